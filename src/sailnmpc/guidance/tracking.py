"""Straight-line trajectory guidance: LOS outside the no-go zone, zigzag inside (paper
Section 4, Fig. 8; spec sections 5 and 8).

:class:`TrajectoryGuidance` is a :class:`sailnmpc.core.types.ReferenceSource`. At every
sample it computes the reference point (x_d, y_d), the path-frame errors (x_e, y_e), decides
between LOS (mode 1) and the latched zigzag (mode 2, spec [A18]) and returns the surge and
heading references u_d = U_d cos(beta), psi_d.

In a current (issue 17) the legs are lines on the chart: the errors and their rates are over
ground, the laws' course and speed are over ground, and the heading and surge references are
those through the water that make them good (:mod:`sailnmpc.guidance.set_drift`): the
current's set is compensated like the leeway. ``guidance.ignore_current`` makes the guidance
blind to the current (still-water steering), for comparison.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from sailnmpc.core.angles import wrap_angle
from sailnmpc.core.types import CurrentSample, Reference, WindSample
from sailnmpc.guidance.corner import CornerGoal
from sailnmpc.guidance.feasible import ReducedTarget
from sailnmpc.guidance.los import (
    GuidanceParams,
    clip_no_go,
    drift_angle,
    los_guidance,
    los_heading,
    side,
)
from sailnmpc.guidance.set_drift import (
    along_across,
    crab_angle,
    reach_over_ground,
    water_track,
)
from sailnmpc.guidance.trajectory import StraightLegTrajectory, path_errors
from sailnmpc.guidance.zigzag import (
    ZigzagStateMachine,
    zigzag_active_for,
    zigzag_heading,
    zigzag_speed,
)
from sailnmpc.model.dynamics import FloatMath, kinematics


class ConstantSpeedLimit:
    """A constant U_max (m/s) whatever the heading and wind (spec [A15]: acceptable on
    reaching legs only); any callable ``(heading_rad, wind) -> u_max_mps`` can be used."""

    def __init__(self, u_max_mps: float = 2.0) -> None:
        if not math.isfinite(u_max_mps) or u_max_mps <= 0.0:
            raise ValueError(f"guidance.speed_limit: must be finite and > 0, got {u_max_mps!r}")
        self.u_max_mps = float(u_max_mps)

    def __call__(self, heading_rad: float, wind: WindSample) -> float:
        return self.u_max_mps


@dataclass(frozen=True, slots=True)
class GuidanceDiagnostics:
    """Extra per-sample quantities of the last call (not part of :class:`Reference`).

    ``speed_mps`` is U_d (total speed, m/s), ``u_max_mps`` the limit used, ``beta_rad`` the
    guarded drift angle, ``psi_tw_rad`` the (possibly filtered) wind direction used,
    ``leg`` the active leg, ``saturated`` / ``clipped`` the LOS saturated-speed law and the
    no-go clip, ``tacking`` True while a zigzag tack is not yet complete, ``through_wind``
    True when the shortest turn from the current heading to psi_d passes through the wind
    direction psi_tw (a tack in any mode; where [A13] suspends the no-go constraint).
    """

    t_s: float
    leg: int
    speed_mps: float
    u_max_mps: float
    beta_rad: float
    psi_tw_rad: float
    saturated: bool
    clipped: bool
    tacking: bool
    through_wind: bool


class TrajectoryGuidance:
    """LOS / zigzag guidance along a :class:`StraightLegTrajectory` (a ``ReferenceSource``).

    Parameters
    ----------
    trajectory : the reference trajectory.
    params : guidance parameters (default :class:`GuidanceParams`).
    speed_limit : callable ``(heading_rad, wind) -> U_max`` (m/s), e.g. ``Polar.u_max``;
        evaluated at psi_A in LOS mode and at the zigzag heading in zigzag mode (spec [A15]).
        Default ``ConstantSpeedLimit(2.0)``.
    reduced_targets : the leg speeds that were beyond the boat's reach and were replaced in
        ``trajectory`` (:class:`~sailnmpc.guidance.feasible.ReducedTarget`), reported once as
        :attr:`notices`.
    min_speeds : leg index -> the slowest speed over ground (m/s) the boat can sail along that
        leg in the current (:func:`~sailnmpc.guidance.set_drift.slowest_over_ground`); in a
        current the LOS speed law never asks for less (a boat ahead of its target that cannot
        slow down waits for the target to catch up instead of being driven into a broad reach).
    close_hauled_course_rad : the close-hauled course over ground's angle off the wind (rad,
        :func:`~sailnmpc.guidance.feasible.close_hauled_course` of the polar): legs closer to
        the wind than this but outside the no-go zone get the leeward tack below. Default: the
        no-go half-angle (no such legs).

    Notes
    -----
    Mode logic (spec [A18]): on the first call and at every leg change, zigzag is entered iff
    ``|wrap(psi_A - psi_tw)| < half``; within a leg it is entered under the same condition
    and left only when ``|wrap(psi_A - psi_tw)| >= half + zigzag_exit_margin_rad`` (wind
    shifts). With ``leeward_tack = "tack"`` the zigzag is also entered on a leg outside the
    no-go zone but within ``close_hauled_course_rad`` of the wind (the close-hauled course over
    ground, the heading at the boundary plus its leeway, is no closer to the wind than the leg,
    so a clipped LOS cannot climb back to it) when the boat is the corridor d or more to
    leeward of it, LOS is clipped at the no-go boundary and the boat is not closing on the
    path (farther off the wind the clipped heading closes on the path, and the other board
    would sail away from the leg): the entry tack
    is the leeward board, which is beyond its corridor side, so the zigzag tacks onto the
    windward board at once, and it is left for LOS when the predicted cross-track error is
    back at the path. The returned heading is wrapped to (-pi, pi]; controllers apply the
    shortest-turn unwrapping of [A11]. ``psi_A_dot`` is 0 on straight legs (corner impulses
    ignored).
    """

    MODE_LOS = 1
    MODE_ZIGZAG = 2

    def __init__(
        self,
        trajectory: StraightLegTrajectory,
        params: GuidanceParams | None = None,
        speed_limit: Callable[[float, WindSample], float] | None = None,
        reduced_targets: Sequence[ReducedTarget] = (),
        min_speeds: Mapping[int, float] | None = None,
        close_hauled_course_rad: float | None = None,
    ) -> None:
        self.trajectory = trajectory
        self.min_speeds: dict[int, float] = dict(min_speeds or {})
        self.reduced_targets: tuple[ReducedTarget, ...] = tuple(reduced_targets)
        self.params = params if params is not None else GuidanceParams()
        half = self.params.no_go_half_rad
        self.close_hauled_course_rad = (
            half if close_hauled_course_rad is None else max(float(close_hauled_course_rad), half)
        )
        self.speed_limit = speed_limit if speed_limit is not None else ConstantSpeedLimit(2.0)
        self.zigzag = ZigzagStateMachine(self.params)
        self.reset()

    def reset(self) -> None:
        """Forget the zigzag latch, the tack log, the leg memory and the wind filter."""
        self.zigzag.reset()
        self._leg = -1
        self._wind_c = math.nan
        self._wind_s = math.nan
        self._t_prev = math.nan
        self._beating_back = False  # zigzag entered to leeward of a leg outside the no-go zone
        self.last: GuidanceDiagnostics | None = None

    @property
    def notices(self) -> tuple[str, ...]:
        """One line per reduced target (for the run's warnings)."""
        return tuple(r.notice() for r in self.reduced_targets)

    @property
    def n_tacks(self) -> int:
        """Number of zigzag tack switches since :meth:`reset`."""
        return self.zigzag.n_tacks

    @property
    def tack_times_s(self) -> tuple[float, ...]:
        """Times (s) of the zigzag tack switches since :meth:`reset`."""
        return tuple(self.zigzag.tack_times_s)

    @property
    def zigzag_entry_times_s(self) -> tuple[float, ...]:
        """Times (s) at which zigzag mode was entered since :meth:`reset`."""
        return tuple(self.zigzag.entry_times_s)

    def _wind_direction(self, t: float, psi_tw: float) -> float:
        tau = self.params.wind_filter_tau_s
        if tau <= 0.0:
            return psi_tw
        c, s = math.cos(psi_tw), math.sin(psi_tw)
        if math.isnan(self._wind_c) or not t > self._t_prev:
            self._wind_c, self._wind_s = c, s
        else:
            a = (t - self._t_prev) / (tau + t - self._t_prev)
            self._wind_c += a * (c - self._wind_c)
            self._wind_s += a * (s - self._wind_s)
        self._t_prev = t
        return math.atan2(self._wind_s, self._wind_c)

    def _corner_goal(self, leg: int, psi_a: float, psi_tw: float) -> CornerGoal | None:
        """What the next leg wants (None if it is upwind too, or if none follows): the tack
        it starts from, and an arrival ``0.7 corner_lead_s U_next`` m across the old path on
        the side away from the next leg (a close-hauled boat covers about that across the old
        path while it turns during the lead time)."""
        legs = self.trajectory.legs
        if leg + 1 >= len(legs):
            return None
        nxt = legs[leg + 1]
        if zigzag_active_for(nxt.course_rad, psi_tw, self.params):
            return None
        away = -side(math.sin(nxt.course_rad - psi_a))
        target = away * 0.7 * self.params.corner_lead_s * nxt.speed_mps
        tack = side(wrap_angle(nxt.course_rad - psi_tw))
        return CornerGoal(tack, target, nxt.speed_mps, legs[leg].speed_mps)

    def _time_to_corner(self, t: float) -> float:
        """Time (s) until the guidance switches to the next leg (``corner_lead_s`` early)."""
        t_left = self.trajectory.time_to_corner(t) - self.params.corner_lead_s
        return t_left if t_left > 0.0 else math.inf

    def _tack_due(self, sigma: int, y_e: float, y_e_rate: float) -> bool:
        """Whether the zigzag's next tack is due within ``tack_entry_s`` (s): moving outwards
        on a completed tack, the predicted error ``y_e + tack_lead_s dy_e/dt`` reaches the
        corridor within that time."""
        p, zz = self.params, self.zigzag
        out = sigma * y_e_rate
        if p.tack_entry_s <= 0.0 or not zz.tack_complete or out <= 0.05:
            return False
        return (zz.corridor_m - sigma * y_e) / out - p.tack_lead_s <= p.tack_entry_s

    def __call__(
        self, t: float, state: np.ndarray, wind: WindSample, current: CurrentSample | None = None
    ) -> Reference:
        """Reference for the sample starting at ``t`` (s) from the 10-entry state
        [u, v, p, r, phi, psi, x, y, delta_s, delta_r] (``u, v`` through the water, ``x, y``
        over ground), the wind and the water current (None: none; module docstring)."""
        p = self.params
        cur = current
        if cur is None or p.ignore_current or (cur.north_mps == 0.0 and cur.east_mps == 0.0):
            cur = None
        vals = state.tolist() if hasattr(state, "tolist") else list(state)
        u, v, p_rate, r_rate, phi, psi, x, y = vals[:8]
        true = self.trajectory.sample(t)
        path = self.trajectory.anticipated(t, p.corner_lead_s, true)
        psi_a = path.course_rad
        psi_a_dot = path.course_rate_radps
        u_a = path.speed_mps
        c = math.cos(psi_a)
        s = math.sin(psi_a)
        dx = x - path.x_d_m
        dy = y - path.y_d_m
        x_e = c * dx + s * dy
        y_e = -s * dx + c * dy
        beta = drift_angle(u, v, phi, p)
        psi_tw = self._wind_direction(t, wind.from_rad)

        flow = None if cur is None else (cur.north_mps, cur.east_mps)
        _, _, x_dot, y_dot = kinematics(FloatMath, (u, v, p_rate, r_rate), phi, psi, flow)
        y_e_rate = -s * x_dot + c * y_dot  # over ground
        zz = self.zigzag
        new_leg = path.leg != self._leg
        self._leg = path.leg
        upwind = zigzag_active_for(psi_a, psi_tw, p)
        leeward = side(wrap_angle(psi_a - psi_tw))  # the side of the path the wind pushes to
        if zz.active and self._beating_back and not upwind:
            if new_leg or leeward * (y_e + p.tack_lead_s * y_e_rate) <= 0.0:
                zz.exit()
                self._beating_back = False
        elif zz.active:
            self._beating_back = False
            margin = 0.0 if new_leg else p.zigzag_exit_margin_rad
            if not zigzag_active_for(psi_a, psi_tw, p, margin):
                zz.exit()
        elif upwind:
            zz.enter(t, psi, psi_tw, los_heading(psi_a, beta, y_e, p.lookahead_m))

        y_los = y_e + p.los_lead_s * y_e_rate
        cmd = None
        if not zz.active:
            u_max = self.speed_limit(psi_a, wind)
            if cur is not None:  # the reach over ground along the leg
                u_max = reach_over_ground(u_max, cur, psi_a)
            cmd = los_guidance(x_e, y_los, psi_a, psi_a_dot, u_a, beta, psi_tw, u_max, p)
            band = abs(wrap_angle(psi_a - psi_tw)) < self.close_hauled_course_rad
            stuck = band and leeward * y_los >= p.corridor_m and leeward * y_e_rate >= 0.0
            if p.leeward_tack == "tack" and cmd.clipped and stuck:
                zz.enter(t, psi, psi_tw, cmd.heading_rad)
                self._beating_back = True
        if zz.active:
            t_left = self._time_to_corner(t)
            goal = None
            if t_left <= p.corner_plan_s:
                goal = self._corner_goal(path.leg, psi_a, psi_tw)
            sigma = zz.update(t, psi, psi_tw, y_e, y_e_rate, t_left, goal)
            psi_d = zigzag_heading(psi_tw, sigma, p)
            u_max = self.speed_limit(psi_d, wind)
            c_par = 0.0 if cur is None else along_across(cur, psi_a)[0]
            speed = zigzag_speed(u_a - c_par, psi_a_dot, x_e, y_e, psi_d, psi_a, beta, u_max, p)
            if c_par < -1e-6 and self._tack_due(sigma, y_e, y_e_rate):  # against the leg
                speed = max(speed, u_max)  # into the tack at full speed (tack_entry_s)
            mode, saturated, clipped, tacking = self.MODE_ZIGZAG, False, False, not zz.tack_complete
        else:
            assert cmd is not None
            sigma = 0
            speed, psi_d = cmd.speed_mps, cmd.heading_rad
            clipped = cmd.clipped
            if cur is not None:
                speed = max(speed, self.min_speeds.get(path.leg, 0.0))
            if cur is not None:  # through the water: make good course psi_d + beta
                course = psi_d + beta
                _, speed = water_track(course, speed, cur, p.u_min_mps)
                v_water = max(math.hypot(u, v * math.cos(phi)), p.u_min_mps)
                crab = crab_angle(course, v_water, cur)
                psi_d, clip2 = clip_no_go(psi_d + crab, psi_a, psi_tw, p)
                psi_d, clipped = wrap_angle(psi_d), clipped or clip2
            mode, saturated, tacking = self.MODE_LOS, cmd.saturated, False

        rel = wrap_angle(psi - psi_tw)
        through = rel * (rel + wrap_angle(psi_d - psi)) < 0.0
        self.last = GuidanceDiagnostics(
            t, path.leg, speed, u_max, beta, psi_tw, saturated, clipped, tacking, through
        )
        if true is not path:  # anticipating a corner: log the errors of the true leg
            x_e, y_e = path_errors(x, y, true.x_d_m, true.y_d_m, true.course_rad)
        return Reference(
            u_mps=speed * math.cos(beta),
            psi_rad=psi_d,
            x_d_m=true.x_d_m,
            y_d_m=true.y_d_m,
            x_e_m=x_e,
            y_e_m=y_e,
            mode=mode,
            tack=sigma,
            course_rad=true.course_rad,
        )
