"""Set and drift: the heading and speed through the water that make good a course and a speed
over ground in a current (issue 17).

A trajectory leg is a straight line on the chart, so the guidance's laws (paper Section 4)
give a course ``chi`` and a speed ``U`` *over ground*. The boat's velocity over ground is its
velocity through the water plus the current ``c``; the velocity through the water it needs is

    w = U e(chi) - c,         e(chi) = (cos chi, sin chi)  (north, east),

split along the course into ``U - c_par`` (never less than ``min_along_mps``: the boat keeps
way on through the water, it does not turn round to drift with a current faster than its
target) and across it into ``-c_perp``. The heading then takes off the leeway ``beta`` as in
still water (spec 5.2): ``psi_d = atan2(w) - beta``. The reach over ground of a water speed
``V`` along a course is ``sqrt(V^2 - c_perp^2) + c_par``, and 0 when ``V <= |c_perp|`` or
the result is <= 0 (the current sets the boat back faster than it can sail): unreachable.
Units: m/s, rad.
"""

from __future__ import annotations

import math

from sailnmpc.core.types import CurrentSample


def along_across(current: CurrentSample, course_rad: float) -> tuple[float, float]:
    """The current's components (m/s) along ``course_rad`` and across it (positive to
    starboard of the course)."""
    c, s = math.cos(course_rad), math.sin(course_rad)
    return current.north_mps * c + current.east_mps * s, current.east_mps * c - current.north_mps * s


def water_track(
    course_rad: float, speed_mps: float, current: CurrentSample, min_along_mps: float
) -> tuple[float, float]:
    """``(set_rad, water_speed_mps)``: the angle from the course over ground ``course_rad`` to
    the track through the water that makes it good at ``speed_mps`` over ground, and the speed
    through the water (module docstring)."""
    c_par, c_perp = along_across(current, course_rad)
    along = max(speed_mps - c_par, min_along_mps)
    return math.atan2(-c_perp, along), math.hypot(along, c_perp)


def reach_over_ground(water_speed_mps: float, current: CurrentSample, course_rad: float) -> float:
    """The speed (m/s) made good over ground along ``course_rad`` by a boat sailing at
    ``water_speed_mps`` through the water in the current, crabbing to hold the course; 0 when
    the course cannot be made good (module docstring)."""
    c_par, c_perp = along_across(current, course_rad)
    if water_speed_mps <= abs(c_perp):
        return 0.0
    return max(math.sqrt(water_speed_mps**2 - c_perp**2) + c_par, 0.0)
