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
import multiprocessing
import os
import shutil
import signal
import sys
import tempfile
import time
import uuid
from collections.abc import Callable, Generator
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

from sailnmpc.campaign.aggregate import classify, is_done, record
from sailnmpc.campaign.runs import boat_of, expand
from sailnmpc.campaign.spec import CampaignError, CampaignSpec, RunSpec
from sailnmpc.scenarios import schema
from sailnmpc.sim.outputs import check_writable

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


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle


def _no_outcomes() -> Outcomes:
    """The outcomes of an empty plan (every run done already)."""
    yield from ()


def local_outcomes(runs: list[RunSpec], workers: int | None) -> Outcomes:
    """Run on a local process pool; yields ``(run, outcome)`` as runs finish."""
    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_ignore_sigint)
    futures = {pool.submit(execute_run, run): run for run in runs}
    clean = False
    try:
        for fut in as_completed(futures):
            run = futures[fut]
            try:
                yield run, fut.result()
            except BrokenProcessPool as err:
                yield run, _error(run, f"worker process died ({err}); rerun with --resume")
            except Exception as err:  # noqa: BLE001
                yield run, _error(run, f"{type(err).__name__}: {err}".splitlines()[0])
        clean = True
    finally:
        if clean:
            pool.shutdown(wait=True)
        else:  # interrupted: stop the workers now, keep what was written
            procs = list((getattr(pool, "_processes", None) or {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for proc in procs:
                proc.terminate()


def open_dask(address: str, workers: int | None) -> tuple[Any, Any]:
    """``(client, cluster)`` for a Dask scheduler at ``address`` (``local``: a new
    LocalCluster of ``workers`` processes, else ``cluster`` is ``None``)."""
    try:
        import distributed
    except ImportError:
        raise CampaignError(
            "--dask: needs the optional package 'distributed' (pip install 'sailnmpc[dask]')"
        ) from None
    cluster = None
    try:
        if address == "local":
            cluster = distributed.LocalCluster(
                n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True
            )
            return distributed.Client(cluster), cluster
        return distributed.Client(address, timeout="20s"), None
    except (OSError, TimeoutError, ValueError) as err:
        if cluster is not None:
            cluster.close()
        raise CampaignError(f"--dask {address}: cannot connect: {err}".splitlines()[0]) from None


def dask_outcomes(runs: list[RunSpec], client: Any, cluster: Any = None) -> Outcomes:
    """Run on a Dask ``client``; yields ``(run, outcome)`` as runs finish, then closes the
    client (and ``cluster`` if given)."""
    import distributed

    token = uuid.uuid4().hex[:8]
    keys = [f"sailnmpc-{token}-{run.run_id}" for run in runs]
    by_key = dict(zip(keys, runs, strict=True))
    futures = []
    try:
        futures = client.map(execute_run, runs, key=keys, pure=False)
        for fut in distributed.as_completed(futures):
            run = by_key[fut.key]
            try:
                yield run, fut.result()
            except Exception as err:  # noqa: BLE001 - e.g. KilledWorker
                yield run, _error(run, f"{type(err).__name__}: {err}".splitlines()[0])
    finally:
        client.cancel(futures)
        client.close()
        if cluster is not None:
            cluster.close()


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
        :class:`~concurrent.futures.ProcessPoolExecutor` (``spawn``: a script calling this
        needs the usual ``if __name__ == "__main__":`` guard).
    resume : bool
        Continue the campaign already in ``out`` (same runs), skipping runs that are done.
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
    KeyboardInterrupt
        On Ctrl-C, after stopping the workers; finished runs stay in ``out/runs``.
    """
    from sailnmpc.campaign import aggregate

    out = Path(out)
    runs = expand(spec)
    if workers is not None and workers < 1:
        raise CampaignError(f"--workers: expected K >= 1 (got {workers})")
    check_writable(out)
    _check_folder(out, runs, resume)
    todo = [r for r in runs if not is_done(out, r)]
    workers = min(workers or os.cpu_count() or 1, max(len(todo), 1))
    conn = open_dask(dask, workers) if dask and todo else None  # connect before writing
    try:
        for run in todo:  # a run that raised before: start it afresh
            shutil.rmtree(out / "runs" / run.run_id, ignore_errors=True)
        _write_plan(out, runs)
    except BaseException:
        if conn is not None:
            conn[0].close()
            if conn[1] is not None:
                conn[1].close()
        raise
    source: Outcomes
    if conn is not None:
        source = dask_outcomes(todo, *conn)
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
