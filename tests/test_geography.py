"""Runs placed on the earth (issue 16): ``[geography]``, ``track_wgs84.csv`` in the WRSC trace
format and its round trip, ``[mission]`` scores in ``summary.json`` and from ``sailnmpc
score``, and the bad inputs (one line, exit code 2, nothing written)."""

from __future__ import annotations

import json
import re
from datetime import UTC, datetime

import numpy as np
import pytest

from sailnmpc.analysis.wgs84_track import read_track
from sailnmpc.cli import main
from sailnmpc.geo import LocalFrame
from sailnmpc.sim.log import Result
from tests.conftest import OPEN_LOOP

GEO = """
[geography]
origin_lat_deg = 29.86710
origin_lon_deg = 121.53870
start_utc = "2019-08-25T10:00:00Z"
"""
STATION = """
[mission]
task = "station-keeping"
centre = {north_m = 0.0, east_m = 0.0}
duration_s = 10.0
"""
FLEET = """
[mission]
task = "fleet-race"
marks = [{north_m = 0.0, east_m = 0.0, radius_m = 1.0, name = "S"},
         {lat_deg = 29.86713941703848, lon_deg = 121.5389755240182, name = "A"}]
"""


@pytest.fixture(scope="module")
def geo_run(tmp_path_factory):
    """One 20 s open-loop run with a geography and a station-keeping mission."""
    folder = tmp_path_factory.mktemp("geo")
    scen = folder / "geo.toml"
    scen.write_text(OPEN_LOOP + GEO + STATION)
    assert main(["run", str(scen), "--out", str(folder / "run"), "--quiet"]) == 0
    return scen, folder / "run"


def test_track_wgs84_is_the_wrsc_trace_format(geo_run):
    _, run = geo_run
    lines = (run / "track_wgs84.csv").read_text().splitlines()
    assert lines[0] == "time,latitude,longitude"
    logged = Result.from_csv(run / "timeseries.csv")
    assert len(lines) - 1 == int(np.floor(logged.t_s[-1])) + 1  # t = 0, 1, ..., 19 s
    row = re.compile(r"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ),(-?\d+\.\d{8,}),(-?\d+\.\d{8,})")
    times = [datetime.strptime(row.fullmatch(x).group(1), "%Y-%m-%dT%H:%M:%SZ") for x in lines[1:]]
    start = datetime(2019, 8, 25, 10, 0, 0)
    assert [(t - start).total_seconds() for t in times] == list(range(len(times)))


def test_track_wgs84_round_trips_to_the_logged_metres(geo_run):
    _, run = geo_run
    track = read_track(run / "track_wgs84.csv")
    assert track.start == datetime(2019, 8, 25, 10, 0, 0, tzinfo=UTC)
    north, east = track.local(LocalFrame(29.86710, 121.53870))
    logged = Result.from_csv(run / "timeseries.csv")
    at = [int(np.argmin(abs(logged.t_s - t))) for t in track.t_s]
    err = np.hypot(north - logged["x_m"][at], east - logged["y_m"][at])
    assert err.max() < 0.05
    assert err.max() < 1e-5  # in fact: 1e-10 deg (the 10th decimal) is about 0.011 mm
    assert np.hypot(logged["x_m"][at], logged["y_m"][at]).max() > 5.0  # the boat moved


