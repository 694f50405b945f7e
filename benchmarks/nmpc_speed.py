"""NMPC back-end speed and closed-loop quality, printed as a Markdown table.

Run: ``python benchmarks/nmpc_speed.py [--quick] [--opti-s 20] [--comb-s 300]``.

In one process it runs, on ``paper-constant-wind`` (200 s) and on a cut of ``paper-comb``
(default 300 s), every NMPC back-end (``ipopt``: CasADi + IPOPT to convergence; ``rti``:
Gauss-Newton real-time iteration + HPIPM, :mod:`sailnmpc.control.nmpc.rti`) and a naive
CasADi ``Opti`` + IPOPT loop on the same model (the Opti problem re-built and solved from
scratch every sample, as a user would first write it; only the first ``--opti-s`` seconds).
do-mpc is an optional comparison point: it is skipped with a message when not importable.

Per back-end: median / p95 / p99 / max solve time per control step, whole-loop wall time per
sample, closed-loop cost (stage cost of Eq. 5 recomputed from the log identically for every
back-end: sum_k P_u (u - u_d)^2 + P_phi phi^2 + P_psi wrap(psi - psi_d)^2 + Q omega^2),
constraint violations, steady-state errors (constant wind, last 50 s) or Table 9 per-leg
mean |x_e|, |y_e| (comb), and ratios to IPOPT.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from sailnmpc.analysis.metrics import constraint_violations, leg_metrics
from sailnmpc.control.base import Command
from sailnmpc.control.nmpc.controller import heading_reference, nogo_active
from sailnmpc.control.nmpc.rti import RtiSolver
from sailnmpc.control.nmpc.solvers import IpoptSolver
from sailnmpc.model.dynamics import CONTROL_STATE, S, casadi_rhs
from sailnmpc.scenarios.build import build_setup, limits, load_scenario
from sailnmpc.sim.loop import simulate


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.remainder(a + np.pi, 2 * np.pi) - np.pi


def stage_cost(result, settings) -> float:
    """Closed-loop cost: Eq. (5) stage cost summed over the logged samples."""
    p, q = settings.P, settings.Q
    e_u = result["u_mps"] - result["u_ref_mps"]
    e_psi = _wrap(result["psi_rad"] - result["psi_ref_rad"])
    c = p[0] * e_u**2 + p[4] * result["phi_rad"] ** 2 + p[5] * e_psi**2
    c += q[0] * result["omega_s_radps"] ** 2 + q[1] * result["omega_r_radps"] ** 2
    return float(np.sum(c))


@dataclass
class Run:
    """One closed-loop run of one back-end."""

    name: str
    times: np.ndarray
    wall_per_sample_s: float
    cost: float
    violations: int
    failures: int
    extra: dict = field(default_factory=dict)


class NaiveOptiController:
    """The NMPC of Eq. (4)-(6) written naively with ``casadi.Opti``: the whole problem is
    re-declared and solved by IPOPT from scratch every sample (same model, weights, soft
    constraints, Euler step and no-go logic as the transcription)."""

    def __init__(self, tr) -> None:
        self.tr = tr
        self.f = casadi_rhs(tr.boat, control_state=True)

    def reset(self) -> None:
        """Nothing to forget (no warm start)."""

    def __call__(self, t, state, ref, wind) -> Command:
        tr, st, lim = self.tr, self.tr.settings, self.tr.limits
        t0 = time.perf_counter()
        x0 = np.asarray(state, dtype=float)[list(CONTROL_STATE)]
        psi_ref = heading_reference(float(state[S.PSI]), ref.psi_rad)
        nogo = nogo_active(float(state[S.PSI]), psi_ref, wind.from_rad)
        n, dt = st.horizon, st.sample_time_s
        opti = ca.Opti()
        x = opti.variable(8, n + 1)
        w = opti.variable(2, n)
        xi = opti.variable(3, n)
        xr = ca.vertcat(ref.u_mps, 0, 0, 0, 0, psi_ref, 0, 0)
        cost = 0
        opti.subject_to(x[:, 0] == x0)
        for k in range(n):
            xn = x[:, k] + dt * self.f(x[:, k], w[:, k], wind.speed_mps, wind.from_rad)
            opti.subject_to(x[:, k + 1] == xn)
            e = x[:, k + 1] - xr
            cost += ca.sum1(ca.DM(st.P) * e**2) + ca.sum1(ca.DM(st.Q) * w[:, k] ** 2)
            cost += st.slack_linear * ca.sum1(xi[:, k]) + st.slack_quadratic * ca.sumsqr(xi[:, k])
            opti.subject_to(opti.bounded(-tr.rate_max, w[:, k], tr.rate_max))
            opti.subject_to(opti.bounded(-lim.sail_max_rad, x[6, k + 1], lim.sail_max_rad))
            opti.subject_to(opti.bounded(-lim.rudder_max_rad, x[7, k + 1], lim.rudder_max_rad))
            opti.subject_to(xi[:, k] >= 0)
            if k + 1 >= st.roll_hard_from_stage:
                opti.subject_to(xi[1, k] == 0)
            opti.subject_to(x[0, k + 1] + xi[0, k] >= lim.u_min_mps)
            opti.subject_to(x[0, k + 1] - xi[0, k] <= lim.u_max_mps)
            opti.subject_to(ca.fabs(x[4, k + 1]) - xi[1, k] <= lim.roll_max_rad)
            ng = nogo * (ca.cos(x[5, k + 1] - wind.from_rad) - math.cos(tr.no_go_half_rad))
            opti.subject_to(ng - xi[2, k] <= 0)
        cost += ca.sum1(ca.DM(st.R) * (x[:, n] - xr) ** 2)
        opti.minimize(cost)
        opti.set_initial(x, np.tile(x0[:, None], (1, n + 1)))
        opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
        try:
            sol = opti.solve()
            rates, status = np.asarray(sol.value(w[:, 0])).ravel(), "ok"
        except RuntimeError:
            rates, status = np.asarray(opti.debug.value(w[:, 0])).ravel(), "fallback"
        rates = np.clip(rates, -tr.rate_max, tr.rate_max)
        return Command(rates, status, time.perf_counter() - t0, 0, math.nan)


def run(scenario: str, duration: float, backend: str) -> Run:
    """Simulate ``scenario`` for ``duration`` s with ``backend`` (ipopt / rti / opti)."""
    scen, base = load_scenario(scenario)
    scen = scen.model_copy(
        update={"scenario": scen.scenario.model_copy(update={"duration_s": duration})}
    )
    setup = build_setup(scen, base)
    ctrl = getattr(setup.controller, "inner", setup.controller)  # offset-free speed wrapper
    tr = ctrl.transcription
    if backend == "rti":
        ctrl.solver = RtiSolver(tr)
    elif backend == "ipopt":
        ctrl.solver = IpoptSolver(tr, max_iter=tr.settings.max_iter, tol=tr.settings.tol)
    elif backend == "opti":
        setup.controller = NaiveOptiController(tr)
    res = simulate(setup)
    lim = limits(scen.limits)
    viol = sum(constraint_violations(res, lim, scen.scenario.sample_time_s).values())
    words = res.status_words()
    out = Run(
        name=backend,
        times=np.asarray(res["solve_time_s"]),
        wall_per_sample_s=res.wall_time_s / len(res),
        cost=stage_cost(res, tr.settings),
        violations=viol,
        failures=sum(1 for wd in words if wd != "ok"),
    )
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
        e_psi = _wrap(res["psi_rad"][m] - res["psi_ref_rad"][m])
        out.extra["e_psi_deg"] = float(np.degrees(np.mean(np.abs(e_psi))))
    return out


def table(title: str, runs: list[Run]) -> str:
    """Markdown table of one scenario; ratios are to the ``ipopt`` row."""
    ref = next((r for r in runs if r.name == "ipopt"), runs[0])
    med_ref = np.median(ref.times)
    head = (
        "| back-end | median ms | p95 ms | p99 ms | max ms | loop ms/sample | speed-up vs ipopt "
        "| closed-loop cost (ratio) | violations | non-ok | tracking |"
    )
    lines = [f"**{title}**", "", head, "|" + "---|" * 11]
    for r in runs:
        t = r.times * 1e3
        if "legs" in r.extra:
            track = "; ".join(f"{x:.2f}/{y:.2f}" for x, y in r.extra["legs"]) + " (|x_e|/|y_e| m)"
        else:
            track = f"|e_u| {r.extra['e_u']:.3f} m/s, |e_psi| {r.extra['e_psi_deg']:.2f} deg"
        cost = f"{r.cost:.1f} ({r.cost / ref.cost:.4f})" if r.name != "opti" else "n/a (cut)"
        lines.append(
            f"| {r.name} | {np.median(t):.3f} | {np.percentile(t, 95):.3f} | "
            f"{np.percentile(t, 99):.3f} | {np.max(t):.3f} | {r.wall_per_sample_s * 1e3:.3f} | "
            f"{med_ref / np.median(r.times):.1f}x | {cost} | {r.violations} | {r.failures} | "
            f"{track} |"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--opti-s", type=float, default=20.0, help="naive Opti loop length (s)")
    ap.add_argument("--comb-s", type=float, default=300.0, help="paper-comb cut (s)")
    ap.add_argument("--quick", action="store_true", help="constant wind only, 60 s")
    args = ap.parse_args()
    try:
        import do_mpc  # noqa: F401

        print("do-mpc found, but its comparison is not implemented here")
    except ImportError:
        print("do-mpc not importable: skipped (install it in a separate venv to compare)")
    cases = [("paper-constant-wind", 60.0 if args.quick else 200.0)]
    if not args.quick:
        cases.append(("paper-comb", args.comb_s))
    for scenario, duration in cases:
        runs = [run(scenario, duration, b) for b in ("ipopt", "rti")]
        if scenario == "paper-constant-wind":
            runs.append(run(scenario, args.opti_s, "opti"))
        print()
        print(table(f"{scenario}, {duration:.0f} s (opti: first {args.opti_s:.0f} s)", runs))
    t0 = time.perf_counter()
    full = run("paper-comb", 3000.0, "rti")
    print(
        f"\nfull 3000 s paper-comb with rti: {time.perf_counter() - t0:.1f} s wall "
        f"(simulate loop {full.wall_per_sample_s * 3e4:.1f} s), violations {full.violations}, "
        f"non-ok samples {full.failures}"
    )


if __name__ == "__main__":
    main()
