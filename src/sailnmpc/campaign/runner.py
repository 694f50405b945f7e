"""Expand a campaign into runs and execute them on a local process pool or a Dask cluster.

Each run is a normal scenario run (:func:`execute_run`, executed in a worker); the parent
writes each result atomically into ``DIR/runs/<run-id>/`` as soon as it arrives, so
nothing finished is lost on Ctrl-C or a worker crash. A run is *done* iff its folder holds
``summary.json``; ``resume=True`` skips those. A run whose simulation raised, diverged or
capsized (``plant.capsize_deg`` of its scenario) gets ``failed.json`` (status and message)
and never stops the campaign; runs that raised have no ``summary.json`` and are tried again
on resume.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Generator
from pathlib import Path
from typing import Any

from sailnmpc.campaign.aggregate import classify, is_done, record
from sailnmpc.campaign.pool import dask_outcomes, open_dask, pool_outcomes
from sailnmpc.campaign.runs import boat_of, expand
from sailnmpc.campaign.spec import CampaignError, CampaignSpec, RunSpec
from sailnmpc.scenarios import schema
from sailnmpc.sim.outputs import check_writable, folder_lock, holds_results, output_transaction

#: ``(run, outcome)`` pairs as runs finish (a generator: closing it stops the workers)
Outcomes = Generator[tuple[RunSpec, dict], None, None]

# --------------------------------------------------------------------- one run


def _error(run: RunSpec, message: str) -> dict[str, Any]:
    return {"run_id": run.run_id, "status": "error", "message": message, "files": {}}


def execute_run(run: RunSpec) -> dict[str, Any]:
    """Simulate one run (in a worker process) and render its files in memory.

    Parameters
    ----------
    run : RunSpec
        The run (plant scenario, optional nominal controller boat).

    Returns
    -------
    dict
        ``run_id``, ``status`` (``ok``, ``capsized``, ``diverged`` or ``error``),
        ``message`` and ``files`` (``{"timeseries.csv": bytes, "summary.json": bytes,
        ...}``; empty for ``error``). A failing run never raises: the exception becomes
        status ``error`` with its first line as message.
    """
    from sailnmpc.api import summarize, write_run
    from sailnmpc.scenarios.build import build_setup
    from sailnmpc.sim.loop import simulate
    from sailnmpc.sim.messages import casadi_warnings_collected

    try:
        scen = schema.parse_scenario(run.scenario, run.run_id)
        ctrl_boat = None
        if run.controller_boat is not None:
            ctrl_boat = boat_of(schema.BoatSection.model_validate(run.controller_boat))
        setup = build_setup(scen, Path(run.base_dir), controller_boat=ctrl_boat)
        with casadi_warnings_collected() as casadi_warnings:
            result = simulate(setup)
        result.extra.update(setup=setup, casadi_warnings=casadi_warnings)
        summary = summarize(scen, result)
        status, message = classify(summary["metrics"])
        summary["campaign"] = {
            "run_id": run.run_id,
            "values": run.values,
            "seed": run.seed,
            "status": status,
            "message": message,
            "controller_boat": run.controller_boat,
        }
        with tempfile.TemporaryDirectory(prefix="sailnmpc-run-") as tmp:
            write_run(Path(tmp), scen, result, summary, figures=run.figures)
            files = {p.name: p.read_bytes() for p in sorted(Path(tmp).iterdir())}
    except Exception as err:  # noqa: BLE001 - any failure of one run is recorded
        return _error(run, f"{type(err).__name__}: {err}".splitlines()[0])
    return {"run_id": run.run_id, "status": status, "message": message, "files": files}


# --------------------------------------------------------------------- executors


def _no_outcomes() -> Outcomes:
    """The outcomes of an empty plan (every run done already)."""
    yield from ()


def local_outcomes(runs: list[RunSpec], workers: int | None) -> Outcomes:
    """Run on local worker processes (:mod:`sailnmpc.campaign.pool`); yields ``(run,
    outcome)`` as runs finish. A run whose worker dies twice becomes an ``error``."""
    return pool_outcomes(runs, execute_run, workers or os.cpu_count() or 1, _error)


# --------------------------------------------------------------------- campaign


def _plan(runs: list[RunSpec]) -> dict[str, Any]:
    return {"runs": [{"run_id": r.run_id, "fingerprint": r.fingerprint()} for r in runs]}


def _check_folder(out: Path, runs: list[RunSpec], resume: bool) -> None:
    plan_file = out / "plan.json"
    has_runs = (out / "runs").is_dir() and any(
        not p.name.startswith(".") for p in (out / "runs").iterdir()
    )
    if not resume:
        if has_runs or plan_file.exists():
            raise CampaignError(
                f"{out}: holds a campaign already; continue it with --resume or use another --out"
            )
        return
    if plan_file.exists():
        try:
            old = json.loads(plan_file.read_text())
        except (OSError, ValueError):
            old = None
        if old != _plan(runs):
            raise CampaignError(
                f"{out}: --resume: the campaign there differs from this one "
                "(other scenario, variations or seeds); use another --out"
            )


def _write_plan(out: Path, runs: list[RunSpec]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / f".plan.json.tmp-{os.getpid()}"
    tmp.write_text(json.dumps(_plan(runs), indent=1) + "\n")
    os.replace(tmp, out / "plan.json")


def _progress_bar(total: int, quiet: bool) -> Any:
    from tqdm import tqdm

    disable = quiet or not sys.stderr.isatty()
    return tqdm(total=total, unit="run", desc="sweep", disable=disable, file=sys.stderr)


def run_campaign(
    spec: CampaignSpec,
    out: Path,
    *,
    workers: int | None = None,
    dask: str | None = None,
    resume: bool = False,
    force: bool = False,
    quiet: bool = True,
    on_record: Callable[[RunSpec, dict], None] | None = None,
) -> dict[str, Any]:
    """Run the campaign into folder ``out`` and aggregate it.

    Parameters
    ----------
    spec : CampaignSpec
        The campaign (see :func:`sailnmpc.campaign.spec.build_campaign`).
    out : Path
        Output folder; each run goes to ``out/runs/<run-id>/`` as it finishes.
    workers : int, optional
        Local worker processes (default: all cores). With ``dask="local"``, the
        LocalCluster's worker count.
    dask : str, optional
        Dask scheduler address (``tcp://host:8786``) or ``"local"``; default: a local
        worker pool (:mod:`sailnmpc.campaign.pool`; ``spawn``: a script calling this
        needs the usual ``if __name__ == "__main__":`` guard).
    resume : bool
        Continue the campaign already in ``out`` (same runs), skipping runs that are done.
    force : bool
        Replace whatever ``out`` holds: the campaign runs in a temporary sibling folder
        swapped in at the end (an interrupt leaves the old folder unchanged). Without it a
        non-empty ``out`` that is not this campaign under ``resume`` is refused.
    quiet : bool
        No progress bar (it is also off when stderr is not a terminal).
    on_record : callable, optional
        ``on_record(run, outcome)`` after each run is written (tests use it).

    Returns
    -------
    dict
        The ``campaign.json`` content plus ``"report"`` (text), ``"ran"`` (run ids executed
        by this call) and ``"skipped"`` (run ids already done).

    Raises
    ------
    ScenarioError
        A bad variation, or ``out`` holding another campaign (one-line message); nothing is
        written then.
    OutputError
        ``out`` is being written by another process (the campaign holds its lock).
    KeyboardInterrupt
        On Ctrl-C, after stopping the workers; finished runs stay in ``out/runs`` (with
        ``force``: ``out`` is left as it was).
    """
    out = Path(out)
    runs = expand(spec)
    if workers is not None and workers < 1:
        raise CampaignError(f"--workers: expected K >= 1 (got {workers})")
    if force and resume:
        raise CampaignError("--force, --resume: give one of them (replace, or continue)")
    check_writable(out)
    args = (spec, runs, workers, dask, quiet, on_record)
    if force and holds_results(out):
        with output_transaction(out, force=True) as tmp:
            return _run_in(tmp, *args)
    with folder_lock(out):
        if holds_results(out) and not (out / "plan.json").exists():
            raise CampaignError(f"{out}: holds other results; use --force to replace them")
        _check_folder(out, runs, resume)
        return _run_in(out, *args)


def _run_in(
    out: Path,
    spec: CampaignSpec,
    runs: list[RunSpec],
    workers: int | None,
    dask: str | None,
    quiet: bool,
    on_record: Callable[[RunSpec, dict], None] | None,
) -> dict[str, Any]:
    """Run the missing runs of ``runs`` into ``out`` and aggregate (the caller holds the
    folder's lock)."""
    from sailnmpc.campaign import aggregate

    todo = [r for r in runs if not is_done(out, r)]
    workers = min(workers or os.cpu_count() or 1, max(len(todo), 1))
    conn = open_dask(dask, workers) if dask and todo else None  # connect before writing
    try:
        for run in todo:  # a run that raised before: start it afresh
            shutil.rmtree(out / "runs" / run.run_id, ignore_errors=True)
        for stale in (out / "runs").glob(".*.tmp-*"):  # left by a killed sweep
            shutil.rmtree(stale, ignore_errors=True)
        _write_plan(out, runs)
    except BaseException:
        if conn is not None:
            conn[0].close()
            if conn[1] is not None:
                conn[1].close()
        raise
    source: Outcomes
    if conn is not None:
        source = dask_outcomes(todo, execute_run, _error, *conn)
    else:
        source = local_outcomes(todo, workers) if todo else _no_outcomes()
    start = time.perf_counter()
    ran: list[str] = []
    failures = 0
    bar = _progress_bar(len(todo), quiet)
    try:
        with contextlib.closing(source):
            for run, outcome in source:
                record(out, run, outcome)
                ran.append(run.run_id)
                failures += outcome["status"] != "ok"
                bar.set_postfix(failed=failures, refresh=False)
                bar.update(1)
                if on_record is not None:
                    on_record(run, outcome)
    finally:
        bar.close()
    wall = time.perf_counter() - start
    agg = aggregate.write_campaign(out, spec, runs, wall)
    agg["report"] = aggregate.report_text(agg)
    agg["ran"] = ran
    agg["skipped"] = [r.run_id for r in runs if r.run_id not in set(ran)]
    return agg
