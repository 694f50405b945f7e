"""Sail-side supervisor: bring the wing across to the side that drives the boat (issue 14).

Not in the paper. The flat-plate wing of the model (spec 2.2) gives the thrust

    X_s = F_n sin(delta_s),   F_n ~ V_aw (a_y cos(delta_s) - a_x sin(delta_s))
        ~ V_aw^2 [cos(beta - 2 delta_s) - cos(beta)] / 2,     beta = atan2(a_y, a_x),

with ``beta`` the apparent-wind angle (0 head-on, negative from port). Over the travel
``|delta_s| <= 90 deg`` (Table 1) this has its maximum at ``beta / 2`` (the *leeward* side,
``sign(delta_s) = sign(beta)``), its minimum at ``m = beta / 2 - sign(beta) 90 deg``, and a
second, local maximum at the windward stop ``delta_s = -sign(beta) 90 deg`` (the same plate
orientation as the leeward stop, but the wing cannot pass it). A wing beyond ``m`` on the
windward side (the *windward basin*) is held at that stop by every local method: the way to
the better side crosses the thrust minimum and takes up to 18 s at 10 deg/s, far beyond the
3 s horizon. The stop gives ``-2 cos(beta)`` against ``1 - cos(beta)`` at the leeward
maximum: nothing forward of the beam, the same dead downwind.

The supervisor (a state machine, :class:`Phase`) acts through three per-sample values: the
pull ``w / N sum_k (delta_s_k - target)^2`` added to the NMPC cost (NLP parameters
``sail_pull_weight``, ``sail_pull_to``, zero otherwise) and a heading that replaces the
commanded one. All angles below are for the commanded course (``beta`` of steady sailing
at ``psi_d``, ``u_d``) unless said.

* **Trap** (IDLE -> RUN): for ``confirm_s`` the apparent wind is on the commanded side, the
  NMPC's plan holds the wing at the windward stop and that stop drives nothing
  (``-2 cos(beta) <= 0``, forward of the beam), or less than ``gain_ratio`` of the leeward
  maximum while the boat is slow and its plan does not gather speed.
* **RUN**: run off to ``run_twa`` (150 deg off the wind) on the present side, where the
  wing unloads as it swings through the centreline; **CROSS** (within ``run_tol`` of it):
  pull towards ``beta / 2`` until the wing is ``release_rad`` past the centreline on the
  leeward side (inside the leeward basin of every apparent wind from that side);
  **RETURN**: back to the commanded heading with the wing held leeward (between its thrust
  maximum and its least side force for the present apparent wind), until within
  ``return_tol``: the NMPC otherwise luffs up with the wing swung to windward (its yaw
  moment helps the turn) and is trapped again.
* **Guard** (IDLE -> RETURN): luffing up to a course forward of the beam with the wing more
  than ``guard_rad`` to windward (eased there on a broad reach).
* **Eased branch** (IDLE -> TRIM): below the polar speed the steady trims form two branches
  (spec section 3), near the apparent-wind line and near the centreline; a wing on the
  centreline branch (or, aft of the beam, at the leeward stop while that stop over-drives
  the boat) while the heading or the speed misses its set-point for ``trim_confirm_s`` is
  pulled to the eased branch (:meth:`SailSide._branch_goal`). The speed is judged against
  the model: a miss counts only where the present wing would keep it in steady sailing on
  the commanded course (:func:`steady_surge_force`), not one the boat is still losing after
  a start or a turn, nor one the current or a new guidance speed makes. A windward goal
  ends when the course comes forward of the beam (where the windward stop is the trap).

A new course on the other side of the wind ends any phase; so does ``timeout_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from sailnmpc.control.nmpc.sail_steady import (
    apparent_wind_angle,
    steady_apparent_wind_angle,
    steady_surge_force,
)
from sailnmpc.control.nmpc.sailside_settings import SailSideSettings
from sailnmpc.core.angles import wrap_angle
from sailnmpc.core.state import S
from sailnmpc.core.types import CurrentSample, Reference
from sailnmpc.model.params import BoatParams


class Phase(IntEnum):
    """State of the supervisor."""

    IDLE = 0
    RUN = 1  # running off to ``run_twa`` with the wing where it is
    CROSS = 2  # pulling the wing across
    RETURN = 3  # back to the commanded heading, wing held leeward
    TRIM = 4  # moving the wing to the eased branch near the apparent-wind line


@dataclass(frozen=True)
class SailPlan:
    """What the supervisor asks of one NMPC sample.

    ``weight`` (cost per rad^2) and ``target_rad`` are the sail pull of the transcription
    (weight 0: none); ``heading_rad`` replaces the commanded heading while the wing crosses
    (NaN: keep the reference's).
    """

    weight: float = 0.0
    target_rad: float = 0.0
    heading_rad: float = math.nan


IDLE = SailPlan()


class SailSide:
    """The supervisor of the module docstring; one per controller, reset with it.

    Parameters
    ----------
    boat : BoatParams
        Model parameters (sail position for the apparent wind).
    sail_max_rad : float
        Sail travel limit (Table 1).
    sample_time_s : float
        Control sample (s).
    settings : SailSideSettings
        Tuning.

    Attributes
    ----------
    side : int
        0 while idle, otherwise the sign of the side the wing is being moved to.
    crossings : int
        Crossings started since the last reset.
    """

    def __init__(
        self,
        boat: BoatParams,
        sail_max_rad: float,
        sample_time_s: float,
        settings: SailSideSettings | None = None,
    ) -> None:
        self.boat = boat
        self.sail_max_rad = float(sail_max_rad)
        self.dt = float(sample_time_s)
        self.settings = SailSideSettings() if settings is None else settings
        self.reset()

    def reset(self) -> None:
        """Idle, no history."""
        self.phase = Phase.IDLE
        self.side = 0
        self.crossings = 0
        self._trap_s = 0.0
        self._phase_s = 0.0
        self._poor_s = 0.0
        self._goal = 0.0

    def _trim_speed(
        self,
        ref: Reference,
        sail_rad: float,
        sign: int,
        wind: tuple[float, float],
        current: CurrentSample | None,
        margin_mps: float,
    ) -> bool:
        """Whether the wing at ``sail_rad`` holds the boat more than ``margin_mps`` above
        (``sign`` +1) or below (-1) the commanded speed in steady sailing on the commanded
        course (:func:`steady_surge_force` at ``u_d +- margin_mps``). A speed miss the trim
        would not keep (the boat still slowing after a start or a turn, a speed reference
        the guidance has just changed, the current's part of it) is not the wing's."""
        u = max(ref.u_mps + sign * margin_mps, 0.0)
        f = steady_surge_force(ref.psi_rad, u, sail_rad, wind[0], wind[1], self.boat, current)
        return sign * f > 0.0

    def _branch_goal(
        self,
        state: np.ndarray,
        ref: Reference,
        beta_ref: float,
        lee: int,
        same_side: bool,
        wind: tuple[float, float],
        current: CurrentSample | None,
    ) -> tuple[bool, float]:
        """``(missed, goal)``: whether the boat misses its set-point (on the commanded side,
        not in the middle of a turn), and where to move a wing that sits on the centreline
        branch (or at the leeward stop with too much drive) meanwhile; NaN if it does not.

        A speed miss counts only where the present trim keeps it (:meth:`_trim_speed`). At
        a speed below the polar's the steady trims form two branches (spec section 3): near
        the apparent-wind line ``f = beta mod pi`` (small normal force, little heel and yaw)
        and near the centreline (a large normal force whose heel and yaw moment the rudder
        has to hold). The goal is the middle of the eased branch: between ``f`` and the
        thrust maximum ``beta / 2`` forward of the beam. Aft of it ``f`` lies on the
        windward side, and the least drive on the leeward side is at the stop
        (``-2 cos(beta)``, nothing at the beam): where that stop still drives the boat
        ``cross_speed_mps`` beyond the commanded speed, between ``f`` and the windward stop
        (reached through the centreline, a run-off; a boat too slow there is the trap of
        :meth:`__call__`), otherwise between the thrust maximum and the leeward stop.
        """
        s = self.settings
        herr = abs(wrap_angle(float(state[S.PSI]) - ref.psi_rad))
        du = float(state[S.U]) - ref.u_mps
        ds = float(state[S.DS])
        sign = 1 if du > 0.0 else -1
        tol = s.trim_speed_mps
        poor = herr > s.trim_heading_rad or (
            abs(du) > tol and self._trim_speed(ref, ds, sign, wind, current, tol)
        )
        if not (same_side and poor and herr <= s.trim_max_heading_rad):
            return False, math.nan
        x = lee * ds  # > 0: leeward of the centreline
        half = 0.5 * abs(beta_ref)  # thrust maximum, leeward
        if abs(beta_ref) <= 0.5 * math.pi:  # forward of the beam: f = beta, leeward
            feather = abs(beta_ref)
            return True, (lee * 0.5 * (feather + half) if x < 0.75 * half else math.nan)
        feather = math.pi - abs(beta_ref)  # aft of the beam: f on the windward side
        if x <= -feather:  # on the windward eased branch already
            return True, math.nan
        stop = self.sail_max_rad
        if self._trim_speed(ref, lee * stop, 1, wind, current, s.cross_speed_mps):
            # even the leeward stop drives the boat well beyond u_d: the eased trims of u_d
            # are on the windward branch, worth the crossing
            return True, -lee * 0.5 * (feather + stop)
        return True, (lee * 0.5 * (half + stop) if x < 0.75 * half else math.nan)

    @staticmethod
    def _held_leeward(beta: float, lee: int) -> float:
        """Where the wing is held on the leeward side (``lee``) while the boat turns, for the
        present apparent-wind angle ``beta``: midway between the thrust maximum
        ``beta / 2`` and the least side force on that side (feathered, ``f = beta``, forward
        of the beam; square to the boat, 90 deg, aft of it), so the wing drives without a
        yaw moment the rudder cannot hold."""
        b = abs(beta) if (beta > 0.0) == (lee > 0) else math.pi  # wind from the other side
        return lee * 0.5 * (min(b, 0.5 * math.pi) + 0.5 * b)

    def _enter(self, phase: Phase) -> None:
        self.phase = phase
        self._phase_s = 0.0
        if phase == Phase.IDLE:
            self.side = 0
            self._trap_s = 0.0

    def __call__(
        self,
        state: np.ndarray,
        ref: Reference,
        wind_speed: float,
        wind_from: float,
        planned_sail_rad: float,
        planned_u_mps: float,
        current: CurrentSample | None = None,
    ) -> SailPlan:
        """The :class:`SailPlan` of this sample (:data:`IDLE` when there is no trap).

        ``planned_sail_rad`` and ``planned_u_mps`` are the terminal sail angle and surge
        speed of the NMPC's last plan (the current ones when there is none); ``current``
        the water current (None: none).
        """
        s = self.settings
        if not s.enabled:
            return IDLE
        beta_ref = steady_apparent_wind_angle(
            ref.psi_rad, ref.u_mps, wind_speed, wind_from, self.boat, current
        )
        lee = 1 if beta_ref > 0.0 else -1  # leeward side of the wing on the commanded course
        ds = float(state[S.DS])
        psi = float(state[S.PSI])
        beta = apparent_wind_angle(state, wind_speed, wind_from, self.boat, current)
        same_side = (beta > 0.0) == (beta_ref > 0.0)  # not in the middle of a tack or gybe
        if self.phase == Phase.IDLE:
            c = math.cos(beta_ref)
            held = -lee * planned_sail_rad >= self.sail_max_rad - s.stop_margin_rad
            # the stop drives nothing on the commanded course, or less than the leeward
            # side while the boat is slow
            no_drive = -2.0 * c <= 0.0
            gain = -2.0 * c < s.gain_ratio * (1.0 - c)
            u = float(state[S.U])
            # slow, and the plan does not see the boat gather speed (not just out of a turn)
            slow = u < ref.u_mps - s.deficit_mps and planned_u_mps < u + s.deficit_mps
            trapped = same_side and held and (no_drive or (gain and slow))
            far = abs(wrap_angle(psi - ref.psi_rad)) > s.return_tol_rad
            if same_side and no_drive and far and -lee * ds > s.guard_rad:
                # luffing up to a course forward of the beam with the wing well to windward
                # (eased there on a broad reach): hold it leeward on the way
                self.side = lee
                self.crossings += 1
                self._enter(Phase.RETURN)
                return SailPlan(s.return_weight, self._held_leeward(beta, lee))
            self._trap_s = self._trap_s + self.dt if trapped else 0.0
            missed, goal = self._branch_goal(
                state, ref, beta_ref, lee, same_side, (wind_speed, wind_from), current
            )
            # time on the centreline branch while the set-point is missed, counted down (not
            # reset) while the wing wanders off the branch: a wing that plays about the
            # branch's edge (the NMPC trims every sample) is caught as well
            if not missed:
                self._poor_s = 0.0
            elif math.isnan(goal):
                self._poor_s = max(self._poor_s - self.dt, 0.0)
            else:
                self._poor_s += self.dt
            if (
                not math.isnan(goal)
                and self._poor_s >= s.trim_confirm_s - 1e-9
                and self._trap_s <= 0.0
            ):
                self.side = lee
                self.crossings += 1
                self._goal = goal
                self._enter(Phase.TRIM)
                return SailPlan(s.weight, goal)
            if self._trap_s < s.confirm_s - 1e-9:
                return IDLE
            self.side = lee
            self.crossings += 1
            self._enter(Phase.RUN if s.run_twa_rad > 0.0 else Phase.CROSS)
        self._phase_s += self.dt
        if self.side != lee or self._phase_s > s.timeout_s:  # new course on the other side
            self._enter(Phase.IDLE)
            return IDLE
        if self.phase == Phase.TRIM:  # (the wing's yaw moment may swing the boat meanwhile)
            if lee * self._goal < 0.0 and abs(beta_ref) <= 0.5 * math.pi:
                # a windward goal (aft of the beam) for a course now forward of it: there
                # the windward stop drives nothing (the trap); start the count again
                self._poor_s = 0.0
                self._enter(Phase.IDLE)
                return IDLE
            if abs(ds - self._goal) > s.trim_release_rad:
                # through the centreline on the run-off heading, as in a crossing
                if not (ds * self._goal < 0.0 and s.run_twa_rad > 0.0):
                    return SailPlan(s.weight, self._goal)
                run = wind_from - lee * s.run_twa_rad
                running = abs(wrap_angle(psi - wind_from)) >= s.run_twa_rad - s.run_tol_rad
                return SailPlan(s.weight if running else 0.0, self._goal, run)
            self._enter(Phase.IDLE)
            return IDLE
        target = 0.5 * beta_ref  # leeward thrust maximum on the commanded course
        run = wind_from - lee * s.run_twa_rad
        if self.phase == Phase.RUN:
            if abs(wrap_angle(psi - wind_from)) < s.run_twa_rad - s.run_tol_rad:
                return SailPlan(0.0, target, run)
            self._enter(Phase.CROSS)
        if self.phase == Phase.CROSS:
            # past the centreline the wing is in the leeward basin of every apparent wind
            # from this side (the thrust minimum lies on the other side of it)
            if not (lee * ds > s.release_rad and same_side):
                return SailPlan(s.weight, target, run if s.run_twa_rad > 0.0 else math.nan)
            self._enter(Phase.RETURN)
        # back to the course with the wing held leeward: the NMPC would otherwise luff up
        # with the wing swung to windward (its yaw moment helps the turn) and be trapped
        if abs(wrap_angle(psi - ref.psi_rad)) > s.return_tol_rad:
            return SailPlan(s.return_weight, self._held_leeward(beta, lee))
        self._enter(Phase.IDLE)
        return IDLE
