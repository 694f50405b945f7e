"""Where the time of one warm real-time-iteration step goes, per back-end, side by side.

Run: ``python benchmarks/rti_step_profile.py [--seconds 60] [--calls 2000]``. Sails
``paper-constant-wind`` for ``--seconds`` with each back-end (``rti``, ``rti-exact``,
``rti-exact`` with eigenvalue clipping), keeps the solver's last warm-started sample
(parameters, warm start, multipliers) and then repeats that one sample ``--calls`` times,
timing the whole ``RtiSolver.solve`` and each of its parts on their own: the QP-data Function
(CasADi, compiled), the convexification of the stage blocks (exact Hessian only), HPIPM's
``set_all``, one interior-point solve (warm-started from the same QP's solution, as in the
closed loop's steady state; its iteration count is printed), reading the solution, the
objective / dynamics-gap Function, the first-input check and the multipliers. Prints the 10th
percentile and the median wall time of each, in microseconds (the parts do not add up to
``solve``: the rest is Python in ``solve`` and ``HpipmQp.step``). The ratios between rows
carry; on a shared machine the absolute numbers do not.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from sailnmpc.control.nmpc.options import Convexification, SolverOptions  # noqa: E402
from sailnmpc.control.nmpc.rti import RtiSolver  # noqa: E402
from sailnmpc.scenarios.build import build_setup, load_scenario  # noqa: E402
from sailnmpc.sim.loop import simulate  # noqa: E402


def _times(fn: Callable[[], object], calls: int) -> tuple[float, float]:
    """10th percentile and median wall time of ``fn()`` over ``calls`` calls (us)."""
    t = np.empty(calls)
    for i in range(calls):
        t0 = time.perf_counter()
        fn()
        t[i] = time.perf_counter() - t0
    return float(np.percentile(t, 10) * 1e6), float(np.median(t) * 1e6)


def profile(name: str, convexification: Convexification | None, args) -> dict[str, tuple]:
    """Sail, keep the last warm sample, time its parts (see the module docstring)."""
    scen, base = load_scenario("paper-constant-wind")
    meta = scen.scenario.model_copy(update={"duration_s": args.seconds})
    setup = build_setup(scen.model_copy(update={"scenario": meta}), base)
    ctrl = getattr(setup.controller, "inner", setup.controller)
    rti = SolverOptions.named(name).rti
    if convexification is not None:
        rti = dataclasses.replace(rti, convexification=convexification)
    solver = RtiSolver(ctrl.transcription, rti, ipopt=ctrl.options.ipopt)
    ctrl.solver = solver
    last: list = []
    solve = solver.solve

    def keep(p, w0, lam_g0=None, lam_x0=None, soft=False):
        if lam_g0 is not None and not soft:
            last[:] = [np.array(p), np.array(w0), np.array(lam_g0)]
        return solve(p, w0, lam_g0, lam_x0, soft)

    solver.solve = keep  # type: ignore[method-assign]
    simulate(setup)
    solver.solve = solve  # type: ignore[method-assign]
    p, w0, lam = last
    qp, n = solver._qp(False), args.calls
    out = {"solve": _times(lambda: solver.solve(p, w0, lam), n)}
    d = qp.data
    d.inputs[0][:], d.inputs[1][:] = w0, p
    if qp._blocks is not None:
        d.inputs[2][:] = lam
    out["QP data (CasADi)"] = _times(d, n)
    if qp._blocks is not None:
        raw, blocks = d.outputs[0].copy(), qp._blocks

        def convexify() -> None:
            d.outputs[0][:] = raw
            blocks.clip(d.outputs[0])

        copy = _times(lambda: d.outputs[0].__setitem__(slice(None), raw), n)
        conv = _times(convexify, n)
        out["convexification"] = (conv[0] - copy[0], conv[1] - copy[1])
    qp.step(w0, p, lam)  # the data of this sample in HPIPM, its solution as warm start
    out["HPIPM set_all"] = _times(lambda: qp._set_all(*qp._set_args), n)
    out["HPIPM IPM (1 iteration)"] = _times(lambda: qp._ipm(*qp._solve_args[1]), n)
    qp._get_iter(*qp._it_args)
    out["(IPM iterations)"] = (float(qp._iter.value),) * 2
    out["HPIPM solution"] = _times(lambda: qp._get_all(*qp._get_args), n)
    out["objective and gaps"] = _times(lambda: solver._evaluate(w0, p), n)
    out["first-input check"] = _times(lambda: solver._first_input_ok(w0, False), n)
    out["multipliers"] = _times(lambda: qp.multipliers(solver.tr.n_g), n)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated span (s)")
    ap.add_argument("--calls", type=int, default=2000, help="timed calls per part")
    args = ap.parse_args()
    rows = {
        "rti": profile("rti", None, args),
        "rti-exact": profile("rti-exact", None, args),
        "rti-exact eigen-clip": profile("rti-exact", Convexification.EIGEN_CLIP, args),
    }
    parts = list(rows["rti-exact"])
    print(f"one warm RTI step of paper-constant-wind after {args.seconds:g} s, {args.calls} calls")
    print(f"{'us (p10 / median)':26s}" + "".join(f"{k:>24s}" for k in rows))
    for part in parts:
        cells = [r.get(part) for r in rows.values()]
        print(f"{part:26s}" + "".join(
            f"{'-':>24s}" if c is None else f"{c[0]:>14.1f} / {c[1]:7.1f}" for c in cells
        ))  # fmt: skip


if __name__ == "__main__":
    main()
