"""Waypoint courses and station keeping (issue 16, part B): the laylines' geometry, the board
logic, and short closed-loop runs with the default NMPC (marks reached, no dwell near dead
downwind beyond a gybe, the roll bound, a station held by heaving to)."""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from sailnmpc.api import simulate_scenario, summarize
from sailnmpc.cli import main
from sailnmpc.core.angles import wrap_angle
from sailnmpc.core.mission import Mark, Side
from sailnmpc.guidance.laylines import Board, Leg, steer
from sailnmpc.guidance.station import StationSettings
from sailnmpc.guidance.waypoints import WaypointSettings, angles_for, mark_reached
from sailnmpc.model.params import BoatParams, Limits
from sailnmpc.scenarios.schema import parse_scenario


@cache
def _polar():  # noqa: ANN202
    from sailnmpc.model.polar import compute_polar

    return compute_polar(BoatParams(), Limits(), 12.0)


def _angles():  # noqa: ANN202
    return angles_for(_polar(), Limits().no_go_half_rad, WaypointSettings())


def test_boards_lie_outside_the_no_go_zone_and_off_dead_downwind() -> None:
    a = _angles()
    s = WaypointSettings()
    assert a.beat_rad >= Limits().no_go_half_rad + s.overshoot_rad - 1e-9
    assert a.run_rad <= math.pi - s.dead_downwind_rad - s.run_margin_rad + 1e-9
    # leeway turns the course over ground away from the wind on both boards
    assert a.beat_cog_rad > a.beat_rad
    assert a.run_rad <= a.run_cog_rad <= math.pi


def _steer(bearing_deg: float, heading_deg: float, board: Board, t: float = 0.0) -> float:
    h = steer(
        t,
        math.radians(bearing_deg),
        0.0,
        math.radians(heading_deg),
        _angles(),
        _polar(),
        board,
        8.0,
    )
    return math.degrees(h)


def test_a_dead_upwind_mark_is_beaten_to_on_the_board_of_the_heading() -> None:
    a = _angles()
    for heading, side in ((20.0, 1), (-20.0, -1)):
        board = Board()
        h = _steer(0.0, heading, board)
        assert board.leg is Leg.BEAT and board.side == side
        assert h == pytest.approx(side * math.degrees(a.beat_rad))


def test_the_board_holds_until_the_other_board_fetches_the_mark() -> None:
    a = _angles()
    board = Board(Leg.BEAT, 1, -math.inf)
    lay = math.degrees(a.beat_cog_rad)
    _steer(-(lay - 2.0), 50.0, board, t=20.0)  # short of the other layline: hold
    assert board.leg is Leg.BEAT and board.side == 1
    h = _steer(-(lay + 1.0), 50.0, board, t=21.0)  # beyond it: tack, and go for the mark
    assert board.side in (0, -1)
    assert wrap_angle(math.radians(h)) < 0.0
    assert board.since_s == 21.0


def test_a_dead_downwind_mark_is_reached_by_gybing_not_by_running_dead() -> None:
    a = _angles()
    board = Board()
    h = _steer(180.0, 170.0, board)
    assert board.leg is Leg.RUN
    assert abs(abs(h) - math.degrees(a.run_rad)) < 1e-6
    assert 180.0 - abs(h) >= 15.0


def test_a_sailable_bearing_is_sailed_straight_with_leeway_allowed_for() -> None:
    board = Board()
    h = _steer(90.0, 90.0, board)
    assert board.leg is Leg.DIRECT
    assert 80.0 < h < 90.0  # the bow points a little to windward of the course


def test_a_mark_with_a_side_is_reached_only_when_passed_on_that_side() -> None:
    port = Mark(0.0, 0.0, 5.0, Side.PORT)
    # heading north just west of the mark: the mark is to starboard -> not yet rounded
    assert not mark_reached(port, 0.0, -2.0, 0.0)
    assert mark_reached(port, 0.0, 2.0, 0.0)
    assert mark_reached(Mark(0.0, 0.0, 5.0), 0.0, -2.0, 0.0)


_UP_DOWN = """
[scenario]
name = "up-down"
duration_s = 150.0
[initial]
u_mps = 0.5
[wind]
kind = "paper-variable"
speed_mps = 12.0
[reference]
kind = "waypoints"
marks = [{ north_m = 40.0, east_m = 0.0, radius_m = 5.0 },
         { north_m = -20.0, east_m = 0.0, radius_m = 5.0 }]
[controller]
kind = "nmpc"
"""


