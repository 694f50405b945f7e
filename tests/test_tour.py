"""The README's five-minute tour works as written.

The default suite runs every tour command in a temporary folder with shortened runs
(``--duration 20`` for run/compare, one seed and two rotations of 20 s for the sweep) and
checks what each writes; the ``slow`` test runs them exactly as the README prints them.
"""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import pytest

from sailnmpc.cli import main

README = Path(__file__).resolve().parents[1] / "README.md"


def tour_commands() -> list[list[str]]:
    """The ``sailnmpc ...`` lines of the README's tour block, comments stripped."""
    text = README.read_text()
    block = text.split("## A five-minute tour", 1)[1].split("```sh", 1)[1].split("```", 1)[0]
    cmds = []
    for line in block.splitlines():
        line = line.split("#", 1)[0].strip()
        if line.startswith("sailnmpc "):
            cmds.append(shlex.split(line)[1:])
    return cmds


def shorten(args: list[str]) -> list[str]:
    if args[0] in ("run", "compare"):
        return [*args, "--duration", "20", "--quiet"]
    if args[0] == "sweep":
        return [*args, "--seeds", "1", "--rotate", "0,90", "--set", "scenario.duration_s=20",
                "--workers", "1", "--quiet"]  # fmt: skip
    if args[0] == "animate":
        return [a if a != "200" else "20" for a in args]
    return args


def _run_tour(tmp_path: Path, monkeypatch, transform) -> dict[str, int]:
    monkeypatch.chdir(tmp_path)
    codes = {}
    for args in tour_commands():
        codes[" ".join(args)] = main(transform(args))
    return codes


def test_tour_block_is_found():
    cmds = tour_commands()
    assert [c[0] for c in cmds] == ["polar", "compare", "run", "run", "animate", "sweep", "list"]


def test_tour_commands_shortened(tmp_path, monkeypatch, capsys):
    codes = _run_tour(tmp_path, monkeypatch, shorten)
    assert all(code == 0 for code in codes.values()), codes
    out = tmp_path / "out"
    assert json.loads((out / "polar" / "polar.json").read_text())["points"]
    for name in ("nmpc", "mpc", "pid"):
        assert (out / "paper-constant-wind-compare" / name / "summary.json").is_file()
    assert (out / "paper-constant-wind-compare" / "report.html").is_file()
    for run in ("paper-variable-wind", "paper-comb"):
        summary = json.loads((out / run / "summary.json").read_text())
        assert summary["metrics"]["steps"] == 200
        assert (out / run / "report.html").is_file()
    assert list((out / "paper-comb").glob("*.gif"))
    campaign = json.loads((out / "sweep" / "campaign.json").read_text())
    assert len(campaign["runs"]) == 2
    assert all(r["status"] == "ok" for r in campaign["runs"])
    assert "paper-comb" in capsys.readouterr().out


@pytest.mark.slow
def test_tour_commands_as_written(tmp_path, monkeypatch):
    codes = _run_tour(tmp_path, monkeypatch, lambda a: a)
    assert all(code == 0 for code in codes.values()), codes
    assert re.search(r"paper-comb", (tmp_path / "out" / "paper-comb" / "report.html").read_text())
