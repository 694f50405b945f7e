"""The worker subprocess protocol of the NMPC benchmark, both ends, and the in-process client.

A comparison point that cannot run in the benchmark's process (another interpreter, another
CasADi build) runs in a worker: ``python -m nmpc_bench dompc|acados`` with ``benchmarks/`` on
``PYTHONPATH``. The worker reads one JSON line with the problem data
(:func:`nmpc_bench.common.problem_data`), answers with one line ``{"ready": true, "build_s":
..., "version": ...}`` (or ``{"ready": false, "error": ...}``), then reads one JSON line per
request and answers each with one JSON line on the original stdout (C-level solver output is
redirected to stderr):

* ``{"p": [13 numbers]}`` (optionally ``"repeat": n``, ``"plan": true``): one solve, answered
  with ``{"rates", "status", "t", "t_inner", "it"}`` (and ``"plan"``);
* ``{"reset": true}``: forget the warm start, answered with ``{"ok": true}``;
* ``{"quit": true}``: exit.

:class:`WorkerClient` is the parent's end; :class:`LocalClient` offers the same interface for a
solver built in the benchmark's process.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

BENCH = Path(__file__).resolve().parents[1]
KINDS = ("dompc", "acados")


def _build(kind: str, data: dict):
    """Build the solver of ``kind`` for ``data``; return it and its ``ready`` answer."""
    if kind == "dompc":
        from .dompc_worker import DoMpcSolver as solver_class
        from .dompc_worker import worker_version
    else:
        from .acados_worker import AcadosSolver as solver_class
        from .acados_worker import worker_version
    t0 = time.perf_counter()
    solver = solver_class(data)
    info = {"ready": True, "build_s": time.perf_counter() - t0}
    info["version"] = worker_version()
    return solver, info


def serve(kind: str) -> None:
    """Serve solves over stdin / stdout (one JSON object per line).

    Parameters
    ----------
    kind : {"dompc", "acados"}
        Which solver to build from the first line.
    """
    proto = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)  # solver libraries print to fd 1: send that to stderr
    sys.stdout = sys.stderr
    data = json.loads(sys.stdin.readline())
    try:
        solver, info = _build(kind, data)
    except Exception as err:  # noqa: BLE001 - report any build failure to the parent
        proto.write(json.dumps({"ready": False, "error": f"{type(err).__name__}: {err}"}) + "\n")
        return
    proto.write(json.dumps(info) + "\n")
    for line in sys.stdin:
        msg = json.loads(line)
        if msg.get("quit"):
            break
        if msg.get("reset"):
            solver.reset()
            proto.write('{"ok": true}\n')
            continue
        p = np.asarray(msg["p"], dtype=float)
        for _ in range(int(msg.get("repeat", 1))):  # repeat > 1: iterate RTI to convergence
            ans = solver.solve(p)
        if msg.get("plan"):  # predicted states / inputs (consistency checks)
            ans["plan"] = [a.tolist() for a in solver.plan()]
        proto.write(json.dumps(ans) + "\n")


def main(argv: list[str] | None = None) -> None:
    """Entry point of ``python -m nmpc_bench KIND``.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default ``sys.argv[1:]``).
    """
    ap = argparse.ArgumentParser(prog="python -m nmpc_bench", description="NMPC solver worker")
    ap.add_argument("kind", choices=KINDS)
    serve(ap.parse_args(argv).kind)


class WorkerClient:
    """A solver living in a subprocess (another interpreter / CasADi build).

    Parameters
    ----------
    kind : {"dompc", "acados"}
        Which solver the worker builds.
    python : str
        The worker's interpreter.
    data : dict
        Problem data, sent as the first line.
    env : dict, optional
        The worker's environment (default: this process's); ``benchmarks/`` is prepended to
        its ``PYTHONPATH`` so that ``nmpc_bench`` imports.

    Raises
    ------
    RuntimeError
        The worker exited or could not build its solver.
    OSError
        The interpreter could not be started.
    """

    def __init__(self, kind: str, python: str, data: dict, env: dict | None = None) -> None:
        env = dict(os.environ if env is None else env)
        env["PYTHONPATH"] = os.pathsep.join([str(BENCH), env.get("PYTHONPATH", "")]).rstrip(
            os.pathsep
        )
        self._log = tempfile.NamedTemporaryFile(
            "w+", prefix=f"sailnmpc-{kind}-", suffix=".log", delete=False
        )
        self.proc = subprocess.Popen(
            [python, "-m", "nmpc_bench", kind],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self._log,
            text=True,
            bufsize=1,
            env=env,
        )
        self.info = self._ask(data)
        if not self.info.get("ready"):
            raise RuntimeError(self.info.get("error", "worker failed"))

    def _ask(self, msg: dict) -> dict:
        self.proc.stdin.write(json.dumps(msg) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            self._log.flush()
            tail = Path(self._log.name).read_text()[-800:].strip().splitlines()
            raise RuntimeError(
                f"worker exited (log {self._log.name}): " + (tail[-1] if tail else "no output")
            )
        return json.loads(line)

    def reset(self) -> None:
        """Forget the worker solver's warm start."""
        self._ask({"reset": True})

    def solve(self, p: np.ndarray, **opts) -> dict:
        """Solve for the parameter vector ``p`` (``opts``: ``repeat``, ``plan``)."""
        return self._ask({"p": [float(v) for v in p], **opts})

    def close(self) -> None:
        """Stop the worker; delete its log unless it failed."""
        if self.proc.poll() is None:
            try:
                self.proc.stdin.write('{"quit": true}\n')
                self.proc.stdin.flush()
                self.proc.wait(timeout=10)
            except (OSError, subprocess.TimeoutExpired):
                self.proc.kill()
        if self.proc.returncode == 0:  # keep the log of a worker that failed
            self._log.close()
            os.unlink(self._log.name)


class LocalClient:
    """The :class:`WorkerClient` interface for a solver built in this process.

    Parameters
    ----------
    solver : DoMpcSolver or AcadosSolver
        The solver.
    info : dict
        ``build_s`` and ``version``, as a worker reports them.
    """

    def __init__(self, solver, info: dict) -> None:
        self.solver, self.info = solver, info

    def reset(self) -> None:
        """Forget the solver's warm start."""
        self.solver.reset()

    def solve(self, p: np.ndarray) -> dict:
        """Solve for the parameter vector ``p``."""
        return self.solver.solve(p)

    def close(self) -> None:
        """Nothing to release."""
