"""Gymnasium environments on the sailnmpc plant (the optional extra ``pip install
'sailnmpc[rl]'``; nothing else in the package imports Gymnasium).

Importing this package registers ``sailnmpc/CourseKeeping-v0`` and
``sailnmpc/LineFollowing-v0``::

    import gymnasium
    import sailnmpc.envs

    env = gymnasium.make("sailnmpc/LineFollowing-v0", scenario="paper-comb",
                         overrides={"scenario.duration_s": 300.0})
    obs, info = env.reset(seed=0)

(or ``gymnasium.make("sailnmpc.envs:sailnmpc/LineFollowing-v0")`` without the import).
Environment: :class:`~sailnmpc.envs.sail_env.SailEnv`; observation and reward:
:mod:`sailnmpc.envs.observe`; the NMPC and the PID as policies:
:mod:`sailnmpc.envs.policies`.
"""

from __future__ import annotations

from sailnmpc.envs.observe import Obs
from sailnmpc.envs.registration import ENV_IDS, register_envs
from sailnmpc.envs.task import Task

__all__ = ["ENV_IDS", "Obs", "Task", "register_envs"]

register_envs()
