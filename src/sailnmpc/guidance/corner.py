"""Arrival planning of the upwind zigzag before a corner (a deviation from the paper).

The zigzag tacks at the corridor edges (spec 5.3), so the tack the boat is on when the leg
ends is a matter of phase. A boat that reaches the corner on the tack that does not lead into
the next leg (e.g. starboard when the next leg runs west with the wind from the north) must
tack at the corner, slowly, while the next reference point already runs away at the next
leg's speed: on paper-comb this cost 3-8 m of leg-3 distance error where a boat arriving on
the other tack, just upwind of the corner, keeps it near 2 m.

:func:`plan_corridor` rolls a one-dimensional model of the cross-track error forward to
the corner for a few corridor half-widths at once (lateral rate ``sigma * v`` on a board, a
tack reversing it linearly over ``tack_duration_s``, so that the boat first drifts on by
``v T / 4``; the corridor rule with ``tack_lead_s``) and returns the widest corridor whose
arrival is close to the best: the boards before the corner are narrowed just enough to
bring the boat to the corner on the right tack, just upwind of it. Units: m, s, m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sailnmpc.guidance.los import GuidanceParams


@dataclass(frozen=True)
class CornerGoal:
    """What the next leg wants from the zigzag.

    Attributes
    ----------
    side : int
        The tack (sigma, +1 or -1) from which the next leg's course is sailable without a
        tack; 0: no preference (no planning).
    target_y_m : float
        Cross-track error (m, current leg) at which the boat should be when the guidance
        turns to the next leg: just upwind of the corner, on the side away from the next leg.
    speed_next_mps : float
        Reference speed of the next leg (m/s): a tack at the corner costs about
        ``speed_next_mps * tack_duration_s / 2`` of distance to the next reference point.
    speed_now_mps : float
        Reference speed of the current leg (m/s): each tack costs about
        ``speed_now_mps * tack_duration_s / 2`` of lag on it.
    """

    side: int
    target_y_m: float
    speed_next_mps: float
    speed_now_mps: float


def arrival_costs(
    y_m: float,
    sigma: int,
    v_mps: float,
    t_left_s: float,
    since_tack_s: float,
    corridors_m: np.ndarray,
    goal: CornerGoal,
    params: GuidanceParams,
    dt_s: float = 0.25,
) -> np.ndarray:
    """Cost (m) at the corner of sailing the boards left with each of the corridor
    half-widths ``corridors_m`` (vectorised over the candidates).

    The cost is ``|y - target_y|`` at the corner, plus ``speed_next * T / 2`` when the boat
    arrives on the wrong tack or still tacking, plus the along-track lag each tack on the way
    leaves at the corner: ``0.35 speed_now T`` when it is made (paper-comb leg 2: about
    2.7 m), recovered at ``0.2 speed_now`` m/s on the boards (the margin of the best
    velocity made good over the reference, 0.64 against 0.5 m/s at 12 m/s); ``T =
    tack_duration_s``. The boat starts on a complete board ``sigma`` at ``y_m``,
    ``since_tack_s`` after its last switch; switches are at least ``min_tack_interval_s``
    apart and never during a tack.
    """
    p = params
    t_tack = max(p.tack_duration_s, dt_s)
    v = max(v_mps, 1e-3)
    corridor = np.asarray(corridors_m, dtype=float)
    n = corridor.size
    y = np.full(n, float(y_m))
    sig = np.full(n, float(sigma))
    rate = sig * v
    ramp = np.zeros(n)  # time left of the current tack
    ramp_from = rate.copy()
    since = np.full(n, float(since_tack_s))
    lag = np.zeros(n)  # lag at the corner left by the tacks so far
    lag_tack = 0.35 * goal.speed_now_mps * t_tack
    recover = 0.2 * goal.speed_now_mps
    steps = max(int(math.ceil(t_left_s / dt_s)), 0)
    for i in range(steps + 1):
        t = i * dt_s
        free = (ramp <= 0.0) & (since >= p.min_tack_interval_s)
        y_pred = y + p.tack_lead_s * rate
        beyond = np.where(sig > 0, y_pred >= corridor, y_pred <= -corridor)
        switch = free & beyond
        if switch.any():
            sig = np.where(switch, -sig, sig)
            ramp = np.where(switch, t_tack, ramp)
            ramp_from = np.where(switch, rate, ramp_from)
            since = np.where(switch, 0.0, since)
            lag += np.where(switch, np.maximum(lag_tack - recover * (t_left_s - t), 0.0), 0.0)
        if i == steps:
            break
        tacking = ramp > 0.0
        ramp = np.maximum(ramp - dt_s, 0.0)
        rate = np.where(tacking, ramp_from + (1.0 - ramp / t_tack) * (sig * v - ramp_from), rate)
        y += rate * dt_s
        since += dt_s
    half = p.tack_duration_s / 2.0
    wrong = (sig != goal.side) | (ramp > 0.0)
    return np.abs(y - goal.target_y_m) + np.where(wrong, goal.speed_next_mps * half, 0.0) + lag


def plan_corridor(
    y_m: float,
    sigma: int,
    v_mps: float,
    t_left_s: float,
    since_tack_s: float,
    goal: CornerGoal,
    params: GuidanceParams,
    shrink: tuple[float, ...] = (1.0, 0.97, 0.94, 0.91, 0.88, 0.85),
) -> float:
    """Corridor half-width (m) for the boards left before the corner: the largest of
    ``shrink * corridor_m`` whose predicted arrival (:func:`arrival_costs`) is within 0.5 m
    of the best. Narrower boards shift the tack phase over several boards, where one extra
    tack close to the corner would leave its along-track lag at the corner."""
    if goal.side == 0 or not math.isfinite(t_left_s) or t_left_s <= 0.0:
        return params.corridor_m
    widths = params.corridor_m * np.asarray(shrink)
    cost = arrival_costs(y_m, sigma, v_mps, t_left_s, since_tack_s, widths, goal, params)
    ok = np.flatnonzero(cost <= cost.min() + 0.5)
    return float(widths[ok[0]])
