"""Rounding a mark quickly (issue 16, fleet race): where on its circle to steer for.

A mark is reached anywhere within its acceptance radius, so a course sailed centre to centre
gives away up to a radius at each end of every leg. :func:`rounding_point` chooses the point of
a circle inside the mark's (``share`` of its radius, so that the boat stays inside for a scored
sample) that the polar reaches soonest from the boat and then leaves soonest for the next mark:
the least time of each stretch is its length over the polar's best velocity made good along its
bearing (:class:`MadeGood`, tacking or gybing freely; the same measure as the course's lower
bound, :func:`~sailnmpc.guidance.feasible.lower_bound_s`). Units: m, s, rad.
"""

from __future__ import annotations

import math

import numpy as np

from sailnmpc.core.mission import Mark
from sailnmpc.guidance.feasible import best_made_good
from sailnmpc.model.polar import Polar


class MadeGood:
    """The polar's best velocity made good (m/s) along any bearing off the wind, tacking or
    gybing freely (:func:`~sailnmpc.guidance.feasible.best_made_good`), tabulated every
    ``step_rad`` over ``[0, pi]`` (the polar is symmetric about the wind) and interpolated."""

    def __init__(self, polar: Polar, step_rad: float = math.radians(2.0)) -> None:
        self._twa = np.linspace(0.0, math.pi, round(math.pi / step_rad) + 1)
        self._vmg = np.array([best_made_good(polar, float(a)) for a in self._twa])

    def __call__(self, bearing_twa_rad: np.ndarray) -> np.ndarray:
        """The best made good (m/s, at the polar's wind speed) along the bearings (rad off
        the wind's from-direction)."""
        a = np.abs(np.remainder(np.asarray(bearing_twa_rad) + math.pi, 2 * math.pi) - math.pi)
        return np.interp(a, self._twa, self._vmg)


def rounding_point(
    mark: Mark,
    x: float,
    y: float,
    after: tuple[float, float] | None,
    wind_from_rad: float,
    made_good: MadeGood,
    share: float,
    n_points: int = 72,
) -> tuple[float, float]:
    """The point (north, east, m) of the circle of ``share * mark.radius_m`` round ``mark``
    that minimises the polar's least time from the boat at (``x``, ``y``) to it plus, when
    ``after`` (the next point, m) is given, from it on to ``after``: each stretch's length
    over :class:`MadeGood` along its bearing in the wind from ``wind_from_rad`` (rad).
    ``n_points`` candidates are tried, equally spaced round the circle."""
    rho = share * mark.radius_m
    if rho <= 0.0:
        return mark.north_m, mark.east_m
    th = np.linspace(0.0, 2 * math.pi, n_points, endpoint=False)
    pn, pe = mark.north_m + rho * np.cos(th), mark.east_m + rho * np.sin(th)

    def stretch(
        n0: float | np.ndarray,
        e0: float | np.ndarray,
        n1: float | np.ndarray,
        e1: float | np.ndarray,
    ) -> np.ndarray:
        dn, de = np.subtract(n1, n0), np.subtract(e1, e0)
        vmg = made_good(np.arctan2(de, dn) - wind_from_rad)
        return np.hypot(dn, de) / np.maximum(vmg, 1e-6)

    cost = stretch(x, y, pn, pe)
    if after is not None:
        cost = cost + stretch(pn, pe, after[0], after[1])
    k = int(np.argmin(cost))
    return float(pn[k]), float(pe[k])
