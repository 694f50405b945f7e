"""Sensor and estimator settings (SI units, radians): the ``[sensors]`` table.

The defaults are the ``preset = "typical"`` figures (docs/sensing.md): GPS 1.5 m standard
deviation at 5 Hz with 0.2 s latency, compass 1 deg, gyro 0.2 deg/s, IMU roll 0.5 deg, vane
5 deg and anemometer 0.5 m/s, all but the GPS at 10 Hz. ``preset = "ideal"``
(:data:`IDEAL`) is the same set without noise or latency.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sailnmpc.core.settings import setting


@dataclass(frozen=True)
class EstimatorSettings:
    """Tuning of the EKF (:mod:`sailnmpc.sensing.estimator`) and of the true-wind filter
    (:mod:`sailnmpc.sensing.wind_estimate`).

    ``accel_noise_mps2`` / ``angular_accel_noise_radps2`` are the standard deviations of the
    white process noise on the surge / sway and roll / yaw accelerations (what the model
    with the estimated wind leaves unexplained: the gusts and direction noise of the true
    wind); ``position_noise_mps`` a small random walk on the position rows.
    ``internal_step_s`` is the RK4 step of the prediction. ``wind_direction_tau_s`` and
    ``wind_speed_tau_s`` are the time constants (s) of the first-order low-pass of the
    true-wind direction (on its unit vector: a circular average) and speed.
    ``output_tau_s`` (0: off) smooths the position the guidance and the controller get: each
    GPS correction of the filter reaches the output over this time constant instead of in
    one step (the filter itself is not changed). Measured on the comb (README, "Sensors and
    estimator"): without it the 5 Hz correction steps make the Lyapunov speed law jump
    (u_d changes by 0.13 m/s RMS from sample to sample, 0.04 with 3 s).
    """

    accel_noise_mps2: float = setting(0.05, gt=0.0)
    angular_accel_noise_radps2: float = setting(0.05, gt=0.0)
    position_noise_mps: float = setting(0.02, gt=0.0)
    internal_step_s: float = setting(0.05, gt=0.0, le=1.0)
    wind_direction_tau_s: float = setting(5.0, ge=0.0)
    wind_speed_tau_s: float = setting(1.0, ge=0.0)
    output_tau_s: float = setting(3.0, ge=0.0)


@dataclass(frozen=True)
class SensorSettings:
    """Noise (one standard deviation, white Gaussian), rate (Hz) and latency of each sensor.

    A sensor with rate ``f`` reads at the first control sample at or after each multiple of
    ``1 / f``; a rate above the control rate reads at every sample. The GPS latency is
    rounded to whole control samples (the reading taken at ``t`` describes the boat at
    ``t - latency``). The vane and anemometer sit at the sail's centre of effort (the point
    whose apparent wind drives the model's sail force, spec 2.2). ``seed`` (None: the
    scenario's seed) seeds every noise stream.
    """

    gps_noise_m: float = setting(1.5, ge=0.0)
    gps_rate_hz: float = setting(5.0, gt=0.0)
    gps_latency_s: float = setting(0.2, ge=0.0, le=5.0)
    compass_noise_rad: float = setting(math.radians(1.0), ge=0.0)
    compass_rate_hz: float = setting(10.0, gt=0.0)
    gyro_noise_radps: float = setting(math.radians(0.2), ge=0.0)
    gyro_rate_hz: float = setting(10.0, gt=0.0)
    roll_noise_rad: float = setting(math.radians(0.5), ge=0.0)
    roll_rate_hz: float = setting(10.0, gt=0.0)
    vane_noise_rad: float = setting(math.radians(5.0), ge=0.0)
    vane_rate_hz: float = setting(10.0, gt=0.0)
    anemometer_noise_mps: float = setting(0.5, ge=0.0)
    anemometer_rate_hz: float = setting(10.0, gt=0.0)
    seed: int | None = setting(None, ge=0)
    estimator: EstimatorSettings = setting(EstimatorSettings())


#: ``preset = "ideal"``: the typical rates without noise or latency (file keys, degrees)
IDEAL: dict[str, float] = {
    "gps_noise_m": 0.0,
    "gps_latency_s": 0.0,
    "compass_noise_deg": 0.0,
    "gyro_noise_degps": 0.0,
    "roll_noise_deg": 0.0,
    "vane_noise_deg": 0.0,
    "anemometer_noise_mps": 0.0,
}
