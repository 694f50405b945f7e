"""Environment speed: steps per second of ``sailnmpc.envs`` beside the plant's own samples
per second, measured in the same process (run: ``python benchmarks/env_speed.py``; needs the
``[rl]`` extra).

For each environment: the bare environment (``env.unwrapped``) and the one
``gymnasium.make`` returns (its order-enforcing and checker wrappers), driven by uniformly
random actions drawn beforehand from a seeded generator (the environment's own cost) and by
``env.action_space.sample()`` at every step (what a naive loop pays); then the vectorised
path, ``gymnasium.make_vec`` with ``vectorization_mode="sync"`` (one process) and
``"async"`` (one process per environment), in environment steps per second. Episodes that
end are reset inside the timed loop. The target of issue 18: at least 20 000 steps/s on one
core for the single environment.
"""

from __future__ import annotations

import argparse
import os
import time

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


def vector_steps_per_second(env_id: str, num_envs: int, mode: str, n: int) -> float:
    vec = gymnasium.make_vec(env_id, num_envs=num_envs, vectorization_mode=mode)
    vec.reset(seed=0)
    high = vec.single_action_space.high
    actions = np.random.default_rng(0).uniform(-high, high, size=(n, num_envs, 2))
    start = time.perf_counter()
    for k in range(n):
        vec.step(actions[k])  # sub-environments reset themselves (autoreset)
    rate = n * num_envs / (time.perf_counter() - start)
    vec.close()
    return rate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=30000, help="steps per measurement")
    ap.add_argument("--num-envs", type=int, default=8, help="environments of the sync vector")
    ap.add_argument("--async-envs", type=int, default=2, help="processes of the async vector")
    args = ap.parse_args()
    n = args.steps
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; {n} steps each")
    for env_id in sorted(sailnmpc.envs.ENV_IDS):
        env = gymnasium.make(env_id)
        plant = plant_samples_per_second(env, n)
        bare = env_steps_per_second(env.unwrapped, n, sample=False)
        wrapped = env_steps_per_second(env, n, sample=False)
        sampled = env_steps_per_second(env, n, sample=True)
        sync = vector_steps_per_second(env_id, args.num_envs, "sync", n // args.num_envs)
        asyn = vector_steps_per_second(env_id, args.async_envs, "async", n // args.async_envs)
        print(f"{env_id} (scenario {env.unwrapped.scenario.scenario.name})")
        print(f"  plant.step alone            {plant:9.0f} samples/s")
        rows = (
            ("env, pre-drawn actions", bare),
            ("make(), pre-drawn actions", wrapped),
            ("make(), action_space.sample()", sampled),
            (f"make_vec sync x{args.num_envs}", sync),
            (f"make_vec async x{args.async_envs}", asyn),
        )
        for label, rate in rows:
            print(f"  {label:<29} {rate:9.0f} steps/s  ({rate / plant:.2f} x plant)")


if __name__ == "__main__":
    main()
