"""Output folders are transactions: a folder holding results is refused unless --force and
then replaced whole; concurrent writers get one line; failures leave the old folder.

Each case asserts the exit code, the one line on stderr and the folder afterwards: the old
files byte for byte, the complete new set, or nothing.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from sailnmpc.cli import main
from sailnmpc.sim.outputs import folder_lock, output_transaction
from tests.test_campaign import TINY

RUN_FILES = {"timeseries.csv", "summary.json", "states.png", "track.png", "report.html"}
STALE = {"errors.png", "animation.gif"}  # not written by a run of the open-loop scenario
OLD = {
    "summary.json": b'{"scenario": {"scenario": {"name": "another"}}, "metrics": {}}\n',
    "errors.png": b"old errors figure",
    "animation.gif": b"old animation",
    "report.html": b"<html>old report</html>",
}


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (relative name -> bytes)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def is_complete_run(folder: Path) -> bool:
    """A complete new run folder of the test scenario: every run file, nothing stale."""
    files = set(snapshot(folder))
    if not RUN_FILES <= files or files & STALE:
        return False
    summary = json.loads((folder / "summary.json").read_text())
    return summary["scenario"]["scenario"]["name"] == "t-open-loop"


def leftovers(parent: Path) -> list[str]:
    """Hidden temporary folders or lock files a writer left beside its target."""
    return sorted(p.name for p in parent.iterdir() if p.name.startswith("."))


@dataclass
class Case:
    label: str
    argv: Callable[[Path, Path], list[str]]  # (scenario file, out) -> argv
    prior: str  # "none", "old" (OLD files), "empty" (empty folder), "file"
    code: int
    line: str  # a fragment of the one line on stderr ("" when stderr must be empty)
    after: str  # "old", "new" (a complete run), "polar", "none", "file"
    setup: Callable[[Path, pytest.MonkeyPatch], object] = field(default=lambda out, mp: None)


def _run(path: Path, out: Path) -> list[str]:
    return ["run", str(path), "--out", str(out), "--quiet"]


def _fail_figure(out: Path, mp: pytest.MonkeyPatch) -> None:
    import sailnmpc.analysis.plots as plots

    def broken(*args, **kwargs):
        raise RuntimeError("figure writer broke")

    mp.setattr(plots, "track_figure", broken)


def _stale_tmp(out: Path, mp: pytest.MonkeyPatch) -> None:
    (out.parent / f".{out.name}.tmp-killed").mkdir()  # left by a SIGKILLed writer
    (out.parent / f".{out.name}.tmp-killed" / "timeseries.csv").write_text("partial")


CASES = [
    Case("fresh folder", _run, "none", 0, "", "new"),
    Case("empty folder is no result", _run, "empty", 0, "", "new"),
    Case(
        "results refused",
        _run,
        "old",
        2,
        "holds earlier results; use --force to replace them",
        "old",
    ),
    Case("--force replaces whole", lambda p, o: [*_run(p, o), "--force"], "old", 0, "", "new"),
    Case("a file is no folder", _run, "file", 2, "exists and is not a folder", "file"),
    Case(
        "a failing write keeps the old folder",
        lambda p, o: [*_run(p, o), "--force"],
        "old",
        1,
        "RuntimeError: figure writer broke",
        "old",
        _fail_figure,
    ),
    Case(
        "a failing write into nothing writes nothing",
        _run,
        "none",
        1,
        "RuntimeError: figure writer broke",
        "none",
        _fail_figure,
    ),
    Case("a killed writer's temporary folder is cleared", _run, "none", 0, "", "new", _stale_tmp),
    Case(
        "compare is refused before simulating",
        lambda p, o: ["compare", "paper-constant-wind", "--out", str(o), "--quiet"],
        "old",
        2,
        "holds earlier results",
        "old",
    ),
    Case(
        "polar is refused",
        lambda p, o: ["polar", "--out", str(o)],
        "old",
        2,
        "holds earlier results",
        "old",
    ),
    Case(
        "polar --force replaces whole",
        lambda p, o: ["polar", "--out", str(o), "--force"],
        "old",
        0,
        "",
        "polar",
    ),
    Case(
        "the current folder is never replaced",
        lambda p, o: [*_run(p, o), "--force"],
        "old",
        2,
        "refusing to replace the current folder, a parent or home",
        "old",
        lambda out, mp: mp.chdir(out),
    ),
    Case(
        "sweep into other results is refused",
        lambda p, o: ["sweep", str(p), "--out", str(o), "--quiet", "--workers", "1"],
        "old",
        2,
        "holds other results; use --force to replace them",
        "old",
    ),
]


def _prepare(out: Path, prior: str) -> None:
    if prior == "old":
        out.mkdir()
        for name, blob in OLD.items():
            (out / name).write_bytes(blob)
    elif prior == "empty":
        out.mkdir()
    elif prior == "file":
        out.write_bytes(b"not a folder")


@pytest.mark.parametrize("case", CASES, ids=[c.label for c in CASES])
def test_output_folder_cases(case: Case, scenario_file, tmp_path, monkeypatch, capsys):
    path = scenario_file()
    parent = tmp_path / "results"
    parent.mkdir()
    out = parent / "x"
    _prepare(out, case.prior)
    case.setup(out, monkeypatch)
    code = main(case.argv(path, out))
    err = capsys.readouterr().err
    assert code == case.code, err
    if case.line:
        assert err.count("\n") == 1 and case.line in err, err
    else:
        assert err == ""
    assert leftovers(parent) == []
    if case.after == "old":
        assert snapshot(out) == OLD
    elif case.after == "new":
        assert is_complete_run(out)
        summary = json.loads((out / "summary.json").read_text())
        assert summary["scenario"]["scenario"]["name"] == "t-open-loop"
        report = (out / "report.html").read_bytes()
        assert b"t-open-loop" in report and b".tmp-" not in report  # written before the swap
    elif case.after == "polar":
        assert set(snapshot(out)) == {"polar.json", "polar.png"}
    elif case.after == "none":
        assert not out.exists()
    else:
        assert out.read_bytes() == b"not a folder"


@pytest.mark.parametrize(
    "argv",
    [
        lambda p, o: _run(p, o),
        lambda p, o: [*_run(p, o), "--force"],
        lambda p, o: ["report", str(o)],
        lambda p, o: ["sweep", str(p), "--out", str(o), "--quiet", "--resume"],
    ],
    ids=["run", "run --force", "report", "sweep --resume"],
)
def test_a_second_writer_gets_one_line(argv, scenario_file, tmp_path, capsys):
    """While one process holds a folder (here: this test holds its lock), every other
    writer is refused with one line and the folder is untouched."""
    out = tmp_path / "x"
    _prepare(out, "old")
    with folder_lock(out):
        code = main(argv(scenario_file(), out))
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert "another sailnmpc process is writing this folder" in err
    assert snapshot(out) == OLD
    assert leftovers(tmp_path) == []


def test_the_transaction_swaps_in_one_step(tmp_path):
    """Inside the block the target still holds the old files; afterwards exactly the new
    ones; the lock is taken up front (a second transaction is refused at once)."""
    out = tmp_path / "x"
    _prepare(out, "old")
    with output_transaction(out, force=True) as tmp:
        assert tmp.parent == tmp_path and tmp.name.startswith(".x.tmp-")
        (tmp / "a.txt").write_text("new")
        assert snapshot(out) == OLD
        with pytest.raises(OSError, match="another sailnmpc process"):
            with output_transaction(out, force=True):
                pass
    assert snapshot(out) == {"a.txt": b"new"}
    assert leftovers(tmp_path) == []


def test_sweep_force_replaces_other_results_whole(scenario_file, tmp_path, capsys):
    out = tmp_path / "x"
    _prepare(out, "old")
    path = scenario_file(TINY)
    argv = ["sweep", str(path), "--out", str(out), "--quiet", "--workers", "1", "--force"]
    assert main(argv) == 0
    assert not set(OLD) & set(snapshot(out))
    assert (out / "runs" / "seed=1" / "summary.json").is_file()
    assert leftovers(tmp_path) == []
    capsys.readouterr()
    # an existing campaign is continued with --resume, refused without
    assert main(argv[:-1]) == 2
    assert "--resume" in capsys.readouterr().err
    assert main([*argv[:-1], "--resume"]) == 0


@pytest.mark.parametrize(
    "damage, done",
    [
        (b"", False),
        (b'{"metrics": {"steps": 5', False),
        (b"[]", False),
        (b"\xff\xfe\x00binary", False),
        (b'{"scenario": {}}', False),
        (b'{"metrics": {"steps": 50}}', True),
    ],
    ids=["empty", "truncated", "not an object", "binary", "no metrics", "valid"],
)
def test_a_run_is_done_only_with_a_readable_summary(damage, done, tmp_path):
    from sailnmpc.campaign.aggregate import is_done, run_entry
    from sailnmpc.campaign.spec import RunSpec

    run = RunSpec(run_id="seed=1", values={}, seed=1, scenario={}, base_dir=".")
    (tmp_path / "runs" / "seed=1").mkdir(parents=True)
    (tmp_path / "runs" / "seed=1" / "summary.json").write_bytes(damage)
    assert is_done(tmp_path, run) is done
    assert run_entry(tmp_path, run)["status"] == ("ok" if done else "missing")


def test_resume_redoes_a_run_with_an_empty_summary(scenario_file, tmp_path):
    from sailnmpc.campaign import build_campaign, run_campaign

    spec = build_campaign(str(scenario_file(TINY)), seeds=2)
    out = tmp_path / "sweep"
    run_campaign(spec, out, workers=1)
    good = (out / "runs" / "seed=2" / "summary.json").read_bytes()
    (out / "runs" / "seed=1" / "summary.json").write_bytes(b"")
    agg = run_campaign(spec, out, workers=1, resume=True)
    assert agg["ran"] == ["seed=1"] and agg["skipped"] == ["seed=2"]
    assert json.loads((out / "runs" / "seed=1" / "summary.json").read_text())["metrics"]
    assert (out / "runs" / "seed=2" / "summary.json").read_bytes() == good
