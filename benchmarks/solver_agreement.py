"""Do two NMPC back-ends sail the comb alike? Table 9 and the sailing, judged as statistics.

Run (it simulates; one process, resumable)::

    python benchmarks/solver_agreement.py --seeds 10 --cut 300 --out out/agreement
    python benchmarks/solver_agreement.py --seeds 10 --leg-s 150 --backends rti rti-exact \\
        --out out/agreement-150

For each wind seed ``1..--seeds`` it runs ``paper-comb`` with IPOPT (the reference), with each
of ``--backends`` and with each back-end again from a start ``--perturb`` m/s faster
(default 1e-4). ``--cut S`` simulates only the first S seconds; ``--leg-s L`` shortens every
leg of the comb to L seconds (the same course and winds otherwise), so that all three legs
fit a short run (IPOPT takes minutes per full 3000 s comb). Each run's metrics are kept in
``--out`` as one JSON file, and a later call with the same options reuses them.

The loop is chaotic in the tack phase: the same solver started 1e-4 m/s faster moves single
leg-2 metrics by up to 20 %, so per-seed agreement says little. Per Table 9 metric it prints
the seed mean of IPOPT and of each back-end, their difference, and the yardstick: the
difference of the back-end's seed mean to its own perturbed runs, and ``2 se``, twice the
standard error of a seed-mean difference between runs that differ by chaos alone
(``rms(e_s) / sqrt(N)``, ``e_s`` = back-end - perturbed back-end on seed s). A metric
agrees (``ok``) when ``|difference| <= max(|self difference|, 2 se)``. Then the physics of
leg 2 (the upwind leg): mean surge speed (bar: within 1 % of IPOPT's), mean tack duration
(heading within ``TACK_DEG`` of the wind, bar 5 %) and tacks per leg.

The old mode, ``python benchmarks/solver_agreement.py REFERENCE_DIR DIR [DIR ...]``,
compares the ``campaign.json`` of sweep folders (``sailnmpc sweep paper-comb-seeds``) seed
by seed. No timing anywhere: agreement is a property of the trajectories.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

METRICS = (
    ("legs.1.D_mean_m", "leg 1 D mean"),
    ("legs.1.D_max_m", "leg 1 D max"),
    ("legs.2.x_e_settled_mean_m", "leg 2 |x_e| mean after 100 s"),
    ("legs.2.x_e_settled_max_m", "leg 2 |x_e| max after 100 s"),
    ("legs.2.y_e_max_m", "leg 2 |y_e| max"),
    ("legs.2.y_e_mean_m", "leg 2 |y_e| mean"),
    ("legs.3.D_mean_m", "leg 3 D mean"),
    ("legs.3.D_max_m", "leg 3 D max"),
    ("legs.2.tacks", "leg 2 tacks"),
)
#: physical statistics of the upwind leg: (key, label, bar on the relative difference)
SAILING = (
    ("leg2_surge_mps", "leg 2 surge speed (m/s)", 0.01),
    ("leg2_tack_s", "leg 2 tack duration (s)", 0.05),
    ("legs.1.tacks", "leg 1 tacks", None),
    ("legs.2.tacks", "leg 2 tacks", None),
    ("legs.3.tacks", "leg 3 tacks", None),
)
#: a tack lasts while the heading is within this angle of the wind (deg; close-hauled is 50)
TACK_DEG = 40.0


def _get(metrics: dict, path: str) -> float:
    """A flattened metric (``legs.2.tacks``...); NaN when the run did not reach it."""
    value = metrics.get(path)
    return math.nan if value is None else float(value)


def load(folder: str) -> dict[int, dict]:
    """Per-seed metrics of one sweep folder (ok runs only)."""
    data = json.loads((Path(folder) / "campaign.json").read_text())
    return {r["seed"]: r["metrics"] for r in data["runs"] if r["status"] == "ok"}


def tack_sailing(
    t: np.ndarray, u: np.ndarray, psi: np.ndarray, wind: np.ndarray, window: tuple[float, float]
) -> tuple[float, float]:
    """Mean surge speed (m/s) and mean tack duration (s) over ``window`` (s): a tack is the
    contiguous time around each change of side with the heading within ``TACK_DEG`` of the
    window's mean wind direction (NaN without a tack)."""
    leg = (t >= window[0]) & (t < window[1])
    if not leg.any():
        return math.nan, math.nan
    mean_wind = np.angle(np.mean(np.exp(1j * wind[leg])))
    rel = np.angle(np.exp(1j * (psi[leg] - mean_wind)))
    near = np.abs(rel) < np.radians(TACK_DEG)
    durations = []
    for i in np.flatnonzero(np.diff(np.sign(rel)) != 0):
        lo, hi = i, i + 1
        while lo > 0 and near[lo - 1]:
            lo -= 1
        while hi < near.size - 1 and near[hi + 1]:
            hi += 1
        durations.append((hi - lo + 1) * (t[1] - t[0]))
    return float(np.mean(u[leg])), float(np.mean(durations)) if durations else math.nan


