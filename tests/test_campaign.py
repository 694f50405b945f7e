"""Robustness campaigns (``sailnmpc sweep``): expansion, resume, failures, Dask == local."""

from __future__ import annotations

import argparse
import csv
import io
import json
from pathlib import Path

import pytest

from sailnmpc.campaign import build_campaign, expand, run_campaign
from sailnmpc.campaign.cli import add_sweep_parser
from sailnmpc.campaign.edit import parse_values
from sailnmpc.campaign.runner import execute_run
from sailnmpc.campaign.spec import load_campaign_file
from sailnmpc.scenarios.schema import ScenarioError

TINY = """
[scenario]
name = "t-sweep"
duration_s = 5.0
sample_time_s = 0.1
[initial]
u_mps = 0.5
heading_deg = 90.0
[wind]
kind = "paper-variable"
[reference]
kind = "trajectory"
legs = [ { duration_s = 2.5, speed_mps = 1.0, course_deg = 90.0 },
         { duration_s = 2.5, speed_mps = 0.5, course_deg = 0.0 } ]
[controller]
kind = "pid"
"""

TINY_CSV_WIND = """
[scenario]
name = "t-sweep-csv"
duration_s = 3.0
[initial]
u_mps = 0.5
heading_deg = 90.0
[wind]
kind = "csv"
file = "wind.csv"
[controller]
kind = "open-loop"
sail_deg = 40.0
"""


def sweep_main(argv: list[str], monkeypatch: pytest.MonkeyPatch) -> int:
    """``sailnmpc.cli.main`` with the sweep command registered (whether or not cli.py has it)."""
    import sailnmpc.cli as cli

    original = cli.build_parser

    def build() -> argparse.ArgumentParser:
        parser = original()
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        if "sweep" not in sub.choices:
            add_sweep_parser(sub)
        return parser

    monkeypatch.setattr(cli, "build_parser", build)
    return cli.main(argv)


def csv_without_timing(path: Path) -> list[dict[str, str]]:
    rows = list(csv.DictReader(io.StringIO(path.read_text())))
    timing = ("wall_time", "solve_time")
    return [{k: v for k, v in r.items() if not any(t in k for t in timing)} for r in rows]


def test_value_syntax_ranges_and_lists():
    assert parse_values("0:360:45", "x") == [0, 45, 90, 135, 180, 225, 270, 315]
    assert parse_values("0.8:1.21:0.2", "x") == [0.8, 1.0, 1.2]
    assert parse_values("1:4", "x") == [1, 2, 3]
    assert parse_values("200,230.5,rk4,true", "x") == [200, 230.5, "rk4", True]
    for bad in ("5:0:1", "0:1:0", "a:b", "1,,2"):
        with pytest.raises(ScenarioError):
            parse_values(bad, "--vary x")


def test_product_count_ids_and_seeds(scenario_file):
    path = scenario_file(TINY)
    spec = build_campaign(
        str(path), seeds=3, seed_start=5, rotate="0:360:90", vary=["boat.mass_kg=200,230"]
    )
    runs = expand(spec)
    assert spec.count() == len(runs) == 4 * 2 * 3
    assert len({r.run_id for r in runs}) == len(runs)
    assert runs[0].run_id == "rotate=0_boat.mass_kg=200_seed=5"
    assert {r.seed for r in runs} == {5, 6, 7}
    assert all(r.scenario["scenario"]["seed"] == r.seed for r in runs)
    assert {r.scenario["boat"]["mass_kg"] for r in runs} == {200, 230}


def test_rotate_turns_wind_legs_and_heading_together(scenario_file):
    runs = expand(build_campaign(str(scenario_file(TINY)), rotate="135,270"))
    scen = runs[0].scenario
    assert scen["wind"]["from_deg"] == 135.0
    assert [leg["course_deg"] for leg in scen["reference"]["legs"]] == [-135.0, 135.0]
    assert scen["initial"]["heading_deg"] == -135.0
    assert runs[1].scenario["reference"]["legs"][1]["course_deg"] == -90.0  # 0 + 270


def test_mismatch_scales_the_plant_only(scenario_file):
    spec = build_campaign(str(scenario_file(TINY)), mismatch=["boat.sail_area_m2=0.5,1"])
    runs = expand(spec)
    from sailnmpc.model.params import seagull

    nominal = seagull().sail_area_m2
    assert runs[0].scenario["boat"]["sail_area_m2"] == pytest.approx(0.5 * nominal)
    assert runs[0].controller_boat is not None
    assert runs[0].controller_boat.get("sail_area_m2") is None  # controller: nominal preset
    half, full = execute_run(runs[0]), execute_run(runs[1])
    assert half["status"] == full["status"] == "ok"
    assert half["files"]["timeseries.csv"] != full["files"]["timeseries.csv"]
    with pytest.raises(ScenarioError, match="mismatch names a boat field"):
        expand(build_campaign(str(scenario_file(TINY)), mismatch=["wind.speed_mps=2"]))


