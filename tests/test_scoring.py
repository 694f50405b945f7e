"""WRSC scoring of hand-made tracks with analytic answers, and the polar's lower bound of a
course (issue 16)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sailnmpc.analysis.scoring import score_fleet_race, score_station_keeping
from sailnmpc.core.mission import Mark, Station, StationRules
from sailnmpc.guidance.feasible import (
    best_made_good,
    leg_lower_bounds_s,
    lower_bound_s,
    made_good,
    tacking_made_good,
)
from sailnmpc.model.params import Limits, seagull
from sailnmpc.model.polar import Polar, compute_polar


def test_a_straight_line_reaches_the_marks_at_known_times():
    # east at 1 m/s from -10 m, 1 s samples: a 5 m circle around east = 0 / 20 / 40 is
    # entered at east = -5 / 15 / 35, i.e. t = 5 / 25 / 45 s
    t = np.arange(0.0, 60.0)
    north, east = np.zeros_like(t), t - 10.0
    marks = [Mark(0.0, 0.0, 5.0, name="A"), Mark(0.0, 20.0, 5.0), Mark(2.0, 40.0, 5.0)]
    score = score_fleet_race(t, north, east, marks)
    # the third mark is 2 m off the line: entered when (east - 40)^2 + 4 <= 25
    third = math.ceil(40.0 - math.sqrt(21.0) + 10.0)
    assert score.arrivals_s == (5.0, 25.0, float(third))
    assert score.finished and score.elapsed_s == third - 5.0
    assert score.to_json_dict()["arrivals"][0] == {"mark": "A", "t_s": 5.0}


def test_marks_count_in_order_only():
    t = np.arange(0.0, 60.0)
    north, east = np.zeros_like(t), t - 10.0
    # B lies behind the start, never entered: not reached, nor C after it
    marks = [Mark(0.0, 20.0, 5.0), Mark(0.0, -30.0, 5.0), Mark(0.0, 40.0, 5.0)]
    score = score_fleet_race(t, north, east, marks)
    assert score.marks_reached == 1 and not score.finished
    assert math.isnan(score.elapsed_s) and math.isnan(score.arrivals_s[2])
    # a mark reached twice in a row (the same mark listed twice) counts at the same sample
    twice = score_fleet_race(t, north, east, [Mark(0.0, 20.0, 5.0)] * 2)
    assert twice.arrivals_s == (25.0, 25.0) and twice.elapsed_s == 0.0


def _approach_then_circle(radius: float, centre: tuple[float, float], period: float = 60.0):
    """1 s samples: 60 m south of ``centre`` northward at 1 m/s (outside 20 m up to t = 39 s),
    then from t = 40 s on a circle of ``radius`` around the centre, 5 whole turns in 300 s."""
    t = np.arange(0.0, 400.0)
    north = centre[0] - 60.0 + t
    east = np.full_like(t, centre[1])
    on = t >= 40.0
    angle = 2.0 * math.pi * (t[on] - 40.0) / period
    north[on] = centre[0] + radius * np.cos(angle)
    east[on] = centre[1] + radius * np.sin(angle)
    return t, north, east


def test_station_keeping_on_a_circle_scores_its_radius():
    t, north, east = _approach_then_circle(3.0, (100.0, -50.0))
    score = score_station_keeping(t, north, east, Station(100.0, -50.0))
    assert score.entered_s == 40.0 and score.window_end_s == 340.0 and score.samples == 300
    assert score.pc_offset_m == pytest.approx(0.0, abs=1e-9)
    assert score.radius_m == pytest.approx(3.0, rel=1e-12)
    assert score.complete and score.pc_ok and score.valid


def test_the_95_percent_radius_is_the_285th_of_300_distances():
    t = np.arange(300.0)
    for far, expected in ((15, 2.0), (16, 10.0)):
        near = 300 - far
        radius = np.r_[np.full(near, 2.0), np.full(far, 10.0)]
        angle = np.r_[
            2 * math.pi * np.arange(near) / near, 2 * math.pi * np.arange(far) / far
        ]  # each ring evenly spread: Pc stays at the centre
        north, east = radius * np.cos(angle), radius * np.sin(angle)
        north[0], east[0] = 2.0, 0.0  # the first sample within 20 m opens the window
        score = score_station_keeping(t, north, east, Station(0.0, 0.0))
        assert score.samples == 300 and score.pc_offset_m < 1e-9
        assert score.radius_m == pytest.approx(expected)


def test_station_keeping_failures():
    t = np.arange(400.0)
    # never within 20 m
    far = score_station_keeping(t, np.full_like(t, 25.0), np.zeros_like(t), Station(0.0, 0.0))
    assert math.isnan(far.entered_s) and not far.valid
    # enters at 19 m, then holds a point 30 m off: Pc (29.96 m away) is outside the circle
    north = np.full_like(t, 30.0)
    north[0] = 19.0
    off = score_station_keeping(t, north, np.zeros_like(t), Station(0.0, 0.0))
    assert off.entered_s == 0.0 and off.pc_offset_m == pytest.approx(30.0 - 11.0 / 300.0)
    assert not off.pc_ok and not off.valid and off.complete
    # the track stops inside the window: scored, but not valid
    short = _approach_then_circle(3.0, (0.0, 0.0))
    cut = score_station_keeping(*(a[:200] for a in short), Station(0.0, 0.0))
    assert not cut.complete and not cut.valid and cut.samples == 160
    # custom rules: a 100 s window
    rules = StationRules(window_s=100.0)
    assert score_station_keeping(*short, Station(0.0, 0.0), rules).samples == 100


def test_a_malformed_track_is_refused():
    with pytest.raises(ValueError, match="increase"):
        score_fleet_race([0.0, 0.0], [0.0, 1.0], [0.0, 0.0], [Mark(0.0, 0.0, 1.0)])
    with pytest.raises(ValueError, match="at least one mark"):
        score_fleet_race([0.0], [0.0], [0.0], [])
    with pytest.raises(ValueError, match="radius"):
        Mark(0.0, 0.0, 0.0)


# ---------------------------------------------------------------- the polar's lower bound


@pytest.fixture(scope="module")
def polar12() -> Polar:
    return compute_polar(seagull(), Limits(), 12.0)


def test_best_made_good_against_the_polar(polar12):
    p = polar12
    # dead upwind: the best VMG trim on both tacks; and symmetric about the wind
    assert best_made_good(p, 0.0) == pytest.approx(p.best_vmg_mps, rel=1e-9)
    for deg in (0, 20, 45, 60, 90, 135, 170, 180):
        b = math.radians(deg)
        assert best_made_good(p, b) == pytest.approx(best_made_good(p, -b), rel=1e-9)
        # never below a two-board mix at the no-go angle nor below any single heading
        # sailed straight along the bearing's course over ground
        assert best_made_good(p, b) >= tacking_made_good(p, b, p.no_go_half_rad, 1.0) - 1e-9
    # dead downwind: the polar's run (no leeway at 180 deg)
    assert best_made_good(p, math.pi) == pytest.approx(made_good(p, math.pi, math.pi), rel=1e-3)
    # linear in the wind scale
    assert best_made_good(p, 1.0, scale=0.5) == pytest.approx(0.5 * best_made_good(p, 1.0))


def test_lower_bound_of_a_course(polar12):
    p = polar12
    wind_from = math.radians(30.0)
    up = (100.0 * math.cos(wind_from), 100.0 * math.sin(wind_from))  # 100 m dead upwind
    marks = [Mark(0.0, 0.0, 5.0), Mark(*up, 5.0), Mark(0.0, 0.0, 5.0)]
    upwind, downwind = 100.0 / p.best_vmg_mps, 100.0 / best_made_good(p, math.pi)
    assert lower_bound_s(p, marks, None, wind_from) == pytest.approx(upwind + downwind)
    # from a start 50 m south of the first mark, in half the wind: every leg twice as long
    start = (-50.0, 0.0)
    legs = leg_lower_bounds_s(p, [start] + [(m.north_m, m.east_m) for m in marks], wind_from, 6.0)
    assert legs[1:] == pytest.approx([2 * upwind, 2 * downwind])
    first = 50.0 / best_made_good(p, -wind_from)
    assert legs[0] == pytest.approx(2 * first)
    assert lower_bound_s(p, marks, start, wind_from, 6.0) == pytest.approx(sum(legs))
    assert lower_bound_s(p, marks[:1], None, wind_from) == 0.0
