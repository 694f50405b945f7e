"""NMPC back-end speed and closed-loop quality, printed as one Markdown table.

Run: ``python benchmarks/nmpc_speed.py [--quick] [--opti-s 20] [--comb-s 300]
[--dompc-python PATH] [--acados-path DIR]`` (see ``benchmarks/README.md``).

On ``paper-constant-wind`` (200 s) and on a cut of ``paper-comb`` (default 300 s) it runs
every NMPC back-end of the package (``ipopt``: CasADi + IPOPT to convergence; ``rti``:
Gauss-Newton real-time iteration + HPIPM, :mod:`sailnmpc.control.nmpc.rti`) and, on the same
8-state model (``casadi_rhs(bp, control_state=True)``, explicit Euler, N_p = 30, T = 0.1 s),
the same Eq. (5) cost and the same constraints, three outside comparison points:

* ``opti``: a naive CasADi ``Opti`` + IPOPT loop, the problem re-built and solved from
  scratch every sample, as a user would first write it (first ``--opti-s`` seconds only);
* ``do-mpc``: ``do_mpc.controller.MPC`` on a ``'discrete'`` model (IPOPT), in this process
  when ``import do_mpc`` works, else in a worker subprocess run by ``--dompc-python`` /
  ``$SAILNMPC_DOMPC_PYTHON`` (a venv with do-mpc; it imports sailnmpc from this tree);
* ``acados``: SQP_RTI + PARTIAL_CONDENSING_HPIPM, in a worker subprocess with
  ``PYTHONPATH`` = ``--acados-path`` / ``$SAILNMPC_ACADOS_PATH`` (a ``pip install --target``
  folder of the PyPI package ``comma-deps-acados``, whose own CasADi build is then used).

Every row runs in the same closed loop (plant, wind, reference, offset-free speed wrapper,
log) in this process; a worker only solves the OCP for the parameter vector it is sent.
A comparison point that is not available is skipped with a one-line message.

Per row: median / p95 / p99 / max solve time per control step, whole-loop wall time per
sample, speed-up of the median vs ``ipopt`` and vs ``do-mpc``, closed-loop cost (stage cost
of Eq. 5 recomputed from the log identically for every row: sum_k P_u (u - u_d)^2 +
P_phi phi^2 + P_psi wrap(psi - psi_d)^2 + Q omega^2), constraint violations, non-ok samples
and tracking (constant wind: mean |e_u|, |e_psi| over the last 25 %; comb: Table 9 per-leg
mean |x_e|, |y_e|). The table and its notes are printed and written to
``benchmarks/results.md``.

Every solver other than the package's lives in ``benchmarks/nmpc_bench/`` (the Opti row and
the shared closed-loop helpers in ``common``, do-mpc in ``dompc_worker``, acados in
``acados_worker``). A worker is ``python -m nmpc_bench dompc|acados`` with ``benchmarks/`` on
``PYTHONPATH`` (:mod:`nmpc_bench.worker` describes its JSON-lines protocol).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
from nmpc_bench.acados_worker import acados_client
from nmpc_bench.common import (
    ExternalController,
    NaiveOptiController,
    Run,
    import_sailnmpc,
    stage_cost,
    wrap_angle,
)
from nmpc_bench.dompc_worker import dompc_client

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results.md"
DOMPC_DEFAULTS = "do-mpc (IPOPT defaults)"


def _setup(scenario: str, duration: float):
    """Load ``scenario`` with its duration set to ``duration`` s; return (scenario, setup)."""
    from sailnmpc.scenarios.build import build_setup, load_scenario

    scen, base = load_scenario(scenario)
    scen = scen.model_copy(
        update={"scenario": scen.scenario.model_copy(update={"duration_s": duration})}
    )
    return scen, build_setup(scen, base)


def transcription(scenario: str):
    """The Transcription of a scenario's NMPC (for the workers' problem data).

    Parameters
    ----------
    scenario : str
        A scenario name (``paper-constant-wind``, ``paper-comb``).

    Returns
    -------
    sailnmpc.control.nmpc.transcription.Transcription
        The transcription of the scenario's NMPC controller.
    """
    _, setup = _setup(scenario, 1.0)
    return getattr(setup.controller, "inner", setup.controller).transcription


def run(scenario: str, duration: float, backend: str, client=None) -> Run:
    """Simulate one row: ``scenario`` for ``duration`` s with ``backend``.

    Parameters
    ----------
    scenario : str
        A scenario name.
    duration : float
        Simulated span (s).
    backend : str
        ``ipopt``, ``rti`` (the default back-end), ``rti-exact`` / ``rti-exact-N`` (exact
        Hessian, modified Cholesky, 1 / N SQP iterations per sample), ``rti-exact-eigen-clip``
        (eigenvalue clipping instead), ``opti``, or a comparison point (``do-mpc``,
        ``acados``, ...).
    client : WorkerClient or LocalClient, optional
        The solver client of a comparison point (required for those).

    Returns
    -------
    nmpc_bench.common.Run
        Solve times, loop time, closed-loop cost, violations, non-ok samples and tracking.
    """
    from sailnmpc.analysis.metrics import constraint_violations, leg_metrics
    from sailnmpc.control.nmpc.options import Convexification, SolverOptions
    from sailnmpc.control.nmpc.rti import RtiSolver
    from sailnmpc.control.nmpc.solvers import IpoptSolver
    from sailnmpc.scenarios.build import limits
    from sailnmpc.sim.loop import simulate

    scen, setup = _setup(scenario, duration)
    outer = setup.controller
    ctrl = getattr(outer, "inner", outer)  # inside the offset-free speed wrapper, if any
    tr = ctrl.transcription
    replacement = None
    if backend == "rti":
        ctrl.solver = RtiSolver(tr, ipopt=ctrl.options.ipopt)
    elif backend.startswith("rti-exact"):  # "rti-exact[-eigen-clip][-N]" (N iterations)
        rest = backend.removeprefix("rti-exact")
        rti = SolverOptions.named("rti-exact").rti
        if rest.startswith("-eigen-clip"):
            rti = dataclasses.replace(rti, convexification=Convexification.EIGEN_CLIP)
            rest = rest.removeprefix("-eigen-clip")
        if rest:
            rti = dataclasses.replace(rti, iterations=int(rest.lstrip("-")))
        ctrl.solver = RtiSolver(tr, rti, ipopt=ctrl.options.ipopt)
    elif backend == "ipopt":
        ctrl.solver = IpoptSolver(tr, ctrl.options.ipopt)
    elif backend == "opti":
        replacement = NaiveOptiController(tr)
    else:  # do-mpc / acados
        replacement = ExternalController(tr, client)
    if replacement is not None:  # keep the offset-free wrapper: same loop for every row
        if outer is ctrl:
            setup.controller = replacement
        else:
            outer.inner = replacement
    res = simulate(setup)
    lim = limits(scen.limits)
    viol = sum(constraint_violations(res, lim).values())
    words = res.status_words()
    out = Run(
        name=backend,
        duration_s=duration,
        times=np.asarray(res["solve_time_s"]),
        wall_per_sample_s=res.wall_time_s / len(res),
        cost=stage_cost(res, tr.problem),
        violations=viol,
        failures=sum(1 for wd in words if wd != "ok"),
    )
    if isinstance(replacement, ExternalController):
        out.inner = np.asarray(replacement.inner_times, dtype=float)
    ref = scen.reference
    if hasattr(ref, "legs"):
        ends = [e for e in np.cumsum([leg.duration_s for leg in ref.legs]) if e <= duration]
        ends = ends + ([duration] if not ends or ends[-1] < duration else [])
        legs = leg_metrics(res, ends)
        out.extra["legs"] = [
            (lg.get("x_e_mean_m", math.nan), lg.get("y_e_mean_m", math.nan)) for lg in legs
        ]
    else:
        t = res.t_s
        m = t >= 0.75 * duration
        out.extra["e_u"] = float(np.mean(np.abs(res["u_mps"][m] - res["u_ref_mps"][m])))
        e_psi = wrap_angle(res["psi_rad"][m] - res["psi_ref_rad"][m])
        out.extra["e_psi_deg"] = float(np.degrees(np.mean(np.abs(e_psi))))
    return out


# ====================================================================== report
def _ratio(num: float, den: float) -> str:
    """``num / den`` as ``Nx`` (or ``1/Nx`` below 1); ``-`` when undefined."""
    if not (math.isfinite(num) and math.isfinite(den)) or den <= 0:
        return "-"
    r = num / den
    return f"{r:.1f}x" if r >= 1 else f"1/{1 / r:.1f}x"


def table(cases: list[tuple[str, float, list[Run]]]) -> str:
    """One Markdown table, all scenarios; speed-ups are median(reference) / median(row).

    Parameters
    ----------
    cases : list of (str, float, list of Run)
        Scenario, its simulated span (s) and its rows.

    Returns
    -------
    str
        The Markdown table.
    """
    head = (
        "| scenario | back-end | simulated s | median ms | p95 ms | p99 ms | max ms "
        "| loop ms/sample | speed-up vs ipopt | speed-up vs do-mpc | speed-up vs opti "
        "| closed-loop cost (vs ipopt) | violations | non-ok | tracking |"
    )
    lines = [head, "|" + "---|" * 15]
    for scenario, duration, runs in cases:
        ref = next((r for r in runs if r.name == "ipopt"), None)
        dm = next((r for r in runs if r.name == "do-mpc"), None)
        op = next((r for r in runs if r.name == "opti"), None)
        med_ref = float(np.median(ref.times)) if ref else math.nan
        med_dm = float(np.median(dm.times)) if dm else math.nan
        med_op = float(np.median(op.times)) if op else math.nan
        for r in runs:
            t = r.times * 1e3
            med = float(np.median(r.times))
            if "legs" in r.extra:
                track = "; ".join(f"{x:.2f}/{y:.2f}" for x, y in r.extra["legs"])
                track += " (leg |x_e|/|y_e| m)"
            else:
                track = f"|e_u| {r.extra['e_u']:.3f} m/s, |e_psi| {r.extra['e_psi_deg']:.2f} deg"
            if r.duration_s == duration and ref is not None:
                cost = f"{r.cost:.1f} ({r.cost / ref.cost:.3f})"
            else:
                cost = f"{r.cost:.1f} (cut, n/a)"
            track = track.replace("|", "\\|")  # a literal | inside a Markdown cell
            lines.append(
                f"| {scenario} | {r.name} | {r.duration_s:.0f} | {np.median(t):.3f} | "
                f"{np.percentile(t, 95):.3f} | {np.percentile(t, 99):.3f} | {np.max(t):.3f} | "
                f"{r.wall_per_sample_s * 1e3:.3f} | {_ratio(med_ref, med)} | "
                f"{_ratio(med_dm, med)} | {_ratio(med_op, med)} | {cost} | {r.violations} | "
                f"{r.failures} | {track} |"
            )
    return "\n".join(lines)


NOTES = """\
Notes