def test_summary_score_matches_sailnmpc_score_on_the_track(geo_run, capsys):
    scen, run = geo_run
    score = json.loads((run / "summary.json").read_text())["metrics"]["score"]
    assert score["task"] == "station-keeping" and score["entered_s"] == 0.0
    assert score["samples"] == 10 and score["complete"]
    capsys.readouterr()
    assert main(["score", "station-keeping", str(run / "track_wgs84.csv"), "--scenario", str(scen),
                 "--json"]) == 0  # fmt: skip
    cli = json.loads(capsys.readouterr().out)
    assert cli["track_start_utc"] == "2019-08-25T10:00:00Z"
    for key in ("entered_s", "samples", "valid", "pc_ok"):
        assert cli[key] == score[key]
    for key in ("pc_offset_m", "radius_m"):
        assert cli[key] == pytest.approx(score[key], abs=1e-5)
    # the centre on the command line (degrees) scores the same
    code = main(["score", "station-keeping", str(run / "track_wgs84.csv"), "--centre",
                 "29.86710,121.53870", "--duration", "10", "--json"])  # fmt: skip
    assert code == 0
    assert json.loads(capsys.readouterr().out)["radius_m"] == pytest.approx(score["radius_m"])


def test_a_fleet_race_summary_has_arrivals_and_the_lower_bound(scenario_file, tmp_path):
    from sailnmpc.api import run_to_dir
    from sailnmpc.scenarios.build import load_scenario

    scen, base = load_scenario(scenario_file(OPEN_LOOP + GEO + FLEET))
    _, summary = run_to_dir(scen, base, tmp_path / "run", figures=False)
    score = summary["metrics"]["score"]
    assert score["arrivals"][0] == {"mark": "S", "t_s": 0.0}
    assert score["marks"] == 2 and score["lower_bound_s"] > 0.0
    assert (tmp_path / "run" / "track_wgs84.csv").is_file()


def test_off_by_default_no_track_no_score(scenario_file, tmp_path):
    from sailnmpc.api import run_to_dir
    from sailnmpc.scenarios.build import load_scenario

    scen, base = load_scenario(scenario_file(OPEN_LOOP))
    _, summary = run_to_dir(scen, base, tmp_path / "run", figures=False)
    assert "score" not in summary["metrics"]
    assert not (tmp_path / "run" / "track_wgs84.csv").exists()
    assert summary["scenario"]["geography"] is None and summary["scenario"]["mission"] is None


def test_campaign_runs_write_the_track(scenario_file, tmp_path):
    from sailnmpc.campaign import build_campaign, run_campaign

    path = scenario_file(OPEN_LOOP.replace("duration_s = 20.0", "duration_s = 3.0") + GEO)
    run_campaign(build_campaign(str(path), seeds=1), tmp_path / "sweep", workers=1)
    lines = (tmp_path / "sweep" / "runs" / "seed=1" / "track_wgs84.csv").read_text().splitlines()
    assert lines[0] == "time,latitude,longitude" and len(lines) == 4


def _mission(marks: str) -> str:
    return f'\n[mission]\ntask = "fleet-race"\nmarks = [{marks}]\n'


# (id, extra scenario text, words the one line must hold)
BAD = [
    ("latitude>90", GEO.replace("29.86710", "90.5"), ["geography.origin_lat_deg", "90"]),
    ("pole", GEO.replace("29.86710", "89.95"), ["geography.origin_lat_deg", "pole"]),
    ("not-utc", GEO.replace("10:00:00Z", "10:00:00"), ["geography.start_utc", "UTC"]),
    ("no-time", GEO.replace("2019-08-25T10:00:00Z", "yesterday"), ["geography.start_utc"]),
    (
        "antipode",
        GEO + _mission("{lat_deg = -29.8671, lon_deg = -58.4613}"),
        ["mission.marks[0]", "20015 km"],
    ),
    (
        "mark-latitude>90",
        GEO + _mission("{lat_deg = 91.0, lon_deg = 121.5}"),
        ["mission.marks[0].lat_deg", "90"],
    ),
    (
        "zero-radius",
        _mission("{north_m = 1.0, east_m = 2.0, radius_m = 0.0}"),
        ["mission.marks[0].radius_m", "greater than 0"],
    ),
    ("empty-course", _mission(""), ["mission.marks", "at least 1"]),
    ("nan", _mission("{north_m = nan, east_m = 2.0}"), ["mission.marks[0].north_m", "finite"]),
    (
        "degrees-without-origin",
        _mission("{lat_deg = 29.8, lon_deg = 121.5}"),
        ["mission.marks[0]", "[geography]"],
    ),
    ("half-a-point", _mission("{north_m = 1.0, lat_deg = 29.8}"), ["mission.marks[0]", "either"]),
    ("no-marks", '\n[mission]\ntask = "fleet-race"\n', ["mission", "needs marks"]),
    ("no-centre", '\n[mission]\ntask = "station-keeping"\n', ["mission", "needs a centre"]),
]


