"""Signals for real: SIGINT and SIGTERM at several points of a ``run`` subprocess, SIGINT,
SIGTERM and SIGKILL of a sweep and SIGKILL of one of its workers.

Each case asserts the exit code, the one line on stderr, the folder afterwards (the old
files byte for byte, the complete new set, or nothing), that no temporary folder or lock
file is left, and that no process is left.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sailnmpc.campaign.pool import pool_outcomes
from sailnmpc.cli import main
from tests._pool_tasks import flaky
from tests.test_campaign import TINY, TINY_CSV_WIND
from tests.test_outputs import OLD, is_complete_run, leftovers, snapshot

psutil = pytest.importorskip("psutil")


def _interruptible() -> None:
    """In the child, before exec: SIGINT back to its default, so that Python installs its
    KeyboardInterrupt handler even when the test runner was started with SIGINT ignored (a
    background job of a non-interactive shell inherits SIG_IGN)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _drive(point: str, flag: Path, argv: list[str]) -> subprocess.Popen:
    """Start the CLI under :data:`DRIVER`, pausing at ``point`` (``flag`` written there)."""
    return subprocess.Popen(
        [sys.executable, "-c", DRIVER, point, str(flag), *argv],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=ENV,
        preexec_fn=_interruptible,
    )


# Runs the CLI after making it pause (flag file written, then sleep) at one point:
# "simulate" (sample 20 of the loop), "write" (all run files written into the temporary
# folder, report not yet), "commit" (inside the swap, where signals are deferred).
DRIVER = """
import pathlib, sys, time
point, flag, *argv = sys.argv[1:]

def pause(seconds):
    pathlib.Path(flag).write_text(point)
    time.sleep(seconds)

import sailnmpc.api as api
import sailnmpc.sim.outputs as outputs
if point == "simulate":
    real_sim = api.simulate
    def hook(k, log):
        if k == 20:
            pause(60)
    api.simulate = lambda setup, progress=None: real_sim(setup, progress=hook)
elif point == "write":
    real_write = api.write_run
    def write(*args, **kwargs):
        out = real_write(*args, **kwargs)
        pause(60)
        return out
    api.write_run = write
elif point == "commit":
    real_swap = outputs._swap_in
    def swap(new, target):
        pause(1.5)
        real_swap(new, target)
    outputs._swap_in = swap
from sailnmpc.cli import main
sys.exit(main(argv))
"""

ENV = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}

# Makes every simulation of a process (and of its spawned workers) start with a sleep, so
# the workers are busy when their sweep is signalled (environment of that test only).
SLOW_SITE = """
import os, pathlib, time
import sailnmpc.sim.loop as loop
real = loop.simulate
def slow(*args, **kwargs):
    (pathlib.Path(os.environ["SAILNMPC_TEST_MARKS"]) / str(os.getpid())).touch()
    time.sleep(float(os.environ["SAILNMPC_TEST_SLEEP_S"]))
    return real(*args, **kwargs)
loop.simulate = slow
"""


def wait_for(predicate, timeout: float = 90.0, what: str = "") -> None:
    end = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > end:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def gone(procs: list) -> bool:
    return not [p for p in procs if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]


RUN_CASES = [
    # (point, signal, prior folder, folder afterwards, message)
    ("simulate", signal.SIGINT, "old", "old", "interrupted; {out} unchanged"),
    ("simulate", signal.SIGTERM, "none", "none", "interrupted; no output written"),
    ("write", signal.SIGINT, "none", "none", "interrupted; no output written"),
    ("write", signal.SIGTERM, "old", "old", "interrupted; {out} unchanged"),
    ("commit", signal.SIGINT, "old", "new", "interrupted; wrote {out}/ (complete)"),
    ("commit", signal.SIGTERM, "none", "new", "interrupted; wrote {out}/ (complete)"),
]


