"""Upwind zigzag strategy with a lateral corridor (paper Section 4.2; spec 5.3, [A17]-[A19]).

Geometry (sign check). With psi_tw the direction the wind comes from, the two close-hauled
headings are psi_tw + sigma (psi_zone/2 + theta), sigma in {+1, -1}. The cross-track error
obeys y_e_dot = U sin(psi - psi_A + beta) (spec 5.1, straight leg). While zigzag is latched
the path course satisfies |wrap(psi_A - psi_tw)| < psi_zone/2, so for sigma = +1

    psi - psi_A = (psi_tw - psi_A) + psi_zone/2 + theta  in  (theta, psi_zone + theta),

which lies in (0, pi) for psi_zone/2 = 45 deg: y_e increases (the boat sails to the right of
the path) and the tack must switch to sigma = -1 when y_e >= +d; symmetrically sigma = -1 makes
y_e decrease and switches at y_e <= -d. Example: wind from north (psi_tw = 0), path north,
heading 50 deg (north-east) moves the boat east = to the right of a northbound path. The
spec's signs are therefore correct, for any wind direction (the test suite checks 0, 45, 90
and 200 deg).

Anti-chattering (not in the paper): a switch additionally requires that the previous tack is
complete (the heading is on the commanded side of the wind, ``sign(wrap(psi - psi_tw)) ==
sigma``, and within ``tack_complete_tol_rad`` of the commanded heading; latched once reached)
and that ``min_tack_interval_s`` has passed since the previous switch. The corridor test is
one-sided per tack (sigma = +1 only looks at y_e >= +d), which is itself a hysteresis of
width 2 d.
"""

from __future__ import annotations

import math

from sailnmpc.core.angles import in_no_go, wrap_angle
from sailnmpc.guidance.corner import CornerGoal, plan_corridor
from sailnmpc.guidance.los import GuidanceParams, side


def zigzag_active_for(
    psi_a_rad: float, psi_tw_rad: float, params: GuidanceParams, margin_rad: float = 0.0
) -> bool:
    """True iff the path course itself is upwind: |wrap(psi_A - psi_tw)| < half + margin
    (spec [A18] latch condition)."""
    return in_no_go(psi_a_rad, psi_tw_rad, params.no_go_half_rad + margin_rad)


def zigzag_heading(psi_tw_rad: float, sigma: int, params: GuidanceParams) -> float:
    """Commanded close-hauled heading psi_tw + sigma (psi_zone/2 + theta) (rad, wrapped),
    spec 5.3."""
    return wrap_angle(psi_tw_rad + sigma * (params.no_go_half_rad + params.overshoot_rad))


def zigzag_speed(
    u_a_mps: float,
    psi_a_dot_radps: float,
    x_e_m: float,
    y_e_m: float,
    psi_d_rad: float,
    psi_a_rad: float,
    beta_rad: float,
    u_max_mps: float,
    params: GuidanceParams,
) -> float:
    """Along-track speed law of the zigzag (spec 5.3, V1 = x_e^2 / 2, V1_dot = -k4 x_e^2):

    U_d = (U_A - psi_A_dot y_e - k4 x_e) / cos(psi_d - psi_A + beta),

    with the cosine guarded at >= ``zigzag_cos_min`` and U_d clamped to [U_min, U_max] (m/s),
    where U_min is the largest of ``u_min_mps``, ``zigzag_speed_floor * U_max`` and
    ``min(zigzag_tack_speed_mps, U_max)`` (a boat ahead of its target keeps way on instead of
    stalling close-hauled or in its next tack; 0 = the paper). ``u_max_mps`` below
    ``u_min_mps`` is raised to ``u_min_mps``.
    """
    c = math.cos(psi_d_rad - psi_a_rad + beta_rad)
    if c < params.zigzag_cos_min:
        c = params.zigzag_cos_min
    u_d = (u_a_mps - psi_a_dot_radps * y_e_m - params.k4 * x_e_m) / c
    u_min = max(
        params.u_min_mps,
        params.zigzag_speed_floor * u_max_mps,
        min(params.zigzag_tack_speed_mps, u_max_mps),
    )
    u_max = u_max_mps if u_max_mps > u_min else u_min
    return u_min if u_d < u_min else (u_max if u_d > u_max else u_d)