@pytest.mark.parametrize(
    ("option", "words"),
    [
        (["--vary", "wind.fromdeg=0,90"], ["wind.fromdeg", "unknown key"]),
        (["--vary", "boat.mass_kg=230,-1"], ["boat.mass_kg"]),
        (["--vary", "scenario.duration_s=0:10:0"], ["--vary scenario.duration_s", "step"]),
        (["--vary", "noequals"], ["FIELD=VALUES"]),
        (["--mismatch", "boat.mass=1,2"], ["boat.mass", "unknown key"]),
        (["--seeds", "0"], ["--seeds"]),
    ],
)
def test_bad_option_is_one_line_exit_2_and_writes_nothing(
    option, words, scenario_file, tmp_path, monkeypatch, capsys
):
    out = tmp_path / "sweep"
    rc = sweep_main(["sweep", str(scenario_file(TINY)), "--out", str(out), *option], monkeypatch)
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1, err
    for w in words:
        assert w in err
    assert not out.exists()


def test_resume_after_interrupt_runs_only_the_missing_runs(
    scenario_file, tmp_path, monkeypatch, capsys
):
    path = scenario_file(TINY)
    ref = tmp_path / "ref"
    argv = ["sweep", str(path), "--seeds", "3", "--rotate", "0,90", "--quiet", "--workers", "2"]
    assert sweep_main([*argv, "--out", str(ref)], monkeypatch) == 0
    report = capsys.readouterr().out
    assert "6 runs, 6 ok, 0 failed" in report and "Table 9" in report
    for name in ("campaign.json", "campaign.csv", "tracks.png", "box_rotate.png"):
        assert (ref / name).stat().st_size > 0

    spec = build_campaign(str(path), seeds=3, rotate="0,90")
    out = tmp_path / "interrupted"
    seen: list[str] = []

    def interrupt_after_two(run, outcome):
        seen.append(run.run_id)
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_campaign(spec, out, workers=1, on_record=interrupt_after_two)
    done = sorted(p.parent.name for p in (out / "runs").glob("*/summary.json"))
    assert done == sorted(seen)
    mtimes = {d: (out / "runs" / d / "summary.json").stat().st_mtime_ns for d in done}
    with pytest.raises(ScenarioError, match="--resume"):
        run_campaign(spec, out, workers=1)  # without --resume: refuses to mix campaigns

    agg = run_campaign(spec, out, workers=2, resume=True)
    assert sorted(agg["skipped"]) == done
    assert len(agg["ran"]) == 4 and not set(agg["ran"]) & set(done)
    assert {d: (out / "runs" / d / "summary.json").stat().st_mtime_ns for d in done} == mtimes
    assert csv_without_timing(out / "campaign.csv") == csv_without_timing(ref / "campaign.csv")
    row = csv_without_timing(out / "campaign.csv")[0]
    assert {"rotate", "seed", "status", "legs.1.x_e_mean_m", "constraint_violations.roll"} <= set(
        row
    )
    again = run_campaign(spec, out, workers=1, resume=True)
    assert again["ran"] == [] and len(again["skipped"]) == 6


def test_failed_and_capsized_runs_are_recorded_and_the_campaign_finishes(scenario_file, tmp_path):
    (tmp_path / "wind.csv").write_text("t_s,speed_mps,from_deg\n0,12,0\n100,12,0\n")
    path = scenario_file(TINY_CSV_WIND, name="csvwind.toml")
    spec = build_campaign(str(path), vary=["wind.file=wind.csv,missing.csv"])
    agg = run_campaign(spec, tmp_path / "out", workers=2)
    by_id = {e["run_id"]: e for e in agg["runs"]}
    assert by_id["wind.file=wind.csv_seed=1"]["status"] == "ok"
    bad = by_id["wind.file=missing.csv_seed=1"]
    assert bad["status"] == "error" and "missing.csv" in bad["message"]
    folder = tmp_path / "out" / "runs" / "wind.file=missing.csv_seed=1"
    assert json.loads((folder / "failed.json").read_text())["status"] == "error"
    assert not (folder / "summary.json").exists()  # not done: tried again on resume
    assert agg["totals"]["failed"] == 1 and "errors 1" in agg["report"]

    spec.scenario.setdefault("plant", {})["capsize_deg"] = 0.5  # any heel is a capsize
    agg = run_campaign(spec, tmp_path / "capsize", workers=1)
    ok_run = tmp_path / "capsize" / "runs" / "wind.file=wind.csv_seed=1"
    assert agg["totals"]["status"] == {"capsized": 1, "error": 1}
    assert (ok_run / "summary.json").exists() and (ok_run / "failed.json").exists()
    m = json.loads((ok_run / "summary.json").read_text())["metrics"]
    assert m["capsized"] and m["outcome"] == "capsized" and not m["completed"]
    assert m["steps"] < 200  # the run stopped at the capsize


