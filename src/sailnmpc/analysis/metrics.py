"""Metrics of a run: the basic summary and the paper's tables (3, 5-7, 9).

Windows (the paper leaves them undefined, spec [A25]):
* Table 3 "steady state": ``t >= analysis.steady_from_s`` (paper-constant-wind: 150-200 s).
* Tables 5-7 "stable phase": each set-point phase minus its first ``analysis.settle_s``
  seconds (default 20 s, spec [A25]).
* Table 9: each trajectory leg, whole leg (the paper's maxima include the corner transients).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from sailnmpc.core.angles import in_no_go
from sailnmpc.core.angles import wrap_angles as _wrap
from sailnmpc.core.state import S
from sailnmpc.core.status import word_usable
from sailnmpc.model.params import Limits
from sailnmpc.sim.log import Outcome, Result

_TOL = 1e-9


def _stats(values: np.ndarray, prefix: str, unit: str) -> dict[str, float]:
    if values.size == 0:
        return {}
    return {
        f"{prefix}_max_{unit}": float(np.max(values)),
        f"{prefix}_min_{unit}": float(np.min(values)),
        f"{prefix}_mean_{unit}": float(np.mean(values)),
    }


def constraint_violations(result: Result, lim: Limits) -> dict[str, int]:
    """Samples at which a Table 1 constraint is violated (actuator bounds must be 0).

    The roll bound is checked with a 0.01 deg tolerance, speed bounds with 1e-3 m/s, angle
    and rate bounds with 1e-9 rad (they are enforced exactly by the plant).
    """
    phi = np.abs(result["phi_rad"])
    u = result["u_mps"]
    return {
        "roll": int(np.sum(phi > lim.roll_max_rad + math.radians(0.01))),
        "speed": int(np.sum((u < lim.u_min_mps - 1e-3) | (u > lim.u_max_mps + 1e-3))),
        "sail_angle": int(np.sum(np.abs(result["delta_s_rad"]) > lim.sail_max_rad + _TOL)),
        "rudder_angle": int(np.sum(np.abs(result["delta_r_rad"]) > lim.rudder_max_rad + _TOL)),
        "sail_rate": int(np.sum(np.abs(result["omega_s_radps"]) > lim.sail_rate_max_radps + _TOL)),
        "rudder_rate": int(
            np.sum(np.abs(result["omega_r_radps"]) > lim.rudder_rate_max_radps + _TOL)
        ),
    }


def nogo_violations(result: Result, lim: Limits, tol_rad: float = 0.0) -> int:
    """Samples at which the heading is inside the no-go zone while the constraint applies.

    The constraint applies (spec [A13], and the controller's rule) once the boat sails
    outside the zone on the side of its reference; it is off from the moment the reference
    or the heading changes side (a tack) until the heading has left the zone again. A
    violation is then ``|wrap(psi - psi_tw)| < half - 0.5 deg - tol_rad``. Callers pass as
    ``tol_rad`` the largest change of the wind direction between two samples (twice the
    amplitude of the paper's white direction noise, drawn afresh every sample): the zone's
    edge can move that far in one sample, further than the boat can turn, and the controller
    sees the new direction only at that sample.
    """
    psi, wind = result["psi_rad"], result["wind_from_rad"]
    rel = _wrap(psi - wind)
    ref_rel = _wrap(result["psi_ref_rad"] - wind)
    edge = lim.no_go_half_rad - math.radians(0.5) - tol_rad
    inside = in_no_go(psi, wind, lim.no_go_half_rad).tolist()
    deep = in_no_go(psi, wind, edge).tolist()
    armed = False
    count = 0
    prev_sides = (0.0, 0.0)
    for a, b, zone, violation in zip(rel.tolist(), ref_rel.tolist(), inside, deep, strict=True):
        if not math.isfinite(b):
            armed = False
            continue
        sides = (math.copysign(1.0, a), math.copysign(1.0, b))
        if sides != prev_sides or sides[0] != sides[1]:
            armed = False
        prev_sides = sides
        if sides[0] == sides[1] and not zone:
            armed = True
        elif armed and violation:
            count += 1
    return count


def basic_metrics(result: Result, lim: Limits, nogo_tol_rad: float = 0.0) -> dict[str, Any]:
    """Metrics every run gets (names are a stable contract, see the README).

    ``max_abs_roll_deg`` is over the logged samples and, for a run that capsized, also the
    state that ended it.
    """
    x, y = result["x_m"], result["y_m"]
    roll = np.abs(result["phi_rad"])
    final = result.final_state
    if result.outcome == Outcome.CAPSIZED and final is not None:
        roll = np.append(roll, abs(final[S.PHI]))
    solve = result["solve_time_s"]
    words = result.status_words()
    counts: dict[str, int] = {}
    for w in words:
        counts[w] = counts.get(w, 0) + 1
    failures = sum(n for w, n in counts.items() if not word_usable(w))
    out: dict[str, Any] = {
        "steps": len(result),
        "completed": result.outcome == Outcome.COMPLETED,
        "outcome": result.outcome.value,
        "capsized": result.outcome == Outcome.CAPSIZED,
        "termination": result.termination,
        "wall_time_s": result.wall_time_s,
        "max_abs_roll_deg": float(np.degrees(np.max(roll))),
        "mean_u_mps": float(np.mean(result["u_mps"])),
        "distance_m": float(np.sum(np.hypot(np.diff(x), np.diff(y)))),
        "solver_failures": failures,
        "solver_status_counts": counts,
        "solve_time_median_s": float(np.median(solve)),
        "solve_time_p95_s": float(np.percentile(solve, 95)),
        "solve_time_p99_s": float(np.percentile(solve, 99)),
        "solve_time_max_s": float(np.max(solve)),
        "iterations_median": float(np.median(result["iterations"])),
        "iterations_max": int(np.max(result["iterations"])),
        "constraint_violations": constraint_violations(result, lim),
        "nogo_violations": nogo_violations(result, lim, nogo_tol_rad),
    }
    cost = result["cost"]
    if np.any(np.isfinite(cost)):
        out["closed_loop_cost"] = float(np.nansum(cost))
    return out


def made_good(result: Result, course_rad: float, mask: np.ndarray) -> float:
    """Mean speed made good (m/s) along ``course_rad`` over the samples ``mask``: the
    earth-frame velocity of paper Eq. 2 projected on the course,
    ``u cos(psi - c) - v cos(phi) sin(psi - c)``."""
    a = result["psi_rad"][mask] - course_rad
    u, v, phi = result["u_mps"][mask], result["v_mps"][mask], result["phi_rad"][mask]
    return float(np.mean(u * np.cos(a) - v * np.cos(phi) * np.sin(a)))


def phase_metrics(
    result: Result,
    schedule: list[tuple[float, float, float]],
    duration_s: float,
    settle_s: float,
    requested_rad: list[float] | None = None,
) -> list[dict[str, float]]:
    """Tables 5-7: per set-point phase (after ``settle_s``): |speed error| (m/s), |heading
    error| (deg) and roll (deg, signed) max / min / mean, plus mean u, v and signed errors,
    all against the schedule tracked; and ``made_good_mps``, the speed made good along the
    heading asked for (``requested_rad``, default the schedule's: a heading inside the no-go
    zone is tracked close-hauled, :mod:`sailnmpc.guidance.feasible`)."""
    t = result.t_s
    phases = []
    bounds = [s[0] for s in schedule] + [duration_s]
    for i, (t0, u_d, psi_d) in enumerate(schedule):
        mask = (t >= t0 + settle_s - _TOL) & (t < bounds[i + 1] - _TOL)
        if not np.any(mask):
            continue
        asked = psi_d if requested_rad is None else requested_rad[i]
        e_u = u_d - result["u_mps"][mask]
        e_psi = np.degrees(_wrap(psi_d - result["psi_rad"][mask]))
        roll = np.degrees(result["phi_rad"][mask])
        entry: dict[str, float] = {
            "t_start_s": float(t0 + settle_s),
            "t_end_s": float(bounds[i + 1]),
            "u_ref_mps": float(u_d),
            "heading_ref_deg": float(np.degrees(psi_d)),
            "u_mean_mps": float(np.mean(result["u_mps"][mask])),
            "v_mean_mps": float(np.mean(result["v_mps"][mask])),
            "speed_error_signed_mean_mps": float(np.mean(e_u)),
            "heading_error_signed_mean_deg": float(np.mean(e_psi)),
            "roll_abs_max_deg": float(np.max(np.abs(roll))),
            "made_good_mps": made_good(result, asked, mask),
        }
        if asked != psi_d:
            entry["heading_asked_deg"] = float(np.degrees(asked))
        entry.update(_stats(np.abs(e_u), "speed_error", "mps"))
        entry.update(_stats(np.abs(e_psi), "heading_error", "deg"))
        entry.update(_stats(roll, "roll", "deg"))
        phases.append(entry)
    return phases


def leg_metrics(
    result: Result,
    leg_ends_s: list[float],
    leg_speeds_mps: list[float] | None = None,
    settle_s: float = 100.0,
) -> list[dict[str, float]]:
    """Table 9: per leg, |x_e|, |y_e| and D = sqrt(x_e^2 + y_e^2) max / min / mean (m).

    Also, over the settled part of the leg (after its first ``settle_s`` seconds, the window
    of the upwind-leg acceptance): ``x_e_settled_mean_m`` / ``x_e_settled_max_m`` (|x_e|, m),
    ``y_e_settled_mean_m`` (|y_e|, m), ``D_settled_mean_m`` / ``D_settled_max_m`` (m), and
    ``D_first_mean_m`` over the first ``settle_s`` (m, e.g. joining the first leg)
    and, when ``leg_speeds_mps`` (the reference speed U_A of each leg) is given,
    ``made_good_mps``: the speed made good along the leg's course, U_A + (x_e(end) -
    x_e(start)) / duration (x_e signed, positive ahead of the reference point).
    """
    t = result.t_s
    legs = []
    start = 0.0
    for i, end in enumerate(leg_ends_s):
        mask = (t > start + _TOL if i else t >= 0.0) & (t <= end + _TOL)
        settled = mask & (t > start + settle_s + _TOL)
        start = end
        if not np.any(mask):
            continue
        xe = np.abs(result["x_e_m"][mask])
        ye = np.abs(result["y_e_m"][mask])
        dist = np.hypot(xe, ye)
        tack = result["tack"][mask]
        entry: dict[str, float] = {"t_end_s": float(min(end, t[mask][-1] + (t[1] - t[0])))}
        entry.update(_stats(xe, "x_e", "m"))
        entry.update(_stats(ye, "y_e", "m"))
        entry.update(_stats(dist, "D", "m"))
        entry["tacks"] = int(np.sum((tack[1:] != tack[:-1]) & (tack[:-1] != 0) & (tack[1:] != 0)))
        if np.count_nonzero(settled) >= 2:
            xs = result["x_e_m"][settled]
            entry["settle_s"] = float(settle_s)
            entry["x_e_settled_mean_m"] = float(np.mean(np.abs(xs)))
            entry["x_e_settled_max_m"] = float(np.max(np.abs(xs)))
            entry["y_e_settled_mean_m"] = float(np.mean(np.abs(result["y_e_m"][settled])))
            d_settled = np.hypot(xs, result["y_e_m"][settled])
            entry["D_settled_mean_m"] = float(np.mean(d_settled))
            entry["D_settled_max_m"] = float(np.max(d_settled))
            first = mask & ~settled
            entry["D_first_mean_m"] = float(
                np.mean(np.hypot(result["x_e_m"], result["y_e_m"])[first])
            )
            if leg_speeds_mps is not None:
                ts = t[settled]
                slope = (xs[-1] - xs[0]) / (ts[-1] - ts[0])
                entry["made_good_mps"] = float(leg_speeds_mps[i] + slope)
                entry["reference_mps"] = float(leg_speeds_mps[i])
        legs.append(entry)
    return legs


def _rms(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    return float(np.sqrt(np.mean(finite * finite))) if finite.size else math.nan


def sensing_metrics(result: Result) -> dict[str, float]:
    """Errors of the estimates of a run with sensors (RMS over the logged samples).

    ``position_rms_m`` is the horizontal distance between the estimated and the true
    position, ``gps_rms_m`` that of the raw GPS fixes from the true position at the sample
    they arrive (latency included); ``wind_from_rms_deg`` the wrapped difference of the
    filtered true-wind direction from the true one (``wind_from_raw_rms_deg``: unfiltered),
    and the heading, roll, speed and wind-speed errors likewise.
    """
    x, y = result["x_m"], result["y_m"]
    ang = {"psi": "psi_rad", "phi": "phi_rad"}
    out = {
        "position_rms_m": _rms(np.hypot(result["x_est_m"] - x, result["y_est_m"] - y)),
        "gps_rms_m": _rms(np.hypot(result["gps_x_m"] - x, result["gps_y_m"] - y)),
        "heading_rms_deg": _rms(np.degrees(_wrap(result["psi_est_rad"] - result[ang["psi"]]))),
        "roll_rms_deg": _rms(np.degrees(result["phi_est_rad"] - result[ang["phi"]])),
        "u_rms_mps": _rms(result["u_est_mps"] - result["u_mps"]),
        "v_rms_mps": _rms(result["v_est_mps"] - result["v_mps"]),
        "wind_speed_rms_mps": _rms(result["wind_speed_est_mps"] - result["wind_speed_mps"]),
    }
    for key, col in (
        ("wind_from_rms_deg", "wind_from_est_rad"),
        ("wind_from_raw_rms_deg", "wind_from_raw_rad"),
    ):
        out[key] = _rms(np.degrees(_wrap(result[col] - result["wind_from_rad"])))
    return out
