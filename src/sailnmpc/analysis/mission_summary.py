"""A run's mission results for ``summary.json`` (``metrics.score``) and the run's printout.

With ``[mission] task = "fleet-race"`` the run's 1 s samples (those of ``track_wgs84.csv``)
are scored by :func:`~sailnmpc.analysis.scoring.score_fleet_race`, with ``"station-keeping"``
by :func:`~sailnmpc.analysis.scoring.score_station_keeping`. When the run has a course of
marks (a fleet-race mission, or a ``[reference]`` with ``marks``) the polar's lower bound of
its timed part is added (:func:`~sailnmpc.guidance.feasible.lower_bound_s`, first mark to
last, in the run's mean wind), with the elapsed time's ratio to it.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from sailnmpc.analysis.scoring import score_fleet_race, score_station_keeping
from sailnmpc.analysis.wgs84_track import per_second
from sailnmpc.scenarios import schema
from sailnmpc.scenarios.geo_schema import mission_marks, mission_station
from sailnmpc.sim.log import Result


def _has_course(scen: schema.Scenario) -> bool:
    mission = scen.mission
    if mission is not None:
        return mission.task == "fleet-race"
    return bool(getattr(scen.reference, "marks", None))


def course_lower_bound_s(scen: schema.Scenario, result: Result) -> float:
    """The polar's lower bound (s) of the course's timed part, first mark to last, in the
    run's mean wind (the reference's polar if it kept one, else computed here)."""
    from sailnmpc.guidance.feasible import lower_bound_s
    from sailnmpc.scenarios.build import boat_params, limits, wind_model
    from sailnmpc.scenarios.checks import mean_wind
    from sailnmpc.scenarios.guidance_build import polar_wind_speed

    setup = result.extra.get("setup")
    wind = setup.wind if setup is not None else wind_model(scen, Path("."))
    mw = mean_wind(scen, wind, 0.0, scen.scenario.duration_s)
    polar = getattr(getattr(setup, "reference", None), "polar", None)
    if polar is None:
        from sailnmpc.model.polar import compute_polar

        polar = compute_polar(boat_params(scen.boat), limits(scen.limits), polar_wind_speed(scen))
    return lower_bound_s(polar, mission_marks(scen), None, mw.from_rad, mw.speed_mps)


def mission_metrics(scen: schema.Scenario, result: Result) -> dict[str, Any] | None:
    """``metrics.score`` of a run (module docstring), or ``None`` when it has no mission
    and no course."""
    if scen.mission is None and not _has_course(scen):
        return None
    t, north, east = per_second(result.t_s, result["x_m"], result["y_m"])
    out: dict[str, Any] = {}
    if scen.mission is not None and scen.mission.task == "station-keeping":
        out = score_station_keeping(t, north, east, mission_station(scen)).to_json_dict()
    else:
        fleet = score_fleet_race(t, north, east, mission_marks(scen))
        out = fleet.to_json_dict()
        if scen.mission is None:
            out["task"] = "course"
        bound = course_lower_bound_s(scen, result)
        out["lower_bound_s"] = round(bound, 6) if math.isfinite(bound) else None
        ratio = fleet.elapsed_s / bound if math.isfinite(bound) and bound > 0 else math.nan
        out["elapsed_over_bound"] = round(ratio, 6) if math.isfinite(ratio) else None
    return out


def mission_line(score: dict[str, Any]) -> str:
    """One line for ``sailnmpc run``'s printout."""
    if score["task"] == "station-keeping":
        if score["entered_s"] is None:
            return "station-keeping: never within the circle (no score)"
        valid = "" if score["valid"] else " (not valid: " + _why(score) + ")"
        return (
            f"station-keeping: entered at {score['entered_s']:g} s, "
            f"Pc {score['pc_offset_m']:.2f} m from the centre, "
            f"95 % radius {score['radius_m']:.2f} m{valid}"
        )
    bound = score.get("lower_bound_s")
    beside = f" (polar lower bound {bound:.1f} s" if bound is not None else ""
    if beside and score["elapsed_over_bound"] is not None:
        beside += f", x{score['elapsed_over_bound']:.2f}"
    beside += ")" if beside else ""
    if not score["finished"]:
        return f"{score['task']}: {score['marks_reached']}/{score['marks']} marks reached{beside}"
    return (
        f"{score['task']}: {score['marks']}/{score['marks']} marks, elapsed "
        f"{score['elapsed_s']:.1f} s first to last{beside}"
    )


def _why(score: dict[str, Any]) -> str:
    if not score["complete"]:
        return "the run ends inside the window"
    return "Pc outside the circle"