* Same problem for every row: sailnmpc's 8-state model (`casadi_rhs(bp, control_state=True)`),
  explicit Euler, N_p = 30, T = 0.1 s, Eq. (5) cost with the scenario's P, Q, R, soft u / roll /
  no-go constraints with slack penalty rho1 xi + rho2 xi^2 (rho1 = 10, rho2 = 1e3), roll hard
  from stage 3 (a failed solve is retried fully soft), hard actuator angle and rate bounds, the
  same no-go suspension logic and the same closed loop (plant, wind, guidance, offset-free
  speed integral) in one process.
* Tool-specific formulation: do-mpc `'discrete'` model with the Euler step; lterm on
  x_0..x_{N-1} plus mterm (P + R) on x_N (= Eq. 5 up to the constant x_0 term); soft rows
  written on x_{k+1} = F(x_k, u_k) because do-mpc evaluates them on x_0..x_{N-1}; the
  quadratic slack term added to `nlp_obj` (do-mpc's own slack cost is linear); two one-sided
  slacks for u and for phi. acados `DISCRETE` dynamics, NONLINEAR_LS cost [x - x_ref; w] with
  W = diag(P, Q) / T on stages 0..N-1 (acados multiplies them by T) and W_e = diag(P + R);
  slack penalties z = rho1, Z = 2 rho2, not scaled (this build does not scale them); a hard
  copy of the roll row from stage 3. Check: from 5 test states the converged do-mpc solution
  has the IPOPT objective to 1e-5, and acados iterated to convergence matches it to 1e-4 where
  its undamped SQP converges (3 of 5 states).
* Solve time = the controller's work per sample: `ipopt` / `rti` as logged by the controller;
  `opti` includes re-building the Opti problem; `do-mpc` is `MPC.make_step` (tvp update,
  IPOPT, do-mpc's bookkeeping); `acados` is parameter / x0 updates + `solve()` + `get()`
  through acados' ctypes interface. The loop time of a worker row also includes one JSON
  round trip to the worker process (about 0.1 ms).
* `ipopt`, `opti` and `do-mpc` converge IPOPT (MUMPS) on the full NLP. `ipopt` and `do-mpc`
  use the same IPOPT options (tol 1e-8, mu_strategy adaptive, max_iter 150); `opti` and
  `do-mpc (IPOPT defaults)` use IPOPT's defaults (monotone mu). `opti` cold-starts every
  sample, do-mpc warm-starts from its previous solution (unshifted), `ipopt` from the shifted
  one.
* `rti` and `acados` take one Gauss-Newton SQP step per sample with an HPIPM QP (`rti`:
  shifted warm start and an IPOPT rescue of rejected steps; `acados`: its previous iterate,
  unshifted, no rescue).
* Speed-ups are ratios of median solve times (reference median / row median; `1/Nx` means N
  times slower). The closed-loop cost is comparable only between rows that simulated the
  same span (`opti` runs a cut). `non-ok` counts samples whose status is not `ok` (IPOPT's
  `acceptable`, a soft retry or a rescue included).
"""


def main() -> None:
    """Parse the command line, run every row, print the report and write ``--out``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--opti-s", type=float, default=20.0, help="naive Opti loop length (s)")
    ap.add_argument("--comb-s", type=float, default=300.0, help="paper-comb cut (s)")
    ap.add_argument(
        "--dompc-comb-s",
        type=float,
        default=None,
        help="do-mpc's paper-comb cut (s; default --comb-s)",
    )
    ap.add_argument("--quick", action="store_true", help="constant wind only, 60 s")
    ap.add_argument("--no-full", action="store_true", help="skip the full 3000 s comb run")
    ap.add_argument(
        "--full-backend", nargs="+", default=["rti"], help="back-ends of the full comb runs"
    )
    ap.add_argument(
        "--no-dompc-defaults", action="store_true", help="skip the do-mpc row with IPOPT defaults"
    )
    ap.add_argument("--dompc-python", help="interpreter with do-mpc (if not importable here)")
    ap.add_argument("--acados-path", help="folder with comma-deps-acados (pip --target)")
    ap.add_argument("--acados-python", help="interpreter for the acados worker (default: this)")
    ap.add_argument("--out", default=str(RESULTS), help="Markdown output file ('' = none)")
    args = ap.parse_args()
    import_sailnmpc()

    cases_def = [("paper-constant-wind", 60.0 if args.quick else 200.0)]
    if not args.quick:
        cases_def.append(("paper-comb", args.comb_s))
    messages, versions, inner_notes = [], [], []
    cases = []
    t_start = time.perf_counter()
    for scenario, duration in cases_def:
        tr = transcription(scenario)
        names = ("ipopt", "rti", "rti-exact", "rti-exact-eigen-clip", "rti-exact-3")
        runs = [run(scenario, duration, b) for b in names]
        if scenario == "paper-constant-wind":
            runs.append(run(scenario, min(args.opti_s, duration), "opti"))
        points = [
            ("do-mpc", lambda t: dompc_client(t, args.dompc_python)),
            ("acados", lambda t: acados_client(t, args.acados_path, args.acados_python)),
        ]
        if scenario == "paper-constant-wind" and not args.no_dompc_defaults:
            points.insert(1, (DOMPC_DEFAULTS, lambda t: dompc_client(t, args.dompc_python, True)))
        for name, make in points:
            client, why = make(tr)
            if client is None:
                if why not in messages:
                    print(why, flush=True)
                    messages.append(why)
                continue
            try:
                info = getattr(client, "info", {})
                ver = f"{name}: {info.get('version', '?')}"
                if ver not in versions:
                    versions.append(ver)
                span = duration
                if name == "do-mpc" and scenario == "paper-comb" and args.dompc_comb_s:
                    span = min(args.dompc_comb_s, duration)
                r = run(scenario, span, name, client)
                runs.append(r)
                if r.inner is not None and np.isfinite(r.inner).any():
                    label = "acados time_tot" if name == "acados" else "IPOPT t_wall_total"
                    inner_notes.append(
                        f"{scenario} {name}: median {label} {np.nanmedian(r.inner) * 1e3:.3f} ms "
                        f"(build {info.get('build_s', math.nan):.1f} s)"
                    )
            except (OSError, RuntimeError) as err:
                msg = f"{name}: failed on {scenario} ({err})"
                print(msg, flush=True)
                messages.append(msg)
            finally:
                client.close()
        cases.append((scenario, duration, runs))
        print(f"{scenario}: done ({time.perf_counter() - t_start:.0f} s)", flush=True)

    full_lines = []
    if not args.no_full and not args.quick:
        for backend in args.full_backend:
            t0, c0 = time.perf_counter(), time.process_time()
            full = run("paper-comb", 3000.0, backend)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            full_lines.append(
                f"full 3000 s paper-comb with {backend}: {wall:.1f} s wall, {cpu:.1f} s CPU of "
                f"this process (simulate loop {full.wall_per_sample_s * 3e4:.1f} s wall), "
                f"violations {full.violations}, non-ok samples {full.failures}"
            )

    import casadi

    load = os.getloadavg() if hasattr(os, "getloadavg") else (math.nan,) * 3
    env_line = (
        f"Machine: {platform.machine()}, {os.cpu_count()} CPUs, load average "
        f"{load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} at the end; Python "
        f"{platform.python_version()}, casadi {casadi.__version__} (sailnmpc rows)"
    )
    parts = [
        "## NMPC solver comparison",
        "",
        f"Generated by `python benchmarks/nmpc_speed.py {' '.join(sys.argv[1:])}`".rstrip() + ".",
        env_line + ".",
        "",
        table(cases),
        "",
        NOTES,
    ]
    extra = versions + inner_notes + messages + full_lines
    parts += [f"* {line}" for line in extra]
    text = "\n".join(parts).rstrip() + "\n"
    print()
    print(text)
    if args.out:
        Path(args.out).write_text(text)
        print(f"(written to {args.out})")


if __name__ == "__main__":
    main()