def _dwell_segments(t: np.ndarray, near: np.ndarray) -> list[tuple[float, float]]:
    segs, start = [], None
    for k, v in enumerate(near):
        if v and start is None:
            start = k
        if not v and start is not None:
            segs.append((float(t[start]), float(t[k - 1])))
            start = None
    if start is not None:
        segs.append((float(t[start]), float(t[-1])))
    return segs


def test_dead_upwind_then_dead_downwind_course() -> None:
    """From a standing start heading into the wind: a mark 40 m dead upwind, then one 60 m
    dead downwind of it (paper-variable wind, 12 m/s from north, default NMPC)."""
    import tomllib

    scen = parse_scenario(tomllib.loads(_UP_DOWN))
    result = simulate_scenario(scen)
    summary = summarize(scen, result)
    mission = summary["metrics"]["mission"]
    assert mission["all_marks_reached"]
    assert summary["metrics"]["score"]["finished"]  # the WRSC score sees both marks too
    t = result.t_s
    off_run = np.abs(np.remainder(result["psi_rad"], 2 * np.pi) - np.pi)  # wind from 0
    segs = _dwell_segments(t, off_run < math.radians(15.0))
    gybes = mission["manoeuvres_s"]
    for t0, t1 in segs:  # only while gybing: short, and right after a manoeuvre
        assert t1 - t0 <= 8.0
        assert any(g - 1.0 <= t0 <= g + 10.0 for g in gybes)
    assert np.degrees(np.abs(result["phi_rad"][t >= 15.0])).max() <= 25.0


_STATION = """
[scenario]
name = "short-station"
duration_s = 160.0
[geography]
origin_lat_deg = 29.86710
origin_lon_deg = 121.53870
[initial]
u_mps = 0.5
x_m = -40.0
[wind]
kind = "paper-variable"
speed_mps = 12.0
[reference]
kind = "station"
centre = { lat_deg = 29.86710, lon_deg = 121.53870 }
radius_m = 20.0
duration_s = 60.0
[controller]
kind = "nmpc"
[mission]
task = "station-keeping"
"""


def test_station_is_held_by_heaving_to() -> None:
    """40 m downwind of the centre: the boat stays outside the circle until its final run,
    stops near the hold point (``hold_from_centre_m`` from the centre) and stays there for the
    minute (scored by the WRSC rules over that window), hove to head to wind."""
    import tomllib

    scen = parse_scenario(tomllib.loads(_STATION))
    result = simulate_scenario(scen)
    summary = summarize(scen, result)
    score = summary["metrics"]["score"]
    assert score["valid"]
    hold_n, hold_e = summary["metrics"]["mission"]["hold_point_m"]
    st = StationSettings()
    assert math.hypot(hold_n, hold_e) <= st.hold_from_centre_m + st.stop_radius_m + 1e-9
    assert math.hypot(score["pc_north_m"] - hold_n, score["pc_east_m"] - hold_e) < 5.0
    hove = result["mode"] == int(Leg.HOVE)
    assert hove.any()
    tail = result.t_s >= result.t_s[np.argmax(hove)]
    assert np.abs(result["u_mps"][tail]).max() < 1.0  # stopped, not sailing round
    assert np.hypot(result["x_m"][tail] - hold_n, result["y_m"][tail] - hold_e).max() < 6.0
    assert score["radius_m"] < 6.0
    # hove to head to wind: psi_d is the (filtered) wind direction, u_d never above the creep
    psi_ref = result["psi_ref_rad"][hove]
    off_wind = np.angle(np.exp(1j * (psi_ref - result["wind_from_rad"][hove])))
    assert np.degrees(np.abs(off_wind)).max() < 10.0
    assert result["u_ref_mps"][hove].max() <= st.creep_speed_mps + 1e-12
    # upright after the start (the way round the circle at most approach_speed_mps)
    assert np.degrees(np.abs(result["phi_rad"][result.t_s >= 15.0])).max() <= 25.0


@pytest.mark.parametrize(
    ("reference", "field"),
    [
        ('{ kind = "waypoints", marks = [] }', "reference.marks"),
        ('{ kind = "station" }', "reference.centre"),
        (
            '{ kind = "waypoints", marks = [{ north_m = 1.0, east_m = 0.0, radius_m = 0.0 }] }',
            "reference.marks[0].radius_m",
        ),
    ],
)
def test_bad_mission_reference_is_one_line_exit_2(
    tmp_path: Path, reference: str, field: str, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(f'reference = {reference}\n[scenario]\nname = "bad"\n')
    out = tmp_path / "out"
    code = main(["run", str(path), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and field in err and str(path) in err
    assert not out.exists()
