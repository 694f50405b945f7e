"""``sailnmpc score`` with southern / western coordinates given as separate words, and
``python -m sailnmpc`` (issue 16 leftovers)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from datetime import UTC, datetime, timedelta

import pytest

from sailnmpc.analysis.score_cli import coordinate_values
from sailnmpc.cli import main
from sailnmpc.geo import LocalFrame

CENTRE = (-29.5, -10.25)  # south and west: both coordinates negative


def _trace(path, points) -> None:
    """A WRSC trace at 1 Hz through the local ``(north, east)`` points around CENTRE (m)."""
    frame = LocalFrame(*CENTRE)
    start = datetime(2019, 8, 25, 10, tzinfo=UTC)
    rows = ["time,latitude,longitude"]
    for i, (n, e) in enumerate(points):
        lat, lon = frame.to_wgs84(n, e)
        rows.append(f"{(start + timedelta(seconds=i)):%Y-%m-%dT%H:%M:%SZ},{lat:.10f},{lon:.10f}")
    path.write_text("\n".join(rows) + "\n")


def test_coordinate_values_joins_only_negative_coordinates_of_score():
    argv = ["score", "fleet-race", "t.csv", "--mark", "-29.5,10", "--mark", "29.5,-10"]
    assert coordinate_values(argv) == [
        "score", "fleet-race", "t.csv", "--mark=-29.5,10", "--mark", "29.5,-10"
    ]  # fmt: skip
    assert coordinate_values(["score", "x", "t.csv", "--centre", "-.5,3"])[-1] == "--centre=-.5,3"
    assert coordinate_values(["score", "x", "--mark", "--json"])[-2:] == ["--mark", "--json"]
    run = ["run", "x", "--set", "initial.x_m=-3"]
    assert coordinate_values(run) == run


def test_score_station_keeping_with_a_southern_western_centre(tmp_path, capsys):
    """A track on a 3 m circle round the centre for 400 s: the window starts at the first
    sample, Pc is the centre and every sample lies 3 m from it (the 95 % radius is 3 m)."""
    track = tmp_path / "track.csv"
    step = 2 * math.pi / 60  # 5 whole turns in the 300 s window
    _trace(track, [(3 * math.cos(step * i), 3 * math.sin(step * i)) for i in range(400)])
    centre = f"{CENTRE[0]},{CENTRE[1]}"
    assert main(["score", "station-keeping", str(track), "--centre", centre, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["entered_s"] == 0.0 and out["samples"] == 300
    assert out["radius_m"] == pytest.approx(3.0, abs=1e-3)
    assert out["pc_offset_m"] < 1e-3


def test_score_fleet_race_with_negative_marks(tmp_path, capsys):
    """A straight track north at 1 m/s from 10 m south of mark A to mark B 30 m north of A:
    A (radius 5 m) is reached at t = 5 s, B at t = 35 s."""
    track = tmp_path / "track.csv"
    _trace(track, [(-10.0 + i, 0.0) for i in range(50)])
    b = LocalFrame(*CENTRE).to_wgs84(30.0, 0.0)
    argv = ["score", "fleet-race", str(track), "--mark", f"{CENTRE[0]},{CENTRE[1]}",
            "--mark", f"{b[0]:.10f},{b[1]:.10f}", "--json"]  # fmt: skip
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert [a["t_s"] for a in out["arrivals"]] == [5.0, 35.0]
    assert out["elapsed_s"] == 30.0


def test_python_m_sailnmpc_is_the_command_line(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "sailnmpc", "polar", "--out", str(tmp_path / "p")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "p").is_dir()
    bad = subprocess.run(
        [sys.executable, "-m", "sailnmpc", "run", "no-such-scenario"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1, bad.stderr
