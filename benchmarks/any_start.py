"""Set-points and course changes from any start (issue 14 acceptance), pass/fail tables.

Run::

    python benchmarks/any_start.py setpoints [--grid lean|medium|full] [--wind-speed 12]
        [--set KEY=VALUE ...] [--wind-kind constant|paper-variable] [--h0 DEG ...]
    python benchmarks/any_start.py courses [--set KEY=VALUE ...]

Every run is a scenario built through the schema (:func:`parse_scenario` on a dict) and run
with the public API, one process. ``--set`` overrides a ``[controller]`` key (TOML value).

Set-points: initial headings every 45 deg (u0 = 0.5 m/s, wing and rudder at 0) towards desired
headings every 15 deg from 50 to 310 deg off the wind (``--grid lean``: a subset), u_d = 1 m/s,
constant wind and the paper's variable wind, from two directions. A run passes when over
t = 100-150 s mean |heading error| <= 1 deg and mean |u - u_d| <= 0.05 m/s (at 8 / 16 m/s and
u_d beyond the polar: speed >= 90 % of the polar's), no u < 0 after 30 s and |roll| <= 25 deg
after 15 s; a run that capsizes (``plant.capsize_deg``) or diverges fails as such.

Course changes: steady sailing, then a new heading every 60 s (tacks and gybes); each change
passes when heading within 2 deg and speed within 0.1 m/s of the target (held 5 s) are
reached within 40 s, and the run when |roll| <= 25 deg throughout.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import tomllib
from dataclasses import dataclass

import numpy as np

from sailnmpc.api import simulate_scenario
from sailnmpc.scenarios.schema import parse_scenario
from sailnmpc.sim.log import Outcome

ROLL_MAX_DEG = 25.0


def wrap_deg(a: np.ndarray) -> np.ndarray:
    """Wrap degrees to [-180, 180)."""
    return np.remainder(np.asarray(a) + 180.0, 360.0) - 180.0


def scenario(
    name: str,
    heading0_deg: float,
    schedule: list[tuple[float, float, float]],
    wind_kind: str,
    wind_speed: float,
    wind_from_deg: float,
    duration_s: float,
    controller: dict,
    seed: int = 1,
    initial: dict | None = None,
) -> dict:
    """A set-point scenario as the decoded TOML mapping (degrees, as people write it)."""
    init = {"u_mps": 0.5, "heading_deg": heading0_deg}
    init.update(initial or {})
    return {
        "scenario": {"name": name, "duration_s": duration_s, "seed": seed},
        "initial": init,
        "wind": {"kind": wind_kind, "speed_mps": wind_speed, "from_deg": wind_from_deg},
        "reference": {
            "kind": "setpoints",
            "schedule": [{"t_s": t, "u_mps": u, "heading_deg": h} for t, u, h in schedule],
        },
        "controller": {"kind": "nmpc", **controller},
    }


@dataclass(frozen=True)
class Case:
    heading0: float  # deg, relative to the wind's from-direction
    course: float  # deg off the wind
    wind_kind: str
    wind_speed: float
    wind_from: float


def polar_speed(cache: dict, wind_speed: float, twa_deg: float) -> float:
    """The boat's polar speed (m/s) at ``twa_deg`` off the wind (polar cached per speed)."""
    if wind_speed not in cache:
        from sailnmpc.model.params import BOAT_PRESETS, Limits
        from sailnmpc.model.polar import compute_polar

        cache[wind_speed] = compute_polar(BOAT_PRESETS["seagull"](), Limits(), wind_speed)
    return float(cache[wind_speed].speed_at(math.radians(twa_deg)))


