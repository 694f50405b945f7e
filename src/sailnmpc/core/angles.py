"""Angle helpers and the one no-go predicate (spec [A2], [A11]).

Angles are radians, clockwise from north; wind directions are the direction the wind comes
*from* (spec [A1]).
"""

from __future__ import annotations

import math
from typing import Any, overload

import numpy as np


def wrap_angle(a: float) -> float:
    """Wrap an angle to (-pi, pi] (rad)."""
    w = math.remainder(a, 2.0 * math.pi)
    return math.pi if w == -math.pi else w


def wrap_angles(a: np.ndarray) -> np.ndarray:
    """Wrap an array of angles to [-pi, pi) (rad); the array twin of :func:`wrap_angle`."""
    return np.remainder(np.asarray(a) + np.pi, 2.0 * np.pi) - np.pi


def heading_reference(psi: float, psi_d: float) -> float:
    """Shortest-turn heading reference unwrapped near ``psi`` (rad, spec [A11]):
    ``psi + wrap(psi_d - psi)``."""
    return psi + wrap_angle(psi_d - psi)


@overload
def in_no_go(heading_rad: float, wind_from_rad: float, half_rad: float) -> bool: ...
@overload
def in_no_go(heading_rad: np.ndarray, wind_from_rad: np.ndarray, half_rad: float) -> np.ndarray: ...


def in_no_go(heading_rad: Any, wind_from_rad: Any, half_rad: float) -> Any:
    """True iff the heading lies inside the no-go zone, ``|wrap(heading - psi_tw)| < half``
    (spec [A2]; ``half`` is psi_zone / 2, rad).

    The one no-go predicate of the package: guidance (LOS clip, zigzag latch), the NMPC's
    constraint switch and the metrics all ask it. Floats are wrapped with :func:`wrap_angle`
    and give a ``bool``; arrays (either argument) with :func:`wrap_angles` and give a boolean
    array.
    """
    if isinstance(heading_rad, np.ndarray) or isinstance(wind_from_rad, np.ndarray):
        return np.abs(wrap_angles(heading_rad - wind_from_rad)) < half_rad
    return abs(wrap_angle(heading_rad - wind_from_rad)) < half_rad
