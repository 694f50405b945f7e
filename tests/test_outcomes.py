"""Capsize and divergence are outcomes (issue 15 item 3), the same in ``run``, ``compare``,
``sweep`` and the API; unsailable set-points are warnings (item 7)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from sailnmpc.cli import main

STRONG_WIND = """
[scenario]
name = "strong-wind"
duration_s = 20.0
[initial]
u_mps = 0.5
heading_deg = 90.0
[wind]
kind = "constant"
speed_mps = 30.0
from_deg = 0.0
[controller]
kind = "open-loop"
sail_deg = -45.0
"""

COMB_28 = """
[scenario]
name = "comb-28"
duration_s = 20.0
[initial]
u_mps = 0.5
[wind]
kind = "paper-variable"
speed_mps = 28.0
from_deg = 90.0
[reference]
kind = "trajectory"
legs = [
  { duration_s = 1000.0, speed_mps = 1.0, course_deg = 90.0 },
  { duration_s = 1000.0, speed_mps = 0.5, course_deg = 0.0 },
]
[controller]
kind = "nmpc"
"""


def _summary(folder):
    return json.loads((folder / "summary.json").read_text())


def test_open_loop_capsize_stops_the_run_the_same_in_run_compare_sweep_and_api(
    scenario_file, tmp_path, capsys
):
    import sailnmpc
    from sailnmpc.campaign.runner import run_campaign
    from sailnmpc.campaign.spec import build_campaign

    path = scenario_file(STRONG_WIND)
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("sailnmpc: strong-wind: capsized at t = ")
    m = _summary(out)["metrics"]
    assert (m["outcome"], m["capsized"], m["completed"]) == ("capsized", True, False)
    assert m["termination"] in err
    # the run stops at the first sample whose roll passes 60 deg
    phi = np.degrees(np.abs(sailnmpc.Result.from_csv(out / "timeseries.csv")["phi_rad"]))
    assert len(phi) == m["steps"] < 200 and np.all(phi <= 60.0)
    assert m["max_abs_roll_deg"] > 60.0  # the state that ended the run
    assert "The run ended early: capsized at t = " in (out / "report.html").read_text()

    scen, base = sailnmpc.load_scenario(path)
    result = sailnmpc.simulate(scen, base)
    assert result.outcome == sailnmpc.Outcome.CAPSIZED and result.termination == m["termination"]

    agg = run_campaign(build_campaign(str(path)), tmp_path / "sweep", workers=1)
    (entry,) = agg["runs"]
    assert entry["status"] == "capsized" and entry["message"] == m["termination"]

    text = STRONG_WIND + '[compare]\ncontrollers = [{ kind = "open-loop", sail_deg = -45.0 }]\n'
    assert main(["compare", str(scenario_file(text, "c.toml")), "--out", str(tmp_path / "c")]) == 1
    err = capsys.readouterr().err
    assert err == f"sailnmpc: strong-wind: open-loop: {m['termination']}\n"
    assert "The run ended early" in (tmp_path / "c" / "report.html").read_text()


def test_a_larger_capsize_angle_lets_the_same_run_heel_further(scenario_file, tmp_path):
    import sailnmpc

    scen, base = sailnmpc.load_scenario(scenario_file(STRONG_WIND))
    early = sailnmpc.simulate(scen, base)
    later = sailnmpc.simulate(
        scen.model_copy(update={"plant": scen.plant.model_copy(update={"capsize_deg": 90.0})}),
        base,
    )
    assert later.outcome == sailnmpc.Outcome.CAPSIZED
    assert len(later) > len(early)
    # same plant, same inputs: identical up to the first capsize
    assert np.array_equal(later.data[: len(early), :5], early.data[:, :5])


def test_comb_in_28_mps_from_90_deg_capsizes(scenario_file, tmp_path, capsys):
    out = tmp_path / "comb"
    assert main(["run", str(scenario_file(COMB_28)), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "comb-28: capsized at t = " in err
    assert _summary(out)["metrics"]["outcome"] == "capsized"


def test_a_non_finite_state_is_a_divergence(scenario_file, tmp_path, capsys, monkeypatch):
    from sailnmpc.model.plant import Plant

    real_step = Plant.step

    def step(self, state, rates, wind, *sea):  # sea: the current and wave loads (optional)
        nxt = real_step(self, state, rates, wind, *sea)
        return nxt * math.nan if state[0] > 0.6 else nxt

    monkeypatch.setattr(Plant, "step", step)
    out = tmp_path / "o"
    assert main(["run", str(scenario_file()), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "diverged: non-finite state at t = " in err
    m = _summary(out)["metrics"]
    assert (m["outcome"], m["capsized"], m["completed"]) == ("diverged", False, False)


SETPOINTS = """
[scenario]
name = "into-the-wind"
duration_s = 4.0
[initial]
u_mps = 0.5
heading_deg = 90.0
[wind]
kind = "constant"
speed_mps = 12.0
from_deg = 0.0
[reference]
kind = "setpoints"
schedule = [
  { t_s = 0.0, u_mps = 1.0, heading_deg = 90.0 },
  { t_s = 2.0, u_mps = 1.0, heading_deg = 380.0 },
  { t_s = 9.0, u_mps = 1.0, heading_deg = 0.0 },
]
[controller]
kind = "pid"
"""


def test_a_set_point_in_the_no_go_zone_gets_one_warning_and_a_summary_field(
    scenario_file, tmp_path, capsys
):
    out = tmp_path / "o"
    assert main(["run", str(scenario_file(SETPOINTS)), "--out", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("sailnmpc: warning: ")
    assert "reference.schedule[1].heading_deg = 380 deg" in err and "no-go" in err
    summary = _summary(out)
    (entry,) = summary["unsailable"]  # the third set-point starts after the run's end
    assert entry["field"] == "reference.schedule[1].heading_deg"
    assert entry["off_wind_deg"] == pytest.approx(20.0)
    assert summary["warnings"] == [err.removeprefix("sailnmpc: warning: ").strip()]
    assert "no-go zone" in (out / "report.html").read_text()
    text = SETPOINTS + '[compare]\ncontrollers = [{ kind = "pid" }, { kind = "open-loop" }]\n'
    argv = ["compare", str(scenario_file(text, "c.toml")), "--out", str(tmp_path / "c")]
    assert main(argv) == 0
    assert capsys.readouterr().err == err  # once, not once per controller


@pytest.mark.parametrize(
    ("heading_deg", "wind_from_deg", "unsailable"),
    [
        (20.0, 350.0, True),  # 30 deg off, across north
        (-35.0, 350.0, True),
        (325.0, 350.0, True),  # the same heading as -35
        (40.0, 350.0, False),  # 50 deg off
        (305.0, 350.0, False),  # exactly on the 45 deg edge: sailable
        (35.0, 350.0, False),
        (180.0, 0.0, False),  # running
        (200.0, 180.0, True),
    ],
)
def test_no_go_check_is_symmetric_and_wraps(heading_deg, wind_from_deg, unsailable):
    from sailnmpc.scenarios.checks import unsailable_setpoints
    from sailnmpc.scenarios.schema import parse_scenario

    data = {
        "scenario": {"name": "x", "duration_s": 10.0},
        "wind": {"kind": "paper-variable", "from_deg": wind_from_deg},
        "reference": {
            "kind": "setpoints",
            "schedule": [{"t_s": 0.0, "u_mps": 1.0, "heading_deg": heading_deg}],
        },
    }
    found = unsailable_setpoints(parse_scenario(data))
    assert bool(found) == unsailable
    mirrored = dict(data, wind=dict(data["wind"], from_deg=-wind_from_deg))
    mirrored["reference"] = {
        "kind": "setpoints",
        "schedule": [{"t_s": 0.0, "u_mps": 1.0, "heading_deg": -heading_deg}],
    }
    assert bool(unsailable_setpoints(parse_scenario(mirrored))) == unsailable


def test_reference_and_controller_notices_reach_the_summary(scenario_file):
    import sailnmpc

    scen, base = sailnmpc.load_scenario(scenario_file())
    result = sailnmpc.simulate(scen, base)
    setup = result.extra["setup"]
    setup.reference.notices = ["target beyond the polar: sailing 1.2 m/s instead of 3 m/s"]
    setup.controller.notices = ["heading set-point in the no-go zone: close-hauled instead"]
    summary = sailnmpc.summarize(scen, result)
    assert summary["warnings"] == setup.reference.notices + setup.controller.notices
    assert summary["unsailable"] == []


CSV_SETPOINT = """
[scenario]
name = "t-csv-nogo"
duration_s = 20.0
[wind]
kind = "csv"
file = "veer.csv"
[reference]
kind = "setpoints"
schedule = [{ t_s = 0.0, u_mps = 1.0, heading_deg = 20.0 }]
[controller]
kind = "pid"
"""


def test_one_no_go_detector_for_the_warning_the_summary_and_the_heading_sailed(scenario_file):
    """CSV wind from 90 deg at t = 0 that veers to 0 deg within 2 s and stays there: a
    set-point of 20 deg is 70 deg off the wind at its start but inside the no-go zone of its
    phase's mean wind (5 deg). One detector decides: ``summary.json`` lists it, the one
    warning says it is sailed close-hauled, and the schedule sails that heading."""
    import sailnmpc

    path = scenario_file(CSV_SETPOINT)
    (path.parent / "veer.csv").write_text("t_s,speed_mps,from_deg\n0,12,90\n2,12,0\n20,12,0\n")
    scen, base = sailnmpc.load_scenario(path)
    result = sailnmpc.simulate(scen, base)
    summary = sailnmpc.summarize(scen, result)
    (entry,) = summary["unsailable"]
    assert entry["field"] == "reference.schedule[0].heading_deg"
    h = math.sqrt(0.5)  # 1-s samples: 90, 45, then 19 x 0 deg, circular mean
    assert entry["wind_from_deg"] == pytest.approx(math.degrees(math.atan2(1 + h, h + 19)))
    assert entry["sailed_deg"] == pytest.approx(entry["wind_from_deg"] + 50.0)
    (line,) = summary["warnings"]
    assert "sailing close-hauled at" in line and line.startswith(entry["field"])
    sailed = result.extra["setup"].reference(0.0, np.zeros(10), None)
    assert math.degrees(sailed.psi_rad) == pytest.approx(entry["sailed_deg"], abs=1e-9)