def run_setpoint(case: Case, controller: dict, polars: dict) -> dict:
    """One set-point run; returns its metrics and verdict."""
    h0 = case.wind_from + case.heading0
    hd = case.wind_from + case.course
    data = scenario(
        "any-start",
        h0,
        [(0.0, 1.0, hd)],
        case.wind_kind,
        case.wind_speed,
        case.wind_from,
        150.0,
        controller,
    )
    t0 = time.perf_counter()
    res = simulate_scenario(parse_scenario(data))
    wall = time.perf_counter() - t0
    t = res["t_s"]
    u = res["u_mps"]
    err = wrap_deg(np.degrees(res["psi_rad"]) - hd)
    roll = np.degrees(res["phi_rad"])
    if res.outcome is not Outcome.COMPLETED:  # capsized or diverged: nothing to judge
        return {
            "case": case, "mean_err_deg": math.nan, "mean_u": math.nan,
            "polar": polar_speed(polars, case.wind_speed, case.course),
            "max_roll_deg": math.nan, "max_roll_all_deg": float(np.max(np.abs(roll))),
            "ds_end_deg": math.nan, "fails": [res.outcome.value], "wall_s": wall,
            "solve_ms_p50": float(np.median(res["solve_time_s"]) * 1e3),
        }  # fmt: skip
    win = t >= 100.0 - 1e-9
    mean_err = float(np.mean(np.abs(err[win])))
    mean_u = float(np.mean(u[win]))
    mean_du = float(np.mean(np.abs(u[win] - 1.0)))
    polar = polar_speed(polars, case.wind_speed, case.course)
    reachable = polar >= 1.0
    speed_ok = mean_du <= 0.05 if reachable else mean_u >= 0.9 * polar
    u_neg = bool(np.any(u[t >= 30.0] < 0.0))
    max_roll = float(np.max(np.abs(roll[t >= 15.0])))
    ds_end = float(np.degrees(np.mean(res["delta_s_rad"][win])))
    fails = []
    if mean_err > 1.0:
        fails.append("heading")
    if not speed_ok:
        fails.append("speed")
    if u_neg:
        fails.append("u<0")
    if max_roll > ROLL_MAX_DEG:
        fails.append("roll")
    return {
        "case": case,
        "mean_err_deg": mean_err,
        "mean_u": mean_u,
        "polar": polar,
        "max_roll_deg": max_roll,
        "max_roll_all_deg": float(np.max(np.abs(roll))),
        "ds_end_deg": ds_end,
        "fails": fails,
        "wall_s": wall,
        "solve_ms_p50": float(np.median(res["solve_time_s"]) * 1e3),
    }


def setpoint_cases(grid: str, wind_speed: float = 12.0) -> list[Case]:
    """The set-point grid: ``full`` is the issue's acceptance, ``lean`` a quick subset;
    ``medium`` and ``lean`` at ``wind_speed`` (m/s)."""
    if grid == "full":
        h0s = list(range(0, 360, 45))
        courses = list(range(50, 311, 15))
        winds = [(k, s, f) for s in (12.0, 8.0, 16.0) for k in ("constant", "paper-variable")
                 for f in (0.0, 90.0)]  # fmt: skip
    elif grid == "medium":
        h0s = list(range(0, 360, 45))
        courses = list(range(50, 311, 30))
        winds = [("constant", wind_speed, 0.0), ("paper-variable", wind_speed, 90.0)]
    else:
        h0s = [0, 90, 180, 270]
        courses = [60, 90, 135, 180, 225, 270]
        winds = [("constant", wind_speed, 0.0)]
    return [Case(h, c, *w) for w in winds for h in h0s for c in courses]


def parse_sets(items: list[str]) -> dict:
    """``KEY=VALUE`` pairs (TOML values; dotted keys for sub-tables such as
    ``sail_side.enabled=false``) into a ``[controller]`` mapping."""
    out: dict = {}
    for item in items:
        key, _, value = item.partition("=")
        *path, last = key.strip().split(".")
        table = out
        for part in path:
            table = table.setdefault(part, {})
        table[last] = tomllib.loads(f"v = {value}")["v"]
    return out


def main_setpoints(args: argparse.Namespace) -> int:
    controller = parse_sets(args.set)
    cases = [
        c
        for c in setpoint_cases(args.grid, args.wind_speed)
        if (args.wind_kind is None or c.wind_kind == args.wind_kind)
        and (args.h0 is None or c.heading0 in args.h0)
    ]
    polars: dict = {}
    rows = []
    print(f"# set-points, grid {args.grid}, controller {controller or 'defaults'}", flush=True)
    hdr = "wind        V  from  h0  course  |err|  u_mean  polar  roll15  roll  ds_end  fails"
    print(hdr, flush=True)
    for case in cases:
        r = run_setpoint(case, controller, polars)
        rows.append(r)
        print(
            f"{case.wind_kind[:10]:10s} {case.wind_speed:4.0f} {case.wind_from:5.0f}"
            f" {case.heading0:4.0f} {case.course:6.0f} {r['mean_err_deg']:6.2f}"
            f" {r['mean_u']:7.3f} {r['polar']:6.3f} {r['max_roll_deg']:6.1f}"
            f" {r['max_roll_all_deg']:5.1f} {r['ds_end_deg']:7.1f}"
            f"  {','.join(r['fails']) or 'pass'}",
            flush=True,
        )
    n_fail = sum(1 for r in rows if r["fails"])
    print(f"\nPASS {len(rows) - n_fail} / {len(rows)}  (FAIL {n_fail})")
    ends = [o.value for o in Outcome if o is not Outcome.COMPLETED]
    for key in ("heading", "speed", "u<0", "roll", *ends):
        print(f"  failing {key}: {sum(1 for r in rows if key in r['fails'])}")
    walls = [r["wall_s"] for r in rows]
    print(f"  wall per 150 s run: median {np.median(walls):.1f} s; "
          f"solve median {np.median([r['solve_ms_p50'] for r in rows]):.2f} ms")  # fmt: skip
    return 0 if n_fail == 0 else 1