def test_an_exception_in_the_solver_becomes_an_error_outcome(scenario_file, monkeypatch):
    import sailnmpc.sim.loop as loop

    def boom(setup, progress=None):
        raise RuntimeError("solver exploded\nsecond line")

    monkeypatch.setattr(loop, "simulate", boom)
    run = expand(build_campaign(str(scenario_file(TINY))))[0]
    outcome = execute_run(run)
    assert outcome == {
        "run_id": run.run_id,
        "status": "error",
        "message": "RuntimeError: solver exploded",
        "files": {},
    }


def test_dask_and_local_give_identical_runs(scenario_file, tmp_path):
    distributed = pytest.importorskip(
        "distributed", reason="the optional Dask dependency (pip install 'sailnmpc[dask]')"
    )
    spec = build_campaign(str(scenario_file(TINY)), seeds=2, vary=["wind.from_deg=0,30"])
    local = run_campaign(spec, tmp_path / "local", workers=2)
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        remote = run_campaign(spec, tmp_path / "dask", dask=cluster.scheduler_address)
    assert sorted(local["ran"]) == sorted(remote["ran"]) and len(remote["ran"]) == 4
    for run_id in remote["ran"]:
        a = (tmp_path / "local" / "runs" / run_id / "timeseries.csv").read_bytes()
        b = (tmp_path / "dask" / "runs" / run_id / "timeseries.csv").read_bytes()
        assert a == b, run_id
    assert csv_without_timing(tmp_path / "dask" / "campaign.csv") == csv_without_timing(
        tmp_path / "local" / "campaign.csv"
    )


def test_shipped_campaign_keeps_the_upwind_leg_upwind():
    from sailnmpc.campaign.cli import shipped_campaigns

    section, folder = load_campaign_file(shipped_campaigns()["paper-comb-robustness"])
    runs = expand(build_campaign("", file_section=section, file_dir=folder))
    assert len(runs) == 64 and runs[9].run_id == "rotate=45_seed=2"
    for run in runs:
        scen = run.scenario
        assert [leg["duration_s"] for leg in scen["reference"]["legs"]] == [200.0] * 3
        upwind = scen["reference"]["legs"][1]["course_deg"] - scen["wind"]["from_deg"]
        assert upwind % 360.0 == pytest.approx(0.0)
        assert scen["scenario"]["duration_s"] == 600.0


@pytest.mark.parametrize(
    ("name", "count", "duration"),
    [("paper-comb-upwind", 20, 2000.0), ("paper-comb-wind-speed", 15, 2000.0),
     ("paper-comb-seeds", 5, 3000.0), ("comb-wind-speed", 9, 2000.0),
     ("comb-any-start", 96, 3000.0)],
)  # fmt: skip
def test_shipped_acceptance_campaigns_expand(name, count, duration):
    from sailnmpc.campaign.cli import shipped_campaigns

    section, folder = load_campaign_file(shipped_campaigns()[name])
    spec = build_campaign("", file_section=section, file_dir=folder)
    runs = expand(spec)
    assert len(runs) == count and spec.report_metrics
    assert {r.scenario["scenario"]["duration_s"] for r in runs} == {duration}
    for run in runs:  # leg 2 stays upwind however the scenario is turned
        upwind = run.scenario["reference"]["legs"][1]["course_deg"]
        assert (upwind - run.scenario["wind"]["from_deg"]) % 360.0 == pytest.approx(0.0)


