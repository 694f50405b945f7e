"""Observation and reward of the environments, from the state of :class:`sailnmpc.sim.loop.Episode`.

Observation (``float64``; :class:`~sailnmpc.core.state.S` indexes the state, :class:`Obs`
the rest)::

    0-9   u, v (m/s), p, r (rad/s), phi, psi (rad), x, y (m, north / east),
          delta_s, delta_r (rad)          the 10-entry simulation state (core.state.S)
    10    u_d (m/s)                       reference surge speed
    11    psi_d (rad)                     reference heading (clockwise from north, any branch)
    12    u_d - u (m/s)                   speed error
    13    wrap(psi_d - psi) (rad)         heading error in (-pi, pi]
    14    x_e (m)                         along-track error of the path (0 without a path)
    15    y_e (m)                         cross-track error of the path (0 without a path)
    16    true wind speed (m/s)
    17    true wind direction, blowing from (rad, clockwise from north)
    18    t (s)                           time of the sample
    19-20 current north, east (m/s)       water velocity over ground the sample's controller
                                          is given (0 without a ``[current]``)

Reward: minus the stage cost of the NMPC's objective (paper Eq. 5, spec 4.2) with the
scenario's NMPC weights (its ``[controller]`` when that is an NMPC, else the default
:class:`~sailnmpc.control.nmpc.problem.NmpcProblem`), evaluated on the state reached at the
end of the sample against the reference the action was chosen for, and on the rates applied::

    r_k = -( sum_i P_i (X_{k+1} - X_ref,k)_i^2 + Q_s omega_s^2 + Q_r omega_r^2 )

over the 8 controller states ``X = [u, v, p, r, phi, psi, delta_s, delta_r]`` with
``X_ref = [u_d, 0, 0, 0, 0, psi_d, 0, 0]`` and the heading difference wrapped, as the NMPC
unwraps its reference (spec [A11]). A run that ends early (capsize or divergence) is charged
each remaining sample at :meth:`CostWeights.stop_cost`, so that ending an episode never pays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from gymnasium import spaces

from sailnmpc.control.nmpc.problem import NmpcProblem
from sailnmpc.core.angles import wrap_angle
from sailnmpc.core.state import CONTROL_STATE, N_SIM_STATE, S
from sailnmpc.core.types import CurrentSample, Reference, WindSample
from sailnmpc.model.params import Limits
from sailnmpc.scenarios import schema, sections


class Obs(IntEnum):
    """Indices of the observation entries after the state (units in the module docstring);
    entries 0-9 are the simulation state, indexed by :class:`sailnmpc.core.state.S`."""

    U_D = N_SIM_STATE
    PSI_D = N_SIM_STATE + 1
    SPEED_ERROR = N_SIM_STATE + 2
    HEADING_ERROR = N_SIM_STATE + 3
    X_E = N_SIM_STATE + 4
    Y_E = N_SIM_STATE + 5
    WIND_SPEED = N_SIM_STATE + 6
    WIND_FROM = N_SIM_STATE + 7
    T = N_SIM_STATE + 8
    CURRENT_NORTH = N_SIM_STATE + 9
    CURRENT_EAST = N_SIM_STATE + 10


N_OBS = N_SIM_STATE + len(Obs)


def observation_space(lim: Limits, duration_s: float) -> spaces.Box:
    """The observation :class:`~gymnasium.spaces.Box`: bounded where the plant bounds the
    entry (actuator angles, Table 1), the heading error (rad), the wind speed (>= 0) and the
    time (``[0, duration_s]``); unbounded otherwise (speeds, rates and the position)."""
    low, high = np.full(N_OBS, -np.inf), np.full(N_OBS, np.inf)
    low[S.DS], high[S.DS] = -lim.sail_max_rad, lim.sail_max_rad
    low[S.DR], high[S.DR] = -lim.rudder_max_rad, lim.rudder_max_rad
    low[Obs.HEADING_ERROR], high[Obs.HEADING_ERROR] = -math.pi, math.pi
    low[Obs.WIND_SPEED] = 0.0
    low[Obs.T], high[Obs.T] = 0.0, duration_s
    return spaces.Box(low, high, dtype=np.float64)


@dataclass(frozen=True)
class CostWeights:
    """Diagonal weights of the reward: ``P`` on the 8 controller states, ``Q`` on the rates
    ``[omega_s, omega_r]`` (paper Eq. 5; units 1/(state unit)^2 and s^2/rad^2)."""

    P: tuple[float, ...]
    Q: tuple[float, ...]

    @classmethod
    def of_scenario(cls, scen: schema.Scenario) -> CostWeights:
        """The weights of the scenario's NMPC (or the default NMPC's)."""
        dt = scen.scenario.sample_time_s
        if isinstance(scen.controller, schema.NmpcSection):
            problem = sections.build(NmpcProblem, scen.controller, sample_time_s=dt)
        else:
            problem = NmpcProblem(sample_time_s=dt)
        return cls(P=tuple(problem.P), Q=tuple(problem.Q))

    def terms(self) -> tuple[tuple[int, float], ...]:
        """``(simulation-state index, weight)`` of the non-zero state weights."""
        return tuple((int(s), w) for s, w in zip(CONTROL_STATE, self.P, strict=True) if w)

    def stop_cost(self, u_d: float, capsize_rad: float) -> float:
        """Cost charged per remaining sample after an early end: a boat stopped, heeled to
        the capsize angle and heading opposite its reference."""
        p = dict(zip(CONTROL_STATE, self.P, strict=True))
        u_d = u_d if math.isfinite(u_d) else 0.0
        return p[S.U] * u_d**2 + p[S.PHI] * capsize_rad**2 + p[S.PSI] * math.pi**2


class Observer:
    """Fills the observation and computes the reward with no allocation beyond the floats
    (one instance per environment)."""

    def __init__(self, weights: CostWeights) -> None:
        self.weights = weights
        self._terms = weights.terms()
        self._q = weights.Q
        self._psi = int(S.PSI)
        self._u = int(S.U)

    def fill(
        self,
        out: np.ndarray,
        state: np.ndarray,
        ref: Reference,
        wind: WindSample,
        t: float,
        current: CurrentSample | None = None,
    ) -> None:
        """Write the observation of ``state`` (10-entry), ``ref``, ``wind`` and ``current``
        (None: no current, entries 0) at ``t`` (s) into ``out`` (length :data:`N_OBS`)."""
        out[:N_SIM_STATE] = state
        u_d, psi_d = ref.u_mps, ref.psi_rad
        out[Obs.U_D] = u_d
        out[Obs.PSI_D] = psi_d
        out[Obs.SPEED_ERROR] = u_d - state[self._u]
        out[Obs.HEADING_ERROR] = wrap_angle(psi_d - state[self._psi])
        x_e, y_e = ref.x_e_m, ref.y_e_m
        out[Obs.X_E] = x_e if x_e == x_e else 0.0
        out[Obs.Y_E] = y_e if y_e == y_e else 0.0
        out[Obs.WIND_SPEED] = wind.speed_mps
        out[Obs.WIND_FROM] = wind.from_rad
        out[Obs.T] = t
        out[Obs.CURRENT_NORTH] = 0.0 if current is None else current.north_mps
        out[Obs.CURRENT_EAST] = 0.0 if current is None else current.east_mps

    def cost(self, state: np.ndarray, ref: Reference, rates: np.ndarray) -> float:
        """The stage cost (module docstring) of ``state`` against ``ref`` with ``rates``."""
        total = self._q[0] * rates[0] * rates[0] + self._q[1] * rates[1] * rates[1]
        for i, w in self._terms:
            if i == self._psi:
                e = wrap_angle(float(state[i]) - ref.psi_rad)
            elif i == self._u:
                e = float(state[i]) - ref.u_mps
            else:
                e = float(state[i])
            total += w * e * e
        return float(total)