#: course sequence (deg off the wind), a new heading every 60 s: gybes 135 -> 225 -> 135,
#: luffing up 135 -> 60, tacks 60 -> 300 -> 60, bearing away, gybes 150 -> 240 -> 110, a tack
COURSES = (135.0, 225.0, 135.0, 60.0, 300.0, 60.0, 150.0, 240.0, 110.0, 300.0)
LEG_S = 60.0
SETTLE_S = 40.0


def steady_initial(
    course: float, wind_kind: str, wind_from: float, controller: dict, seed: int
) -> dict:
    """The state after 100 s on ``course`` from a standing start: "steady sailing"."""
    hd = wind_from + course
    data = scenario("lead-in", hd, [(0.0, 1.0, hd)], wind_kind, 12.0, wind_from, 100.0,
                    controller, seed=seed)  # fmt: skip
    res = simulate_scenario(parse_scenario(data))
    x = res.final_state
    d = math.degrees
    return {
        "u_mps": float(x[0]), "v_mps": float(x[1]), "roll_rate_degps": d(x[2]),
        "yaw_rate_degps": d(x[3]), "roll_deg": d(x[4]), "heading_deg": d(x[5]),
        "sail_deg": d(x[8]), "rudder_deg": d(x[9]),
    }  # fmt: skip


def run_courses(wind_kind: str, wind_from: float, controller: dict, seed: int = 1) -> list:
    """One course-change run; per change: (from, to, settle time or NaN, max roll)."""
    init = steady_initial(COURSES[0], wind_kind, wind_from, controller, seed)
    sched = [(i * LEG_S, 1.0, wind_from + c) for i, c in enumerate(COURSES)]
    data = scenario("courses", 0.0, sched, wind_kind, 12.0, wind_from,
                    LEG_S * len(COURSES), controller, seed=seed, initial=init)  # fmt: skip
    res = simulate_scenario(parse_scenario(data))
    t, u = res["t_s"], res["u_mps"]
    roll = np.abs(np.degrees(res["phi_rad"]))
    rows = []
    for i in range(1, len(COURSES)):
        t0 = i * LEG_S
        w = (t >= t0 - 1e-9) & (t < t0 + LEG_S - 1e-9)
        err = np.abs(wrap_deg(np.degrees(res["psi_rad"][w]) - (wind_from + COURSES[i])))
        ok = (err <= 2.0) & (np.abs(u[w] - 1.0) <= 0.1)
        bad = np.nonzero(~ok)[0]
        # settled: inside both bands from that sample to the end of the leg
        k = 0 if bad.size == 0 else bad[-1] + 1
        settle = t[w][k] - t0 if k < ok.size else math.nan
        rows.append((COURSES[i - 1], COURSES[i], settle, float(np.max(roll[w]))))
    return rows


def main_courses(args: argparse.Namespace) -> int:
    controller = parse_sets(args.set)
    print(f"# course changes every {LEG_S:g} s, controller {controller or 'defaults'}")
    print("wind        from  seed  change      settle_s  max_roll  verdict", flush=True)
    n = n_fail = 0
    for kind, wind_from in (("constant", 0.0), ("constant", 90.0),
                            ("paper-variable", 0.0), ("paper-variable", 90.0)):  # fmt: skip
        for seed in (1, 2) if kind == "paper-variable" else (1,):
            for a, b, settle, roll in run_courses(kind, wind_from, controller, seed):
                ok = settle <= SETTLE_S and roll <= ROLL_MAX_DEG
                n += 1
                n_fail += not ok
                verdict = "pass" if ok else "FAIL"
                print(f"{kind[:10]:10s} {wind_from:5.0f} {seed:5d}  {a:3.0f} -> {b:3.0f}"
                      f"  {settle:8.1f}  {roll:8.1f}  {verdict}", flush=True)  # fmt: skip
    print(f"\nPASS {n - n_fail} / {n}  (FAIL {n_fail})")
    return 0 if n_fail == 0 else 1


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    sp = sub.add_parser("setpoints")
    sp.add_argument("--grid", choices=("lean", "medium", "full"), default="lean")
    sp.add_argument("--wind-speed", type=float, default=12.0, help="mean wind (m/s), not full")
    sp.add_argument("--set", action="append", default=[])
    sp.add_argument("--wind-kind", choices=("constant", "paper-variable"), default=None,
                    help="only the runs in this wind")  # fmt: skip
    sp.add_argument("--h0", type=float, nargs="+", default=None,
                    help="only these initial headings (deg off the wind)")  # fmt: skip
    cp = sub.add_parser("courses")
    cp.add_argument("--set", action="append", default=[])
    args = ap.parse_args()
    if args.what == "setpoints":
        return main_setpoints(args)
    return main_courses(args)


if __name__ == "__main__":
    sys.exit(main())
