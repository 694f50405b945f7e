"""Where the fleet race's time goes (issue 16): the turns at the marks against the straight
sailing, per wind direction, from a ``wrsc-fleet-race`` campaign's run folders.

Run::

    sailnmpc sweep wrsc-fleet-race --out out/wrsc-fleet-race
    python benchmarks/fleet_turns.py out/wrsc-fleet-race

For every timed leg (A-B, B-C, C-D) of every run, the *turn* is the time from the arrival at
the leg's first mark until the heading first stays within 15 deg of the commanded one for 3 s;
the rest of the leg is *straight*. The table gives, per wind direction (all seeds), the median
turn per rounding, the runs' summed turns, the slack the issue's bars leave over the polar's
lower bound (0.35 x and 0.6 x the bound) and the largest yaw rate sailed. The lower bound has
no turns in it: a course whose three turns take longer than the slack cannot meet the bar
however fast the straight legs are sailed (the boat does make some way while it turns).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from pathlib import Path

import numpy as np

SETTLE_RAD = math.radians(15.0)
HOLD_S = 3.0


def _leg_turns(run: Path) -> tuple[float, list[float], float, float]:
    """(wind from deg, the turn (s) of each timed leg, the bound (s), max |yaw rate| deg/s)."""
    summary = json.loads((run / "summary.json").read_text())
    marks = summary["metrics"]["mission"]["marks"]
    bound = float(summary["metrics"]["score"]["lower_bound_s"])
    cols = ("t_s", "psi_rad", "psi_ref_rad", "r_radps")
    data = np.genfromtxt(run / "timeseries.csv", delimiter=",", names=True, usecols=cols)
    t = data["t_s"]
    err = np.abs(np.remainder(data["psi_rad"] - data["psi_ref_rad"] + math.pi, 2 * math.pi))
    settled = np.abs(err - math.pi) < SETTLE_RAD
    dt = float(t[1] - t[0])
    hold = max(int(round(HOLD_S / dt)), 1)
    turns = []
    for a, b in zip(marks, marks[1:], strict=False):
        if a["arrival_s"] is None or b["arrival_s"] is None:
            continue
        idx = np.flatnonzero((t >= a["arrival_s"]) & (t < b["arrival_s"]))
        end = float(b["arrival_s"])
        for k in range(len(idx)):
            if settled[idx[k] : idx[k] + hold].all():
                end = float(t[idx[k]])
                break
        turns.append(end - float(a["arrival_s"]))
    wind = float(json.loads((run / "summary.json").read_text())["scenario"]["wind"]["from_deg"])
    return wind, turns, bound, float(np.degrees(np.abs(data["r_radps"])).max())


def main() -> None:
    """Print the table (markdown) for the campaign folder given."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="the campaign's --out folder")
    args = ap.parse_args()
    by: dict[float, list[tuple[list[float], float, float]]] = {}
    for run in sorted((args.out / "runs").iterdir()):
        if (run / "summary.json").is_file():
            wind, turns, bound, rmax = _leg_turns(run)
            by.setdefault(wind, []).append((turns, bound, rmax))
    print(
        "| wind from (deg) | turn per rounding, median (s) | turns per run (s) "
        "| slack 0.35 x / 0.6 x bound (s) | max yaw rate (deg/s) |"
    )
    print("|---|---|---|---|---|")
    for wind, rows in sorted(by.items()):
        per = [x for turns, _, _ in rows for x in turns]
        sums = " ".join(f"{sum(turns):.0f}" for turns, _, _ in rows)
        bound = rows[0][1]
        rmax = max(r for _, _, r in rows)
        print(
            f"| {wind:g} | {statistics.median(per):.1f} | {sums} | "
            f"{0.35 * bound:.0f} / {0.6 * bound:.0f} | {rmax:.0f} |"
        )


if __name__ == "__main__":
    main()
