"""Table 9 of the comb with the real-time back-end beside the IPOPT reference, seed by seed.

Run: ``python benchmarks/solver_agreement.py REFERENCE_DIR DIR [DIR ...]`` where each folder
is the ``--out`` of ``sailnmpc sweep paper-comb-seeds`` (the reference e.g. with ``--set
controller.solver=ipopt``). A folder of the *same* solver with a perturbed start, e.g. ``--set
initial.u_mps=0.5001``, measures how far two runs drift apart by themselves (the closed loop
is sensitive to the tack phase). Prints, per Table 9 metric, the seed mean of the reference
and of each folder, the relative difference of the seed means, the largest per-seed
difference and the number of seeds within the issue's bar (5 % or 0.1 m). No timing: the
agreement is a property of the trajectories.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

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
#: a tack lasts while the heading is within this angle of the wind (deg; close-hauled is 50)
TACK_DEG = 40.0


def _get(metrics: dict, path: str) -> float:
    """A flattened campaign metric (``legs.2.tacks``...)."""
    return float(metrics[path])


def load(folder: str) -> dict[int, dict]:
    """Per-seed metrics of one sweep folder (ok runs only)."""
    data = json.loads((Path(folder) / "campaign.json").read_text())
    return {r["seed"]: r["metrics"] for r in data["runs"] if r["status"] == "ok"}


def leg2_sailing(folder: str, seed: int) -> tuple[float, float]:
    """Mean surge speed (m/s) on leg 2 (1000-2000 s) and mean tack duration (s): the
    contiguous time around each change of side with the heading within ``TACK_DEG`` of the
    leg's mean wind direction, from a run's ``timeseries.csv`` (NaN without one)."""
    path = Path(folder) / "runs" / f"seed={seed}" / "timeseries.csv"
    if not path.is_file():
        return math.nan, math.nan
    cols = ("t_s", "u_mps", "psi_rad", "wind_from_rad")
    with path.open() as fh:
        names = fh.readline().strip().split(",")
    use = [names.index(c) for c in cols]
    t, u, psi, wind = np.loadtxt(path, delimiter=",", skiprows=1, usecols=use, unpack=True)
    leg = (t >= 1000.0) & (t < 2000.0)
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


def within(a: float, b: float) -> bool:
    """The issue's bar: within 5 % or 0.1 (m; tacks: 5 %)."""
    return abs(a - b) <= max(0.05 * abs(b), 0.1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("reference", help="sweep folder of the reference (e.g. IPOPT)")
    ap.add_argument("folders", nargs="+", help="sweep folders compared with the reference")
    args = ap.parse_args()
    ref = load(args.reference)
    cols = [(Path(o).name, load(o)) for o in args.folders]
    seeds = sorted(set(ref).intersection(*[set(c) for _, c in cols]))
    print(f"seeds {seeds}; reference {Path(args.reference).name}")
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
    folders = [(Path(args.reference).name, args.reference)]
    folders += [(Path(o).name, o) for o in args.folders]
    print(f"leg 2, seed means: surge speed (m/s), tack duration (s, heading < {TACK_DEG:g} deg)")
    for name, folder in folders:
        stats = np.array([leg2_sailing(folder, s) for s in seeds])
        u, tack = np.nanmean(stats[:, 0]), np.nanmean(stats[:, 1])
        print(f"  {name:20s} u {u:.3f}  tack {tack:.1f}")


if __name__ == "__main__":
    main()
