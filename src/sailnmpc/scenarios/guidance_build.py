"""Build trajectory guidance (paper Section 4) from a scenario: trajectory, parameters and the
speed bound U_max from the boat's speed polar (spec [A15])."""

from __future__ import annotations

import math

from sailnmpc.core.types import ReferenceSource
from sailnmpc.model.params import BoatParams, Limits
from sailnmpc.scenarios import schema, sections
from sailnmpc.scenarios.schema import ScenarioError


def polar_wind_speed(scen: schema.Scenario) -> float:
    """Wind speed at which the polar is computed: the scenario's mean wind (m/s)."""
    w = scen.wind
    speed = getattr(w, "speed_mps", 12.0)
    return speed if speed > 0.5 else 12.0


def trajectory_guidance(
    scen: schema.Scenario, ref: schema.TrajectorySection, boat: BoatParams, lim: Limits
) -> ReferenceSource:
    """LOS / backstepping / zigzag guidance along the scenario's straight legs."""
    from sailnmpc.guidance.los import GuidanceParams
    from sailnmpc.guidance.tracking import TrajectoryGuidance
    from sailnmpc.guidance.trajectory import Leg, StraightLegTrajectory
    from sailnmpc.model.polar import compute_polar

    g = scen.guidance
    try:
        params = sections.build(GuidanceParams, g, no_go_half_rad=lim.no_go_half_rad)
        legs = [
            Leg(leg.duration_s, leg.speed_mps, math.radians(leg.course_deg)) for leg in ref.legs
        ]
        trajectory = StraightLegTrajectory(legs, start=(ref.start_x_m, ref.start_y_m))
    except ValueError as err:
        raise ScenarioError(str(err).splitlines()[0]) from None
    polar = compute_polar(boat, lim, polar_wind_speed(scen))
    cap = lim.u_max_mps
    margin = g.polar_margin

    def speed_limit(heading_rad: float, wind) -> float:  # noqa: ANN001
        return polar.u_max(heading_rad, wind, cap=cap, margin=margin)

    return TrajectoryGuidance(trajectory, params, speed_limit)