@pytest.mark.parametrize(
    "point, signum, prior, after, message",
    RUN_CASES,
    ids=[f"{c[0]}-{c[1].name}-{c[2]}" for c in RUN_CASES],
)
def test_a_signal_leaves_the_old_folder_or_the_new_one(
    point, signum, prior, after, message, scenario_file, tmp_path
):
    parent = tmp_path / "results"
    parent.mkdir()
    out = parent / "x"
    if prior == "old":
        out.mkdir()
        for name, blob in OLD.items():
            (out / name).write_bytes(blob)
    flag = tmp_path / "flag"
    argv = ["run", str(scenario_file()), "--out", str(out), "--quiet", "--force"]
    proc = _drive(point, flag, argv)
    try:
        wait_for(lambda: flag.exists() or proc.poll() is not None, what=f"the {point} step")
        assert proc.poll() is None, proc.communicate()[1]
        if point == "write":  # the temporary folder holds data and figures, no report
            (tmp,) = [p for p in parent.iterdir() if p.name.startswith(".x.tmp-")]
            assert {"timeseries.csv", "summary.json", "track.png"} <= set(snapshot(tmp))
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 128 + signum, err
    assert err == f"sailnmpc: {message.format(out=out)}\n"
    assert leftovers(parent) == []
    if after == "old":
        assert snapshot(out) == OLD
    elif after == "new":
        assert is_complete_run(out)
    else:
        assert not out.exists()


def test_two_processes_writing_one_folder(scenario_file, tmp_path):
    """The first holds the folder (paused in its simulation); the second gets one line and
    exit 2 at once; the first, interrupted, leaves nothing."""
    out = tmp_path / "x"
    flag = tmp_path / "flag"
    argv = ["run", str(scenario_file()), "--out", str(out), "--quiet"]
    first = _drive("simulate", flag, argv)
    try:
        wait_for(lambda: flag.exists() or first.poll() is not None, what="the first run")
        second = subprocess.run(
            [sys.executable, "-m", "sailnmpc.cli", *argv],
            capture_output=True,
            text=True,
            env=ENV,
            timeout=120,
        )
        first.send_signal(signal.SIGINT)
        _, err = first.communicate(timeout=60)
    finally:
        if first.poll() is None:
            first.kill()
    assert second.returncode == 2 and second.stdout == ""
    assert (
        second.stderr
        == f"sailnmpc: error: {out}: another sailnmpc process is writing this folder\n"
    )
    assert first.returncode == 130 and err == "sailnmpc: interrupted; no output written\n"
    assert not out.exists() and leftovers(tmp_path) == []


def test_a_dead_worker_costs_only_its_own_run(tmp_path):
    """Task 1's worker dies once: it is retried and succeeds; task 2's worker dies every
    time: after two attempts it is recorded with the reason; the others are unaffected."""
    tasks = [(n, str(tmp_path)) for n in range(5)]
    got = dict(pool_outcomes(tasks, flaky, 2, lambda task, reason: reason))
    assert got == {
        (0, str(tmp_path)): 0,
        (1, str(tmp_path)): 10,
        (2, str(tmp_path)): "worker process died twice (killed by SIGKILL)",
        (3, str(tmp_path)): 30,
        (4, str(tmp_path)): 40,
    }


def _sweep(path: Path, out: Path, seeds: int, sleep_s: float = 0.0) -> subprocess.Popen:
    argv = ["sweep", str(path), "--seeds", str(seeds), "--workers", "2", "--quiet"]
    argv += ["--out", str(out)]
    env = ENV
    if sleep_s:
        site = out.parent / "site"
        site.mkdir()
        (site / "sitecustomize.py").write_text(SLOW_SITE)
        env = {**ENV, "PYTHONPATH": f"{site}{os.pathsep}{ENV['PYTHONPATH']}"}
        env["SAILNMPC_TEST_SLEEP_S"] = str(sleep_s)
        env["SAILNMPC_TEST_MARKS"] = str(site)
    return subprocess.Popen(
        [sys.executable, "-m", "sailnmpc.cli", *argv],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        preexec_fn=_interruptible,
        start_new_session=True,  # its own process group, as in a terminal
    )


def _workers(proc: subprocess.Popen) -> list:
    try:
        kids = psutil.Process(proc.pid).children(recursive=True)
        return [k for k in kids if "spawn_main" in " ".join(k.cmdline())]
    except psutil.Error:
        return []


def _done(out: Path) -> list[str]:
    return sorted(p.parent.name for p in (out / "runs").glob("*/summary.json"))


