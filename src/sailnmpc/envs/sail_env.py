"""The Gymnasium environment: the scenario's plant, wind and reference, an agent's rates.

One step is one control sample of :class:`sailnmpc.sim.loop.Episode` (the loop ``sailnmpc
run`` uses): the wind and reference of the sample are in the observation, the action is held
over it, the plant integrates it. Observation and reward: :mod:`sailnmpc.envs.observe`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from sailnmpc.core.state import S
from sailnmpc.envs.observe import N_OBS, CostWeights, Observer, observation_space
from sailnmpc.envs.task import Overrides, Task, task_scenario
from sailnmpc.scenarios import schema
from sailnmpc.scenarios.build import build_setup, limits
from sailnmpc.sim.log import Log, Outcome, Result
from sailnmpc.sim.loop import Episode


class SailEnv(gymnasium.Env[np.ndarray, np.ndarray]):
    """A sailboat under the scenario's wind, steered by sail- and rudder-angle rates.

    Parameters
    ----------
    task : Task or str
        ``"course-keeping"`` (a set-point schedule) or ``"line-following"`` (trajectory legs).
    scenario : str, Path, Scenario or None
        Shipped name, TOML path or loaded scenario (default :attr:`Task.default_scenario`).
    overrides : mapping or sequence of str, optional
        Scenario keys to change, as ``sailnmpc run --set`` (:func:`~.task.task_scenario`).
    normalize_actions : bool
        False: the action is ``[omega_s, omega_r]`` in rad/s within Table 1's rate limits;
        True: in ``[-1, 1]``, scaled by those limits.
    randomize : bool
        False: every episode is the scenario's run. True: each :meth:`reset` draws, from the
        environment's generator (``reset(seed=...)``), the wind's noise seed (paper-variable
        wind) and the initial heading (uniform on the circle).
    observe_estimate : bool
        With a ``[sensors]`` table: True observes the estimator's state and filtered wind
        (``Episode.estimate``, ``Episode.wind_estimate``) instead of the true ones, as the NMPC
        does (the reference's errors are the estimate's either way; the reward stays on the
        true state). Without sensors the two are the same.
    record : bool
        Keep the episode's log (:meth:`episode_result`, :meth:`episode_metrics`).
    render_mode : str or None
        ``"rgb_array"``: :meth:`render` returns the boat seen from above (H, W, 3 uint8).
    base_dir : Path, optional
        Folder for the relative paths of a scenario given as an object.

    Notes
    -----
    ``terminated`` when the boat capsizes (``|roll| > plant.capsize_deg``) or the state
    becomes non-finite; ``truncated`` after ``scenario.duration_s``. ``info`` holds ``t_s``
    and, at the end, ``outcome`` and ``termination`` (as ``summary.json``). Options of
    :meth:`reset`: ``wind_seed`` (int) and ``heading_deg`` (float) override the draws.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        task: Task | str = Task.LINE_FOLLOWING,
        scenario: str | Path | schema.Scenario | None = None,
        overrides: Overrides = None,
        *,
        normalize_actions: bool = False,
        randomize: bool = False,
        observe_estimate: bool = False,
        record: bool = False,
        render_mode: str | None = None,
        base_dir: Path | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: expected None or 'rgb_array' (got {render_mode!r})")
        self.task = Task(task)
        self.scenario, self.base_dir = task_scenario(self.task, scenario, overrides, base_dir)
        self.setup = build_setup(self.scenario, self.base_dir, agent_driven=True)
        self._initial = np.array(self.setup.initial_state, dtype=float)
        self._wind_seed = getattr(self.setup.wind, "seed", 0)
        self.limits = limits(self.scenario.limits)
        self.rate_max = np.array(
            [self.limits.sail_rate_max_radps, self.limits.rudder_rate_max_radps]
        )
        self.normalize_actions = bool(normalize_actions)
        self.randomize = bool(randomize)
        self.observe_estimate = bool(observe_estimate)
        self.record = bool(record)
        self.render_mode = render_mode
        self.weights = CostWeights.of_scenario(self.scenario)
        self._observer = Observer(self.weights)
        self._capsize_rad = self.setup.plant.config.capsize_rad
        self.episode = Episode(self.setup)
        self.steps = self.episode.steps
        self._scale = self.rate_max if self.normalize_actions else np.ones(2)
        self._bound = np.ones(2) if self.normalize_actions else self.rate_max
        self.action_space = spaces.Box(-self._bound, self._bound, dtype=np.float64)
        self.observation_space = observation_space(
            self.limits, self.steps * self.setup.sample_time_s
        )
        self._obs = np.zeros(N_OBS)
        self._action = np.zeros(2)
        self._track = np.zeros((self.steps + 1, 2))
        self._renderer: Any = None

    # ------------------------------------------------------------------ gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        options = options or {}
        unknown = sorted(set(options) - {"wind_seed", "heading_deg"})
        if unknown:
            raise ValueError(f"reset options: unknown {unknown}; known: wind_seed, heading_deg")
        initial = self._initial.copy()
        wind = self.setup.wind
        wind_seed = options.get("wind_seed")
        heading = options.get("heading_deg")
        if self.randomize:
            draw_seed = int(self.np_random.integers(2**31))
            draw_heading = float(self.np_random.uniform(-180.0, 180.0))
            wind_seed = draw_seed if wind_seed is None else wind_seed
            heading = draw_heading if heading is None else heading
        if hasattr(wind, "reseed"):  # no draw, no option: the scenario's own seed
            wind.reseed(self._wind_seed if wind_seed is None else int(wind_seed))
        if heading is not None:
            initial[S.PSI] = math.radians(float(heading))
        self.setup.initial_state = initial
        self.episode.log = Log(self.steps) if self.record else None
        self.episode.reset()
        self._track[0] = initial[S.X], initial[S.Y]
        return self._observe(), {"t_s": 0.0}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        reward, terminated, truncated = self.advance(action)
        ep = self.episode
        info: dict[str, Any] = {"t_s": ep.t}
        if ep.done:
            info["outcome"] = ep.outcome.value
            info["termination"] = ep.termination
        return self._observe(), reward, terminated, truncated, info

    def advance(self, action: np.ndarray) -> tuple[float, bool, bool]:
        """:meth:`step` without the observation and the info: ``(reward, terminated,
        truncated)`` (:meth:`observe_into` gives the observation; the vector path uses it)."""
        ep = self.episode
        if ep.done:
            raise RuntimeError("step() after the episode ended: call reset()")
        ref = ep.ref
        a = self._action
        a[0] = action[0]
        a[1] = action[1]
        a *= self._scale
        ep.advance(a)
        x = ep.state
        reward = -self._observer.cost(x, ref, ep.rates)
        terminated = ep.outcome is not Outcome.COMPLETED
        if terminated:
            left = self.steps - ep.k
            reward -= left * self.weights.stop_cost(ref.u_mps, self._capsize_rad)
            if not math.isfinite(reward):
                reward = -1e12
        self._track[ep.k] = x[S.X], x[S.Y]
        return reward, terminated, ep.done and not terminated

    def render(self) -> np.ndarray | None:
        """The boat seen from above as an RGB array (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            return None
        if self._renderer is None:
            from sailnmpc.envs.render import BoatRenderer

            corridor = self.scenario.guidance.corridor_m if self.task is Task.LINE_FOLLOWING else 0
            self._renderer = BoatRenderer(title=self.scenario.scenario.name, corridor_m=corridor)
        ep = self.episode
        return self._renderer.frame(ep.state, ep.ref, ep.wind, ep.t, self._track[: ep.k + 1])

    def close(self) -> None:
        self._renderer = None

    # ------------------------------------------------------------------ helpers
    def _observe(self) -> np.ndarray:
        self.observe_into(self._obs)
        return self._obs.copy()

    def observe_into(self, out: np.ndarray) -> None:
        """Write the current observation into ``out`` (length ``N_OBS``)."""
        ep = self.episode
        if self.observe_estimate:
            self._observer.fill(out, ep.estimate, ep.ref, ep.wind_estimate, ep.t, ep.current)
        else:
            self._observer.fill(out, ep.state, ep.ref, ep.wind, ep.t, ep.current)
        if ep.outcome is Outcome.DIVERGED:  # a non-finite state ends the episode: keep obs finite
            np.nan_to_num(out, copy=False, nan=0.0, posinf=1e12, neginf=-1e12)

    def rates_of(self, action: np.ndarray) -> np.ndarray:
        """The rates (rad/s) an action stands for."""
        return np.asarray(action, dtype=float) * self._scale

    def action_of(self, rates_radps: np.ndarray) -> np.ndarray:
        """The action that stands for rates ``rates_radps`` (rad/s), inside the action space."""
        a = np.asarray(rates_radps, dtype=float) / self._scale
        return np.clip(a, -self._bound, self._bound)

    def episode_result(self) -> Result:
        """The log of the episode so far (``record=True``), as ``sailnmpc run`` keeps it."""
        ep = self.episode
        if ep.log is None:
            raise RuntimeError("episode_result() needs the environment made with record=True")
        result = ep.log.result(
            outcome=ep.outcome, termination=ep.termination, final_state=ep.state.copy()
        )
        result.extra["setup"] = self.setup
        return result

    def episode_metrics(self) -> dict[str, Any]:
        """The metrics of ``summary.json`` (``legs`` for Table 9, ``phases``, ...) of the
        episode so far (``record=True``)."""
        from sailnmpc.api import summarize

        return summarize(self.scenario, self.episode_result())["metrics"]
