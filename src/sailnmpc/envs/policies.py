"""Controllers of the package as policies on an environment's observation.

``policy(obs) -> action`` rebuilds from the observation what the closed loop of ``sailnmpc
run`` gives a controller (the 10-entry state, ``Reference(u_d, psi_d)``, the wind sample, the
current sample when the scenario has a ``[current]`` and ``t``) and returns the controller's
rates as an action of the environment (physical or normalised). Driven this way the NMPC of a
scenario reproduces ``sailnmpc run`` of it, in a current too: same samples, same rates, same
metrics. Call :meth:`ControllerPolicy.reset` after each
``env.reset()`` (it clears warm starts and integrators).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sailnmpc.campaign.edit import apply_overrides
from sailnmpc.core.state import N_SIM_STATE
from sailnmpc.core.types import Command, Controller, CurrentSample, Reference, WindSample
from sailnmpc.envs.observe import Obs
from sailnmpc.scenarios import build, schema


class ControllerPolicy:
    """A :class:`~sailnmpc.core.types.Controller` as a policy of ``env`` (a
    :class:`~sailnmpc.envs.sail_env.SailEnv`, wrapped or not).

    Attributes
    ----------
    controller : Controller
        The wrapped controller.
    last_command : Command or None
        The controller's last command (status, solve time, iterations, cost).
    """

    def __init__(self, controller: Controller, env: Any) -> None:
        self.controller = controller
        self._env = env.unwrapped
        self._has_current = self._env.setup.current is not None
        self.last_command: Command | None = None

    def reset(self) -> None:
        """Forget warm starts and integrators (call after ``env.reset()``)."""
        self.controller.reset()
        self.last_command = None

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """The action for observation ``obs`` (:class:`~sailnmpc.envs.observe.Obs`)."""
        state = np.array(obs[:N_SIM_STATE], dtype=float)
        ref = Reference(float(obs[Obs.U_D]), float(obs[Obs.PSI_D]))
        wind = WindSample(float(obs[Obs.WIND_SPEED]), float(obs[Obs.WIND_FROM]))
        current = (
            CurrentSample(float(obs[Obs.CURRENT_NORTH]), float(obs[Obs.CURRENT_EAST]))
            if self._has_current
            else None
        )
        cmd = self.controller(float(obs[Obs.T]), state, ref, wind, current)
        self.last_command = cmd
        return self._env.action_of(cmd.rates_radps)


def controller_policy(env: Any, section: Any) -> ControllerPolicy:
    """The controller of a ``[controller]`` table (a validated section, or a mapping such as
    ``{"kind": "pid", "kp_heading": 0.8}``) built for ``env``'s scenario, as a policy."""
    scen = env.unwrapped.scenario
    if isinstance(section, dict):  # validated as the scenario's [controller] would be
        section = apply_overrides(scen, {"controller": section}, scen.scenario.name).controller
    boat, lim = build.boat_params(scen.boat), build.limits(scen.limits)
    return ControllerPolicy(build.controller(section, scen, boat, lim), env)


def nmpc_policy(env: Any) -> ControllerPolicy:
    """The scenario's NMPC (its ``[controller]`` when ``kind = "nmpc"``, else the default
    NMPC) as a policy of ``env``."""
    ctrl = env.unwrapped.scenario.controller
    return controller_policy(
        env, ctrl if isinstance(ctrl, schema.NmpcSection) else {"kind": "nmpc"}
    )


def pid_policy(env: Any) -> ControllerPolicy:
    """The scenario's PID (its ``[controller]`` when ``kind = "pid"``, else the paper's
    Table 2 gains) as a policy of ``env``."""
    ctrl = env.unwrapped.scenario.controller
    return controller_policy(env, ctrl if isinstance(ctrl, schema.PidSection) else {"kind": "pid"})
