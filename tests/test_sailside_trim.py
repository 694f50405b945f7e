"""The sail-side supervisor's move to the eased branch (issue 14) judged against the model's
steady surge force, so that a speed miss the trim does not keep, or one from the current,
never sends the wing across (issue 17). Wind from the north (port side on these courses,
so the leeward side of the wing is negative)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sailnmpc.api import load_scenario, simulate_scenario, summarize
from sailnmpc.campaign.edit import apply_overrides
from sailnmpc.control.nmpc.sail_steady import steady_apparent_wind_angle, steady_surge_force
from sailnmpc.control.nmpc.sailside import Phase, SailSide
from sailnmpc.control.nmpc.sailside_settings import SailSideSettings
from sailnmpc.core.state import N_SIM_STATE, S
from sailnmpc.core.types import CurrentSample, Reference
from sailnmpc.model.params import seagull

SAIL_MAX = math.radians(90.0)
#: 0.2 m/s towards 315 deg (north-west), against a boat sailing east-south-east
CURRENT = CurrentSample(
    north_mps=0.2 * math.cos(math.radians(315.0)), east_mps=0.2 * math.sin(math.radians(315.0))
)


def _steady_speed(heading: float, sail: float, wind_speed: float, current=None) -> float:
    """The speed (m/s) at which :func:`steady_surge_force` changes sign (bisection)."""
    lo, hi = 0.0, 5.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        f = steady_surge_force(heading, mid, sail, wind_speed, 0.0, seagull(), current)
        lo, hi = (mid, hi) if f > 0.0 else (lo, mid)
    return lo


def _first_trim(state: np.ndarray, ref: Reference, wind_speed: float, current=None):
    """Feed one state to a fresh supervisor for 3 ``trim_confirm_s``; ``(time of the first
    TRIM sample or inf, its goal)``."""
    dt = 0.1
    side = SailSide(seagull(), SAIL_MAX, dt)
    n = int(3.0 * SailSideSettings().trim_confirm_s / dt)
    for k in range(n):
        plan = side(state, ref, wind_speed, 0.0, float(state[S.DS]), float(state[S.U]), current)
        if side.phase == Phase.TRIM:
            return k * dt, plan.target_rad
    return math.inf, math.nan


def _state(heading_deg: float, u: float, sail_deg: float) -> np.ndarray:
    x = np.zeros(N_SIM_STATE)
    x[S.U], x[S.PSI], x[S.DS] = u, math.radians(heading_deg), math.radians(sail_deg)
    return x


def test_leeward_stop_drives_nothing_at_the_beam_and_more_aft_of_it() -> None:
    """The wing eased to the leeward stop: forward of the beam (80 deg) it backs (no
    positive surge force at any speed), just aft of it (100 deg, 12 m/s) its steady speed
    is near 1 m/s, far aft (150 deg) and in more wind far above it; the present trim's
    steady speed lies below a speed where the force is negative (resistance grows faster)."""
    bp = seagull()
    stop = -SAIL_MAX
    assert all(
        steady_surge_force(math.radians(80.0), u, stop, 12.0, 0.0, bp) <= 0.0
        for u in np.linspace(0.05, 3.0, 60)
    )
    assert 0.8 < _steady_speed(math.radians(100.0), stop, 12.0) < 1.2
    assert _steady_speed(math.radians(150.0), stop, 12.0) > 2.0
    assert _steady_speed(math.radians(120.0), stop, 16.0) > 2.0
    u_star = _steady_speed(math.radians(120.0), stop, 16.0)
    assert steady_surge_force(math.radians(120.0), u_star + 0.1, stop, 16.0, 0.0, bp) < 0.0


def test_no_trim_for_a_speed_miss_the_leeward_stop_does_not_keep_in_a_current() -> None:
    """Joining a line just aft of the beam (100 deg) in a current, 0.5 m/s too fast after
    the start and 3 deg off, with the wing at the leeward stop, whose steady speed there is
    1.1 m/s (less than ``cross_speed_mps`` above the 1 m/s asked for): the boat slows by
    itself, so the supervisor never swings the wing across to the windward branch (the
    start of the comb in a current towards 315 deg did, and ran 31 m off leg 1)."""
    ref = Reference(u_mps=1.0, psi_rad=math.radians(100.0))
    beta = steady_apparent_wind_angle(ref.psi_rad, ref.u_mps, 12.0, 0.0, seagull(), CURRENT)
    assert abs(beta) > 0.5 * math.pi  # aft of the beam
    u_stop = _steady_speed(ref.psi_rad, -SAIL_MAX, 12.0, CURRENT)
    assert 1.0 < u_stop < 1.0 + SailSideSettings().cross_speed_mps
    t, _ = _first_trim(_state(103.0, 1.5, -90.0), ref, 12.0, CURRENT)
    assert math.isinf(t)


def test_over_driven_leeward_stop_moves_the_wing_to_the_windward_eased_branch() -> None:
    """At 16 m/s on a broad reach (120 deg) the leeward stop drives the boat at more than
    2 m/s against the 1 m/s asked for: the only slower trim is the windward eased branch
    (between the feathered line and the windward stop), where the move goes after
    ``trim_confirm_s``; the same boat at 12 m/s just aft of the beam stays put."""
    ref = Reference(u_mps=1.0, psi_rad=math.radians(120.0))
    t, goal = _first_trim(_state(120.0, 2.4, -90.0), ref, 16.0)
    assert t == pytest.approx(SailSideSettings().trim_confirm_s - 0.1, abs=0.15)
    beta = steady_apparent_wind_angle(ref.psi_rad, ref.u_mps, 16.0, 0.0, seagull())
    feather = math.pi - abs(beta)  # windward side
    assert feather < goal < SAIL_MAX
    t, _ = _first_trim(_state(100.0, 1.5, -90.0), Reference(1.0, math.radians(100.0)), 12.0)
    assert math.isinf(t)


def _comb_in_current(towards_deg: float, seed: int, duration_s: float | None = None):
    scen, base = load_scenario("paper-comb")
    edits = {
        "scenario.seed": seed,
        "current.kind": "constant",
        "current.speed_mps": 0.2,
        "current.towards_deg": towards_deg,
        "guidance.target_fraction": 0.9,
    }
    if duration_s is not None:
        edits["scenario.duration_s"] = duration_s
    scen = apply_overrides(scen, edits, "test")
    return scen, simulate_scenario(scen, base)


def test_comb_start_in_a_current_joins_leg_one_without_a_sail_side_move() -> None:
    """The first 60 s of the comb (bow to the wind, wing at 0) in 0.2 m/s towards 315 deg,
    wind seed 1: the supervisor never acts while the guidance turns the boat onto its first
    leg, and the boat is on the line (within 2 m) at the end."""
    _, res = _comb_in_current(315.0, 1, 60.0)
    side = res.extra["setup"].controller.sail_side
    assert side.crossings == 0
    assert abs(res["y_e_m"][-1]) < 2.0


@pytest.mark.slow
def test_full_comb_in_a_current_towards_45_deg_meets_table_9() -> None:
    """The whole comb in 0.2 m/s towards 45 deg, wind seed 3 (leg-1 mean D 59 m when the
    supervisor's trim trigger took the join's speed miss for the wing's): every bar of the
    paper's Table 9, and no sail-side move."""
    scen, res = _comb_in_current(45.0, 3)
    legs = summarize(scen, res)["metrics"]["legs"]
    assert legs[0]["D_mean_m"] <= 0.72 and legs[2]["D_mean_m"] <= 0.56
    assert legs[1]["y_e_max_m"] <= 12.8
    assert legs[1]["x_e_settled_mean_m"] <= 1.75 and legs[1]["x_e_settled_max_m"] <= 3.28
    assert res.extra["setup"].controller.sail_side.crossings == 0
