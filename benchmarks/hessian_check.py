"""Gauss-Newton against exact-Hessian SQP from the same warm starts, close-hauled.

The default back-end (``rti``) takes Gauss-Newton steps; ``rti-exact`` takes exact-Hessian
steps, its indefinite stage blocks made positive definite by the modified Cholesky
factorisation (default) or by eigenvalue clipping (``convexification``). This script shows
why the exact Hessian sails as IPOPT does where Gauss-Newton does not.

Run: ``python benchmarks/hessian_check.py [--t0 1001.5] [--samples 20]``. Sails
``paper-comb`` with the default back-end up to ``--t0`` (leg 2, the upwind zigzag), then for
``--samples`` consecutive samples takes the warm start the controller would use (shifted
plan and multipliers) and solves the same NLP four ways: IPOPT to convergence (the
reference), 15 Gauss-Newton SQP iterations and up to 15 exact-Hessian SQP iterations with
each convexification (all through the direct HPIPM QP, stopping once a step is below 1e-6).
Prints, per method, the largest dynamics gap left (``|F(X_k, U_k) - X_{k+1}|_inf``, mixed SI
units), the objective relative to IPOPT's (only meaningful with a small gap) and the
iterations used. No timing.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from sailnmpc.control.nmpc.options import (  # noqa: E402
    Convexification,
    Fallback,
    Hessian,
    RtiOptions,
)
from sailnmpc.control.nmpc.rti import RtiSolver  # noqa: E402
from sailnmpc.control.nmpc.solvers import IpoptSolver  # noqa: E402
from sailnmpc.core.status import SolveStatus  # noqa: E402
from sailnmpc.scenarios.build import build_setup, load_scenario  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t0", type=float, default=1001.5, help="first compared sample (s)")
    ap.add_argument("--samples", type=int, default=20, help="compared samples")
    args = ap.parse_args()
    scen, base = load_scenario("paper-comb")
    setup = build_setup(scen, base)
    outer = setup.controller
    ctrl = getattr(outer, "inner", outer)
    tr = ctrl.transcription
    ipopt = IpoptSolver(tr, ctrl.options.ipopt)
    methods = {"gauss-newton": (Hessian.GAUSS_NEWTON, Convexification.MODIFIED_CHOLESKY)}
    methods.update({f"exact/{c.value}": (Hessian.EXACT, c) for c in Convexification})
    sqp = {
        name: RtiSolver(
            tr,
            RtiOptions(
                hessian=h,
                convexification=c,
                iterations=15,
                warm_step_tol=1e-6,
                defect_tol=1e-9,
                fallback=Fallback.NONE,
            ),
        )
        for name, (h, c) in methods.items()
    }
    plant, dt = setup.plant, setup.sample_time_s
    x = np.array(setup.initial_state, dtype=float)
    setup.reference.reset()
    outer.reset()
    rows: dict[str, list] = {h: [] for h in sqp}
    k0 = int(round(args.t0 / dt))
    for k in range(k0 + args.samples):
        t = k * dt
        wind = setup.wind.at(t)
        ref = setup.reference(t, x, wind)
        if k >= k0 and ctrl._plan is not None and ctrl._lam_g is not None:
            corr = getattr(outer, "correction_mps", 0.0)
            p = ctrl.parameters(x, dataclasses.replace(ref, u_mps=ref.u_mps + corr), wind)
            guess = tr.with_feasible_slacks(tr.shift_propagated(ctrl._plan, p), p)
            lam = tr.shift_multipliers(ctrl._lam_g)
            best = ipopt.solve(p, guess)
            for h, solver in sqp.items():
                res = solver.solve(p, guess, lam_g0=lam)
                if best.success and res.status is SolveStatus.OK:
                    rel = (res.cost - best.cost) / abs(best.cost)
                    rows[h].append((res.defect, rel, res.iterations))
        cmd = outer(t, x, ref, wind)
        x = plant.step(x, plant.limit_rates(x, cmd.rates_radps), wind)
    print(f"paper-comb, {args.samples} samples from t = {args.t0:g} s (leg 2, close-hauled)")
    for h, r in rows.items():
        a = np.array(r)
        print(
            f"  {h:24s}: samples {len(a)}, dynamics gap median {np.median(a[:, 0]):.1e} "
            f"max {a[:, 0].max():.1e}; cost vs IPOPT median {np.median(a[:, 1]):+.1e} "
            f"[{a[:, 1].min():+.1e}, {a[:, 1].max():+.1e}]; iterations median "
            f"{np.median(a[:, 2]):.0f}"
        )


if __name__ == "__main__":
    main()
