"""Apparent wind and surge force of the boat as the sail-side supervisor
(:mod:`~sailnmpc.control.nmpc.sailside`) sees them: plain-float evaluations of
:mod:`sailnmpc.model.dynamics` (the one model), at the present state or in steady, upright
sailing (no sway, roll or turn). SI units, rad."""

from __future__ import annotations

import math

import numpy as np

from sailnmpc.core.state import S
from sailnmpc.core.types import CurrentSample
from sailnmpc.model.dynamics import FloatMath, apparent_wind, forces
from sailnmpc.model.params import BoatParams


def _current(current: CurrentSample | None) -> tuple[float, float] | None:
    return None if current is None else (current.north_mps, current.east_mps)


def apparent_wind_angle(
    state: np.ndarray,
    wind_speed: float,
    wind_from: float,
    bp: BoatParams,
    current: CurrentSample | None = None,
) -> float:
    """Apparent-wind angle ``beta`` (rad, 0 head-on, negative from port) of a 10-entry state
    (in the current, None: none)."""
    u, v, p, r, phi, psi = (float(state[i]) for i in (S.U, S.V, S.P, S.R, S.PHI, S.PSI))
    cur = _current(current)
    a_x, a_y = apparent_wind(FloatMath, (u, v, p, r), phi, psi, wind_speed, wind_from, bp, cur)
    return math.atan2(a_y, a_x)


def steady_apparent_wind_angle(
    heading_rad: float,
    u_mps: float,
    wind_speed: float,
    wind_from: float,
    bp: BoatParams,
    current: CurrentSample | None = None,
) -> float:
    """Apparent-wind angle ``beta`` (rad) of steady, upright sailing at ``heading_rad`` and
    surge speed ``u_mps`` (no sway, roll or turn; :func:`apparent_wind` with those values)."""
    a_x, a_y = apparent_wind(
        FloatMath,
        (u_mps, 0.0, 0.0, 0.0),
        0.0,
        heading_rad,
        wind_speed,
        wind_from,
        bp,
        _current(current),
    )
    return math.atan2(a_y, a_x)


def steady_surge_force(
    heading_rad: float,
    u_mps: float,
    sail_rad: float,
    wind_speed: float,
    wind_from: float,
    bp: BoatParams,
    current: CurrentSample | None = None,
) -> float:
    """Surge force (N) on the boat sailing steadily and upright at ``heading_rad`` and surge
    speed ``u_mps`` through the water with the wing at ``sail_rad``: :func:`forces` with no
    sway, roll or turn and the rudder amidships (the approximation of
    :func:`steady_apparent_wind_angle`). Positive: that trim drives the boat faster than
    ``u_mps``; the hull resistance grows faster with speed than the drive, so its sign says
    on which side of ``u_mps`` the trim's steady speed lies."""
    f = forces(
        FloatMath,
        (u_mps, 0.0, 0.0, 0.0),
        0.0,
        heading_rad,
        sail_rad,
        0.0,
        wind_speed,
        wind_from,
        bp,
        _current(current),
    )
    return float(f.surge)