SEEDS = ["seed=1", "seed=2", "seed=3", "seed=4"]


def test_sigkill_of_a_sweep_worker(scenario_file, tmp_path):
    out = tmp_path / "sweep"
    proc = _sweep(scenario_file(TINY), out, seeds=4)
    try:
        wait_for(lambda: len(_workers(proc)) == 2, what="two workers")
        victim = _workers(proc)[0]
        victim.kill()
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err  # the killed worker's run was retried
    assert _done(out) == SEEDS and not list(out.glob("runs/*/failed.json"))
    assert not victim.is_running() or victim.status() == psutil.STATUS_ZOMBIE


SWEEP_SIGNALS = [
    (signal.SIGINT, "busy"),
    (signal.SIGTERM, "busy"),
    (signal.SIGKILL, "busy"),
    (signal.SIGINT, "starting"),
]


@pytest.mark.parametrize(
    "signum, when", SWEEP_SIGNALS, ids=[f"{s.name}-{w}" for s, w in SWEEP_SIGNALS]
)
def test_a_signalled_sweep_takes_its_workers_and_resumes(
    signum, when, scenario_file, tmp_path, capsys
):
    """The sweep is signalled while both workers are busy (each run sleeps 60 s first), or
    while they are still starting; they must be gone within seconds (stopped by the sweep,
    or by the kernel on SIGKILL), with one line on stderr (a starting worker prints no
    traceback); after SIGKILL ``--resume`` completes the campaign (resume after Ctrl-C:
    test_campaign)."""
    path = scenario_file(TINY)
    out = tmp_path / "sweep"
    proc = _sweep(path, out, seeds=2, sleep_s=60.0)
    try:
        if when == "busy":
            marks = tmp_path / "site"
            wait_for(lambda: len(list(marks.glob("[0-9]*"))) == 2, what="two busy workers")
        else:  # the workers are still importing
            wait_for(lambda: len(_workers(proc)) == 2, what="two workers")
            time.sleep(0.5)
        family = psutil.Process(proc.pid).children(recursive=True)
        if signum == signal.SIGINT:  # Ctrl-C in a terminal: the whole process group
            os.killpg(proc.pid, signum)
        else:
            proc.send_signal(signum)
        _, err = proc.communicate(timeout=60)
        wait_for(lambda: gone(family), timeout=5, what="the workers to exit")
    finally:
        if proc.poll() is None:
            proc.kill()
    if signum != signal.SIGKILL:  # the sweep stopped its workers and says what it kept
        kept = len(_done(out))
        assert proc.returncode == 128 + signum
        assert err == (
            f"sailnmpc: interrupted; {kept} runs finished in this call are kept in "
            f"{out}/runs/; continue with --resume\n"
        )
        assert leftovers(tmp_path) == [] and leftovers(out) == []
        assert not (out / "runs").exists() or leftovers(out / "runs") == []
        return
    assert proc.returncode == -signum and err == ""  # the kernel took the workers
    before = {d: (out / "runs" / d / "summary.json").read_bytes() for d in _done(out)}
    argv = ["sweep", str(path), "--seeds", "2", "--workers", "1", "--quiet", "--out", str(out)]
    assert main([*argv, "--resume"]) == 0
    assert f"skipped {len(before)} (done before)" in capsys.readouterr().out
    assert _done(out) == SEEDS[:2]
    assert {d: (out / "runs" / d / "summary.json").read_bytes() for d in before} == before
    assert leftovers(tmp_path) == [] and leftovers(out / "runs") == []  # the lock is cleared


def test_sweep_exit_code_says_when_runs_failed(scenario_file, tmp_path, capsys):
    (tmp_path / "wind.csv").write_text("t_s,speed_mps,from_deg\n0,12,0\n100,12,0\n")
    path = scenario_file(TINY_CSV_WIND, name="csvwind.toml")
    argv = ["sweep", str(path), "--vary", "wind.file=wind.csv,missing.csv", "--quiet"]
    assert main([*argv, "--workers", "2", "--out", str(tmp_path / "o")]) == 1
    assert "2 runs, 1 ok, 1 failed" in capsys.readouterr().out
