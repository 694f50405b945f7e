"""True wind from the apparent wind measured on the moving, heeling boat, then filtered.

The vane and anemometer give the apparent wind at the sail point as a body-frame
*coming-from* vector ``(a_x, a_y) = AWS (cos AWA, sin AWA)``. The model's apparent wind
(:func:`sailnmpc.model.dynamics.apparent_wind`, spec 2.2) is::

    a_x = V cos(psi_tw - psi) + u - r y_s
    a_y = V sin(psi_tw - psi) cos(phi) + v + r x_s - p z_s

plus, in a current ``(c_n, c_e)`` (model.md section 12: ``u, v`` are through the water, the
air is still over ground), the current's components along / across the heading
``(c_x, c_y)``: ``c_x`` added to ``a_x`` and ``c_y cos(phi)`` to ``a_y``. So with the
estimated velocity ``(u, v, p, r)``, roll ``phi``, heading ``psi`` and the current the true
wind follows exactly (:func:`true_wind_from_apparent`)::

    V cos(psi_tw - psi) = a_x - u - c_x + r y_s
    V sin(psi_tw - psi) = (a_y - v - r x_s + p z_s) / cos(phi) - c_y

The current is taken as known (the scenario's ``[current]``); it is not estimated.

:class:`WindEstimator` low-passes the result with first-order filters: the direction on its
unit vector (a circular average, no jump at +-180 deg) with ``wind_direction_tau_s``, the
speed with ``wind_speed_tau_s`` (ArduPilot's and Southampton's practice: the tack logic needs
an averaged wind). Until a filter has seen ``tau / dt`` readings it is the running mean of
them (gain ``max(dt / (tau + dt), 1 / n)`` at the ``n``-th reading), so the first noisy
reading does not linger.
"""

from __future__ import annotations

import math

import numpy as np

from sailnmpc.core.state import S
from sailnmpc.core.types import CurrentSample, WindSample
from sailnmpc.model.dynamics import FloatMath, current_along_across
from sailnmpc.model.params import BoatParams
from sailnmpc.sensing.sensors import Measurements
from sailnmpc.sensing.settings import EstimatorSettings


def true_wind_from_apparent(
    awa_rad: float,
    aws_mps: float,
    state: np.ndarray,
    boat: BoatParams,
    current: CurrentSample | None = None,
) -> WindSample:
    """The true wind (speed m/s, from-direction rad) whose apparent wind at the sail point of
    a boat in ``state`` (10-entry: velocities through the water, roll, heading) in the water
    ``current`` (None: still water) has angle ``awa_rad`` and speed ``aws_mps``: the exact
    inverse of :func:`sailnmpc.model.dynamics.apparent_wind`."""
    u, v, p, r = (float(state[i]) for i in (S.U, S.V, S.P, S.R))
    phi, psi = float(state[S.PHI]), float(state[S.PSI])
    a_x = aws_mps * math.cos(awa_rad)
    a_y = aws_mps * math.sin(awa_rad)
    along = a_x - u + r * boat.sail_y_m
    across = (a_y - v - r * boat.sail_x_m + p * boat.sail_z_m) / math.cos(phi)
    if current is not None:
        c_x, c_y = current_along_across(FloatMath, (current.north_mps, current.east_mps), psi)
        along -= c_x
        across -= c_y
    return WindSample(math.hypot(along, across), psi + math.atan2(across, along))


class WindEstimator:
    """Filtered true wind from the vane, the anemometer and the state estimate.

    Parameters
    ----------
    settings : EstimatorSettings
        The two filter time constants (s; 0: no filtering).
    boat : BoatParams
        The boat model the robot knows (its sail point).
    dt : float
        Control sample time (s).
    """

    def __init__(self, settings: EstimatorSettings, boat: BoatParams, dt: float) -> None:
        self.boat = boat
        self._a_dir = dt / (settings.wind_direction_tau_s + dt)
        self._a_speed = dt / (settings.wind_speed_tau_s + dt)
        self.reset()

    def reset(self) -> None:
        """Forget the filtered wind (the next reading starts it)."""
        self._c = self._s = self._speed = math.nan
        self._readings = 0
        self.raw = WindSample(math.nan, math.nan)

    def update(
        self, meas: Measurements, estimate: np.ndarray, current: CurrentSample | None = None
    ) -> WindSample:
        """The filtered wind after this sample's readings (held when the vane or the
        anemometer gave none) in the known ``current`` (None: still water); ``raw`` keeps the
        unfiltered true wind of the last reading."""
        if not (math.isnan(meas.vane_rad) or math.isnan(meas.anemometer_mps)):
            raw = true_wind_from_apparent(
                meas.vane_rad, meas.anemometer_mps, estimate, self.boat, current
            )
            self.raw = raw
            c, s = math.cos(raw.from_rad), math.sin(raw.from_rad)
            self._readings += 1
            if math.isnan(self._c):
                self._c, self._s, self._speed = c, s, raw.speed_mps
            else:  # a running mean until the filter's memory is full
                a_dir = max(self._a_dir, 1.0 / self._readings)
                self._c += a_dir * (c - self._c)
                self._s += a_dir * (s - self._s)
                a_speed = max(self._a_speed, 1.0 / self._readings)
                self._speed += a_speed * (raw.speed_mps - self._speed)
        return WindSample(self._speed, math.atan2(self._s, self._c))
