"""Simulated sensors: what the robot reads of the true state and the true wind.

GPS position (north / east, m) with latency, compass heading, gyro rates ``p`` and ``r``,
IMU roll, and the apparent wind at the masthead unit: vane angle and anemometer speed. Each
reading is the true value plus white Gaussian noise of the sensor's standard deviation
(:class:`~sailnmpc.sensing.settings.SensorSettings`); a sensor not due at a sample gives NaN.
The apparent wind is the model's own (:func:`sailnmpc.model.dynamics.apparent_wind`, spec
2.2): the true wind seen from the moving, rolling, heeling boat at the sail point.

Noise draws: one standard normal per sensor channel at every sample from one seeded
generator, whether the sensor is due or not, so a seed gives the same noise whatever the
rates, and :meth:`Sensors.reset` starts the same sequence again.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from sailnmpc.core.angles import wrap_angle
from sailnmpc.core.state import S
from sailnmpc.core.types import CurrentSample, WindSample
from sailnmpc.model.dynamics import FloatMath, apparent_wind
from sailnmpc.model.params import BoatParams
from sailnmpc.sensing.settings import SensorSettings

#: the noise channels, in the order of the per-sample draw
_CHANNELS = ("gps_x", "gps_y", "compass", "gyro_p", "gyro_r", "roll", "vane", "anemometer")


@dataclass(frozen=True)
class Measurements:
    """The readings of one control sample (NaN: the sensor gave no reading at this sample).

    ``gps_x_m`` / ``gps_y_m`` describe the boat ``gps_delay`` samples earlier (the latency);
    ``compass_rad`` is wrapped to (-pi, pi]; ``vane_rad`` is the apparent-wind angle in the
    body frame (0: head-on, +90 deg: from starboard), ``anemometer_mps`` its speed.
    """

    gps_x_m: float
    gps_y_m: float
    gps_delay: int
    compass_rad: float
    gyro_p_radps: float
    gyro_r_radps: float
    roll_rad: float
    vane_rad: float
    anemometer_mps: float


def true_apparent_wind(
    state: np.ndarray,
    wind: WindSample,
    boat: BoatParams,
    current: CurrentSample | None = None,
) -> tuple[float, float]:
    """The apparent-wind angle (rad, body frame) and speed (m/s) at the sail point of a boat
    in ``state`` (10-entry; ``u, v`` through the water) in the true ``wind`` and the water
    ``current`` (None: still water), spec 2.2 and model.md section 12."""
    nu = (float(state[S.U]), float(state[S.V]), float(state[S.P]), float(state[S.R]))
    flow = None if current is None else (current.north_mps, current.east_mps)
    phi, psi = float(state[S.PHI]), float(state[S.PSI])
    a_x, a_y = apparent_wind(FloatMath, nu, phi, psi, wind.speed_mps, wind.from_rad, boat, flow)
    return math.atan2(a_y, a_x), math.hypot(a_x, a_y)


class Sensors:
    """The sensor suite of :class:`~sailnmpc.sensing.settings.SensorSettings`.

    Parameters
    ----------
    settings : SensorSettings
        Noise, rates, latency.
    boat : BoatParams
        The real boat (its sail point is where the wind unit measures).
    dt : float
        Control sample time (s).
    seed : int
        Seed of the noise generator.
    """

    def __init__(self, settings: SensorSettings, boat: BoatParams, dt: float, seed: int) -> None:
        self.settings = settings
        self.boat = boat
        self.dt = dt
        self.seed = int(seed)
        s = settings
        self.gps_delay = int(round(s.gps_latency_s / dt))
        self._std = np.array(
            [
                s.gps_noise_m,
                s.gps_noise_m,
                s.compass_noise_rad,
                s.gyro_noise_radps,
                s.gyro_noise_radps,
                s.roll_noise_rad,
                s.vane_noise_rad,
                s.anemometer_noise_mps,
            ]
        )
        rates = (s.gps_rate_hz, s.compass_rate_hz, s.gyro_rate_hz, s.roll_rate_hz) + (
            s.vane_rate_hz,
            s.anemometer_rate_hz,
        )
        self._per_sample = [min(1.0, f * dt) for f in rates]
        self.reset()

    def reset(self) -> None:
        """Start the noise sequence and the GPS delay line again."""
        self._rng = np.random.default_rng(np.random.SeedSequence([self.seed, len(_CHANNELS)]))
        self._positions: deque[tuple[float, float]] = deque(maxlen=self.gps_delay + 1)
        self.true_apparent = (math.nan, math.nan)

    def due(self, k: int) -> list[bool]:
        """Which of GPS, compass, gyro, roll, vane, anemometer read at sample ``k``: at
        ``k = 0`` and whenever ``k dt`` passes a multiple of the sensor's period."""
        eps = 1e-9
        return [
            k == 0 or math.floor(k * n + eps) > math.floor((k - 1) * n + eps)
            for n in self._per_sample
        ]

    def measure(
        self,
        k: int,
        state: np.ndarray,
        wind: WindSample,
        current: CurrentSample | None = None,
    ) -> Measurements:
        """The readings at sample ``k`` of the true ``state`` (10-entry) in the true ``wind``
        and ``current`` (None: still water; the GPS reads the position over ground)."""
        noise = self._rng.standard_normal(len(_CHANNELS)) * self._std
        self._positions.append((float(state[S.X]), float(state[S.Y])))
        gps, compass, gyro, roll, vane, anemo = self.due(k)
        nan = math.nan
        gps_x = gps_y = nan
        if gps and len(self._positions) == self.gps_delay + 1:
            x_then, y_then = self._positions[0]
            gps_x, gps_y = x_then + noise[0], y_then + noise[1]
        awa, aws = true_apparent_wind(state, wind, self.boat, current)
        self.true_apparent = (awa, aws)  # for the log only: the robot reads the vane
        return Measurements(
            gps_x_m=gps_x,
            gps_y_m=gps_y,
            gps_delay=self.gps_delay,
            compass_rad=wrap_angle(float(state[S.PSI]) + noise[2]) if compass else nan,
            gyro_p_radps=float(state[S.P]) + noise[3] if gyro else nan,
            gyro_r_radps=float(state[S.R]) + noise[4] if gyro else nan,
            roll_rad=float(state[S.PHI]) + noise[5] if roll else nan,
            vane_rad=wrap_angle(awa + noise[6]) if vane else nan,
            anemometer_mps=max(0.0, aws + noise[7]) if anemo else nan,
        )
