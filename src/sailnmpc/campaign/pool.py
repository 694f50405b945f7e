"""Executors of a campaign's runs: a local worker pool, or a Dask client.

In the local pool a dead worker costs only its own run: each worker is a ``spawn``-ed
process that takes one run at a time over its own pipe, so the parent always knows which
run a worker holds. When a worker dies (killed, out of memory, a crash in compiled code)
its run is given to a fresh worker once more, then recorded as an ``error`` naming the exit
signal; the other workers keep running. Workers ignore Ctrl-C (the parent's to handle), are
stopped by the parent when it leaves (normally, on an exception, on SIGINT/SIGTERM
converted by the CLI), and on Linux die with the parent even if it is SIGKILLed
(``prctl(PR_SET_PDEATHSIG, SIGKILL)``).
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
import uuid
from collections import deque
from collections.abc import Callable, Generator
from multiprocessing import resource_tracker
from multiprocessing.connection import Connection, wait
from typing import Any

from sailnmpc.campaign.spec import CampaignError

_PR_SET_PDEATHSIG = 1
ATTEMPTS = 2  # a run whose worker dies is tried once more


def _die_with_parent(parent_pid: int) -> None:
    """Ask the kernel to SIGKILL this process when its parent dies (Linux only)."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(AttributeError, OSError):
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL))
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(1)


def _worker_main(conn: Connection, parent_pid: int, fn: Callable[[Any], Any]) -> None:
    """Worker loop: receive a task, send ``fn(task)`` back; ``None`` or EOF ends it."""
    _die_with_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        conn.send(fn(task))


class _Worker:
    def __init__(self, ctx: Any, fn: Callable[[Any], Any]) -> None:
        self.conn, child = ctx.Pipe(duplex=True)
        self.proc = ctx.Process(target=_worker_main, args=(child, os.getpid(), fn), daemon=True)
        # born with SIGINT blocked: a Ctrl-C to the terminal's process group during the
        # worker's start-up (before it ignores SIGINT) must not print its traceback
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            self.proc.start()
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        child.close()
        self.task: Any = None

    def stop(self, graceful: bool) -> None:
        if graceful and self.proc.is_alive():
            with contextlib.suppress(OSError):
                self.conn.send(None)
            self.proc.join(5.0)
        if self.proc.is_alive():
            self.proc.terminate()
            self.proc.join(2.0)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        self.conn.close()


def death_reason(exitcode: int | None) -> str:
    """``"killed by SIGKILL"`` or ``"exit code 3"``."""
    if exitcode is not None and exitcode < 0:
        with contextlib.suppress(ValueError):
            return f"killed by {signal.Signals(-exitcode).name}"
    return f"exit code {exitcode}"


def pool_outcomes(
    tasks: list[Any],
    fn: Callable[[Any], Any],
    workers: int,
    on_death: Callable[[Any, str], Any],
) -> Generator[tuple[Any, Any], None, None]:
    """Run ``fn`` on every task in ``workers`` processes; yield ``(task, result)`` as they
    finish (in completion order).

    Parameters
    ----------
    tasks : list
        Picklable tasks.
    fn : callable
        A module-level function (pickled by reference), called once per task in a worker.
    workers : int
        Number of worker processes (>= 1).
    on_death : callable
        ``on_death(task, reason)`` gives the result of a task whose worker died
        :data:`ATTEMPTS` times (``reason`` e.g. ``"worker process died twice (killed by
        SIGKILL)"``).
    """
    ctx = multiprocessing.get_context("spawn")
    # the spawn start method needs multiprocessing's resource tracker; starting it unblocks
    # SIGINT, so it must run before (not inside) the first worker's SIGINT-blocked start
    resource_tracker.ensure_running()
    queue = deque(range(len(tasks)))
    tries = [0] * len(tasks)
    pool: list[_Worker] = []
    clean = False
    try:
        while queue or any(w.task is not None for w in pool):
            for w in [w for w in pool if w.task is None and not w.proc.is_alive()]:
                w.stop(graceful=False)  # died while idle: no run to charge
                pool.remove(w)
            idle = [w for w in pool if w.task is None]
            for _ in range(min(workers - len(pool), len(queue) - len(idle))):
                pool.append(_Worker(ctx, fn))
                idle.append(pool[-1])
            for w in idle:  # idle workers take the next tasks
                if queue:
                    w.task = queue.popleft()
                    tries[w.task] += 1
                    with contextlib.suppress(OSError):  # a dead worker shows in wait()
                        w.conn.send(tasks[w.task])
            busy = [w for w in pool if w.task is not None]
            wait([w.conn for w in busy] + [w.proc.sentinel for w in busy])
            for w in busy:
                result, dead = None, False
                if w.conn.poll():
                    try:
                        result = w.conn.recv()
                    except (EOFError, OSError):
                        dead = True
                elif w.proc.is_alive():
                    continue
                else:
                    dead = True
                index, w.task = w.task, None
                if not dead:
                    yield tasks[index], result
                    continue
                w.proc.join()
                reason = death_reason(w.proc.exitcode)
                w.stop(graceful=False)
                pool.remove(w)
                if tries[index] < ATTEMPTS:
                    queue.appendleft(index)
                else:
                    yield (
                        tasks[index],
                        on_death(tasks[index], f"worker process died twice ({reason})"),
                    )
        clean = True
    finally:
        for w in pool:
            w.stop(graceful=clean)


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


def dask_outcomes(
    runs: list[Any],
    fn: Callable[[Any], Any],
    on_error: Callable[[Any, str], Any],
    client: Any,
    cluster: Any = None,
) -> Generator[tuple[Any, Any], None, None]:
    """Run ``fn`` on a Dask ``client``; yields ``(run, result)`` as runs finish (a run
    whose task raised, e.g. ``KilledWorker``, gives ``on_error(run, message)``), then closes
    the client (and ``cluster`` if given)."""
    import distributed

    token = uuid.uuid4().hex[:8]
    keys = [f"sailnmpc-{token}-{run.run_id}" for run in runs]
    by_key = dict(zip(keys, runs, strict=True))
    futures = []
    try:
        futures = client.map(fn, runs, key=keys, pure=False)
        for fut in distributed.as_completed(futures):
            run = by_key[fut.key]
            try:
                yield run, fut.result()
            except Exception as err:  # noqa: BLE001 - e.g. KilledWorker
                yield run, on_error(run, f"{type(err).__name__}: {err}".splitlines()[0])
    finally:
        client.cancel(futures)
        client.close()
        if cluster is not None:
            cluster.close()
