"""Straight-leg reference trajectories and path-frame errors (paper Section 4.1 and 5.2;
spec sections 5.1 and 6.3).

The reference point (x_d, y_d) (m, x north, y east) moves along a sequence of straight legs,
each with a constant speed U_A (m/s) and course psi_A (rad, clockwise from north). The position
is written in closed form (piecewise linear in t), which equals the paper's Euler update
``x_d += U_A cos(psi_A) T, y_d += U_A sin(psi_A) T`` at the exact sample times.

Leg ``i`` is active on ``(T_{i-1}, T_i]`` (spec 6.3: leg 1 is ``0 < t <= 1000 s``) with
``t <= 0`` belonging to the first leg; a tolerance of ``time_tol_s`` absorbs the rounding of
sample times such as ``k * 0.1``. After the last leg the point *stops* at the end point with
U_A = 0 and keeps the last course (``extend=False``, default), or keeps moving along the last
leg (``extend=True``). Before t = 0 the point waits at the start.
"""

from __future__ import annotations

import math
from bisect import bisect_left
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple


@dataclass(frozen=True)
class Leg:
    """One straight leg: duration (s, > 0), speed U_A (m/s, >= 0), course psi_A (rad)."""

    duration_s: float
    speed_mps: float
    course_rad: float


class PathSample(NamedTuple):
    """The reference point at one time: position (m), course psi_A (rad), course rate
    (rad/s, 0 on straight legs; the corner impulse is ignored, spec 6.3), speed U_A (m/s) and
    the active leg index."""

    x_d_m: float
    y_d_m: float
    course_rad: float
    course_rate_radps: float
    speed_mps: float
    leg: int


def path_errors(
    x_m: float, y_m: float, x_d_m: float, y_d_m: float, psi_a_rad: float
) -> tuple[float, float]:
    """Path-frame errors (spec 5.1, paper Section 4.1):

    [x_e; y_e] = [[cos psi_A, sin psi_A], [-sin psi_A, cos psi_A]] [x - x_d; y - y_d].

    Returns ``(x_e, y_e)`` in m: x_e along track (> 0 when the boat is ahead of the point),
    y_e cross track (> 0 when the boat is to the right of the path direction).
    """
    dx = x_m - x_d_m
    dy = y_m - y_d_m
    c = math.cos(psi_a_rad)
    s = math.sin(psi_a_rad)
    return c * dx + s * dy, -s * dx + c * dy


def finite_triple(item: Any, names: tuple[str, str, str], field: str) -> tuple[float, ...]:
    """Three finite floats from an object with attributes ``names`` or a 3-sequence.

    Shared by set-point schedules and trajectory legs; errors name ``field.name``, one line.
    """
    if hasattr(item, names[0]):
        values = tuple(getattr(item, name) for name in names)
    else:
        try:
            values = tuple(item)
        except TypeError:
            raise ValueError(f"{field}: expected ({', '.join(names)}), got {item!r}") from None
        if len(values) != 3:
            raise ValueError(f"{field}: expected 3 values, got {len(values)}")
    out = []
    for name, value in zip(names, values, strict=True):
        try:
            fv = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{field}.{name}: not a number: {value!r}") from None
        if not math.isfinite(fv):
            raise ValueError(f"{field}.{name}: must be finite, got {value!r}")
        out.append(fv)
    return tuple(out)


def _leg_from(item: Any, i: int) -> Leg:
    field = f"trajectory.legs[{i}]"
    duration, speed, course = finite_triple(item, ("duration_s", "speed_mps", "course_rad"), field)
    if duration <= 0.0:
        raise ValueError(f"{field}.duration_s: must be > 0, got {duration!r}")
    if speed < 0.0:
        raise ValueError(f"{field}.speed_mps: must be >= 0, got {speed!r}")
    return Leg(duration, speed, course)


