"""Rounding marks quickly (issue 16, fleet race): the point of the circle steered for, the
first board of a beat chosen for the exit from the mark, and the polar's made-good table."""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from sailnmpc.core.mission import Mark
from sailnmpc.guidance.feasible import best_made_good
from sailnmpc.guidance.laylines import Board, first_board, steer
from sailnmpc.guidance.rounding import MadeGood, rounding_point
from sailnmpc.guidance.waypoints import WaypointSettings, angles_for
from sailnmpc.model.params import BoatParams, Limits


@cache
def _polar():  # noqa: ANN202
    from sailnmpc.model.polar import compute_polar

    return compute_polar(BoatParams(), Limits(), 12.0)


@cache
def _made_good() -> MadeGood:
    return MadeGood(_polar())


def test_made_good_table_agrees_with_the_hull_and_is_symmetric_about_the_wind() -> None:
    mg = _made_good()
    for deg in (0.0, 37.0, 90.0, 151.0, 180.0):
        a = math.radians(deg)
        exact = best_made_good(_polar(), a)
        assert abs(float(mg(np.array(a))) - exact) < 0.01 * exact + 1e-3
        assert float(mg(np.array(-a))) == float(mg(np.array(a)))
        assert abs(float(mg(np.array(a + 2 * math.pi))) - float(mg(np.array(a)))) < 1e-12


def _time(points: list[tuple[float, float]], wind_from_rad: float) -> float:
    """The polar's least time (s) along the polyline ``points`` (north, east, m)."""
    mg = _made_good()
    total = 0.0
    for a, b in zip(points, points[1:], strict=False):
        bearing = math.atan2(b[1] - a[1], b[0] - a[0])
        total += math.hypot(b[0] - a[0], b[1] - a[1]) / float(mg(np.array(bearing - wind_from_rad)))
    return total


def test_the_last_mark_is_steered_for_at_the_near_edge_of_its_circle() -> None:
    """A boat 30 m abeam of the wind (from north) heads for a point of the inner circle on
    its side, not the centre: about ``share * radius`` less to sail, and no slower than the
    nearest point of the circle in the polar's time."""
    mark = Mark(0.0, 0.0, 5.0)
    n, e = rounding_point(mark, 0.0, 30.0, None, 0.0, _made_good(), 0.5, n_points=360)
    assert abs(math.hypot(n, e) - 2.5) < 1e-9
    assert math.hypot(n, e - 30.0) < 30.0 - 2.5 + 0.5
    assert _time([(0.0, 30.0), (n, e)], 0.0) <= _time([(0.0, 30.0), (0.0, 2.5)], 0.0) + 1e-9


def test_rounding_point_is_mirror_symmetric() -> None:
    """Course and wind mirrored about the north axis: the rounding point mirrors too."""
    mark = Mark(10.0, 0.0, 5.0)
    after = (20.0, -15.0)
    p = rounding_point(mark, -20.0, 4.0, after, math.radians(30.0), _made_good(), 0.5, 360)
    q = rounding_point(
        mark, -20.0, -4.0, (after[0], -after[1]), math.radians(-30.0), _made_good(), 0.5, 360
    )
    assert abs(p[0] - q[0]) < 1e-9 and abs(p[1] + q[1]) < 1e-9


def test_rounding_point_leans_towards_the_next_mark() -> None:
    """Wind from north; boat due south of the mark, next mark due east: the point lies on
    the east half of the circle (the corner is cut), and saves time over the centre."""
    mark = Mark(0.0, 0.0, 5.0)
    mg = _made_good()
    n, e = rounding_point(mark, -30.0, 0.0, (0.0, 30.0), math.pi / 2, mg, 0.5)
    assert e > 0.0
    route = [(-30.0, 0.0), (n, e), (0.0, 30.0)]
    assert _time(route, math.pi / 2) < _time([(-30.0, 0.0), (0.0, 0.0), (0.0, 30.0)], math.pi / 2)


def test_first_board_leaves_the_mark_on_the_side_of_the_next_leg() -> None:
    """Heading dead into the wind (from north) towards a mark upwind: if the next leg runs
    off to the west-south-west (262 deg), the boat starts on starboard (heading 50 deg) so
    as to reach the mark on port (310 deg) and bear away 48 deg from there; mirrored for
    a next leg to the east."""
    beat = math.radians(50.0)
    assert first_board(0.0, 0.0, beat, math.radians(262.0)) == 1
    assert first_board(0.0, 0.0, beat, math.radians(98.0)) == -1
    # already beyond the starboard board: no tack now, whatever the next leg
    for exit_deg in (262.0, 98.0, 0.0, 180.0):
        assert first_board(math.radians(70.0), 0.0, beat, math.radians(exit_deg)) == 1


def test_steer_uses_the_exit_bearing_only_to_choose_the_first_board() -> None:
    angles = angles_for(_polar(), Limits().no_go_half_rad, WaypointSettings())
    headings = []
    for exit_deg in (262.0, 98.0, None):
        board = Board()
        ex = None if exit_deg is None else math.radians(exit_deg)
        h = steer(0.0, 0.0, 0.0, math.radians(1.0), angles, _polar(), board, 8.0, 0.0, ex)
        headings.append(round(math.degrees(h), 6) % 360.0)
    beat = round(math.degrees(angles.beat_rad), 6)
    assert headings == [beat, round(360.0 - beat, 6), beat]


def test_waypoint_guidance_steers_for_the_circle_edge_and_then_the_next_mark() -> None:
    """A boat 30 m south of the first mark, the wind from the east: the point steered for
    (the reference's ``x_d``, ``y_d``) lies on the circle of ``rounding_share`` x the radius,
    on the side of the boat and of the second mark (to the west). Inside the circle at a
    1 s sample the mark counts as reached and the second one is steered for."""
    from sailnmpc.core.state import N_SIM_STATE, S
    from sailnmpc.core.types import WindSample
    from sailnmpc.guidance.waypoints import WaypointGuidance

    marks = [Mark(0.0, 0.0, 5.0), Mark(0.0, -30.0, 5.0)]
    g = WaypointGuidance(marks, _polar(), Limits().no_go_half_rad)
    wind = WindSample(12.0, math.pi / 2)
    state = np.zeros(N_SIM_STATE)
    state[S.X], state[S.U] = -30.0, 1.0
    ref = g(0.0, state, wind)
    share = WaypointSettings().rounding_share
    assert abs(math.hypot(ref.x_d_m, ref.y_d_m) - share * 5.0) < 1e-9
    assert ref.x_d_m < 0.0 and ref.y_d_m <= 0.0  # the near side, leaning to the next mark
    state[S.X], state[S.Y] = -4.0, 0.0  # within the radius at t = 1 s
    ref = g(1.0, state, wind)
    assert g.arrivals_s == [1.0]
    assert abs(math.hypot(ref.x_d_m, ref.y_d_m + 30.0) - share * 5.0) < 1e-9
