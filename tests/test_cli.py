"""CLI and scenario contract: malformed input gets one line and writes nothing; runs are
deterministic; outputs have the contract's names."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from sailnmpc.cli import main
from tests.conftest import OPEN_LOOP

CSV_GAP = "t_s,speed_mps,from_deg\n0,12,0\n10,,0\n"
CSV_BACKWARDS = "t_s,speed_mps,from_deg\n0,12,0\n10,12,0\n5,12,0\n"

MALFORMED = [
    # (description, toml text transform, expected words in the one-line message)
    ("toml syntax", lambda s: s + "\n[broken\n", ["TOML syntax"]),
    (
        "unknown key",
        lambda s: s.replace("seed = 3", "seed = 3\nspeeed = 1"),
        ["scenario.speeed", "unknown key"],
    ),
    (
        "unknown nested key",
        lambda s: s.replace("rudder_deg = 2.0", "rudder_deg = 2.0\nfoo = 1"),
        ["controller.foo", "unknown key"],
    ),
    (
        "wrong type",
        lambda s: s.replace("duration_s = 20.0", 'duration_s = "long"'),
        ["scenario.duration_s"],
    ),
    (
        "nan",
        lambda s: s.replace("duration_s = 20.0", "duration_s = nan"),
        ["scenario.duration_s", "finite"],
    ),
    ("inf", lambda s: s.replace("u_mps = 0.5", "u_mps = inf"), ["initial.u_mps", "finite"]),
    ("negative mass", lambda s: s + "\n[boat]\nmass_kg = -230.0\n", ["boat.mass_kg", "> 0"]),
    ("negative area", lambda s: s + "\n[boat]\nsail_area_m2 = -1.0\n", ["boat.sail_area_m2"]),
    (
        "horizon 0",
        lambda s: s.replace(
            'kind = "open-loop"\nsail_deg = 40.0\nrudder_deg = 2.0', 'kind = "nmpc"\nhorizon = 0'
        ),
        ["controller.horizon"],
    ),
    (
        "sample time 0",
        lambda s: s.replace("sample_time_s = 0.1", "sample_time_s = 0.0"),
        ["scenario.sample_time_s", "greater than or equal to 0.001"],
    ),
    (
        "sample time negative",
        lambda s: s.replace("sample_time_s = 0.1", "sample_time_s = -0.1"),
        ["scenario.sample_time_s"],
    ),
    (
        "unknown wind kind",
        lambda s: s.replace('kind = "paper-variable"', 'kind = "gusty"'),
        ["wind"],
    ),
    (
        "missing name",
        lambda s: s.replace('name = "t-open-loop"', ""),
        ["scenario.name", "required"],
    ),
    (
        "csv gap",
        lambda s: s.replace('kind = "paper-variable"', 'kind = "csv"\nfile = "gap.csv"'),
        ["wind.file", "gap"],
    ),
    (
        "csv non-monotonic",
        lambda s: s.replace('kind = "paper-variable"', 'kind = "csv"\nfile = "back.csv"'),
        ["wind.file", "increasing"],
    ),
]


@pytest.mark.parametrize(("label", "transform", "words"), MALFORMED, ids=[m[0] for m in MALFORMED])
def test_malformed_scenario_gets_one_line_and_no_output(
    label, transform, words, scenario_file, tmp_path, capsys
):
    (tmp_path / "gap.csv").write_text(CSV_GAP)
    (tmp_path / "back.csv").write_text(CSV_BACKWARDS)
    path = scenario_file(transform(OPEN_LOOP))
    out = tmp_path / "out"
    code = main(["run", str(path), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1, err
    assert "Traceback" not in err
    for w in words:
        assert w in err, (w, err)
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out.tmp")]


def test_unknown_scenario_name(capsys, tmp_path):
    code = main(["run", "no-such-scenario", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "unknown scenario name" in err and err.count("\n") == 1
    assert not (tmp_path / "o").exists()


def test_folder_does_not_hide_a_shipped_scenario(tmp_path, monkeypatch):
    """A results folder named like a shipped scenario (``any-course/`` after a sweep) in the
    current directory: the name still means the shipped file; a real file wins over both."""
    from sailnmpc.scenarios.build import resolve_scenario, shipped_scenarios

    monkeypatch.chdir(tmp_path)
    (tmp_path / "paper-comb").mkdir()
    assert resolve_scenario("paper-comb") == shipped_scenarios()["paper-comb"]
    (tmp_path / "own").write_text(OPEN_LOOP)
    assert resolve_scenario("own") == Path("own")
    with pytest.raises(ValueError, match="no such scenario file"):
        resolve_scenario("paper-comb.toml")


def test_unwritable_output_dir(scenario_file, tmp_path, capsys):
    blocker = tmp_path / "file.txt"
    blocker.write_text("x")
    code = main(["run", str(scenario_file()), "--out", str(blocker / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "not a folder" in err and err.count("\n") == 1


def test_run_writes_contract_and_is_deterministic(scenario_file, tmp_path, capsys):
    path = scenario_file()
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["run", str(path), "--out", str(a), "--quiet"]) == 0
    assert main(["run", str(path), "--out", str(b), "--quiet"]) == 0
    csv_a = (a / "timeseries.csv").read_bytes()
    assert csv_a == (b / "timeseries.csv").read_bytes()
    header = csv_a.decode().splitlines()[0].split(",")
    for col in (
        "t_s",
        "x_m",
        "y_m",
        "phi_rad",
        "psi_rad",
        "u_mps",
        "v_mps",
        "p_radps",
        "r_radps",
        "delta_s_rad",
        "delta_r_rad",
        "wind_speed_mps",
        "wind_from_rad",
        "u_ref_mps",
        "psi_ref_rad",
        "solver_status",
        "x_e_m",
        "y_e_m",
    ):
        assert col in header
    assert len(csv_a.decode().splitlines()) == 1 + 200  # 20 s at 0.1 s
    summary = json.loads((a / "summary.json").read_text())
    for key in ("max_abs_roll_deg", "mean_u_mps", "distance_m", "wall_time_s", "steps"):
        assert key in summary["metrics"]
    assert summary["metrics"]["steps"] == 200
    assert summary["scenario"]["scenario"]["seed"] == 3
    assert summary["scenario"]["wind"]["speed_mps"] == 12.0  # expanded defaults
    assert "casadi" in summary["versions"]
    assert (a / "states.png").stat().st_size > 10_000
    assert (a / "track.png").stat().st_size > 10_000
    # a different seed gives a different wind, hence a different track
    c = tmp_path / "c"
    assert (
        main(
            [
                "run",
                str(scenario_file(OPEN_LOOP.replace("seed = 3", "seed = 4"), "s4.toml")),
                "--out",
                str(c),
                "--quiet",
            ]
        )
        == 0
    )
    assert (c / "timeseries.csv").read_bytes() != csv_a


def test_distance_metric_matches_the_track(scenario_file, tmp_path):
    from sailnmpc.sim.log import Result

    out = tmp_path / "o"
    assert main(["run", str(scenario_file()), "--out", str(out), "--quiet"]) == 0
    res = Result.from_csv(out / "timeseries.csv")
    summary = json.loads((out / "summary.json").read_text())
    x, y = res["x_m"], res["y_m"]
    dist = sum(math.hypot(x[i + 1] - x[i], y[i + 1] - y[i]) for i in range(len(x) - 1))
    assert summary["metrics"]["distance_m"] == pytest.approx(dist, rel=1e-6)
    assert summary["metrics"]["mean_u_mps"] == pytest.approx(float(res["u_mps"].mean()), rel=1e-6)


def test_list_shows_paper_scenarios(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in ("paper-constant-wind", "paper-variable-wind", "paper-comb"):
        assert name in out


def test_shipped_scenarios_validate():
    from sailnmpc.scenarios.build import shipped_scenarios
    from sailnmpc.scenarios.schema import load_scenario_file

    names = shipped_scenarios()
    assert {"paper-constant-wind", "paper-variable-wind", "paper-comb"} <= set(names)
    for path in names.values():
        assert load_scenario_file(Path(path)).scenario.duration_s > 0


def test_polar_command_writes_json_and_png(tmp_path, capsys):
    out = tmp_path / "polar"
    assert main(["polar", "--wind-speed", "12", "--out", str(out)]) == 0
    data = json.loads((out / "polar.json").read_text())
    assert data["wind_speed_mps"] == 12.0
    assert 30.0 <= data["no_go_half_angle_deg"] <= 60.0
    twa = [p["twa_deg"] for p in data["points"]]
    assert twa[0] == 0.0 and twa[-1] == 180.0
    assert {"twa_deg", "speed_mps", "sail_deg", "roll_deg"} <= set(data["points"][0])
    assert data["points"][0]["speed_mps"] < 0.05  # head to wind: no speed
    assert (out / "polar.png").stat().st_size > 10_000
    assert "no-go" in capsys.readouterr().out.lower()


def test_polar_command_rejects_bad_wind_speed(tmp_path, capsys):
    code = main(["polar", "--wind-speed", "nan", "--out", str(tmp_path / "p")])
    err = capsys.readouterr().err
    assert code == 2 and "--wind-speed" in err and err.count("\n") == 1
    assert not (tmp_path / "p").exists()


def test_run_set_equals_the_edited_file(scenario_file, tmp_path, capsys):
    """``run --set`` goes through the same schema as a file: overriding two fields gives the
    byte-identical log of a scenario file with those fields edited."""
    edited = OPEN_LOOP.replace(
        'kind = "paper-variable"', 'kind = "paper-variable"\nspeed_mps = 9.0'
    )
    edited = edited.replace("rudder_deg = 2.0", "rudder_deg = -3.0")
    a, b = tmp_path / "a", tmp_path / "b"
    base = scenario_file()
    argv = ["run", str(base), "--out", str(a), "--quiet"]
    assert main([*argv, "--set", "wind.speed_mps=9", "--set", "controller.rudder_deg=-3"]) == 0
    assert main(["run", str(scenario_file(edited, "edited.toml")), "--out", str(b), "--quiet"]) == 0
    assert (a / "timeseries.csv").read_bytes() == (b / "timeseries.csv").read_bytes()
    summary = json.loads((a / "summary.json").read_text())
    assert summary["scenario"]["wind"]["speed_mps"] == 9.0


@pytest.mark.parametrize(
    ("assignment", "words"),
    [
        ("guidance.k9=1", ["guidance.k9", "unknown key"]),
        ("wind.speed_mps=-1", ["wind.speed_mps", "greater than or equal to 0"]),
        ("wind.speed_mps=fast", ["wind.speed_mps", "valid number"]),
        ("wind.speed_mps=1,2", ["--set wind.speed_mps", "one value"]),
        ("wind.speed_mps", ["--set wind.speed_mps", "FIELD="]),
    ],
)
@pytest.mark.parametrize("command", ["run", "compare"])
def test_bad_set_gets_one_line_exit_2(command, assignment, words, tmp_path, capsys):
    out = tmp_path / "out"
    code = main([command, "paper-constant-wind", "--set", assignment, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    for w in words:
        assert w in err, (w, err)
    assert not out.exists()
