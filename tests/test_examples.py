"""The scripts in ``examples/`` run and print what their docstrings promise (so they cannot
rot): each is run in a fresh working folder with a timeout."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _run(name: str, cwd: Path, *args: str) -> str:
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout


def _number(pattern: str, text: str) -> float:
    match = re.search(pattern, text)
    assert match, f"{pattern!r} not in output:\n{text}"
    return float(match.group(1))


def test_every_example_is_tested() -> None:
    tested = {"polar.py", "open_loop.py", "custom_scenario.py", "policy_vs_nmpc.py"}
    assert {p.name for p in EXAMPLES.glob("*.py")} == tested


def test_polar(tmp_path: Path) -> None:
    out = _run("polar.py", tmp_path)
    assert "polar at true wind 12 m/s" in out and "TWA" in out
    assert 30.0 < _number(r"no-go half-angle: (\d+\.\d) deg", out) < 60.0
    beam = _number(r"beam reach \(TWA 90 deg\): speed (\d+\.\d+) m/s", out)
    broad = _number(r"broad reach \(TWA 135 deg\): speed (\d+\.\d+) m/s", out)
    close = _number(r"close-hauled \(TWA \d+ deg\): speed (\d+\.\d+) m/s", out)
    assert 0.5 < close < beam < broad < 3.0  # Table 1: u <= 3 m/s
    assert _number(r"beam reach .* sail (-\d+\.\d) deg", out) < 0.0  # boom to leeward
    assert list(tmp_path.iterdir()) == []  # prints only


def test_open_loop(tmp_path: Path) -> None:
    out = _run("open_loop.py", tmp_path)
    assert "scenario: open-loop-beam-reach" in out
    assert "samples: 2000, termination: completed" in out
    assert "final time: 199.9 s" in out
    assert 0.0 <= _number(r"final speed u: (-?\d+\.\d+) m/s", out) < 3.0
    assert 0.0 <= _number(r"final heading: (\d+\.\d) deg", out) < 360.0


@pytest.mark.parametrize("out_arg", [None, "elsewhere/run"])
def test_custom_scenario(tmp_path: Path, out_arg: str | None) -> None:
    args = () if out_arg is None else (out_arg,)
    out = _run("custom_scenario.py", tmp_path, *args)
    folder = tmp_path / (out_arg or "out/custom-pid")
    assert "simulated 19.9 s with pid: completed" in out
    assert abs(_number(r"final heading: (\d+\.\d) deg", out) - 130.0) < 10.0
    assert _number(r"final speed u: (\d+\.\d+) m/s", out) > 0.0
    for name in ("timeseries.csv", "summary.json", "states.png", "report.html", "animation.gif"):
        assert (folder / name).is_file(), name
    assert f"report: {Path(out_arg or 'out/custom-pid') / 'report.html'}" in out


def test_policy_vs_nmpc(tmp_path: Path) -> None:
    pytest.importorskip("gymnasium")
    out = _run("policy_vs_nmpc.py", tmp_path, "20")
    rows = re.findall(r"^\s+(\d)\s+(nmpc|pid|random)\s+(-?\d+\.\d)\s.*\s(\w+)$", out, re.M)
    assert len(rows) == 6, out
    returns = {(seed, name): float(ret) for seed, name, ret, _ in rows}
    for seed in ("1", "2"):  # the NMPC minimises the cost the reward is made of
        assert returns[seed, "nmpc"] > max(returns[seed, "pid"], returns[seed, "random"])
    assert all(outcome == "completed" for _, name, _, outcome in rows if name == "nmpc")
    assert list(tmp_path.iterdir()) == []  # prints only
