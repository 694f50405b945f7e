"""Upwind variants: speed made good to windward, along-track lag and one tack, before/after.

Run: ``python benchmarks/upwind_tack.py [--seeds 3] [--duration 400]``. Writes
``docs/upwind-variants.md`` (the table) and ``docs/tack-before-after.png`` (one tack of the
spec-literal controller beside the shipped one: heading, speed, sail, rudder, roll).

Each variant sails one upwind leg of the comb's second leg (0.5 m/s into the paper's
variable wind, corridor d = 10 m) from the close-hauled tack, and adds one deviation to the
previous row; the last row is what ``paper-comb`` ships. Metrics after the first 100 s:
mean / max |x_e|, max |y_e| (whole leg), tacks, speed made good to windward (m/s), max roll.
"""

from __future__ import annotations

import argparse
import copy
import tomllib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sailnmpc.api import simulate_scenario, summarize  # noqa: E402
from sailnmpc.scenarios.build import shipped_scenarios  # noqa: E402
from sailnmpc.scenarios.schema import parse_scenario  # noqa: E402

PAPER_P = [5.0, 0.0, 0.0, 0.0, 5.0, 16.0, 0.0, 0.0]


def shipped() -> dict:
    """The decoded ``paper-comb`` scenario (its controller and guidance are the last row)."""
    return tomllib.loads(shipped_scenarios()["paper-comb"].read_text())


def variants() -> list[tuple[str, dict, dict]]:
    """(label, controller overrides, guidance overrides), cumulative."""
    spec = (
        {"P": PAPER_P, "R": PAPER_P, "nogo_resume": "crossing"},
        {"tack_lead_s": 0.0, "k4": 0.05, "polar_margin": 0.9},
    )
    rows = [("spec as written (paper weights, [A13] literal)", *spec)]
    c, g = copy.deepcopy(spec)
    ship_c, ship_g = shipped()["controller"], shipped()["guidance"]
    c["nogo_resume"] = "outside"
    rows.append(("+ no-go constraint back only outside the zone", dict(c), dict(g)))
    c["P"], c["R"] = ship_c["P"], ship_c["R"]
    rows.append((f"+ yaw-rate weight {ship_c['P'][3]:g}", dict(c), dict(g)))
    g["tack_lead_s"] = ship_g["tack_lead_s"]
    rows.append((f"+ tack on y_e predicted {ship_g['tack_lead_s']:g} s ahead", dict(c), dict(g)))
    g["k4"], g["polar_margin"] = ship_g["k4"], ship_g["polar_margin"]
    label = f"+ k4 = {ship_g['k4']:g}, U_max = {ship_g['polar_margin']:g} x polar (shipped)"
    rows.append((label, dict(c), dict(g)))
    return rows


def scenario(duration: float, seed: int, ctrl: dict, guid: dict):
    data = shipped()
    data["scenario"].update({"duration_s": duration, "seed": seed})
    data["initial"] = {"u_mps": 1.0, "heading_deg": 50.0, "sail_deg": -24.0}
    data["reference"]["legs"] = [{"duration_s": duration, "speed_mps": 0.5, "course_deg": 0.0}]
    data["controller"].update(ctrl)
    data["guidance"].update(guid)
    return parse_scenario(data, "upwind-variant")


def measure(result, metrics: dict) -> dict[str, float]:
    t = result.t_s
    late = t >= 100.0
    xe = np.abs(result["x_e_m"])
    return {
        "xe_mean": float(np.mean(xe[late])),
        "xe_max": float(np.max(xe[late])),
        "ye_max": float(np.max(np.abs(result["y_e_m"]))),
        "tacks": float(metrics["legs"][0]["tacks"]),
        "smg": float((result["x_m"][-1] - result["x_m"][0]) / (t[-1] - t[0])),
        "roll": float(metrics["max_abs_roll_deg"]),
    }


def tack_window(result, index: int = 3, before_s: float = 3.0, after_s: float = 25.0):
    tack = result["tack"]
    switches = np.flatnonzero(tack[1:] != tack[:-1]) + 1
    k = switches[min(index, len(switches) - 1)]
    t = result.t_s
    mask = (t >= t[k] - before_s) & (t <= t[k] + after_s)
    return t[mask] - t[k], mask


def tack_figure(before, after, path: Path) -> None:
    fig, ax = plt.subplots(5, 1, figsize=(8, 10), sharex=True)
    for label, res in (("spec as written", before), ("shipped", after)):
        tt, m = tack_window(res)
        ax[0].plot(tt, np.degrees(np.unwrap(res["psi_rad"][m])), label=label)
        ax[1].plot(tt, res["u_mps"][m], label=label)
        ax[2].plot(tt, np.degrees(res["delta_s_rad"][m]), label=label)
        ax[3].plot(tt, np.degrees(res["delta_r_rad"][m]), label=label)
        ax[4].plot(tt, np.degrees(res["phi_rad"][m]), label=label)
    for a, name in zip(ax, ("heading (deg)", "u (m/s)", "sail (deg)", "rudder (deg)",
                            "roll (deg)"), strict=True):  # fmt: skip
        a.set_ylabel(name)
        a.legend(fontsize=8, loc="best")
    ax[0].set_title("one tack (the 4th) on the upwind leg, t = 0 at the tack command")
    ax[-1].set_xlabel("t - t_tack (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--duration", type=float, default=400.0)
    ap.add_argument("--docs", default=str(Path(__file__).resolve().parents[1] / "docs"))
    args = ap.parse_args()
    docs = Path(args.docs)
    docs.mkdir(parents=True, exist_ok=True)
    lines = [
        "| variant (cumulative) | mean \\|x_e\\| m | max \\|x_e\\| m | max \\|y_e\\| m | tacks "
        "| speed made good m/s | max roll deg |",
        "|---|---|---|---|---|---|---|",
    ]
    kept = {}
    for i, (label, ctrl, guid) in enumerate(variants()):
        rows = []
        for seed in range(1, args.seeds + 1):
            scen = scenario(args.duration, seed, ctrl, guid)
            res = simulate_scenario(scen)
            rows.append(measure(res, summarize(scen, res)["metrics"]))
            if seed == 1 and i in (0, len(variants()) - 1):
                kept[i] = res
        cell = {k: (min(r[k] for r in rows), max(r[k] for r in rows)) for k in rows[0]}

        def rng(k: str, fmt: str = ".2f", cell: dict = cell) -> str:
            lo, hi = cell[k]
            return f"{lo:{fmt}}" if abs(hi - lo) < 5e-3 else f"{lo:{fmt}}-{hi:{fmt}}"

        lines.append(
            f"| {label} | {rng('xe_mean')} | {rng('xe_max')} | {rng('ye_max')} "
            f"| {rng('tacks', '.0f')} | {rng('smg', '.3f')} | {rng('roll', '.1f')} |"
        )
        print(lines[-1], flush=True)
    header = (
        f"Upwind leg, 0.5 m/s into the paper's variable wind, d = 10 m, {args.duration:.0f} s, "
        f"seeds 1-{args.seeds} (ranges over seeds); paper: mean 1.75 m, max 3.28 m.\n"
        f"Generated by `python benchmarks/upwind_tack.py --seeds {args.seeds} "
        f"--duration {args.duration:.0f}`.\n\n"
    )
    (docs / "upwind-variants.md").write_text(header + "\n".join(lines) + "\n")
    tack_figure(kept[0], kept[len(variants()) - 1], docs / "tack-before-after.png")
    print(f"wrote {docs / 'upwind-variants.md'}, {docs / 'tack-before-after.png'}")


if __name__ == "__main__":
    main()
