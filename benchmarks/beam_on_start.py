"""How far a beam-on start with the wing at 0 heels, whatever the controller does.

The boat starts at u0 = 0.5 m/s, beam-on (heading 90 deg: wind on the port beam, or 270 deg:
on the starboard beam), wind from the north, wing and rudder at 0, roll and rates at 0.

1. Open loop: the wing eased at its full 10 deg/s towards +90 or -90 deg with the rudder
   slewed to -30, 0 or +30 deg, the capsize stop lifted (``plant.capsize_deg = 180``) so the
   whole roll history shows (six moves, through the public API).
2. Optimal control (the default; ``--no-ocp`` skips it): over the first ``--horizon``
   seconds, the wing and rudder rates of every 0.1 s sample that minimise the peak |roll|
   subject to the plant's own discrete dynamics and the rate and angle limits of paper
   Table 1 (:func:`sailnmpc.analysis.heel_bound.least_peak_roll`: IPOPT from each of the six
   moves as initial guess, the optimum replayed through the plant). Its value is the least
   peak *any* controller within Table 1 can reach from this start. ``--wind paper-variable
   --seed 1 2 3`` uses the wind samples that scenario's wind model gives from t = 0::

    python benchmarks/beam_on_start.py --wind-speed 12 16
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from sailnmpc.analysis.heel_bound import EASES, least_peak_roll  # noqa: E402
from sailnmpc.api import simulate_scenario  # noqa: E402
from sailnmpc.core.state import N_SIM_STATE, S  # noqa: E402
from sailnmpc.core.types import WindSample  # noqa: E402
from sailnmpc.model.params import BOAT_PRESETS, Limits, PlantConfig  # noqa: E402
from sailnmpc.scenarios.schema import parse_scenario  # noqa: E402


def open_loop_run(
    wind_speed: float,
    sail_deg: float,
    rudder_deg: float,
    heading_deg: float,
    wind_kind: str = "constant",
    seed: int = 1,
    duration_s: float = 10.0,
) -> dict:
    """One open-loop ease through the public API (capsize stop lifted): its result columns."""
    data = {
        "scenario": {"name": "beam-on", "duration_s": duration_s, "seed": seed},
        "initial": {"u_mps": 0.5, "heading_deg": heading_deg},
        "wind": {"kind": wind_kind, "speed_mps": wind_speed, "from_deg": 0.0},
        "plant": {"capsize_deg": 180.0},
        "controller": {"kind": "open-loop", "sail_deg": sail_deg, "rudder_deg": rudder_deg},
    }
    return simulate_scenario(parse_scenario(data, "beam-on"), Path("."))


def peak_roll_deg(res: dict) -> tuple[float, float]:
    """Peak |roll| (deg) of a run and its time (s)."""
    roll = np.degrees(np.abs(res["phi_rad"]))
    k = int(np.argmax(roll))
    return float(roll[k]), float(res["t_s"][k])


def wind_samples(wind_speed: float, wind_kind: str, seed: int, n: int) -> list[WindSample]:
    """The ``n`` wind samples the plant sees from t = 0 (the scenario's own wind model)."""
    res = open_loop_run(wind_speed, 0.0, 0.0, 90.0, wind_kind, seed, n * 0.1)
    speeds, froms = res["wind_speed_mps"], res["wind_from_rad"]
    return [WindSample(float(a), float(b)) for a, b in zip(speeds[:n], froms[:n], strict=True)]


def initial_state(heading_deg: float) -> np.ndarray:
    """The beam-on start: u0 = 0.5 m/s, heading ``heading_deg``, everything else 0."""
    x0 = np.zeros(N_SIM_STATE)
    x0[S.U] = 0.5
    x0[S.PSI] = math.radians(heading_deg)
    return x0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wind-speed", type=float, nargs="+", default=[12.0, 16.0])
    ap.add_argument("--heading", type=float, nargs="+", default=[90.0, 270.0],
                    help="beam-on headings (deg; wind from 0 deg)")  # fmt: skip
    ap.add_argument("--wind", default="constant", help="wind kind (constant, paper-variable)")
    ap.add_argument("--seed", type=int, nargs="+", default=[1], help="wind seeds (variable)")
    ap.add_argument("--horizon", type=float, default=8.0, help="OCP horizon (s)")
    ap.add_argument("--no-ocp", action="store_true", help="only the six open-loop moves")
    args = ap.parse_args()
    seeds = args.seed if args.wind != "constant" else [1]
    for ws, heading, seed in itertools.product(args.wind_speed, args.heading, seeds):
        case = f"{args.wind} wind {ws:4.1f} m/s (seed {seed}), heading {heading:3.0f}"
        best = 180.0
        for sail, rudder in (tuple(map(math.degrees, move)) for move in EASES):
            peak, t = peak_roll_deg(open_loop_run(ws, sail, rudder, heading, args.wind, seed))
            best = min(best, peak)
            print(f"{case}, wing -> {sail:+3.0f}, rudder -> {rudder:+3.0f}: "
                  f"peak |roll| {peak:5.1f} deg at t = {t:.1f} s")  # fmt: skip
        print(f"{case}: least peak |roll| of the six moves {best:.2f} deg", flush=True)
        if args.no_ocp:
            continue
        t0 = time.perf_counter()
        cfg = PlantConfig()
        winds = wind_samples(ws, args.wind, seed, round(args.horizon / cfg.sample_time_s))
        r = least_peak_roll(BOAT_PRESETS["seagull"](), Limits(), cfg, initial_state(heading), winds)
        k = round(r.t_peak_s / cfg.sample_time_s)
        at = np.degrees(r.states[k, [S.DS, S.DR, S.PSI]])
        spread = ", ".join(f"{math.degrees(v):.2f} ({s})" for _, _, v, s in r.starts)
        print(f"{case}: OCP over {args.horizon:g} s, least peak |roll| "
              f"{math.degrees(r.peak_rad):.2f} deg at t = {r.t_peak_s:.1f} s (wing {at[0]:+.1f}, "
              f"rudder {at[1]:+.1f}, heading {at[2]:.1f} deg there); the optimal rates replayed "
              f"through the plant {math.degrees(r.replay_peak_rad):.2f} deg; optimum from each "
              f"of the six moves as guess: {spread} [{time.perf_counter() - t0:.0f} s]",
              flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