def leg2_sailing(folder: str, seed: int) -> tuple[float, float]:
    """:func:`tack_sailing` of leg 2 (1000-2000 s) from a sweep run's ``timeseries.csv``."""
    path = Path(folder) / "runs" / f"seed={seed}" / "timeseries.csv"
    if not path.is_file():
        return math.nan, math.nan
    cols = ("t_s", "u_mps", "psi_rad", "wind_from_rad")
    with path.open() as fh:
        names = fh.readline().strip().split(",")
    use = [names.index(c) for c in cols]
    t, u, psi, wind = np.loadtxt(path, delimiter=",", skiprows=1, usecols=use, unpack=True)
    return tack_sailing(t, u, psi, wind, (1000.0, 2000.0))


def within(a: float, b: float) -> bool:
    """The old per-seed bar: within 5 % or 0.1 (m; tacks: 5 %)."""
    return abs(a - b) <= max(0.05 * abs(b), 0.1)


def main_folders(reference: str, folders: list[str]) -> None:
    """The old mode: sweep folders against a reference folder, seed by seed."""
    ref = load(reference)
    cols = [(Path(o).name, load(o)) for o in folders]
    seeds = sorted(set(ref).intersection(*[set(c) for _, c in cols]))
    print(f"seeds {seeds}; reference {Path(reference).name}")
    head = f"{'metric':30s} {'ref':>7s}"
    for name, _ in cols:
        head += f" | {name:>10s} {'mean diff':>9s} {'worst seed':>10s} {'seeds ok':>8s}"
    print(head)
    for key, label in METRICS:
        r = [_get(ref[s], key) for s in seeds]
        line = f"{label:30s} {sum(r) / len(r):7.3f}"
        for _, col in cols:
            c = [_get(col[s], key) for s in seeds]
            mr, mc = sum(r) / len(r), sum(c) / len(c)
            worst = max(abs(a - b) / max(abs(b), 1e-9) for a, b in zip(c, r, strict=True))
            ok = sum(within(a, b) for a, b in zip(c, r, strict=True))
            rel = (mc - mr) / max(abs(mr), 1e-9)
            line += f" | {mc:10.3f} {rel:+9.1%} {worst:10.1%} {ok:5d}/{len(seeds)}"
        print(line)
    runs = [(Path(reference).name, reference)] + [(Path(o).name, o) for o in folders]
    print(f"leg 2, seed means: surge speed (m/s), tack duration (s, heading < {TACK_DEG:g} deg)")
    for name, folder in runs:
        stats = np.array([leg2_sailing(folder, s) for s in seeds])
        u, tack = np.nanmean(stats[:, 0]), np.nanmean(stats[:, 1])
        print(f"  {name:20s} u {u:.3f}  tack {tack:.1f}")


# ====================================================================== simulating mode
def simulate_one(solver: str, seed: int, args: argparse.Namespace, perturbed: bool) -> dict:
    """One ``paper-comb`` run: the flattened summary metrics plus the leg-2 sailing."""
    from sailnmpc.api import load_scenario, simulate_scenario, summarize
    from sailnmpc.campaign.aggregate import flatten
    from sailnmpc.campaign.edit import apply_overrides

    scen, base = load_scenario("paper-comb")
    sets: dict = {"scenario.seed": seed, "controller.solver": solver}
    if args.leg_s is not None:
        sets.update({f"reference.legs.{i}.duration_s": args.leg_s for i in range(3)})
    if perturbed:
        sets["initial.u_mps"] = scen.initial.u_mps + args.perturb
    scen = apply_overrides(scen, sets, "solver_agreement")
    ends = list(np.cumsum([leg.duration_s for leg in scen.reference.legs]))
    duration = min(args.cut or ends[-1], ends[-1])
    scen = apply_overrides(scen, {"scenario.duration_s": duration}, "solver_agreement")
    res = simulate_scenario(scen, base)
    out = {k: v for k, v in flatten(summarize(scen, res)["metrics"]).items() if _number(v)}
    t = np.asarray(res.t_s)
    cols = [np.asarray(res[c]) for c in ("u_mps", "psi_rad", "wind_from_rad")]
    window = (ends[0] + (t[1] - t[0]) / 2, min(ends[1], duration))
    out["leg2_surge_mps"], out["leg2_tack_s"] = tack_sailing(t, *cols, window)
    return out


