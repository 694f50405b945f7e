"""Set and drift: the heading and speed through the water that make good a course and a speed
over ground in a current (issue 17).

A trajectory leg is a straight line on the chart, so the guidance's laws (paper Section 4)
give a course ``chi`` and a speed ``U`` *over ground*. The boat's velocity over ground is its
velocity through the water plus the current ``c``; the velocity through the water it needs is

    w = U e(chi) - c,         e(chi) = (cos chi, sin chi)  (north, east),

split along the course into ``U - c_par`` (never less than ``min_along_mps``: the boat keeps
way on through the water, it does not turn round to drift with a current faster than its
target) and across it into ``-c_perp``; its length is the speed through the water to ask for.
The heading is corrected like the leeway ``beta`` (spec 5.2), from the boat's *measured*
speed through the water ``V``: the crab angle ``gamma = -asin(c_perp / V)`` (limited to
``max_crab_rad``) turns the water track so that the track over ground is the course,
``psi_d = chi + gamma - beta``. (The angle of ``w`` itself would do only once the boat sails
at the speed asked for; a boat faster than that, as after a start or on a reach it cannot
slow on, would be steered far across its course.) The reach over ground of a water speed
``V`` along a course is ``sqrt(V^2 - c_perp^2) + c_par``, and 0 when ``V <= |c_perp|`` or
the result is <= 0 (the current sets the boat back faster than it can sail): unreachable.
Units: m/s, rad.
"""

from __future__ import annotations

import math

from sailnmpc.core.types import CurrentSample
from sailnmpc.model.dynamics import FloatMath, apparent_wind, forces
from sailnmpc.model.params import BoatParams


def along_across(current: CurrentSample, course_rad: float) -> tuple[float, float]:
    """The current's components (m/s) along ``course_rad`` and across it (positive to
    starboard of the course)."""
    c, s = math.cos(course_rad), math.sin(course_rad)
    return (
        current.north_mps * c + current.east_mps * s,
        current.east_mps * c - current.north_mps * s,
    )


def water_track(
    course_rad: float, speed_mps: float, current: CurrentSample, min_along_mps: float
) -> tuple[float, float]:
    """``(set_rad, water_speed_mps)``: the angle from the course over ground ``course_rad`` to
    the track through the water that makes it good at ``speed_mps`` over ground, and the speed
    through the water (module docstring)."""
    c_par, c_perp = along_across(current, course_rad)
    along = max(speed_mps - c_par, min_along_mps)
    return math.atan2(-c_perp, along), math.hypot(along, c_perp)


def crab_angle(
    course_rad: float,
    water_speed_mps: float,
    current: CurrentSample,
    max_crab_rad: float = math.radians(45.0),
) -> float:
    """The angle (rad) from the course over ground ``course_rad`` to the water track of a boat
    sailing at ``water_speed_mps`` through the water that holds the course against the
    current's across component: ``-asin(c_perp / V)``, limited to ``+-max_crab_rad``."""
    _, c_perp = along_across(current, course_rad)
    ratio = -c_perp / water_speed_mps if water_speed_mps > 0.0 else math.copysign(1.0, -c_perp)
    lim = math.sin(max_crab_rad)
    return math.asin(min(max(ratio, -lim), lim))


def reach_over_ground(water_speed_mps: float, current: CurrentSample, course_rad: float) -> float:
    """The speed (m/s) made good over ground along ``course_rad`` by a boat sailing at
    ``water_speed_mps`` through the water in the current, crabbing to hold the course; 0 when
    the course cannot be made good (module docstring)."""
    c_par, c_perp = along_across(current, course_rad)
    if water_speed_mps <= abs(c_perp):
        return 0.0
    return max(math.sqrt(water_speed_mps**2 - c_perp**2) + c_par, 0.0)


def slowest_over_ground(
    course_rad: float,
    current: CurrentSample,
    wind_speed_mps: float,
    wind_from_rad: float,
    bp: BoatParams,
    sail_max_rad: float,
    cap_mps: float,
    step_mps: float = 0.01,
) -> float:
    """The slowest speed (m/s) over ground along ``course_rad`` at which a boat holding the
    course against the current's across component can sail steadily, its wing fully eased.

    Holding the course takes the crab ``u sin(gamma) = -c_perp`` (:func:`crab_angle`), so a
    current setting the boat to windward makes it bear away; eased to ``sail_max_rad`` (Table
    1) on the leeward side, the wing still drives the boat while the apparent wind comes from
    abaft it. The slowest water speed ``u`` (scanned in ``step_mps`` from ``|c_perp|``) whose
    surge force (:func:`~sailnmpc.model.dynamics.forces`: wing eased, rudder amidships, no
    sway, roll or turn) is not positive gives ``u cos(gamma) + c_par``; ``cap_mps`` when no
    ``u`` up to ``cap_mps`` is.
    """
    c_par, c_perp = along_across(current, course_rad)
    flow = (current.north_mps, current.east_mps)
    u = max(abs(c_perp), step_mps)
    while u <= cap_mps:
        gamma = math.asin(max(min(-c_perp / u, 1.0), -1.0))
        psi = course_rad + gamma
        nu = (u, 0.0, 0.0, 0.0)
        _, a_y = apparent_wind(FloatMath, nu, 0.0, psi, wind_speed_mps, wind_from_rad, bp, flow)
        sail = math.copysign(sail_max_rad, a_y)
        f = forces(FloatMath, nu, 0.0, psi, sail, 0.0, wind_speed_mps, wind_from_rad, bp, flow)
        if f.surge <= 0.0:
            return max(u * math.cos(gamma) + c_par, 0.0)
        u += step_mps
    return cap_mps
