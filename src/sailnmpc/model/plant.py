"""The simulated boat: RK4 integration of the model between control samples.

The plant integrates :func:`sailnmpc.model.dynamics.rhs` (the same expression the
controllers use) with fixed-step RK4 at ``internal_step_s`` (default 0.01 s, spec [A26])
under a zero-order hold on the actuator rates, the wind, the current and the external (wave)
loads over one control sample.
The whole sample (all sub-steps) is one CasADi Function, compiled to C and cached
(:mod:`sailnmpc.codegen`), called through a zero-copy buffer.

Actuator limits of paper Table 1 are enforced here, whatever a controller asks: the
rates are clipped to their bounds and then reduced so that the angles cannot leave their
ranges by the end of the sample.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from sailnmpc.codegen import BufferedFunction, compiled
from sailnmpc.core.state import N_INPUT, N_SIM_STATE, S
from sailnmpc.core.types import CurrentSample, WaveLoads, WindSample
from sailnmpc.model.dynamics import casadi_rhs
from sailnmpc.model.params import BoatParams, Limits, PlantConfig

_DS, _DR = int(S.DS), int(S.DR)


def build_sample_map(bp: BoatParams, dt: float, substeps: int, method: str = "rk4") -> ca.Function:
    """CasADi Function ``F(x, w, wind_speed, wind_from, current, tau) -> x_next`` over one
    sample of ``dt`` seconds with ``substeps`` fixed steps of RK4 (or explicit Euler);
    ``current`` = (c_n, c_e) (m/s), ``tau`` = external (sway N, roll N m, yaw N m)."""
    f = casadi_rhs(bp, current=True, disturbance=True)
    x = ca.SX.sym("x", N_SIM_STATE)
    w = ca.SX.sym("w", N_INPUT)
    vw = ca.SX.sym("wind_speed")
    dw = ca.SX.sym("wind_from")
    cur = ca.SX.sym("current", 2)
    tau = ca.SX.sym("tau", 3)
    h = dt / substeps
    xk = x
    for _ in range(substeps):
        if method == "euler":
            xk = xk + h * f(xk, w, vw, dw, cur, tau)
        else:
            k1 = f(xk, w, vw, dw, cur, tau)
            k2 = f(xk + 0.5 * h * k1, w, vw, dw, cur, tau)
            k3 = f(xk + 0.5 * h * k2, w, vw, dw, cur, tau)
            k4 = f(xk + h * k3, w, vw, dw, cur, tau)
            xk = xk + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("plant_step", [x, w, vw, dw, cur, tau], [xk])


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
        step = build_sample_map(boat, config.sample_time_s, substeps, config.method)
        self._step = BufferedFunction(compiled(step))
        self._dt = config.sample_time_s
        self._sail = (limits.sail_max_rad, limits.sail_rate_max_radps)
        self._rudder = (limits.rudder_max_rad, limits.rudder_rate_max_radps)

    def limit_rates(self, state: np.ndarray, rates: np.ndarray) -> np.ndarray:
        """Clip the commanded rates (rad/s) to Table 1's rate and angle limits."""
        out = np.empty(2)
        out[0] = _limit_rate(float(rates[0]), state[_DS], *self._sail, self._dt)
        out[1] = _limit_rate(float(rates[1]), state[_DR], *self._rudder, self._dt)
        return out

    def step(
        self,
        state: np.ndarray,
        rates: np.ndarray,
        wind: WindSample,
        current: CurrentSample | None = None,
        loads: WaveLoads | None = None,
    ) -> np.ndarray:
        """Advance ``state`` by one control sample; returns the new state and never
        modifies the input. ``rates`` are clipped by :meth:`limit_rates` first; ``current``
        and the external ``loads`` (None: none) are held over the sample."""
        fn = self._step
        fn.inputs[0][:] = state
        fn.inputs[1][:] = self.limit_rates(state, rates)
        fn.inputs[2][0] = wind.speed_mps
        fn.inputs[3][0] = wind.from_rad
        cur, tau = fn.inputs[4], fn.inputs[5]
        cur[0], cur[1] = (0.0, 0.0) if current is None else (current.north_mps, current.east_mps)
        if loads is None:
            tau[:] = 0.0
        else:
            tau[0], tau[1], tau[2] = loads.sway_n, loads.roll_nm, loads.yaw_nm
        fn()
        nxt = fn.outputs[0].copy()
        for i, amax in ((_DS, self._sail[0]), (_DR, self._rudder[0])):
            nxt[i] = min(max(nxt[i], -amax), amax)
        return nxt


def _limit_rate(w: float, angle: float, amax: float, wmax: float, dt: float) -> float:
    """Rate ``w`` (rad/s) clipped to ``|w| <= wmax`` and so that ``angle + w dt`` stays in
    ``[-amax, amax]`` (a rate back towards the range is always allowed)."""
    w = min(max(w, -wmax), wmax)
    lo = min((-amax - angle) / dt, 0.0)
    hi = max((amax - angle) / dt, 0.0)
    return min(max(w, lo), hi)
