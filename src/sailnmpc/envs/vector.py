"""The vectorised path: ``num_envs`` environments stepped in one process into preallocated
batch arrays (``gymnasium.make_vec(id, num_envs)``, the registered ``vector_entry_point``).

Gymnasium's :class:`~gymnasium.vector.SyncVectorEnv` (``vectorization_mode="sync"``) and
:class:`~gymnasium.vector.AsyncVectorEnv` (``"async"``, one process per environment) work too;
this one skips their per-step copies and info dictionaries. Autoreset is Gymnasium's
``NEXT_STEP`` mode: the step after an environment's episode ended resets it (its action is
ignored, reward 0, both flags false). ``infos`` is empty; each sub-environment is in
:attr:`SailVectorEnv.envs`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from sailnmpc.envs.observe import N_OBS
from sailnmpc.envs.sail_env import SailEnv
from sailnmpc.envs.task import Overrides, Task
from sailnmpc.scenarios import schema


class SailVectorEnv(VectorEnv):
    """``num_envs`` :class:`~sailnmpc.envs.sail_env.SailEnv` of the same scenario (the other
    parameters are theirs). ``reset(seed=s)`` seeds environment ``i`` with ``s + i`` (a list
    gives one seed each), as Gymnasium's vector environments do."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int,
        task: Task | str = Task.LINE_FOLLOWING,
        scenario: str | Path | schema.Scenario | None = None,
        overrides: Overrides = None,
        *,
        normalize_actions: bool = False,
        randomize: bool = False,
        observe_estimate: bool = False,
        base_dir: Path | None = None,
    ) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs: expected at least 1 (got {num_envs})")
        self.envs = [
            SailEnv(
                task,
                scenario,
                overrides,
                normalize_actions=normalize_actions,
                randomize=randomize,
                observe_estimate=observe_estimate,
                base_dir=base_dir,
            )
            for _ in range(num_envs)
        ]
        self.num_envs = num_envs
        self.single_observation_space = self.envs[0].observation_space
        self.single_action_space = self.envs[0].action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._obs = np.zeros((num_envs, N_OBS))
        self._rewards = np.zeros(num_envs)
        self._terminated = np.zeros(num_envs, dtype=bool)
        self._truncated = np.zeros(num_envs, dtype=bool)
        self._ended = np.zeros(num_envs, dtype=bool)

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is None or isinstance(seed, int):
            seeds = [None if seed is None else seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: expected {self.num_envs} seeds (got {len(seeds)})")
        for i, env in enumerate(self.envs):
            env.reset(seed=seeds[i], options=options)
            env.observe_into(self._obs[i])
        self._ended[:] = False
        return self._obs.copy(), {}

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        obs, rewards, ended = self._obs, self._rewards, self._ended
        terminated, truncated = self._terminated, self._truncated
        for i, env in enumerate(self.envs):
            if ended[i]:
                env.reset()
                rewards[i], terminated[i], truncated[i] = 0.0, False, False
            else:
                rewards[i], terminated[i], truncated[i] = env.advance(actions[i])
            env.observe_into(obs[i])
        np.logical_or(terminated, truncated, out=ended)
        return obs.copy(), rewards.copy(), terminated.copy(), truncated.copy(), {}

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()
