"""Targets within the polar (issue 14): a leg faster than the boat can make good tracks a
reduced target, reported once; a set-point inside the no-go zone is sailed close-hauled on
the nearer tack; the ``paper`` preset reproduces the paper's literal settings."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sailnmpc.api import simulate_scenario, summarize
from sailnmpc.guidance.feasible import (
    close_hauled,
    close_hauled_course,
    made_good,
    reachable_speed,
    tacking_made_good,
)
from sailnmpc.model.params import Limits, seagull
from sailnmpc.model.polar import Polar, compute_polar
from sailnmpc.scenarios import presets, schema
from sailnmpc.scenarios.build import build_setup

R = math.radians


@pytest.fixture(scope="module")
def polar8() -> Polar:
    return compute_polar(seagull(), Limits(), 8.0)


def test_tacking_made_good_is_the_board_vmg_upwind_and_symmetric(polar8: Polar) -> None:
    # dead upwind both boards count equally: the mix is the VMG of one board (paper Eq. 2)
    board = R(50.0)
    vmg_board = made_good(polar8, board, 0.0)
    assert tacking_made_good(polar8, 0.0, board, 1.0) == pytest.approx(vmg_board, rel=1e-12)
    # mirror symmetry about the wind axis, and a course off the wind is made good faster
    for a in (R(10.0), R(30.0)):
        left = tacking_made_good(polar8, -a, board, 1.0)
        assert tacking_made_good(polar8, a, board, 1.0) == pytest.approx(left, rel=1e-9)
        assert left > vmg_board
    # no board beats the best VMG to windward over all trims
    assert vmg_board < polar8.best_vmg_mps


def test_reduced_target_is_below_the_best_vmg(polar8: Polar) -> None:
    lim = Limits()
    reach, upwind = reachable_speed(polar8, 0.0, 8.0, 0.0, lim.no_go_half_rad, R(50.0), 0.88, 3.0)
    assert upwind and 0.0 < reach < polar8.best_vmg_mps
    # outside the zone the reach is the polar speed on the course (spec [A15] scaling)
    beam, upwind = reachable_speed(
        polar8, R(90.0), 12.0, 0.0, lim.no_go_half_rad, R(50.0), 0.88, 3.0
    )
    assert not upwind and beam == pytest.approx(polar8.speed_at(R(90.0)) * 12.0 / 8.0)


def test_close_hauled_course_over_ground_is_the_board_plus_its_leeway(polar8: Polar) -> None:
    # close-hauled (45 + 5 deg) the velocity (paper Eq. 2) points along that course: nothing is
    # made good across it; the boat makes leeway, so the course is wider than the boundary
    board = Limits().no_go_half_rad + R(5.0)
    cog = close_hauled_course(polar8, board)
    assert made_good(polar8, board, cog + math.pi / 2) == pytest.approx(0.0, abs=1e-12)
    assert made_good(polar8, board, cog) > 0.0
    assert R(60.0) < cog < R(75.0)
    # a leg between the boundary and that course is reached by tacking
    reach, upwind = reachable_speed(polar8, R(60.0), 8.0, 0.0, cog, R(50.0), 0.88, 3.0)
    assert upwind and reach < made_good(polar8, R(50.0), R(60.0))


def test_close_hauled_on_the_nearer_tack() -> None:
    half, board = R(45.0), R(50.0)
    assert close_hauled(R(20.0), 0.0, half, board, -1) == pytest.approx(R(50.0))
    assert close_hauled(R(-20.0), 0.0, half, board, 1) == pytest.approx(R(-50.0))
    assert close_hauled(0.0, 0.0, half, board, -1) == pytest.approx(R(-50.0))  # dead upwind
    assert close_hauled(R(200.0), R(180.0), half, board, 1) == pytest.approx(R(-130.0))
    assert close_hauled(R(60.0), 0.0, half, board, 1) is None  # sailable as given


COMB_8 = """
[scenario]
name = "t-upwind-8"
duration_s = 300.0
[initial]
u_mps = 0.5
heading_deg = -50.0
[wind]
kind = "constant"
speed_mps = 8.0
[reference]
kind = "trajectory"
legs = [{ duration_s = 300.0, speed_mps = 0.5, course_deg = 0.0 }]
[controller]
kind = "nmpc"
"""


def test_unreachable_upwind_leg_is_reduced_and_reported_once(scenario_file) -> None:
    scen = schema.load_scenario_file(scenario_file(COMB_8))
    setup = build_setup(scen)
    [reduced] = setup.reference.reduced_targets
    assert reduced.upwind and reduced.requested_mps == 0.5
    assert reduced.target_mps == pytest.approx(0.9 * reduced.reachable_mps)
    assert reduced.target_mps < reduced.reachable_mps < reduced.best_vmg_mps < 0.5
    assert setup.reference.trajectory.legs[0].speed_mps == reduced.target_mps
    assert len(setup.reference.notices) == 1 and "0.5 m/s is beyond" in setup.reference.notices[0]
    # the paper's guidance asks for the leg as given
    data = scen.model_dump(mode="json")
    data["guidance"]["target_fraction"] = 0.0
    assert build_setup(schema.parse_scenario(data)).reference.reduced_targets == ()


def test_reduced_target_tracked_without_stalling(scenario_file) -> None:
    # 8 m/s of constant wind, an upwind leg at 0.5 m/s (beyond the best VMG, 0.43 m/s): the
    # boat tracks the reduced target, the along-track error after 100 s stays within the
    # paper's leg-2 bars (Table 9: mean 1.75 m, max 3.28 m) and it never sails backwards
    scen = schema.load_scenario_file(scenario_file(COMB_8))
    result = simulate_scenario(scen)
    summary = summarize(scen, result)
    [entry] = summary["reduced_targets"]
    assert entry["target_mps"] < entry["best_vmg_mps"]
    assert summary["warnings"] == [result.extra["setup"].reference.notices[0]]
    leg = summary["metrics"]["legs"][0]
    assert leg["reference_mps"] == pytest.approx(entry["target_mps"], abs=1e-6)
    assert leg["x_e_settled_mean_m"] <= 1.75 and leg["x_e_settled_max_m"] <= 3.28
    assert float(np.min(result["u_mps"][result.t_s > 30.0])) > 0.0


SETPOINT_NOGO = """
[scenario]
name = "t-nogo-setpoint"
duration_s = 60.0
[initial]             # close-reaching on starboard tack, the wing trimmed to leeward
u_mps = 1.0
heading_deg = 70.0
sail_deg = -30.0
[wind]
kind = "constant"
speed_mps = 12.0
[reference]
kind = "setpoints"
schedule = [{ t_s = 0.0, u_mps = 1.0, heading_deg = 20.0 }]
[controller]
kind = "nmpc"
[analysis]
settle_s = 40.0
"""


def test_nogo_setpoint_is_sailed_close_hauled_on_the_nearer_tack(scenario_file) -> None:
    scen = schema.load_scenario_file(scenario_file(SETPOINT_NOGO))
    result = simulate_scenario(scen)
    summary = summarize(scen, result)
    assert len(summary["warnings"]) == 1 and "close-hauled at 50.0 deg" in summary["warnings"][0]
    phase = summary["metrics"]["phases"][0]
    assert phase["heading_ref_deg"] == pytest.approx(50.0)  # starboard tack, nearer to 20 deg
    assert phase["heading_asked_deg"] == pytest.approx(20.0)
    psi = np.degrees(result["psi_rad"][result.t_s >= 40.0])
    assert np.all(np.abs(psi - 50.0) < 2.0)  # outside the zone, on the tack of the request
    assert phase["made_good_mps"] > 0.0


MINIMAL = """
[scenario]
name = "t-preset"
preset = "paper"
[reference]
kind = "trajectory"
legs = [{ duration_s = 10.0, speed_mps = 0.5, course_deg = 0.0 }]
[guidance]
k4 = 0.2
[controller]
kind = "nmpc"
"""


def test_paper_preset_reproduces_the_literal_settings(scenario_file) -> None:
    scen = schema.load_scenario_file(scenario_file(MINIMAL))
    for key, value in presets.PAPER["guidance"].items():
        if key != "k4":
            assert getattr(scen.guidance, key) == value, key
    assert scen.guidance.k4 == 0.2  # an explicit key wins over the preset
    assert list(scen.controller.P) == presets.PAPER["nmpc"]["P"]
    params = build_setup(scen).reference.params
    assert (params.tack_lead_s, params.corner_lead_s, params.los_lead_s) == (0.0, 0.0, 0.0)
    assert params.zigzag_speed_floor == 0.0 and params.zigzag_tack_speed_mps == 0.0
    # the default preset deviates exactly where the table says the paper differs
    default = schema.load_scenario_file(scenario_file(MINIMAL.replace('preset = "paper"', "")))
    differs = [k for k, v in presets.PAPER["guidance"].items() if getattr(default.guidance, k) != v]
    assert sorted(differs) == sorted(presets.PAPER["guidance"])
