"""Paper Section 5.1 (issue 3 acceptance) on shortened runs; full length is ``slow``.

Constant wind (Tables 2-3): NMPC holds u = 1 m/s and psi = 130 deg with |phi| <= 25 deg
and every actuator constraint held at every sample; the PID holds the heading but not the
speed (the paper's qualitative result); the linear MPC is reported, not judged.
Variable wind (Tables 4-7): mean speed error <= 0.02 m/s and mean heading error <= 0.3 deg
in each phase.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.paper_helpers import edited, run

ACTUATOR_KEYS = ("sail_angle", "rudder_angle", "sail_rate", "rudder_rate")


def _constant_wind(duration: float, steady_from: float):
    return edited(
        "paper-constant-wind",
        scenario={"duration_s": duration},
        analysis={"steady_from_s": steady_from},
    )


def _check_nmpc_constant_wind(result, m):
    steady = m["steady"]
    assert m["completed"]
    assert abs(steady["u_mean_mps"] - 1.0) <= 0.02
    assert steady["speed_error_max_mps"] <= 0.02 + 0.02  # max over the window, mean above
    assert steady["heading_error_mean_deg"] <= 0.1
    assert np.max(np.abs(result["phi_rad"])) <= math.radians(25.0) + math.radians(0.01)
    for key in ACTUATOR_KEYS + ("roll",):
        assert m["constraint_violations"][key] == 0, key
    # steady heel to windward, small (paper: -1.13 deg)
    assert -3.0 < steady["roll_mean_deg"] < 0.0


def test_nmpc_constant_wind_short():
    scen = _constant_wind(70.0, 50.0)
    result, m = run(scen)
    _check_nmpc_constant_wind(result, m)


@pytest.mark.slow
def test_nmpc_constant_wind_full():
    scen = _constant_wind(200.0, 150.0)
    result, m = run(scen)
    _check_nmpc_constant_wind(result, m)


def test_pid_holds_heading_not_speed():
    scen = _constant_wind(120.0, 90.0)
    pid = next(c for c in scen.compare.controllers if c.kind == "pid")
    result, m = run(scen, pid)
    steady = m["steady"]
    assert steady["heading_error_mean_deg"] < 0.5  # heading held (paper: -0.00 deg)
    assert steady["u_mean_mps"] > 1.8  # speed not regulated (paper: 2.48 m/s for u_d = 1)
    assert abs(steady["roll_mean_deg"]) < 1.0  # sail square, running: small heel
    for key in ACTUATOR_KEYS:
        assert m["constraint_violations"][key] == 0


def test_mpc_runs_within_actuator_limits():
    scen = _constant_wind(30.0, 20.0)
    mpc = next(c for c in scen.compare.controllers if c.kind == "mpc")
    result, m = run(scen, mpc)
    assert m["completed"] and len(result) == 300
    for key in ACTUATOR_KEYS:
        assert m["constraint_violations"][key] == 0
    assert np.all(np.isfinite(result["u_mps"]))


def _variable_wind(phase_s: float, seed: int = 1):
    sched = [
        {"t_s": 0.0, "u_mps": 1.5, "heading_deg": 90.0},
        {"t_s": phase_s, "u_mps": 1.0, "heading_deg": 90.0},
        {"t_s": 2 * phase_s, "u_mps": 1.0, "heading_deg": 50.0},
    ]
    return edited(
        "paper-variable-wind",
        scenario={"duration_s": 3 * phase_s, "seed": seed},
        reference={"kind": "setpoints", "schedule": sched},
    )


def _check_variable_wind(m):
    assert m["completed"]
    assert len(m["phases"]) == 3
    for ph in m["phases"]:
        assert ph["speed_error_mean_mps"] <= 0.02, ph
        assert ph["heading_error_mean_deg"] <= 0.3, ph
    for key in ACTUATOR_KEYS:
        assert m["constraint_violations"][key] == 0


def test_nmpc_variable_wind_short():
    _, m = run(_variable_wind(45.0))
    _check_variable_wind(m)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_nmpc_variable_wind_full(seed):
    _, m = run(_variable_wind(100.0, seed))
    _check_variable_wind(m)