@pytest.mark.parametrize(("label", "extra", "words"), BAD, ids=[b[0] for b in BAD])
def test_bad_geography_is_one_line_exit_2_and_nothing_written(
    label, extra, words, scenario_file, tmp_path, capsys
):
    path = scenario_file(OPEN_LOOP + extra)
    out = tmp_path / "results"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err, err
    assert all(w in err for w in words), (words, err)
    assert not out.exists()


def test_bad_score_options_are_one_line_exit_2(geo_run, tmp_path, capsys):
    _, run = geo_run
    track = str(run / "track_wgs84.csv")
    bad_track = tmp_path / "bad.csv"
    bad_track.write_text("time,latitude,longitude\n2019-08-25T10:00:00Z,95.0,121.5\n")
    cases = [
        (
            ["fleet-race", track, "--mark", "95,121.5"],
            "--mark 95,121.5: latitude 95.0 deg is outside",
        ),
        (["fleet-race", track, "--mark", "29.8671,121.5387", "--mark=-29.8671,-58.4613"], "km"),
        (["fleet-race", track, "--mark", "29.8671,121.5387", "--radius", "0"], "--radius"),
        (["fleet-race", track], "give either --mark"),
        (["station-keeping", track, "--mark", "29.8671,121.5387"], "--mark: not an option"),
        (["fleet-race", str(bad_track), "--mark", "29.8671,121.5387"], "line 2: latitude 95.0"),
        (["fleet-race", str(tmp_path / "none.csv"), "--mark", "29.8,121.5"], "cannot read"),
    ]
    for argv, words in cases:
        assert main(["score", *argv]) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err, (argv, err)


def test_score_prints_the_polar_lower_bound(geo_run, capsys):
    import math

    from sailnmpc.core.mission import Mark
    from sailnmpc.guidance.feasible import lower_bound_s
    from sailnmpc.model.params import Limits, seagull
    from sailnmpc.model.polar import compute_polar

    _, run = geo_run
    rows = (run / "track_wgs84.csv").read_text().splitlines()
    b = rows[1 + 12].split(",")[1:]  # the boat's position at t = 12 s
    capsys.readouterr()
    argv = ["score", "fleet-race", str(run / "track_wgs84.csv"), "--mark", "29.86710,121.53870",
            "--mark", ",".join(b), "--wind-from", "30", "--wind-speed", "10", "--json"]  # fmt: skip
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["elapsed_s"] <= 12.0 and out["wind_from_deg"] == 30.0
    frame = LocalFrame(29.86710, 121.53870)
    marks = [Mark(0.0, 0.0, 5.0), Mark(*frame.to_local(float(b[0]), float(b[1])), 5.0)]
    polar = compute_polar(seagull(), Limits(), 10.0)
    expected = lower_bound_s(polar, marks, None, math.radians(30.0))
    assert out["lower_bound_s"] == pytest.approx(expected, rel=1e-6)
    assert out["elapsed_over_bound"] == pytest.approx(out["elapsed_s"] / expected, rel=1e-5)


def test_set_takes_a_utc_time():
    from sailnmpc.campaign.edit import parse_overrides

    assert parse_overrides(["geography.start_utc=2019-08-25T10:00:00Z"]) == {
        "geography.start_utc": "2019-08-25T10:00:00Z"
    }
    from sailnmpc.campaign.edit import parse_values

    assert parse_values("0:90:45", "--vary") == [0, 45]  # ranges are still ranges
