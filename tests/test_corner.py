"""Arrival planner of the upwind zigzag (:mod:`sailnmpc.guidance.corner`): analytic facts of
its one-dimensional model, mirror symmetry, and the choice of a narrower corridor only when
the full one would bring the boat to the corner on the wrong tack."""

from __future__ import annotations

import numpy as np
import pytest

from sailnmpc.guidance.corner import CornerGoal, arrival_costs, plan_corridor
from sailnmpc.guidance.los import GuidanceParams

P = GuidanceParams(corridor_m=10.0, tack_lead_s=4.0, tack_duration_s=15.0, corner_lead_s=5.0)
GOAL = CornerGoal(side=-1, target_y_m=3.5, speed_next_mps=1.0, speed_now_mps=0.5)
WIDE = np.array([10.0])


def test_straight_board_is_exact():
    """No tack within the window: y arrives at y0 + sigma v t, on the right tack, no lag."""
    cost = arrival_costs(-2.0, -1, 0.8, 5.0, 20.0, WIDE, GOAL, P)
    assert cost[0] == pytest.approx(abs(-2.0 - 0.8 * 5.0 - GOAL.target_y_m))


def test_tack_overshoot_is_a_quarter_ramp():
    """A corridor tack reverses the rate linearly over T: the boat drifts on by v T / 4 and
    is back where it tacked T later; arriving mid-tack adds the corner-tack penalty."""
    v, t_ramp = 1.0, P.tack_duration_s
    y0 = 10.0 - P.tack_lead_s * v  # the corridor rule fires at once
    goal = CornerGoal(side=-1, target_y_m=0.0, speed_next_mps=0.0, speed_now_mps=0.0)
    half = arrival_costs(y0, 1, v, t_ramp / 2, 20.0, WIDE, goal, P, dt_s=0.01)
    full = arrival_costs(y0, 1, v, t_ramp, 20.0, WIDE, goal, P, dt_s=0.01)
    assert half[0] == pytest.approx(y0 + v * t_ramp / 4, abs=0.02)
    assert full[0] == pytest.approx(y0, abs=0.02)


def test_wrong_phase_narrows_the_corridor_and_fixes_the_arrival():
    """Search the start phase: where the full corridor arrives on the wrong tack, the
    planner narrows it, and its width then arrives on the goal tack; where the full
    corridor arrives well, it keeps it."""
    narrowed = kept = 0
    for y0 in np.linspace(-9.0, 5.0, 15):
        for t_left in (120.0, 160.0, 200.0):
            width = plan_corridor(y0, 1, 1.0, t_left, 20.0, GOAL, P)
            full, chosen = arrival_costs(y0, 1, 1.0, t_left, 20.0, np.array([10.0, width]), GOAL, P)
            assert chosen <= full + 1e-9
            if width < P.corridor_m:
                narrowed += 1
                assert full > chosen + 0.5  # only when it pays
            else:
                kept += 1
    assert narrowed > 0 and kept > 0


@pytest.mark.parametrize("y0", [-6.0, -1.0, 3.0])
def test_mirror_symmetry(y0):
    """Mirrored state and goal give the same corridor."""
    mirror = CornerGoal(side=1, target_y_m=-3.5, speed_next_mps=1.0, speed_now_mps=0.5)
    for t_left in (90.0, 150.0):
        a = plan_corridor(y0, 1, 0.9, t_left, 15.0, GOAL, P)
        b = plan_corridor(-y0, -1, 0.9, t_left, 15.0, mirror, P)
        assert a == b


def test_no_goal_no_plan():
    """Without a preferred tack (next leg upwind too) or with no time left: full corridor."""
    none = CornerGoal(side=0, target_y_m=0.0, speed_next_mps=1.0, speed_now_mps=0.5)
    assert plan_corridor(2.0, 1, 1.0, 100.0, 20.0, none, P) == P.corridor_m
    assert plan_corridor(2.0, 1, 1.0, 0.0, 20.0, GOAL, P) == P.corridor_m
