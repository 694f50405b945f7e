"""The environment ids, registered with Gymnasium under the ``sailnmpc`` namespace."""

from __future__ import annotations

import gymnasium

from sailnmpc.envs.task import Task

#: id -> task of every registered environment
ENV_IDS: dict[str, Task] = {
    "sailnmpc/CourseKeeping-v0": Task.COURSE_KEEPING,
    "sailnmpc/LineFollowing-v0": Task.LINE_FOLLOWING,
}


def register_envs() -> None:
    """Register :data:`ENV_IDS` (once; later calls do nothing). The episode length is the
    scenario's ``duration_s`` (the environment truncates itself), so no ``max_episode_steps``;
    ``gymnasium.make_vec`` builds :class:`~sailnmpc.envs.vector.SailVectorEnv` unless a
    ``vectorization_mode`` is given."""
    for env_id, task in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point="sailnmpc.envs.sail_env:SailEnv",
                vector_entry_point="sailnmpc.envs.vector:SailVectorEnv",
                kwargs={"task": task.value},
            )
