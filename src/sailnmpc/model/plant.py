"""The simulated boat: RK4 integration of the model between control samples.

The plant integrates :func:`sailnmpc.model.dynamics.rhs` (the same expression the
controllers use) with fixed-step RK4 at ``internal_step_s`` (default 0.01 s, spec [A26])
under a zero-order hold on the actuator rates and on the wind over one control sample.
The whole sample (all sub-steps) is one compiled CasADi Function call.

Actuator limits of paper Table 1 are enforced here, whatever a controller asks: the
rates are clipped to their bounds and then reduced so that the angles cannot leave their
ranges by the end of the sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from sailnmpc.control.base import WindSample
from sailnmpc.model.dynamics import N_INPUT, N_SIM_STATE, S, casadi_rhs
from sailnmpc.model.params import BoatParams, Limits


@dataclass(frozen=True)
class PlantConfig:
    """Integration settings: control sample ``sample_time_s`` (s), RK4 sub-step (s), and
    the integrator (``"rk4"`` or ``"euler"``)."""

    sample_time_s: float = 0.1
    internal_step_s: float = 0.01
    method: str = "rk4"

    def __post_init__(self) -> None:
        if not self.sample_time_s > 0:
            raise ValueError("scenario.sample_time_s: must be > 0")
        if not self.internal_step_s > 0:
            raise ValueError("plant.internal_step_s: must be > 0")
        if self.method not in ("rk4", "euler"):
            raise ValueError("plant.method: expected 'rk4' or 'euler'")


def build_sample_map(bp: BoatParams, dt: float, substeps: int, method: str = "rk4") -> ca.Function:
    """CasADi Function ``F(x, w, wind_speed, wind_from) -> x_next`` over one sample of
    ``dt`` seconds with ``substeps`` fixed steps of RK4 (or explicit Euler)."""
    f = casadi_rhs(bp)
    x = ca.SX.sym("x", N_SIM_STATE)
    w = ca.SX.sym("w", N_INPUT)
    vw = ca.SX.sym("wind_speed")
    dw = ca.SX.sym("wind_from")
    h = dt / substeps
    xk = x
    for _ in range(substeps):
        if method == "euler":
            xk = xk + h * f(xk, w, vw, dw)
        else:
            k1 = f(xk, w, vw, dw)
            k2 = f(xk + 0.5 * h * k1, w, vw, dw)
            k3 = f(xk + 0.5 * h * k2, w, vw, dw)
            k4 = f(xk + h * k3, w, vw, dw)
            xk = xk + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("plant_step", [x, w, vw, dw], [xk])


class Plant:
    """The boat as simulated.

    Parameters
    ----------
    boat : BoatParams
        Physical parameters (may differ from the controller's model).
    limits : Limits
        Actuator angle and rate limits enforced on every command.
    config : PlantConfig
        Sample time and RK4 sub-step.
    """

    def __init__(self, boat: BoatParams, limits: Limits, config: PlantConfig) -> None:
        self.boat = boat
        self.limits = limits
        self.config = config
        substeps = max(1, round(config.sample_time_s / config.internal_step_s))
        self.substeps = substeps
        self._step = build_sample_map(boat, config.sample_time_s, substeps, config.method)
        self._angle_max = np.array([limits.sail_max_rad, limits.rudder_max_rad])
        self._rate_max = np.array([limits.sail_rate_max_radps, limits.rudder_rate_max_radps])

    def limit_rates(self, state: np.ndarray, rates: np.ndarray) -> np.ndarray:
        """Clip the commanded rates (rad/s) to Table 1's rate and angle limits."""
        dt = self.config.sample_time_s
        angles = state[[S.DS, S.DR]]
        w = np.clip(np.asarray(rates, dtype=float), -self._rate_max, self._rate_max)
        lo = (-self._angle_max - angles) / dt
        hi = (self._angle_max - angles) / dt
        return np.minimum(np.maximum(w, np.minimum(lo, 0.0)), np.maximum(hi, 0.0))

    def step(self, state: np.ndarray, rates: np.ndarray, wind: WindSample) -> np.ndarray:
        """Advance ``state`` by one control sample; returns the new state and never
        modifies the input. ``rates`` are clipped by :meth:`limit_rates` first."""
        w = self.limit_rates(state, rates)
        nxt = np.asarray(self._step(state, w, wind.speed_mps, wind.from_rad)).ravel()
        nxt[[S.DS, S.DR]] = np.clip(nxt[[S.DS, S.DR]], -self._angle_max, self._angle_max)
        return nxt

    def applied_rates(self, state: np.ndarray, rates: np.ndarray) -> np.ndarray:
        """The rates the plant actually applies for a command (for logging)."""
        return self.limit_rates(state, rates)