def test_campaign_file_is_strict(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[campaign]\nscenario = "paper-comb"\nseedz = 3\n')
    with pytest.raises(ScenarioError, match=r"campaign\.seedz: unknown key"):
        load_campaign_file(bad)
    bad.write_text('[campaign]\nscenario = "paper-comb"\n[campaign.vary]\n"boat.mass_kg" = 2\n')
    with pytest.raises(ScenarioError, match="non-empty list"):
        load_campaign_file(bad)


def test_dask_without_distributed_is_a_one_line_error(scenario_file, tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    spec = build_campaign(str(scenario_file(TINY)), seeds=2)
    with pytest.raises(ScenarioError, match=r"needs the optional package 'distributed'"):
        run_campaign(spec, tmp_path / "out", dask="tcp://127.0.0.1:8786")
    assert not (tmp_path / "out").exists()


def test_report_metrics_give_a_per_run_table(scenario_file, tmp_path):
    path = scenario_file(TINY, name="tiny.toml")
    camp = tmp_path / "camp.toml"
    camp.write_text(
        f'[campaign]\nscenario = "{path}"\nseeds = 2\n'
        'report_metrics = ["legs.2.tacks", "max_abs_roll_deg", "no.such.metric"]\n'
    )
    section, folder = load_campaign_file(camp)
    spec = build_campaign("", file_section=section, file_dir=folder)
    agg = run_campaign(spec, tmp_path / "out", workers=1)
    lines = agg["report"].splitlines()
    start = lines.index("per run: legs.2.tacks, max_abs_roll_deg, no.such.metric")
    rows = {ln.split()[0]: ln.split()[1:] for ln in lines[start + 1 : start + 4]}
    assert set(rows) == {"seed=1", "seed=2", "max"}
    rolls = [e["metrics"]["max_abs_roll_deg"] for e in agg["runs"]]
    assert float(rows["max"][1]) == pytest.approx(max(rolls), abs=1e-3)
    assert rows["seed=1"][2] == "-" and rows["max"][2] == "-"
    camp.write_text(f'[campaign]\nscenario = "{path}"\nreport_metrics = ["bad name"]\n')
    with pytest.raises(ScenarioError, match="report_metrics"):
        load_campaign_file(camp)


ANY = """
[campaign]
scenario = "{scenario}"
course_deg = [0, 90]
rotate_deg = [0, 90]
[campaign.choices.reference]
point = {{ kind = "setpoints", schedule = [{{ t_s = 0.0, u_mps = 1.0, heading_deg = 10.0 }}] }}
line = {{ kind = "trajectory", legs = [{{ duration_s = 5.0, speed_mps = 1, course_deg = 10.0 }}] }}
[campaign.vary]
"initial.heading_deg" = [30.0]
"""


def test_course_and_choice_axes_turn_the_reference_then_rotate_turns_all(scenario_file, tmp_path):
    base = scenario_file(TINY)
    path = tmp_path / "any.toml"
    path.write_text(ANY.format(scenario=base.name))
    section, folder = load_campaign_file(path)
    runs = expand(build_campaign("", file_section=section, file_dir=folder))
    assert len(runs) == 2 * 2 * 2
    by_id = {r.run_id: r.scenario for r in runs}
    point = by_id["reference=point_rotate=0_course=90_initial.heading_deg=30_seed=1"]
    assert point["reference"]["schedule"][0]["heading_deg"] == 100.0  # course turns the ask
    assert point["wind"]["from_deg"] == 0.0 and point["initial"]["heading_deg"] == 30.0
    line = by_id["reference=line_rotate=90_course=90_initial.heading_deg=30_seed=1"]
    # the axes apply as choice, set, course, rotate: the rotation turns the set heading too
    assert line["reference"]["legs"][0]["course_deg"] == -170.0  # 10 + 90 + 90
    assert line["initial"]["heading_deg"] == 120.0 and line["wind"]["from_deg"] == 90.0


def test_shipped_any_course_and_comb_any_start_expand():
    from sailnmpc.campaign.cli import shipped_campaigns

    section, folder = load_campaign_file(shipped_campaigns()["any-course"])
    runs = expand(build_campaign("", file_section=section, file_dir=folder))
    assert len(runs) == 2 * 12 * 4 * 3
    for run in runs:
        ref = run.scenario["reference"]
        asked = (ref.get("legs") or ref.get("schedule"))[0]
        heading = asked.get("course_deg", asked.get("heading_deg"))
        assert (heading - run.values["course"]) % 360.0 == pytest.approx(0.0)
    section, folder = load_campaign_file(shipped_campaigns()["comb-any-start"])
    runs = expand(build_campaign("", file_section=section, file_dir=folder))
    assert len(runs) == 8 * 4 * 3
    for run in runs:
        scen = run.scenario
        first = scen["reference"]["legs"][0]["course_deg"]
        offset = (scen["initial"]["heading_deg"] - first) % 360.0
        assert offset == pytest.approx((run.values["initial.heading_deg"] - 90.0) % 360.0)
        upwind = scen["reference"]["legs"][1]["course_deg"] - scen["wind"]["from_deg"]
        assert upwind % 360.0 == pytest.approx(0.0)
