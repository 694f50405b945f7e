"""A policy beside the NMPC on the same episodes and metrics (needs the ``[rl]`` extra).

The environment ``sailnmpc/CourseKeeping-v0`` (the paper's constant-wind set-point, u_d =
1 m/s, psi_d = 130 deg) with a random start heading per seed; each episode is sailed by the
scenario's NMPC, by the PID baseline and by a random policy (stand-ins for a learned one: any
``policy(obs) -> action`` fits), and each row prints the return (the sum of the rewards,
minus the NMPC's stage costs) and the metrics ``sailnmpc run`` writes to ``summary.json``
(mean |speed error| and |heading error| after the first 20 s, max |roll|, the outcome).

Run: ``python examples/policy_vs_nmpc.py [SECONDS]`` (episodes of 60 s by default; prints
only).
"""

from __future__ import annotations

import sys

import gymnasium
import numpy as np

import sailnmpc.envs  # noqa: F401 - registers the environments
from sailnmpc.envs.policies import nmpc_policy, pid_policy


class RandomPolicy:
    """Uniform random rates within the action space (seeded)."""

    def __init__(self, env: gymnasium.Env, seed: int) -> None:
        self.space = env.action_space
        self.seed = seed

    def reset(self) -> None:
        self.space.seed(self.seed)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return self.space.sample()


def episode(env: gymnasium.Env, policy, seed: int) -> tuple[float, dict]:
    """Return and metrics of one episode of ``policy`` from ``reset(seed=seed)``."""
    obs, _ = env.reset(seed=seed)
    policy.reset()
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        total += reward
        done = terminated or truncated
    return total, env.unwrapped.episode_metrics()


def main(seconds: float) -> None:
    env = gymnasium.make(
        "sailnmpc/CourseKeeping-v0",
        overrides={"scenario.duration_s": seconds},
        randomize=True,
        record=True,
    )
    policies = {
        "nmpc": nmpc_policy(env),
        "pid": pid_policy(env),
        "random": RandomPolicy(env, seed=0),
    }
    print(
        f"{'seed':>4}  {'policy':<7} {'return':>10}  {'|u err|':>7}  {'|psi err|':>9}  "
        f"{'max roll':>8}  outcome"
    )
    for seed in (1, 2):
        for name, policy in policies.items():
            total, m = episode(env, policy, seed)
            phase = m["phases"][0] if m.get("phases") else {}
            print(
                f"{seed:>4}  {name:<7} {total:10.1f}  "
                f"{phase.get('speed_error_mean_mps', float('nan')):5.2f} m/s  "
                f"{phase.get('heading_error_mean_deg', float('nan')):5.1f} deg  "
                f"{m['max_abs_roll_deg']:4.1f} deg  {m['outcome']}"
            )
    heading = np.degrees(env.unwrapped.setup.initial_state[5])
    print(f"last start heading: {heading:.1f} deg (drawn from reset(seed=...))")


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 60.0)
