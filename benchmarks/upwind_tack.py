"""Upwind variants: speed made good to windward, along-track lag and one tack, before/after.

Run: ``python benchmarks/upwind_tack.py [--seeds 3] [--workers 2]``. Writes
``docs/upwind-variants.md`` (the table) and ``docs/tack-before-after.png`` (one tack of the
spec-literal controller beside the shipped one: heading, speed, sail, rudder, roll).

Each variant sails the first two legs of ``paper-comb`` (2000 s: the reach, the corner, then
the upwind leg at 0.5 m/s into the paper's variable wind, corridor d = 10 m) and adds one
deviation to the previous row; the last row is what ``paper-comb`` ships. Metrics of leg 2
after its first 100 s (the acceptance window): mean / max |x_e|, speed made good along the
leg (m/s); over the whole leg: max |y_e| and tacks; max roll over the run.
"""

from __future__ import annotations

import argparse
import copy
import tomllib
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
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
        {"tack_lead_s": 0.0, "k4": 0.05, "polar_margin": 0.9, "corner_tack_s": 0.0}
        | {"corner_lead_s": 0.0, "zigzag_speed_floor": 0.0, "los_lead_s": 0.0}
        | {"corner_plan_s": 0.0, "denom_eps_m2": 1e-3},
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
    label = f"+ k4 = {ship_g['k4']:g}, U_max = {ship_g['polar_margin']:g} x polar"
    rows.append((label, dict(c), dict(g)))
    g["corner_tack_s"] = ship_g["corner_tack_s"]
    rows.append((f"+ last tack timed for the corner ({g['corner_tack_s']:g} s)", dict(c), dict(g)))
    g["corner_lead_s"] = ship_g["corner_lead_s"]
    label = f"+ steer by the next leg {g['corner_lead_s']:g} s before a corner"
    rows.append((label, dict(c), dict(g)))
    g["zigzag_speed_floor"] = ship_g["zigzag_speed_floor"]
    label = f"+ zigzag speed floor {g['zigzag_speed_floor']:g} x U_max"
    rows.append((label, dict(c), dict(g)))
    g["los_lead_s"] = ship_g["los_lead_s"]
    label = f"+ LOS on y_e predicted {g['los_lead_s']:g} s ahead"
    rows.append((label, dict(c), dict(g)))
    g["corner_plan_s"], g["denom_eps_m2"] = ship_g["corner_plan_s"], ship_g["denom_eps_m2"]
    label = f"+ arrival planner {g['corner_plan_s']:g} s, speed-law guard (shipped)"
    rows.append((label, dict(c), dict(g)))
    return rows


def scenario(seed: int, ctrl: dict, guid: dict):
    data = shipped()
    data["scenario"].update({"duration_s": 2000.0, "seed": seed})
    data["controller"].update(ctrl)
    data["guidance"].update(guid)
    return parse_scenario(data, "upwind-variant")


FIGURE_COLUMNS = ("t_s", "tack", "psi_rad", "u_mps", "delta_s_rad", "delta_r_rad", "phi_rad")


def measure(task: tuple[int, int, dict, dict]) -> tuple[int, int, dict, dict | None]:
    """Run one (variant, seed); returns its leg-2 metrics and, for seed 1, the columns of
    the tack figure."""
    i, seed, ctrl, guid = task
    scen = scenario(seed, ctrl, guid)
    res = simulate_scenario(scen)
    m = summarize(scen, res)["metrics"]
    leg = m["legs"][1]
    row = {
        "xe_mean": leg["x_e_settled_mean_m"],
        "xe_max": leg["x_e_settled_max_m"],
        "ye_max": leg["y_e_max_m"],
        "tacks": float(leg["tacks"]),
        "smg": leg["made_good_mps"],
        "roll": float(m["max_abs_roll_deg"]),
    }
    cols = {k: np.asarray(res[k]) if k != "t_s" else res.t_s for k in FIGURE_COLUMNS}
    return i, seed, row, (cols if seed == 1 else None)


def tack_window(result, index: int = 4, before_s: float = 3.0, after_s: float = 25.0):
    tack = result["tack"]
    switches = np.flatnonzero(tack[1:] != tack[:-1]) + 1  # the first is the leg-2 entry
    k = switches[min(index, len(switches) - 1)]
    t = result["t_s"]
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
    ax[0].set_title("one tack (the 4th of leg 2), t = 0 at the tack command")
    ax[-1].set_xlabel("t - t_tack (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--docs", default=str(Path(__file__).resolve().parents[1] / "docs"))
    args = ap.parse_args()
    docs = Path(args.docs)
    docs.mkdir(parents=True, exist_ok=True)
    rows = variants()
    seeds = range(1, args.seeds + 1)
    tasks = [(i, seed, c, g) for i, (_, c, g) in enumerate(rows) for seed in seeds]
    found: dict[int, list[dict]] = {i: [] for i in range(len(rows))}
    kept = {}
    with ProcessPoolExecutor(args.workers, mp_context=get_context("spawn")) as pool:
        for i, _seed, row, cols in pool.map(measure, tasks):
            found[i].append(row)
            if cols is not None:
                kept[i] = cols
    lines = [
        "| variant (cumulative) | mean \\|x_e\\| m | max \\|x_e\\| m | max \\|y_e\\| m | tacks "
        "| speed made good m/s | max roll deg |",
        "|---|---|---|---|---|---|---|",
    ]
    for i, (label, _, _) in enumerate(rows):
        cell = {k: (min(r[k] for r in found[i]), max(r[k] for r in found[i])) for k in found[i][0]}

        def rng(k: str, fmt: str = ".2f", cell: dict = cell) -> str:
            lo, hi = cell[k]
            return f"{lo:{fmt}}" if abs(hi - lo) < 5e-3 else f"{lo:{fmt}}-{hi:{fmt}}"

        lines.append(
            f"| {label} | {rng('xe_mean')} | {rng('xe_max')} | {rng('ye_max')} "
            f"| {rng('tacks', '.0f')} | {rng('smg', '.3f')} | {rng('roll', '.1f')} |"
        )
        print(lines[-1], flush=True)
    header = (
        "paper-comb legs 1-2 (2000 s), leg 2 = 0.5 m/s into the paper's variable wind, "
        f"d = 10 m; x_e and speed made good after the leg's first 100 s; seeds 1-{args.seeds} "
        "(ranges over seeds); paper: mean 1.75 m, max 3.28 m.\n"
        f"Generated by `python benchmarks/upwind_tack.py --seeds {args.seeds}`.\n\n"
    )
    (docs / "upwind-variants.md").write_text(header + "\n".join(lines) + "\n")
    tack_figure(kept[0], kept[len(rows) - 1], docs / "tack-before-after.png")
    print(f"wrote {docs / 'upwind-variants.md'}, {docs / 'tack-before-after.png'}")


if __name__ == "__main__":
    main()
