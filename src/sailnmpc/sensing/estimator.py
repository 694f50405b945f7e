"""The state estimator: an extended Kalman filter over the model of :mod:`sailnmpc.model.dynamics`.

State: the first eight entries of the simulation state, ``[u, v, p, r, phi, psi, x, y]``
(:mod:`sailnmpc.core.state`); the sail and rudder angles come from their encoders (taken as
exact) and the applied rates are known, so they are inputs, not states.

Prediction (once per control sample): the model's RK4 map over the sample
(:func:`sailnmpc.model.plant.build_sample_map`, ``internal_step_s`` steps) in the *estimated*
wind, and its Jacobian ``A = d x_{k+1} / d x_k`` from CasADi's algorithmic differentiation,
one compiled C Function for both (:mod:`sailnmpc.codegen`); ``P <- A P A^T + Q dt`` with a
diagonal ``Q`` (white accelerations: the gusts and direction noise the estimated wind does
not carry). Correction: every reading is a direct, independent measurement of one state
entry (``H`` a unit row), applied as a sequence of scalar updates (no matrix inverse); the
compass innovation is wrapped to (-pi, pi]. A GPS fix describes the boat ``L`` samples
earlier (the latency): its innovation is taken against the position estimate of that
sample, kept in a short delay line that every later position correction also shifts, and
the gain is the current one (the error's propagation over the ``L`` samples is taken as the
identity; exact for ``L = 0``).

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
from sailnmpc.core.types import WindSample
from sailnmpc.model.params import BoatParams
from sailnmpc.model.plant import build_sample_map
from sailnmpc.sensing.sensors import Measurements
from sailnmpc.sensing.settings import SensorSettings

#: the estimated entries of the simulation state (the first eight: S.U ... S.Y)
N_EST = 8
#: the smallest measurement variance used (noise-free sensors keep the update well posed)
_MIN_VARIANCE = 1e-12


def ekf_prediction(boat: BoatParams, dt: float, internal_step_s: float) -> ca.Function:
    """CasADi Function ``(x, w, wind_speed, wind_from) -> (x_next, A)``: the model's RK4
    map over one sample of ``dt`` s and its Jacobian with respect to the eight estimated
    entries (``A``: 8 x 8)."""
    substeps = max(1, round(dt / internal_step_s))
    step = build_sample_map(boat, dt, substeps)
    x = ca.SX.sym("x", N_SIM_STATE)
    w = ca.SX.sym("w", N_INPUT)
    vw = ca.SX.sym("wind_speed")
    dw = ca.SX.sym("wind_from")
    nxt = step(x, w, vw, dw)
    jac = ca.densify(ca.jacobian(nxt[:N_EST], x[:N_EST]))  # the buffer is dense
    return ca.Function("ekf_predict", [x, w, vw, dw], [nxt, jac])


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
        self.reset()

    def reset(self) -> None:
        """Start again from the initial state and covariance."""
        self.x = self._x0.copy()
        self.P = self._p0.copy()
        self._history: list[tuple[float, float]] = []

    def _scalar_update(self, i: int, innovation: float, variance: float) -> None:
        """Kalman update with the direct measurement of entry ``i`` (``H = e_i``)."""
        P = self.P
        gain = P[:, i] / (P[i, i] + variance)
        before = self.x[S.X], self.x[S.Y]
        self.x[:N_EST] += gain * innovation
        self.P = P - np.outer(gain, P[i, :])
        dx, dy = self.x[S.X] - before[0], self.x[S.Y] - before[1]
        if dx or dy:  # the delay line moves with every position correction
            self._history = [(hx + dx, hy + dy) for hx, hy in self._history]

    def correct(self, meas: Measurements, sail_rad: float, rudder_rad: float) -> np.ndarray:
        """Apply this sample's readings; the encoders give the actuator angles. Returns the
        10-entry estimate (a copy)."""
        self._history.append((float(self.x[S.X]), float(self.x[S.Y])))
        del self._history[: -(meas.gps_delay + 1)]
        x = self.x
        if not math.isnan(meas.compass_rad):
            innov = wrap_angle(meas.compass_rad - x[S.PSI])
            self._scalar_update(S.PSI, innov, self._var["compass"])
        if not math.isnan(meas.gyro_r_radps):
            self._scalar_update(S.P, meas.gyro_p_radps - x[S.P], self._var["gyro"])
            self._scalar_update(S.R, meas.gyro_r_radps - x[S.R], self._var["gyro"])
        if not math.isnan(meas.roll_rad):
            self._scalar_update(S.PHI, meas.roll_rad - x[S.PHI], self._var["roll"])
        if not math.isnan(meas.gps_x_m) and len(self._history) == meas.gps_delay + 1:
            then_x, _ = self._history[0]
            self._scalar_update(S.X, meas.gps_x_m - then_x, self._var["gps"])
            _, then_y = self._history[0]
            self._scalar_update(S.Y, meas.gps_y_m - then_y, self._var["gps"])
        self.x[S.DS], self.x[S.DR] = sail_rad, rudder_rad
        return self.x.copy()

    def predict(self, rates: np.ndarray, wind: WindSample) -> None:
        """Propagate the estimate over one sample with the applied ``rates`` (rad/s) in the
        estimated ``wind``."""
        fn = self._predict
        fn.inputs[0][:] = self.x
        fn.inputs[1][:] = rates
        fn.inputs[2][0] = wind.speed_mps
        fn.inputs[3][0] = wind.from_rad
        fn()
        self.x = fn.outputs[0].copy()
        a = fn.outputs[1].reshape(N_EST, N_EST, order="F")
        P = a @ self.P @ a.T + self._q
        self.P = 0.5 * (P + P.T)
