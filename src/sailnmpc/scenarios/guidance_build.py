"""Build the reference of a scenario: trajectory guidance (paper Section 4) with its
parameters and the speed bound U_max from the boat's speed polar (spec [A15]), or a set-point
schedule; both with targets the boat can reach (:mod:`sailnmpc.guidance.feasible`)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from sailnmpc.core.angles import wrap_angle
from sailnmpc.core.types import CurrentSample, ReferenceSource, WindSample
from sailnmpc.environment.current import CurrentModel
from sailnmpc.environment.wind import WindModel
from sailnmpc.guidance.feasible import (
    ReducedTarget,
    close_hauled_course,
    reachable_speed,
    tacking_made_good,
)
from sailnmpc.guidance.set_drift import along_across, reach_over_ground, slowest_over_ground
from sailnmpc.model.params import BoatParams, Limits
from sailnmpc.scenarios import schema, sections
from sailnmpc.scenarios.checks import mean_wind, unsailable_setpoints
from sailnmpc.scenarios.schema import ScenarioError

if TYPE_CHECKING:
    from sailnmpc.model.polar import Polar


def polar_wind_speed(scen: schema.Scenario) -> float:
    """Wind speed at which the polar is computed: the scenario's mean wind (m/s)."""
    w = scen.wind
    speed = getattr(w, "speed_mps", 12.0)
    return speed if speed > 0.5 else 12.0


def mean_current(current: CurrentModel | None, t0_s: float, t1_s: float) -> CurrentSample | None:
    """The mean current over ``[t0_s, t1_s]`` (sampled every second; None: no current or
    a zero mean)."""
    if current is None:
        return None
    times = np.arange(t0_s, max(t1_s, t0_s) + 1e-9, 1.0)
    samples = [current.at(float(t)) for t in times]
    mean = CurrentSample(
        float(np.mean([c.north_mps for c in samples])),
        float(np.mean([c.east_mps for c in samples])),
    )
    return None if mean.speed_mps == 0.0 else mean


def _board_rad(scen: schema.Scenario, lim: Limits) -> float:
    """The zigzag's close-hauled angle off the wind, psi_zone / 2 + theta (rad, spec 5.3)."""
    return lim.no_go_half_rad + math.radians(scen.guidance.overshoot_deg)


def _slowest_zigzag(
    scen: schema.Scenario,
    lim: Limits,
    polar: Polar,
    course: float,
    wind: WindSample,
    current: CurrentSample,
) -> float:
    """The slowest speed (m/s) the upwind zigzag makes good along ``course`` in the current:
    its boards never slower than the zigzag speed law's floor
    (:func:`~sailnmpc.guidance.zigzag.zigzag_speed`), plus the current along the leg."""
    g = scen.guidance
    board = _board_rad(scen, lim)
    u_max = polar.u_max(wind.from_rad + board, wind, cap=lim.u_max_mps, margin=g.polar_margin)
    floor = max(g.u_min_mps, g.zigzag_speed_floor * u_max, min(g.zigzag_tack_speed_mps, u_max))
    scale = floor / float(polar.speed_at(board))
    twa = wrap_angle(course - wind.from_rad)
    made = tacking_made_good(polar, twa, board, scale)  # no tack losses: the upper estimate
    return max(made + along_across(current, course)[0], 0.0)


