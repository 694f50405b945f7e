"""How far a beam-on start with the wing at 0 heels, whatever the controller does.

The boat starts at u0 = 0.5 m/s, beam-on (heading 90 deg: wind on the port beam, or 270 deg:
on the starboard beam), wind from the north, wing and rudder at 0, roll and rates at 0.

1. Open loop: the wing eased at its full 10 deg/s towards +90 or -90 deg with the rudder
   slewed to -30, 0 or +30 deg, the capsize stop lifted (``plant.capsize_deg = 180``) so the
   whole roll history shows (six moves, through the public API).
2. Optimal control (``--ocp``, the default): over the first ``--horizon`` seconds choose the
   wing and rudder *rates* of every 0.1 s sample (zero-order hold, as the plant applies them)
   to minimise the peak |roll| subject to the plant's own discrete dynamics (the RK4 sample
   map of :func:`sailnmpc.model.plant.build_sample_map`, the same expression the plant
   integrates) and the rate and angle limits of paper Table 1 (10 deg/s on both, wing
   +-90 deg, rudder +-30 deg). An epigraph NLP (min s subject to -s <= phi_k <= s) solved by
   IPOPT from each of the six open-loop moves as initial guess; the best optimum is the least
   peak any controller within Table 1 can reach from this start, and the optimal rates are
   replayed through :class:`~sailnmpc.model.plant.Plant` (which clips them to Table 1 again)
   as a check::

    python benchmarks/beam_on_start.py --wind-speed 12 16
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from sailnmpc.api import simulate_scenario  # noqa: E402
from sailnmpc.core.state import N_SIM_STATE, S  # noqa: E402
from sailnmpc.core.types import WindSample, rate_towards  # noqa: E402
from sailnmpc.model.params import BOAT_PRESETS, Limits, PlantConfig  # noqa: E402
from sailnmpc.model.plant import Plant, build_sample_map  # noqa: E402
from sailnmpc.scenarios.schema import parse_scenario  # noqa: E402

MOVES = tuple(itertools.product((90.0, -90.0), (-30.0, 0.0, 30.0)))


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


def initial_state(heading_deg: float) -> np.ndarray:
    """The beam-on start: u0 = 0.5 m/s, heading ``heading_deg``, everything else 0."""
    x0 = np.zeros(N_SIM_STATE)
    x0[S.U] = 0.5
    x0[S.PSI] = math.radians(heading_deg)
    return x0


def rollout(plant: Plant, x0: np.ndarray, rates: np.ndarray, winds: list) -> np.ndarray:
    """States (n + 1, 10) of the plant under the rates (n, 2) (rad/s) and the wind samples."""
    xs = [x0]
    for w, wind in zip(rates, winds, strict=True):
        xs.append(plant.step(xs[-1], w, wind))
    return np.array(xs)


def ease_rates(
    plant: Plant, x0: np.ndarray, sail_deg: float, rudder_deg: float, winds: list
) -> np.ndarray:
    """The rates (n, 2) of one open-loop move: both actuators slewed at full rate to the
    targets (``rate_towards``, as the open-loop controller does it)."""
    lim, dt = plant.limits, plant.config.sample_time_s
    x, out = x0, np.zeros((len(winds), 2))
    for k, wind in enumerate(winds):
        out[k, 0] = rate_towards(math.radians(sail_deg), x[S.DS], lim.sail_rate_max_radps, dt)
        out[k, 1] = rate_towards(math.radians(rudder_deg), x[S.DR], lim.rudder_rate_max_radps, dt)
        x = plant.step(x, out[k], wind)
    return out


def wind_samples(wind_speed: float, wind_kind: str, seed: int, n: int) -> list[WindSample]:
    """The ``n`` wind samples the plant sees from t = 0 (the scenario's own wind model)."""
    res = open_loop_run(wind_speed, 0.0, 0.0, 90.0, wind_kind, seed, n * 0.1)
    speeds, froms = res["wind_speed_mps"], res["wind_from_rad"]
    return [WindSample(float(a), float(b)) for a, b in zip(speeds[:n], froms[:n], strict=True)]


def min_peak_roll(heading_deg: float, winds: list[WindSample]) -> dict:
    """The OCP: min over Table-1-feasible rates of max_k |phi_k| over the samples of ``winds``.

    Returns the best optimum (deg), every start's optimum and IPOPT status, the peak's time,
    the actuator angles and heading there, and the peak of the optimal rates replayed through
    the plant (deg).
    """
    bp, lim, cfg = BOAT_PRESETS["seagull"](), Limits(), PlantConfig()
    dt, n = cfg.sample_time_s, len(winds)
    plant = Plant(bp, lim, PlantConfig(capsize_rad=math.pi))
    x0 = initial_state(heading_deg)
    step = build_sample_map(bp, dt, plant.substeps, cfg.method)
    opti = ca.Opti()
    xv, wv, peak = opti.variable(N_SIM_STATE, n + 1), opti.variable(2, n), opti.variable()
    opti.subject_to(xv[:, 0] == x0)
    zero2, zero3 = ca.DM.zeros(2), ca.DM.zeros(3)
    for k, wind in enumerate(winds):
        nxt = step(xv[:, k], wv[:, k], wind.speed_mps, wind.from_rad, zero2, zero3)
        opti.subject_to(xv[:, k + 1] == nxt)
    for row, amax in ((0, lim.sail_rate_max_radps), (1, lim.rudder_rate_max_radps)):
        opti.subject_to(opti.bounded(-amax, wv[row, :], amax))
    for idx, amax in ((S.DS, lim.sail_max_rad), (S.DR, lim.rudder_max_rad)):
        opti.subject_to(opti.bounded(-amax, xv[int(idx), :], amax))
    opti.subject_to(opti.bounded(-peak, xv[int(S.PHI), :], peak))
    # a tiny rate penalty picks one control among those with the same peak
    opti.minimize(peak + 1e-4 * ca.sumsqr(wv))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "max_iter": 3000, "tol": 1e-8})
    starts, best = [], None
    for sail, rudder in MOVES:
        guess = ease_rates(plant, x0, sail, rudder, winds)
        xs = rollout(plant, x0, guess, winds)
        opti.set_initial(xv, xs.T)
        opti.set_initial(wv, guess.T)
        opti.set_initial(peak, float(np.max(np.abs(xs[:, S.PHI]))))
        try:
            sol, status = opti.solve(), "optimal"
        except RuntimeError:
            sol, status = opti.debug, str(opti.debug.stats()["return_status"])
        value = math.degrees(float(sol.value(peak)))
        starts.append((sail, rudder, value, status))
        if status == "optimal" and (best is None or value < best[0]):
            best = (value, np.asarray(sol.value(xv)), np.asarray(sol.value(wv)).reshape(2, n))
    if best is None:
        raise RuntimeError(f"no start converged, heading {heading_deg}")
    value, xs, ws = best
    k = int(np.argmax(np.abs(xs[S.PHI])))
    replay = rollout(plant, x0, ws.T, winds)
    return {
        "peak_deg": value,
        "starts": starts,
        "t_peak_s": k * dt,
        "sail_deg": math.degrees(xs[S.DS, k]),
        "rudder_deg": math.degrees(xs[S.DR, k]),
        "heading_deg": math.degrees(xs[S.PSI, k]),
        "replay_deg": math.degrees(float(np.max(np.abs(replay[:, S.PHI])))),
    }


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
        for sail, rudder in MOVES:
            peak, t = peak_roll_deg(open_loop_run(ws, sail, rudder, heading, args.wind, seed))
            best = min(best, peak)
            print(f"{case}, wing -> {sail:+3.0f}, rudder -> {rudder:+3.0f}: "
                  f"peak |roll| {peak:5.1f} deg at t = {t:.1f} s")  # fmt: skip
        print(f"{case}: least peak |roll| of the six moves {best:.2f} deg", flush=True)
        if args.no_ocp:
            continue
        t0 = time.perf_counter()
        r = min_peak_roll(heading, wind_samples(ws, args.wind, seed, round(args.horizon / 0.1)))
        spread = ", ".join(f"{v:.2f} ({s})" for _, _, v, s in r["starts"])
        print(f"{case}: OCP over {args.horizon:g} s, least peak |roll| {r['peak_deg']:.2f} deg "
              f"at t = {r['t_peak_s']:.1f} s (wing {r['sail_deg']:+.1f}, rudder "
              f"{r['rudder_deg']:+.1f}, heading {r['heading_deg']:.1f} deg there); the optimal "
              f"rates replayed through the plant {r['replay_deg']:.2f} deg; optimum from each "
              f"of the six moves as guess: {spread} [{time.perf_counter() - t0:.0f} s]",
              flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
