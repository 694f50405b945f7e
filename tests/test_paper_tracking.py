"""Trajectory tracking with the NMPC in the loop (paper Section 4 / 5.2; issue 4 acceptance).

Short closed-loop runs by default; the full 3000 s comb is ``slow``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sailnmpc.core.angles import wrap_angles
from tests.paper_helpers import edited, run

ACTUATOR_KEYS = ("sail_angle", "rudder_angle", "sail_rate", "rudder_rate")


def _single_leg(
    course_deg: float, speed: float, duration: float, wind_from: float, initial: dict, seed: int = 1
):
    return edited(
        "paper-comb",
        scenario={"duration_s": duration, "seed": seed},
        wind={"kind": "paper-variable", "from_deg": wind_from},
        initial=initial,
        reference={
            "kind": "trajectory",
            "legs": [{"duration_s": duration, "speed_mps": speed, "course_deg": course_deg}],
        },
    )


def test_los_drives_cross_track_error_to_zero():
    # path east at 1 m/s, wind from north; the boat starts 2 m north of the path, on course
    # with the sail trimmed to leeward (polar trim at TWA 90 deg: about -43 deg)
    start = {"u_mps": 1.0, "heading_deg": 90.0, "x_m": 2.0, "sail_deg": -43.0}
    scen = _single_leg(90.0, 1.0, 80.0, 0.0, start)
    scen = scen.model_copy(
        update={
            "wind": scen.wind.model_copy(
                update={
                    "speed_noise_mps": 0.0,
                    "direction_noise_deg": 0.0,
                    "sine_amplitude_mps": 0.0,
                }
            )
        }
    )
    result, m = run(scen)
    y_e, x_e = result["y_e_m"], result["x_e_m"]
    assert abs(y_e[0]) == pytest.approx(2.0, abs=1e-9)
    late = result.t_s >= 60.0
    assert np.max(np.abs(y_e[late])) < 0.3
    assert np.max(np.abs(x_e[late])) < 0.5
    assert np.all(result["mode"] == 1)  # LOS mode throughout
    for key in ACTUATOR_KEYS + ("roll",):
        assert m["constraint_violations"][key] == 0


@pytest.mark.parametrize("wind_from", [0.0, 200.0])
def test_zigzag_keeps_the_corridor_upwind(wind_from):
    # an upwind leg (course = wind direction) at 0.5 m/s, corridor d = 10 m
    start = {"u_mps": 1.0, "heading_deg": wind_from + 50.0, "sail_deg": -24.0}
    scen = _single_leg(wind_from, 0.5, 150.0, wind_from, start)
    result, m = run(scen)
    d = scen.guidance.corridor_m
    assert np.all(result["mode"] == 2)  # zigzag latched for the whole upwind leg
    assert np.max(np.abs(result["y_e_m"])) <= d + 3.0
    tack = result["tack"]
    switches = np.flatnonzero(tack[1:] != tack[:-1])
    assert len(switches) >= 2  # it really zigzags
    gaps = np.diff(result.t_s[switches])
    assert np.all(gaps >= scen.guidance.min_tack_interval_s - 1e-9)  # no chattering
    # the boat tacks through the wind (both sides of the wind are sailed)
    rel = wrap_angles(result["psi_rad"] - result["wind_from_rad"])
    assert np.any(rel > math.radians(40)) and np.any(rel < -math.radians(40))
    for key in ACTUATOR_KEYS:
        assert m["constraint_violations"][key] == 0


@pytest.fixture(scope="module")
def full_comb():
    scen = edited("paper-comb")
    result, m = run(scen)
    return scen, result, m


@pytest.mark.slow
def test_full_comb_matches_the_paper_bar(full_comb):
    scen, result, m = full_comb
    legs = m["legs"]
    assert m["completed"]
    assert legs[0]["D_mean_m"] <= 0.72 and legs[0]["D_max_m"] <= 5.18
    assert legs[2]["D_mean_m"] <= 0.56 and legs[2]["D_max_m"] <= 2.53
    assert legs[1]["y_e_max_m"] <= scen.guidance.corridor_m + 3.0
    after = (result.t_s > 1100.0) & (result.t_s <= 2000.0)
    assert np.mean(np.abs(result["x_e_m"][after])) <= 1.75
    assert legs[1]["x_e_settled_mean_m"] == pytest.approx(np.mean(np.abs(result["x_e_m"][after])))
    assert legs[1]["x_e_settled_max_m"] <= 3.28  # issue 6: the paper's max after 100 s
    assert legs[1]["made_good_mps"] >= 0.49
    for key in ACTUATOR_KEYS + ("roll", "speed"):
        assert m["constraint_violations"][key] == 0
    assert m["nogo_violations"] == 0  # outside tacks, beyond one sample's wind-direction jump