class ZigzagStateMachine:
    """Tack state of the upwind zigzag: latched mode, tack side sigma, tack log.

    The owner (:class:`sailnmpc.guidance.tracking.TrajectoryGuidance`) decides when the mode is
    active; this object only chooses sigma.

    Attributes
    ----------
    active : zigzag mode latched.
    sigma : current tack (+1: heading psi_tw + half + theta, boat moves to the right of the
        path; -1: the mirror image); 0 when inactive.
    tack_times_s : times of every tack switch (s); entries do not count as tacks.
    entry_times_s : times at which the mode was entered (s).
    """

    def __init__(self, params: GuidanceParams) -> None:
        self.params = params
        self.reset()

    def reset(self) -> None:
        """Forget the latch, the tack side and the logs."""
        self.active = False
        self.sigma = 0
        self.tack_complete = True
        self.last_switch_t = -math.inf
        self.tack_times_s: list[float] = []
        self.entry_times_s: list[float] = []
        self.lateral_speed_mps = math.nan  # low-passed |dy_e/dt| on complete tacks
        self._t_last = math.nan
        self._t_plan = -math.inf  # next arrival-planning evaluation
        self.corridor_m = self.params.corridor_m  # half-width in use (planner: narrower)

    @property
    def n_tacks(self) -> int:
        """Number of tack switches so far."""
        return len(self.tack_times_s)

    def enter(self, t: float, psi_rad: float, psi_tw_rad: float, psi_los_rad: float) -> int:
        """Latch the mode at time ``t`` and choose the entry tack (spec [A18]).

        ``zigzag_entry == "heading"``: sigma = sign(wrap(psi - psi_tw)) (no immediate tack);
        ``"los"``: sigma = sign(wrap(psi_d,LOS(t_in) - psi_tw)) (paper). The entry tack is
        treated as complete, so :meth:`update` may switch at once if the boat is already
        beyond the corridor on the side this tack leads to.
        """
        ref = psi_rad if self.params.zigzag_entry == "heading" else psi_los_rad
        self.active = True
        self.sigma = side(wrap_angle(ref - psi_tw_rad))
        self.tack_complete = True
        self.last_switch_t = -math.inf
        self.entry_times_s.append(t)
        return self.sigma

    def exit(self) -> None:
        """Release the latch (the leg became sailable)."""
        self.active = False
        self.sigma = 0
        self.tack_complete = True

    def update(
        self,
        t: float,
        psi_rad: float,
        psi_tw_rad: float,
        y_e_m: float,
        y_e_rate_mps: float = 0.0,
        time_to_corner_s: float = math.inf,
        goal: CornerGoal | None = None,
    ) -> int:
        """Advance the tack logic by one sample and return sigma.

        Parameters
        ----------
        t : time (s).
        psi_rad : measured heading (rad).
        psi_tw_rad : true wind direction, coming from (rad).
        y_e_m : cross-track error (m), > 0 right of the path.
        y_e_rate_mps : its rate (m/s). With ``tack_lead_s > 0`` the switch uses the predicted
            error ``y_e + tack_lead_s * y_e_rate`` (a deviation from the paper: the boat keeps
            drifting outwards while it tacks, so switching on the prediction keeps |y_e|
            within the corridor).
        time_to_corner_s : time left on this leg when another leg follows (s). With
            ``corner_tack_s > 0`` the boat also tacks when it is moving away from the path and
            coming back would take at least the time left, ``|y_e| / |dy_e/dt| +
            corner_tack_s``, so that it reaches the corner near the path (a deviation from the
            paper: otherwise the next leg starts up to d off its reference point).
        goal : what the next leg wants (:class:`~sailnmpc.guidance.corner.CornerGoal`), given
            by the owner within ``corner_plan_s`` of a corner. Then the arrival planner
            (:func:`~sailnmpc.guidance.corner.plan_corridor`, re-planned at 1 Hz) replaces the
            corner tack above: it narrows the corridor of the boards left
            (``self.corridor_m``) so that the boat reaches the corner on ``goal.side`` near
            ``goal.target_y_m``.
        """
        p = self.params
        sigma = self.sigma
        rel = wrap_angle(psi_rad - psi_tw_rad)
        if not self.tack_complete:
            target = sigma * (p.no_go_half_rad + p.overshoot_rad)
            if side(rel) == sigma and abs(wrap_angle(rel - target)) <= p.tack_complete_tol_rad:
                self.tack_complete = True
        dt = t - self._t_last if t > self._t_last else 0.0
        self._t_last = t
        if self.tack_complete and p.corner_plan_s > 0.0:  # the planner's lateral speed
            speed = abs(y_e_rate_mps)
            if math.isnan(self.lateral_speed_mps):
                self.lateral_speed_mps = speed
            else:
                self.lateral_speed_mps += min(dt / 10.0, 1.0) * (speed - self.lateral_speed_mps)
        planning = goal is not None and goal.side != 0
        if goal is None or not planning:
            self.corridor_m = p.corridor_m
        elif self.tack_complete and t >= self._t_plan:  # re-plan the boards left, at 1 Hz
            self._t_plan = t + 1.0 - 1e-9
            since = t - self.last_switch_t
            v = max(self.lateral_speed_mps, 0.1)
            self.corridor_m = plan_corridor(y_e_m, sigma, v, time_to_corner_s, since, goal, p)
        d = self.corridor_m
        y_pred = y_e_m + p.tack_lead_s * y_e_rate_mps
        beyond = y_pred >= d if sigma > 0 else y_pred <= -d
        free = self.tack_complete and t - self.last_switch_t >= p.min_tack_interval_s
        if not beyond and p.corner_tack_s > 0.0 and not planning:
            beyond = self._corner_tack(y_e_m, y_e_rate_mps, time_to_corner_s)
        if beyond and free:
            self.sigma = -sigma
            self.tack_complete = False
            self.last_switch_t = t
            self.tack_times_s.append(t)
        return self.sigma

    def _corner_tack(self, y_e: float, rate: float, t_left: float) -> bool:
        """Whether to tack now so that the leg ends near the path (``corner_tack_s``).

        Moving away from the path at ``v = |dy_e/dt|`` at ``a = |y_e|`` from it, tack once the
        return takes the time left, ``t_left <= a / v + T`` with ``T = corner_tack_s`` the time
        a tack costs. (Also steering for the tack the next leg starts from, with two more
        tacks, was tried: it cost 6 m of along-track lag on two of five seeds.)
        """
        v = abs(rate)
        if v <= 0.05 or not math.isfinite(t_left) or y_e * rate <= 0.0:
            return False
        return t_left <= abs(y_e) / v + self.params.corner_tack_s