def _number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def gather(args: argparse.Namespace) -> dict[str, dict[int, dict]]:
    """Every run's metrics, label -> seed -> metrics (computed once, kept in ``--out``)."""
    labels = [("ipopt", "ipopt", False)]
    for b in args.backends:
        labels += [(b, b, False), (f"{b}+{args.perturb:g}", b, True)]
    out = Path(args.out)
    tag = f"cut={args.cut}_leg={args.leg_s}"
    data: dict[str, dict[int, dict]] = {}
    for seed in range(1, args.seeds + 1):  # seed by seed: a shorter call reuses the runs
        for label, solver, perturbed in labels:
            path = out / tag / label / f"seed={seed}.json"
            if not path.is_file():
                print(f"  running {label} seed {seed}", flush=True)
                metrics = simulate_one(solver, seed, args, perturbed)
                path.parent.mkdir(parents=True, exist_ok=True)
                tmp = path.with_suffix(".tmp")
                tmp.write_text(json.dumps(metrics))
                tmp.replace(path)
            data.setdefault(label, {})[seed] = json.loads(path.read_text())
    return data


def report(data: dict[str, dict[int, dict]], args: argparse.Namespace) -> None:
    """The statistical comparison of the module docstring."""
    seeds = sorted(data["ipopt"])
    n = len(seeds)
    span = f"first {args.cut:g} s" if args.cut else "whole comb"
    legs = f", legs of {args.leg_s:g} s" if args.leg_s else ""
    print(f"paper-comb, {span}{legs}, wind seeds 1-{n}; reference ipopt; self = the back-end")
    print(f"started {args.perturb:g} m/s faster; ok: |diff| <= max(|self diff|, 2 se)")

    def col(label: str, key: str) -> np.ndarray:
        return np.array([_get(data[label][s], key) for s in seeds])

    for b in args.backends:
        pert = f"{b}+{args.perturb:g}"
        print(f"\n{b}:")
        print(f"{'metric':30s} {'ipopt':>8s} {b:>10s} {'diff':>8s} {'self diff':>9s} "
              f"{'2 se':>7s}  verdict")  # fmt: skip
        for key, label in METRICS:
            r, c, p = col("ipopt", key), col(b, key), col(pert, key)
            if np.isnan(r).all():
                continue
            diff = np.nanmean(c) - np.nanmean(r)
            self_diff = np.nanmean(p) - np.nanmean(c)
            se2 = 2 * np.sqrt(np.nanmean((c - p) ** 2) / n)
            ok = abs(diff) <= max(abs(self_diff), se2)
            print(f"{label:30s} {np.nanmean(r):8.3f} {np.nanmean(c):10.3f} {diff:+8.3f} "
                  f"{self_diff:+9.3f} {se2:7.3f}  {'ok' if ok else 'OUTSIDE'}")  # fmt: skip
        print(f"{'sailing':30s} {'ipopt':>8s} {b:>10s} {'rel diff':>8s} {'self':>9s}  bar")
        for key, label, bar in SAILING:
            r, c, p = col("ipopt", key), col(b, key), col(pert, key)
            if np.isnan(r).all():
                continue
            mr, mc, mp = np.nanmean(r), np.nanmean(c), np.nanmean(p)
            rel, rel_self = (mc - mr) / max(abs(mr), 1e-9), (mp - mc) / max(abs(mc), 1e-9)
            verdict = "-" if bar is None else ("ok" if abs(rel) <= bar else f"> {bar:.0%}")
            print(f"{label:30s} {mr:8.3f} {mc:10.3f} {rel:+8.1%} {rel_self:+9.1%}  {verdict}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="*", help="old mode: REFERENCE_DIR DIR [DIR ...]")
    ap.add_argument("--seeds", type=int, default=10, help="wind seeds 1..N (default 10)")
    ap.add_argument("--cut", type=float, default=None, help="simulate the first S seconds")
    ap.add_argument("--leg-s", type=float, default=None, help="every comb leg this long (s)")
    ap.add_argument("--backends", nargs="+", default=["rti", "rti-exact"])
    ap.add_argument("--perturb", type=float, default=1e-4, help="start faster by (m/s)")
    ap.add_argument("--out", default="out/solver-agreement", help="folder of the run metrics")
    args = ap.parse_args()
    if args.folders:
        if len(args.folders) < 2:
            ap.error("the old mode needs REFERENCE_DIR and at least one DIR")
        main_folders(args.folders[0], args.folders[1:])
        return
    if args.seeds < 1 or (args.cut is not None and args.cut <= 0) or (args.leg_s or 1) <= 0:
        ap.error("--seeds, --cut and --leg-s must be positive")
    report(gather(args), args)


if __name__ == "__main__":
    main()