class StraightLegTrajectory:
    """Piecewise-linear reference trajectory made of straight legs.

    Parameters
    ----------
    legs : sequence of :class:`Leg` or ``(duration_s, speed_mps, course_rad)`` triples.
    start : start point ``(x0, y0)`` in m (default the origin).
    extend : keep moving along the last leg after its end (default: stop at the end point).
    time_tol_s : tolerance on leg boundaries (s).

    Examples
    --------
    The comb of spec 6.3 (corners (0, 1000), (500, 1000), end (500, 0))::

        StraightLegTrajectory([(1000, 1.0, pi/2), (1000, 0.5, 0.0), (1000, 1.0, -pi/2)])
    """

    def __init__(
        self,
        legs: Sequence[Any],
        start: tuple[float, float] = (0.0, 0.0),
        extend: bool = False,
        time_tol_s: float = 1e-9,
    ) -> None:
        items = list(legs)
        if not items:
            raise ValueError("trajectory.legs: at least one leg is required")
        self.legs: tuple[Leg, ...] = tuple(_leg_from(item, i) for i, item in enumerate(items))
        x0, y0 = (float(start[0]), float(start[1]))
        if not (math.isfinite(x0) and math.isfinite(y0)):
            raise ValueError(f"trajectory.start: must be finite, got {start!r}")
        self.start = (x0, y0)
        self.extend = bool(extend)
        self.time_tol_s = float(time_tol_s)
        t = 0.0
        x, y = x0, y0
        starts_t, starts_xy, ends_t, vel = [], [], [], []
        for leg in self.legs:
            vx = leg.speed_mps * math.cos(leg.course_rad)
            vy = leg.speed_mps * math.sin(leg.course_rad)
            starts_t.append(t)
            starts_xy.append((x, y))
            vel.append((vx, vy))
            x += vx * leg.duration_s
            y += vy * leg.duration_s
            t += leg.duration_s
            ends_t.append(t)
        self._t0 = tuple(starts_t)
        self._xy0 = tuple(starts_xy)
        self._vel = tuple(vel)
        self._t_end_tol = tuple(te + self.time_tol_s for te in ends_t)
        self._t_end = tuple(ends_t)
        self.end_time_s = t
        self.end_point = (x, y)

    @property
    def n_legs(self) -> int:
        """Number of legs."""
        return len(self.legs)

    def corners(self) -> list[tuple[float, float]]:
        """Start point of every leg followed by the end point (m)."""
        return [*self._xy0, self.end_point]

    def leg_index(self, t: float) -> int:
        """Index of the leg active at time ``t`` (s): leg i on (T_{i-1}, T_i]; clamped to
        [0, n_legs - 1]."""
        i = bisect_left(self._t_end_tol, t)
        n = len(self.legs)
        return i if i < n else n - 1

    def time_to_corner(self, t: float) -> float:
        """Time (s) until the active leg ends and the next begins; ``inf`` on the last leg."""
        i = self.leg_index(t)
        if i >= len(self.legs) - 1:
            return math.inf
        return self._t_end[i] - t

    def finished(self, t: float) -> bool:
        """True once ``t`` is past the end of the last leg."""
        return t > self._t_end_tol[-1]

    def sample(self, t: float) -> PathSample:
        """Reference point, course, course rate, speed and leg index at time ``t`` (s)."""
        i = bisect_left(self._t_end_tol, t)
        n = len(self.legs)
        moving = True
        if i >= n:
            i = n - 1
            moving = self.extend
        leg = self.legs[i]
        x0, y0 = self._xy0[i]
        vx, vy = self._vel[i]
        if not moving:
            return PathSample(*self.end_point, leg.course_rad, 0.0, 0.0, i)
        tau = t - self._t0[i]
        if tau < 0.0:
            tau = 0.0
        return PathSample(x0 + vx * tau, y0 + vy * tau, leg.course_rad, 0.0, leg.speed_mps, i)

    def anticipated(self, t: float, lead_s: float, now: PathSample | None = None) -> PathSample:
        """The leg to steer by at ``t`` when corners are anticipated by ``lead_s`` (s).

        Within ``lead_s`` of a corner this is the *next* leg, with the reference point
        projected onto the next leg's line (so y_e is the offset from the next path and x_e
        the along-track offset from the actual reference point, measured along the next
        course); the boat then turns before the corner instead of after it. Otherwise (and
        for ``lead_s <= 0``) it is :meth:`sample`, returned as the object ``now`` when that
        is given (``sample(t)`` already computed by the caller). Tracking errors are always
        reported against :meth:`sample`.
        """
        if now is None:
            now = self.sample(t)
        if not (lead_s > 0.0 and self.time_to_corner(t) < lead_s):
            return now
        i = now.leg + 1
        leg = self.legs[i]
        xc, yc = self._xy0[i]
        c, s = math.cos(leg.course_rad), math.sin(leg.course_rad)
        along = (now.x_d_m - xc) * c + (now.y_d_m - yc) * s
        return PathSample(xc + along * c, yc + along * s, leg.course_rad, 0.0, leg.speed_mps, i)

    def position(self, t: float) -> tuple[float, float]:
        """Reference point (x_d, y_d) at time ``t`` (m)."""
        s = self.sample(t)
        return s.x_d_m, s.y_d_m

    def course(self, t: float) -> float:
        """Path course psi_A at time ``t`` (rad)."""
        return self.legs[self.leg_index(t)].course_rad

    def course_rate(self, t: float) -> float:
        """Path course rate psi_A_dot (rad/s): 0 on straight legs (corners ignored)."""
        return 0.0

    def speed(self, t: float) -> float:
        """Path speed U_A at time ``t`` (m/s); 0 after the end unless ``extend``."""
        return self.sample(t).speed_mps

    def errors(self, t: float, x_m: float, y_m: float) -> tuple[float, float]:
        """Path-frame errors (x_e, y_e) (m) of a boat at (x, y) at time ``t``."""
        s = self.sample(t)
        return path_errors(x_m, y_m, s.x_d_m, s.y_d_m, s.course_rad)
