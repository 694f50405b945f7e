"""Tables of the WRSC campaigns (issue 16) from their ``campaign.csv``, by wind direction.

Run::

    sailnmpc sweep wrsc-fleet-race --out out/wrsc-fleet-race
    python benchmarks/wrsc_tables.py fleet out/wrsc-fleet-race/campaign.csv
    sailnmpc sweep wrsc-station-keeping --out out/wrsc-station-keeping
    python benchmarks/wrsc_tables.py station out/wrsc-station-keeping/campaign.csv
    python benchmarks/wrsc_tables.py spread out/wrsc-station-keeping/campaign.csv

The numbers are the runs' WRSC scores (``summary.json`` ``metrics.score``, flattened into the
campaign's ``score.*`` columns): fleet race, the marks reached, the elapsed time first mark to
last and its ratio to the polar's lower bound; station keeping, when the boat entered the
circle, Pc's distance from the centre and the radius holding 95 % of the window's samples;
``spread``, where that radius comes from, from the runs' ``timeseries.csv`` next to the
campaign: the samples' distance from Pc and the bow's angle off the wind through the window.
"""

from __future__ import annotations

import argparse
import csv
import statistics
from pathlib import Path

import numpy as np


def _by_wind(rows: list[dict[str, str]]) -> dict[float, list[dict[str, str]]]:
    out: dict[float, list[dict[str, str]]] = {}
    for r in rows:
        out.setdefault(float(r["wind.from_deg"]), []).append(r)
    return dict(sorted(out.items()))


def fleet(rows: list[dict[str, str]]) -> list[str]:
    """Markdown rows of the fleet race, then the distribution of elapsed / bound."""
    lines = [
        "| wind from (deg) | marks reached | elapsed (s) | lower bound (s) | elapsed / bound |",
        "|---|---|---|---|---|",
    ]
    ratios: list[float] = []
    for w, rs in _by_wind(rows).items():
        q = [float(r["score.elapsed_over_bound"]) for r in rs if r["score.elapsed_over_bound"]]
        ratios += q
        lines.append(
            f"| {w:g} | {' '.join(r['score.marks_reached'] for r in rs)} | "
            f"{' '.join(r['score.elapsed_s'] or '-' for r in rs)} | "
            f"{float(rs[0]['score.lower_bound_s']):.1f} | {' '.join(f'{x:.2f}' for x in q)} |"
        )
    done = sum(r["score.finished"] == "true" for r in rows)
    lines.append("")
    lines.append(f"all four marks in {done} of {len(rows)} runs")
    if ratios:
        lines.append(
            f"elapsed / bound (finished runs): min {min(ratios):.2f}, "
            f"median {statistics.median(ratios):.2f}, max {max(ratios):.2f}"
        )
    return lines


def station(rows: list[dict[str, str]]) -> list[str]:
    """Markdown rows of the station keeping, then the distribution of the 95 % radius."""
    lines = [
        "| wind from (deg) | entered (s) | Pc from centre (m) | 95 % radius (m) |",
        "|---|---|---|---|",
    ]
    radii: list[float] = []
    for w, rs in _by_wind(rows).items():
        radii += [float(r["score.radius_m"]) for r in rs]
        cells = [
            " ".join(f"{float(r[key]):.{digits}f}" for r in rs)
            for key, digits in (
                ("score.entered_s", 0),
                ("score.pc_offset_m", 2),
                ("score.radius_m", 2),
            )
        ]
        lines.append(f"| {w:g} | " + " | ".join(cells) + " |")
    valid = sum(r["score.valid"] == "true" for r in rows)
    lines.append("")
    lines.append(f"Pc within the circle in {valid} of {len(rows)} runs")
    lines.append(
        f"95 % radius: min {min(radii):.2f}, median {statistics.median(radii):.2f}, "
        f"max {max(radii):.2f} m"
    )
    return lines


def spread(rows: list[dict[str, str]], runs: Path) -> list[str]:
    """Markdown rows: over the runs, the range of the distance (m) of the window's 1 s samples
    from Pc and of the bow's angle off the wind (deg) at times through the window, then the
    median 95 % radius of the window without its first 20 s and the largest |roll| after the
    run's first 15 s (deg)."""
    times = (0, 15, 30, 45, 90, 150, 210, 270, 299)
    dist: list[list[float]] = []
    off: list[list[float]] = []
    late: list[float] = []
    roll: list[float] = []
    for r in rows:
        a = np.genfromtxt(runs / r["run_id"] / "timeseries.csv", delimiter=",", names=True)
        t0 = float(r["score.entered_s"])
        idx = np.searchsorted(a["t_s"], t0 + np.arange(300.0) - 1e-6)  # the 1 s samples
        n, e = a["x_m"][idx], a["y_m"][idx]
        d = np.hypot(n - n.mean(), e - e.mean())
        rel = np.angle(np.exp(1j * (a["psi_rad"][idx] - a["wind_from_rad"][idx])))
        roll.append(float(np.degrees(np.abs(a["phi_rad"][a["t_s"] >= 15.0]).max())))
        dist.append([float(d[k]) for k in times])
        off.append([abs(float(np.degrees(rel[k]))) for k in times])
        n20, e20 = n[20:], e[20:]
        late.append(float(np.quantile(np.hypot(n20 - n20.mean(), e20 - e20.mean()), 0.95)))
    lines = [
        "| window time (s) | " + " | ".join(str(k) for k in times) + " |",
        "|---" * (len(times) + 1) + "|",
    ]
    for label, vals in (("from Pc (m)", dist), ("off the wind (deg)", off)):
        cols = np.array(vals).T
        cells = [f"{c.min():.1f}-{c.max():.1f}" for c in cols]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append(
        f"95 % radius without the window's first 20 s: median {statistics.median(late):.2f} m"
    )
    lines.append(f"max |roll| after the first 15 s: {max(roll):.2f} deg")
    return lines


def main() -> None:
    """Print the table of one campaign."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("task", choices=("fleet", "station", "spread"))
    ap.add_argument("csv", type=Path)
    args = ap.parse_args()
    with args.csv.open() as fh:
        rows = list(csv.DictReader(fh))
    if args.task == "spread":
        print("\n".join(spread(rows, args.csv.parent / "runs")))
    else:
        print("\n".join(fleet(rows) if args.task == "fleet" else station(rows)))


if __name__ == "__main__":
    main()
