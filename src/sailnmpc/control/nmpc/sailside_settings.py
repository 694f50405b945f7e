"""Settings of the sail-side supervisor (:mod:`~sailnmpc.control.nmpc.sailside`), kept light
(no CasADi) so that the scenario schema can be generated from them."""

from __future__ import annotations

import math
from dataclasses import dataclass

from sailnmpc.core.settings import setting


@dataclass(frozen=True)
class SailSideSettings:
    """Tuning of :class:`SailSide` (SI units, rad; ``[controller.sail_side]`` in a scenario,
    angles there in degrees).

    Parameters
    ----------
    enabled : bool
        False: never pull (the paper's formulation).
    weight : float
        Pull weight on ``(delta_s_N - beta / 2)^2`` (cost units per rad^2).
    gain_ratio : float
        Cross only where the windward stop gives less than this fraction of the leeward
        maximum thrust.
    stop_margin_rad : float
        The plan "holds the wing at the stop" when ``|delta_s_N| >= sail_max - margin``.
    deficit_mps : float
        Speed deficit ``u_d - u`` (m/s) that shows the stop does not drive the boat enough
        (when the plan's terminal speed is not this much above ``u`` either).
    confirm_s : float
        How long (s) the trap must persist before a crossing starts.
    release_rad : float
        The crossing ends once the wing is this far past the centreline on the leeward side
        (inside the leeward basin of every apparent wind from that side).
    timeout_s : float
        Longest crossing (s).
    run_twa_rad : float
        While the wing crosses, the boat runs off to this true-wind angle on its present
        side (where the wing unloads as it swings through the centreline); 0 keeps the
        commanded heading.
    run_tol_rad : float
        The pull starts once the true-wind angle is within this of ``run_twa_rad``.
    return_weight : float
        Pull weight that holds the wing leeward on the way back to the commanded heading.
    return_tol_rad : float
        The supervisor is idle again once the heading is within this of the commanded one.
    guard_rad : float
        A wing more than this to windward of the centreline when the boat must luff up to
        a course forward of the beam is held leeward from the start of the turn.
    trim_heading_rad, trim_speed_mps : float
        A heading error (rad) or speed error (m/s) above these for ``trim_confirm_s`` with
        the wing on the centreline branch moves it to the eased branch (see
        :meth:`SailSide._branch_goal`); a speed error only where the present wing would
        keep it in steady sailing on the commanded course.
    cross_speed_mps : float
        Aft of the beam a wing that misses the set-point is sent across to the windward
        eased branch only when even the leeward stop holds the boat this much (m/s) above
        the commanded speed in steady sailing (the crossing costs a run-off; a smaller
        excess is left to the speed law of the guidance, which asks no straight leg for less
        than that speed); otherwise it is eased towards the leeward stop.
    trim_confirm_s : float
        How long (s) that must persist (net of the time the wing spends off the branch
        meanwhile: the count goes down, not back to 0, while it is off).
    trim_max_heading_rad : float
        ... with the heading error below this (not in the middle of a turn).
    trim_release_rad : float
        The move ends once the wing is this close to its goal.
    """

    enabled: bool = setting(True)
    weight: float = setting(1000.0, ge=0.0)
    gain_ratio: float = setting(0.9, gt=0.0, le=1.0)
    stop_margin_rad: float = setting(math.radians(3.0), ge=0.0)
    deficit_mps: float = setting(0.05, ge=0.0)
    confirm_s: float = setting(1.0, ge=0.0)
    release_rad: float = setting(math.radians(10.0), ge=0.0)
    timeout_s: float = setting(30.0, gt=0.0)
    run_twa_rad: float = setting(math.radians(150.0), ge=0.0, le=math.pi)
    run_tol_rad: float = setting(math.radians(15.0), ge=0.0)
    return_weight: float = setting(1000.0, ge=0.0)
    return_tol_rad: float = setting(math.radians(20.0), ge=0.0)
    guard_rad: float = setting(math.radians(40.0), ge=0.0)
    trim_heading_rad: float = setting(math.radians(1.5), ge=0.0)
    trim_speed_mps: float = setting(0.1, ge=0.0)
    cross_speed_mps: float = setting(0.3, ge=0.0)
    trim_confirm_s: float = setting(8.0, ge=0.0)
    trim_max_heading_rad: float = setting(math.radians(20.0), ge=0.0)
    trim_release_rad: float = setting(math.radians(10.0), ge=0.0)
