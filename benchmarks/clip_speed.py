"""The exact-Hessian step's convexification: compiled C against batched NumPy, side by side.

Run: ``python benchmarks/clip_speed.py [--seconds 30] [--repeat 10]``. Sails
``paper-constant-wind`` for ``--seconds`` with ``rti-exact``, keeps the stage-block buffer of
every QP before its convexification, then convexifies copies of the same buffers
``--repeat`` times with each method (modified Cholesky, eigenvalue clipping), compiled
(``control/nmpc/stage_clip.c``) and in NumPy
(:class:`~sailnmpc.control.nmpc.convexify.StageBlocks` with ``compiled=False``). Prints the
median and mean CPU time per call of each (process time, less sensitive to a loaded machine
than wall time), the ratios of the medians, the stages changed per call and the largest
difference between the compiled and the NumPy result of each method.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from sailnmpc.control.nmpc.convexify import StageBlocks  # noqa: E402
from sailnmpc.control.nmpc.options import Convexification, SolverOptions  # noqa: E402
from sailnmpc.control.nmpc.rti import RtiSolver  # noqa: E402
from sailnmpc.scenarios.build import build_setup, load_scenario  # noqa: E402
from sailnmpc.sim.loop import simulate  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=30.0, help="simulated span (s)")
    ap.add_argument("--repeat", type=int, default=10, help="clips of each buffer")
    args = ap.parse_args()
    scen, base = load_scenario("paper-constant-wind")
    meta = scen.scenario.model_copy(update={"duration_s": args.seconds})
    setup = build_setup(scen.model_copy(update={"scenario": meta}), base)
    ctrl = getattr(setup.controller, "inner", setup.controller)
    rti = SolverOptions.named("rti-exact").rti
    ctrl.solver = solver = RtiSolver(ctrl.transcription, rti, ipopt=ctrl.options.ipopt)
    qp = solver._qp(False)
    blocks = qp._blocks
    assert blocks is not None
    kept: list[np.ndarray] = []
    clip = blocks.clip

    def keep_and_clip(buf: np.ndarray) -> int:
        kept.append(buf.copy())
        return clip(buf)

    blocks.clip = keep_and_clip  # type: ignore[method-assign]
    simulate(setup)
    lay = qp._lay
    print(f"paper-constant-wind, {args.seconds:g} s with rti-exact: {len(kept)} QPs, "
          f"{len(lay.dims['nu'])} stages; compiled C: {blocks.is_compiled}")  # fmt: skip
    results: dict[tuple[Convexification, bool], tuple[float, list[np.ndarray]]] = {}
    for method in Convexification:
        for compiled in (True, False):
            sb = StageBlocks(
                lay.off, lay.dims["nu"], lay.dims["nx"], blocks.margin, compiled, method=method
            )
            bufs = [b.copy() for b in kept for _ in range(args.repeat)]
            times, changed = np.zeros(len(bufs)), np.zeros(len(bufs))
            for i, b in enumerate(bufs):
                t0 = time.process_time()
                changed[i] = sb.clip(b)
                times[i] = time.process_time() - t0
            cpu = float(np.median(times))
            results[method, compiled] = (cpu, bufs)
            name = f"{method.value} {'compiled C' if sb.is_compiled else 'NumPy'}"
            print(f"  {name:29s}: median {cpu * 1e6:7.1f} us, mean {np.mean(times) * 1e6:7.1f} "
                  f"us CPU; stages changed per call median {np.median(changed):.0f}")  # fmt: skip
    base = results[Convexification.MODIFIED_CHOLESKY, True][0]
    for method in Convexification:
        (c_cpu, c_bufs), (n_cpu, n_bufs) = results[method, True], results[method, False]
        diff = max(float(np.max(np.abs(a - b))) for a, b in zip(c_bufs, n_bufs, strict=True))
        print(
            f"  {method.value}: NumPy / compiled {n_cpu / c_cpu:.1f}x; compiled, against "
            f"compiled modified-cholesky {c_cpu / base:.1f}x; largest C - NumPy difference "
            f"{diff:.1e}"
        )


if __name__ == "__main__":
    main()
