"""Environment speed: steps per second of ``sailnmpc.envs`` beside the plant's own samples
per second, measured in the same process (run: ``python benchmarks/env_speed.py``; needs the
``[rl]`` extra).

For each environment: the bare environment (``env.unwrapped``) and the one
``gymnasium.make`` returns (its order-enforcing and checker wrappers), driven by uniformly
random actions drawn beforehand from a seeded generator (the environment's own cost) and by
``env.action_space.sample()`` at every step (what a naive loop pays); then the vectorised
path, ``gymnasium.make_vec`` with its default (the registered
:class:`~sailnmpc.envs.vector.SailVectorEnv`), ``vectorization_mode="sync"`` (Gymnasium's
``SyncVectorEnv``, one process) and ``"async"`` (one process per environment), in
environment steps per second. Episodes that end are reset inside the timed loop. Each rate
is the best of ``--repeat`` rounds of all the measurements (interleaved: a shared machine's
load changes during a run). The target of
issue 18: at least 20 000 steps/s on one core for the single environment.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from functools import partial

import gymnasium
import numpy as np

import sailnmpc.envs
from sailnmpc.core.types import WindSample


def plant_samples_per_second(env: gymnasium.Env, n: int) -> float:
    plant = env.unwrapped.setup.plant
    x = np.array(env.unwrapped.setup.initial_state)
    wind, rates = WindSample(12.0, 0.0), np.array([0.1, 0.0])
    start = time.perf_counter()
    for _ in range(n):
        x = plant.step(x, rates, wind)
    return n / (time.perf_counter() - start)


def env_steps_per_second(env: gymnasium.Env, n: int, sample: bool) -> float:
    env.reset(seed=0)
    env.action_space.seed(0)
    high = env.action_space.high
    actions = np.random.default_rng(0).uniform(-high, high, size=(n, 2))
    start = time.perf_counter()
    for k in range(n):
        action = env.action_space.sample() if sample else actions[k]
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return n / (time.perf_counter() - start)


def vector_steps_per_second(vec: gymnasium.vector.VectorEnv, n: int) -> float:
    vec.reset(seed=0)
    high = vec.single_action_space.high
    actions = np.random.default_rng(0).uniform(-high, high, size=(n, vec.num_envs, 2))
    start = time.perf_counter()
    for k in range(n):
        vec.step(actions[k])  # sub-environments reset themselves (autoreset)
    return n * vec.num_envs / (time.perf_counter() - start)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=30000, help="steps per measurement")
    ap.add_argument("--num-envs", type=int, default=8, help="environments of the sync vector")
    ap.add_argument("--async-envs", type=int, default=2, help="processes of the async vector")
    ap.add_argument("--repeat", type=int, default=3, help="measurements per rate (best kept)")
    args = ap.parse_args()
    n, r, nv, na = args.steps, args.repeat, args.num_envs, args.async_envs
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; {n} steps each")
    for env_id in sorted(sailnmpc.envs.ENV_IDS):
        report(env_id, n, r, nv, na)


def report(env_id: str, n: int, repeat: int, nv: int, na: int) -> None:
    """Print the rates of one environment (module docstring): each measurement is taken
    ``repeat`` times, interleaved with the others, and the best is kept."""
    env = gymnasium.make(env_id)
    vectors = {
        mode: gymnasium.make_vec(env_id, num_envs=num, vectorization_mode=mode)
        for mode, num in ((None, nv), ("sync", nv), ("async", na))
    }
    rows: list[tuple[str, Callable[[], float]]] = [
        ("plant.step alone (samples/s)", partial(plant_samples_per_second, env, n)),
        ("env, pre-drawn actions", partial(env_steps_per_second, env.unwrapped, n, False)),
        ("make(), pre-drawn actions", partial(env_steps_per_second, env, n, False)),
        ("make(), action_space.sample()", partial(env_steps_per_second, env, n, True)),
    ]
    for mode, vec in vectors.items():
        label = f"make_vec {mode or 'default'} x{vec.num_envs} ({type(vec).__name__})"
        rows.append((label, partial(vector_steps_per_second, vec, n // vec.num_envs)))
    rates = [0.0] * len(rows)
    for _ in range(repeat):
        for i, (_, measure) in enumerate(rows):
            rates[i] = max(rates[i], measure())
    for vec in vectors.values():
        vec.close()
    print(f"{env_id} (scenario {env.unwrapped.scenario.scenario.name})")
    for (label, _), rate in zip(rows, rates, strict=True):
        print(f"  {label:<40} {rate:9.0f} /s  ({rate / rates[0]:.2f} x plant)")


if __name__ == "__main__":
    main()