def reachable_legs(
    scen: schema.Scenario,
    ref: schema.TrajectorySection,
    lim: Limits,
    polar: Polar,
    wind: WindModel,
    current: CurrentModel | None = None,
    boat: BoatParams | None = None,
    close_hauled_course_rad: float | None = None,
) -> tuple[list[tuple[float, float, float]], list[ReducedTarget]]:
    """The legs ``(duration_s, speed_mps, course_rad)`` with every speed beyond the boat's
    reach in the leg's mean wind (and over ground in its mean current) replaced by
    ``guidance.target_fraction`` of that reach
    (:func:`~sailnmpc.guidance.feasible.reachable_speed`), and the replacements made. In a
    current (unless the guidance ignores it) every leg beyond its reach over ground is
    reported, tracked as given when ``target_fraction = 0`` (a reach of 0: unreachable); a
    leg slower than, or within 10 % of, the slowest the boat can sail in the current with
    its wing eased (``boat``'s :func:`~sailnmpc.guidance.set_drift.slowest_over_ground`; an
    upwind leg: :func:`_slowest_zigzag`) tracks that floor over 0.9 instead (the default
    ``target_fraction``'s margin, the other way)."""
    g = scen.guidance
    if close_hauled_course_rad is None:
        close_hauled_course_rad = close_hauled_course(polar, _board_rad(scen, lim))
    legs, reduced = [], []
    t = 0.0
    for i, leg in enumerate(ref.legs):
        course = math.radians(leg.course_deg)
        speed = leg.speed_mps
        mc = None if g.ignore_current else mean_current(current, t, t + leg.duration_s)
        if g.target_fraction > 0.0 or mc is not None:
            mw = mean_wind(scen, wind, t, t + leg.duration_s)
            reach, upwind = reachable_speed(
                polar,
                course,
                mw.speed_mps,
                mw.from_rad,
                close_hauled_course_rad,
                _board_rad(scen, lim),
                g.tack_efficiency,
                lim.u_max_mps,
            )
            slow = 0.0
            if mc is not None:
                c_par, c_perp = along_across(mc, course)
                if upwind:  # the boards' shares take the cross current, the current adds
                    twa = wrap_angle(course - mw.from_rad)
                    scale = max(mw.speed_mps, 0.0) / polar.wind_speed_mps
                    board = _board_rad(scen, lim)
                    tacking = tacking_made_good(polar, twa, board, scale, c_perp)
                    reach = max(min(g.tack_efficiency * tacking, lim.u_max_mps) + c_par, 0.0)
                else:
                    reach = reach_over_ground(reach, mc, course)
                if upwind:
                    slow = _slowest_zigzag(scen, lim, polar, course, mw, mc)
                elif boat is not None:
                    slow = slowest_over_ground(
                        course, mc, mw.speed_mps, mw.from_rad, boat, lim.sail_max_rad, reach
                    )
            if 0.0 < speed < slow / 0.9 and slow < reach:  # within 10 % of the floor
                reduced.append(
                    ReducedTarget(
                        f"reference.legs[{i}].speed_mps",
                        speed,
                        slow,
                        min(slow / 0.9, reach),
                        polar.best_vmg_mps * mw.speed_mps / polar.wind_speed_mps,
                        upwind,
                        mw.speed_mps,
                        mw.from_rad,
                        mc.speed_mps if mc is not None else 0.0,
                        math.atan2(mc.east_mps, mc.north_mps) if mc is not None else 0.0,
                        too_slow=True,
                        leg=i,
                    )
                )
                speed = reduced[-1].target_mps
            elif speed > reach and (g.target_fraction > 0.0 or mc is not None):
                target = g.target_fraction * reach if g.target_fraction > 0.0 else speed
                reduced.append(
                    ReducedTarget(
                        f"reference.legs[{i}].speed_mps",
                        speed,
                        reach,
                        target,
                        polar.best_vmg_mps * mw.speed_mps / polar.wind_speed_mps,
                        upwind,
                        mw.speed_mps,
                        mw.from_rad,
                        0.0 if mc is None else mc.speed_mps,
                        0.0 if mc is None else math.atan2(mc.east_mps, mc.north_mps),
                        leg=i,
                    )
                )
                speed = target
        legs.append((leg.duration_s, speed, course))
        t += leg.duration_s
    return legs, reduced


