"""The state estimator: an extended Kalman filter over the model of :mod:`sailnmpc.model.dynamics`.

State: the first eight entries of the simulation state, ``[u, v, p, r, phi, psi, x, y]``
(:mod:`sailnmpc.core.state`); the sail and rudder angles come from their encoders (taken as
exact) and the applied rates are known, so they are inputs, not states.

Prediction (once per control sample): the model's RK4 map over the sample
(:func:`sailnmpc.model.plant.build_sample_map`, ``internal_step_s`` steps) in the *estimated*
wind and the current taken as known (the scenario's ``[current]``, zero without one; the
current is not estimated), without wave loads (the filter does not know the sea: the waves are
part of what ``Q`` covers), and its Jacobian ``A = d x_{k+1} / d x_k`` from CasADi's
algorithmic differentiation, one compiled C Function for both (:mod:`sailnmpc.codegen`);
``P <- A P A^T + Q dt`` with a diagonal ``Q`` (white accelerations: the gusts and direction noise
the estimated wind does not carry). Correction: every reading is a direct, independent
measurement of one state entry (``H`` rows of the identity), applied in one batch update (the
same as a sequence of scalar updates, the noises being independent); the compass innovation is
wrapped to (-pi, pi]. A GPS fix describes the boat ``L`` samples earlier (the latency): its
innovation is taken against the position estimate of that sample, kept in a short delay line
that every later position correction also shifts, and the gain is the current one (the error's
propagation over the ``L`` samples is taken as the identity; exact for ``L = 0``).

Output: the filter's state, except that its position corrections reach the output through a
first-order lag of ``output_tau_s`` (the output position is the filter's minus the part of
the past corrections not yet passed on, which decays by ``exp(-dt / tau)`` per sample), so
the guidance sees a position that moves smoothly instead of stepping at every GPS fix.

Why our own EKF rather than filterpy: the prediction must be the package's one model (the
same CasADi expression as the plant and the NMPC, spec 2), with exact Jacobians compiled to C;
the update needs the wrapped heading innovation and the delayed GPS fix. What is left for
the filter is a dozen lines of NumPy on 8 x 8 matrices, and no dependency is added.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from sailnmpc.codegen import BufferedFunction, compiled
from sailnmpc.core.angles import wrap_angle
from sailnmpc.core.state import N_INPUT, N_SIM_STATE, S
from sailnmpc.core.types import CurrentSample, WindSample
from sailnmpc.model.params import BoatParams
from sailnmpc.model.plant import build_sample_map
from sailnmpc.sensing.sensors import Measurements
from sailnmpc.sensing.settings import SensorSettings

#: the estimated entries of the simulation state (the first eight: S.U ... S.Y)
N_EST = 8
_P, _R, _PHI, _PSI, _X, _Y = (int(i) for i in (S.P, S.R, S.PHI, S.PSI, S.X, S.Y))
_DS, _DR = int(S.DS), int(S.DR)
#: the smallest measurement variance used (noise-free sensors keep the update well posed)
_MIN_VARIANCE = 1e-12


def ekf_prediction(boat: BoatParams, dt: float, internal_step_s: float) -> ca.Function:
    """CasADi Function ``(x, w, wind_speed, wind_from, current) -> (x_next, A)``: the
    model's RK4 map over one sample of ``dt`` s in the current ``(c_n, c_e)`` (m/s), no wave
    loads, and its Jacobian with respect to the eight estimated entries (``A``: 8 x 8)."""
    substeps = max(1, round(dt / internal_step_s))
    step = build_sample_map(boat, dt, substeps)
    x = ca.SX.sym("x", N_SIM_STATE)
    w = ca.SX.sym("w", N_INPUT)
    vw = ca.SX.sym("wind_speed")
    dw = ca.SX.sym("wind_from")
    cur = ca.SX.sym("current", 2)
    nxt = step(x, w, vw, dw, cur, ca.DM.zeros(3))
    jac = ca.densify(ca.jacobian(nxt[:N_EST], x[:N_EST]))  # the buffer is dense
    return ca.Function("ekf_predict", [x, w, vw, dw, cur], [nxt, jac])


class StateEstimator:
    """EKF of the vessel state from the readings of :class:`~sailnmpc.sensing.sensors.Sensors`.

    Parameters
    ----------
    settings : SensorSettings
        Sensor noise (the measurement variances) and the estimator tuning.
    boat : BoatParams
        The boat model the robot knows (the controller's).
    dt : float
        Control sample time (s).
    initial_state : np.ndarray
        The 10-entry state the run starts from (known at launch).
    """

    def __init__(
        self, settings: SensorSettings, boat: BoatParams, dt: float, initial_state: np.ndarray
    ) -> None:
        est = settings.estimator
        self._predict = BufferedFunction(compiled(ekf_prediction(boat, dt, est.internal_step_s)))
        a, alpha, pos = est.accel_noise_mps2, est.angular_accel_noise_radps2, est.position_noise_mps
        q = [a, a, alpha, alpha, alpha * dt, alpha * dt, pos, pos]
        self._q = np.diag(np.square(q)) * dt
        s = settings
        self._var = {
            "gps": max(s.gps_noise_m**2, _MIN_VARIANCE),
            "compass": max(s.compass_noise_rad**2, _MIN_VARIANCE),
            "gyro": max(s.gyro_noise_radps**2, _MIN_VARIANCE),
            "roll": max(s.roll_noise_rad**2, _MIN_VARIANCE),
        }
        p0 = [0.1, 0.1, 0.01, 0.01]  # u, v (m/s), p, r (rad/s)
        p0 += [max(s.roll_noise_rad, 1e-3), max(s.compass_noise_rad, 1e-3)]
        p0 += [max(s.gps_noise_m, 0.1)] * 2
        self._p0 = np.diag(np.square(p0))
        self._x0 = np.array(initial_state, dtype=float)
        tau = est.output_tau_s
        self._decay = math.exp(-dt / tau) if tau > 0.0 else 0.0
        self.reset()

    def reset(self) -> None:
        """Start again from the initial state and covariance."""
        self.x = self._x0.copy()
        self.P = self._p0.copy()
        self._history = np.zeros((0, 2))  # the last position estimates, oldest first
        self._filled = 0
        self._lag = np.zeros(2)  # position corrections not yet passed on to the output

    def _remember(self, keep: int) -> None:
        """Append the present position estimate to the delay line of ``keep`` entries."""
        if self._history.shape[0] != keep:
            self._history, self._filled = np.zeros((keep, 2)), 0
        h = self._history
        h[:-1] = h[1:]
        h[-1] = self.x[_X : _Y + 1]
        self._filled = min(self._filled + 1, keep)

    def correct(self, meas: Measurements, sail_rad: float, rudder_rad: float) -> np.ndarray:
        """Apply this sample's readings; the encoders give the actuator angles. Returns the
        10-entry estimate (a copy).

        The readings are independent direct measurements (``H`` rows of the identity), so
        the one batch update below equals the sequence of scalar updates, one per reading.
        """
        x = self.x
        keep = meas.gps_delay + 1
        self._remember(keep)
        rows: list[int] = []
        innov: list[float] = []
        var: list[float] = []
        if not math.isnan(meas.compass_rad):
            rows.append(_PSI)
            innov.append(wrap_angle(meas.compass_rad - x[_PSI]))
            var.append(self._var["compass"])
        if not math.isnan(meas.gyro_r_radps):
            rows += [_P, _R]
            innov += [meas.gyro_p_radps - x[_P], meas.gyro_r_radps - x[_R]]
            var += [self._var["gyro"]] * 2
        if not math.isnan(meas.roll_rad):
            rows.append(_PHI)
            innov.append(meas.roll_rad - x[_PHI])
            var.append(self._var["roll"])
        if not math.isnan(meas.gps_x_m) and self._filled == keep:
            then_x, then_y = self._history[0]  # the estimate when the fix was taken
            rows += [_X, _Y]
            innov += [meas.gps_x_m - then_x, meas.gps_y_m - then_y]
            var += [self._var["gps"]] * 2
        self._lag *= self._decay
        if rows:
            P = self.P
            p_h = P[:, rows]  # P H^T
            gain = np.linalg.solve(p_h[rows, :] + np.diag(var), p_h.T).T  # P H^T S^-1
            step = gain @ np.array(innov)
            x[:N_EST] += step
            self.P = P - gain @ p_h.T
            self._history += step[_X : _Y + 1]  # the delay line moves with the correction
            if self._decay > 0.0:
                self._lag += step[_X : _Y + 1]
        x[_DS], x[_DR] = sail_rad, rudder_rad
        out = x.copy()
        out[_X : _Y + 1] -= self._lag
        return out

    def predict(
        self, rates: np.ndarray, wind: WindSample, current: CurrentSample | None = None
    ) -> None:
        """Propagate the estimate over one sample with the applied ``rates`` (rad/s) in the
        estimated ``wind`` and the known ``current`` (None: still water)."""
        fn = self._predict
        fn.inputs[0][:] = self.x
        fn.inputs[1][:] = rates
        fn.inputs[2][0] = wind.speed_mps
        fn.inputs[3][0] = wind.from_rad
        flow = fn.inputs[4]
        flow[0], flow[1] = (0.0, 0.0) if current is None else (current.north_mps, current.east_mps)
        fn()
        self.x = fn.outputs[0].copy()
        a = fn.outputs[1].reshape(N_EST, N_EST, order="F")
        P = a @ self.P @ a.T + self._q
        self.P = 0.5 * (P + P.T)