def setpoint_schedule(
    scen: schema.Scenario, ref: schema.SetpointsSection, lim: Limits, wind: WindModel
) -> ReferenceSource:
    """The set-point schedule; a heading inside the no-go zone of its phase's mean wind is
    replaced by the close-hauled heading on the nearer tack when
    ``guidance.nogo_setpoints = "close-hauled"``, and reported (the one detector,
    :func:`~sailnmpc.scenarios.checks.unsailable_setpoints`)."""
    from sailnmpc.guidance.setpoints import SetpointSchedule

    entries = [(e.t_s, e.u_mps, math.radians(e.heading_deg)) for e in ref.schedule]
    notices = []
    for found in unsailable_setpoints(scen, wind):
        if found.sailed_rad is not None:
            t_s, u_mps, _ = entries[found.index]
            entries[found.index] = (t_s, u_mps, found.sailed_rad)
            notices.append(found.warning())
    return SetpointSchedule(entries, notices=notices)


def trajectory_guidance(
    scen: schema.Scenario,
    ref: schema.TrajectorySection,
    boat: BoatParams,
    lim: Limits,
    wind: WindModel,
    current: CurrentModel | None = None,
) -> ReferenceSource:
    """LOS / backstepping / zigzag guidance along the scenario's straight legs, each with a
    speed the boat can make good (:func:`reachable_legs`, over ground in a current)."""
    from sailnmpc.guidance.los import GuidanceParams
    from sailnmpc.guidance.tracking import TrajectoryGuidance
    from sailnmpc.guidance.trajectory import Leg, StraightLegTrajectory
    from sailnmpc.model.polar import compute_polar

    g = scen.guidance
    try:
        params = sections.build(GuidanceParams, g, no_go_half_rad=lim.no_go_half_rad)
    except ValueError as err:
        raise ScenarioError(str(err).splitlines()[0]) from None
    polar = compute_polar(boat, lim, polar_wind_speed(scen))
    course_rad = close_hauled_course(polar, _board_rad(scen, lim))
    legs, reduced = reachable_legs(scen, ref, lim, polar, wind, current, boat, course_rad)
    try:
        trajectory = StraightLegTrajectory(
            [Leg(*leg) for leg in legs], start=(ref.start_x_m, ref.start_y_m)
        )
    except ValueError as err:
        raise ScenarioError(str(err).splitlines()[0]) from None
    cap = lim.u_max_mps
    margin = g.polar_margin

    def speed_limit(heading_rad: float, wind) -> float:  # noqa: ANN001
        return polar.u_max(heading_rad, wind, cap=cap, margin=margin)

    floors = {r.leg: r.reachable_mps for r in reduced if r.too_slow}
    return TrajectoryGuidance(
        trajectory,
        params,
        speed_limit,
        reduced_targets=reduced,
        min_speeds=floors,
        close_hauled_course_rad=course_rad,
    )


def mission_guidance(
    scen: schema.Scenario,
    ref: schema.WaypointsSection | schema.StationSection,
    boat: BoatParams,
    lim: Limits,
) -> ReferenceSource:
    """The waypoint course or the station keeping of a mission ``[reference]``, steering by
    the boat's polar in the scenario's mean wind speed (positions placed in the local frame
    of ``[geography]``, :mod:`sailnmpc.scenarios.geo_schema`)."""
    from sailnmpc.core.mission import Station
    from sailnmpc.guidance.station import StationKeeping, StationSettings
    from sailnmpc.guidance.waypoints import WaypointGuidance, WaypointSettings
    from sailnmpc.model.polar import compute_polar
    from sailnmpc.scenarios.geo_schema import local_frame

    polar = compute_polar(boat, lim, polar_wind_speed(scen))
    frame = local_frame(scen)
    if isinstance(ref, schema.WaypointsSection):
        marks = [m.mark(frame) for m in ref.marks]
        settings = sections.build(WaypointSettings, ref)
        return WaypointGuidance(marks, polar, lim.no_go_half_rad, settings, lim.u_max_mps)
    leave = ref.leave.mark(frame) if ref.leave is not None else None
    north, east = ref.centre.local(frame)
    station = Station(north, east, ref.radius_m, ref.duration_s)
    return StationKeeping(
        station,
        polar,
        lim.no_go_half_rad,
        sections.build(StationSettings, ref),
        lim.u_max_mps,
        leave,
    )
