"""LOS heading and Lyapunov/backstepping speed outside the no-go zone (paper Section 4.1;
spec section 5.2, guards [A14], [A16]).

All functions are pure and work on plain floats with :mod:`math` (they run every 0.1 s sample).
Angles are in radians, clockwise from north; ``psi_tw`` is the direction the true wind comes
*from* (spec [A1]); x_e / y_e are the path-frame errors of spec section 5.1 (m).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal, NamedTuple

from sailnmpc.core.angles import in_no_go, wrap_angle
from sailnmpc.core.settings import setting


@dataclass(frozen=True)
class GuidanceParams:
    """Parameters of the trajectory guidance (paper Table 8, spec sections 5 and 6.3).

    The defaults are the configuration that works on scenarios nobody tuned for (the paper's
    Table 8 plus the deviations of the README); the paper's literal values of the deviating
    fields are :data:`sailnmpc.scenarios.presets.PAPER` (``[scenario] preset = "paper"``).

    Attributes
    ----------
    lookahead_m : LOS look-ahead distance Delta (m), "Sight = 3".
    corridor_m : zigzag corridor half-width d (m).
    overshoot_rad : heading margin theta outside the no-go boundary (rad), spec [A17].
    k1, k2 : gains of the Lyapunov speed law (1/s and 1/(m s)), spec 5.2.
    k3 : gain of the saturated-speed LOS heading law (1/s), spec 5.2.
    k4 : gain of the zigzag along-track speed law (1/s), spec [A19].
    u_min_mps : lower clamp of U_d (steerage speed, m/s), spec [A14].
    no_go_half_rad : no-go half-angle psi_zone / 2 (rad), spec [A2].
    beta_max_rad : clamp of the drift angle beta (rad), spec [A16].
    beta_u_min_mps : beta is set to 0 below this surge speed (m/s), spec [A16].
    denom_eps_m2 : singularity guard eps_D of the Lyapunov law (m^2), spec [A14]: within it
        of the singular curve ``Delta x_e = y_e^2`` (which lies in x_e >= 0, where the law
        asks for up to U_max) the law is replaced by ``U_A - k1 x_e``.
    zigzag_cos_min : lower guard of cos(psi_d - psi_A + beta) in the zigzag law, spec 5.3.
    zigzag_speed_floor : the zigzag speed law never asks for less than this fraction of U_max
        (a deviation: slowed to steerage speed close-hauled, the boat stalls and its next tack
        fails; 0 = the paper's clamp at ``u_min_mps``); must be < 1.
    zigzag_tack_speed_mps : nor less than this speed (m/s; at most U_max): a deviation, in
        light wind a boat slowed to ``zigzag_speed_floor * U_max`` stalls in its next tack
        (8 m/s mean wind, floor 0.5: u down to 0.02-0.07 m/s); 0 = off (the paper).
    min_tack_interval_s : anti-chattering: minimum time between two tacks (s).
    corner_tack_s : when another leg follows, the zigzag also tacks towards the path once coming
        back would take the time left on the leg, ``|y_e| / |dy_e/dt| + corner_tack_s`` (s);
        0 disables it (the paper).
    corner_plan_s : within this time of a corner (s) the zigzag narrows its last boards so
        that the boat arrives on the tack that leads into the next leg (see
        :mod:`sailnmpc.guidance.corner`); 0 = off.
    tack_duration_s : the arrival planner's model of a tack: the cross-track rate reverses
        linearly over this time (s), so the boat first drifts on by ``v * T / 4`` and is back
        where it tacked after ``T``.
    corner_lead_s : the guidance steers by the next leg this long before each corner (s), with
        the next leg's reference point extrapolated back from the corner (a deviation: the
        boat turns before the corner rather than after it); 0 = the paper.
    los_lead_s : the LOS laws act on the cross-track error predicted this far ahead (s),
        ``y_e + los_lead_s * dy_e/dt`` (a deviation: a derivative term that damps the approach
        to a line, e.g. joining a leg after a corner); 0 = the paper's laws on y_e.
    tack_lead_s : the zigzag switches side when the cross-track error predicted this far ahead
        (s) reaches the corridor, ``y_e + tack_lead_s * dy_e/dt`` (0: the paper's rule on y_e).
    tack_entry_s : in a current against the leg (guidance over ground), the zigzag asks for
        U_max this long (s) before its next tack is due (the predicted error reaching the
        corridor): a boat slowed by the speed law to a reduced target enters the tack slowly,
        nearly stops in it, and the current sets it back (comb, 0.2 m/s towards 135 deg: 0.56
        m/s into the tack, 5.4 m of along-track loss). 0 = off; no effect in still water or
        in a current with or across the leg (there a slow tack loses nothing to the current,
        and a boat at full speed that cannot slow below the floor runs ahead: towards 0 deg,
        leg-2 mean |x_e| 30 m).
    tack_complete_tol_rad : a tack counts as complete once the heading is on the commanded side
        of the wind and within this angle of the commanded zigzag heading (rad).
    zigzag_exit_margin_rad : hysteresis for leaving zigzag *within* a leg (wind shifts): leave
        when ``|wrap(psi_A - psi_tw)| >= no_go_half_rad + margin`` (rad). At a leg change the
        decision is made without margin (spec [A18]: leave when the leg becomes sailable).
    zigzag_entry : initial tack rule, ``"heading"`` (side of the current heading, spec default)
        or ``"los"`` (side of the LOS heading at entry, the paper's rule).
    wind_filter_tau_s : time constant of a circular low-pass filter on psi_tw used by the
        guidance (s); 0 disables it (the paper uses the instantaneous wind, spec 5.3).
    target_fraction : a leg whose speed is beyond what the boat can make good in the leg's mean
        wind tracks this fraction of that reach instead (a deviation; 0 = the legs as given,
        the paper); see :mod:`sailnmpc.guidance.feasible`.
    tack_efficiency : the share of the close-hauled boards' speed made good that the zigzag's
        tacks leave (the reach of an upwind leg; measured 0.87-0.89 at 8-16 m/s).
    nogo_setpoints : ``"close-hauled"``: a set-point heading inside the no-go zone is sailed
        close-hauled on the nearer tack (a deviation); ``"as-given"``: the paper.
    ignore_current : with a ``[current]``, the trajectory guidance works on the velocity over
        ground and steers the heading that makes good the LOS course against the current's
        set (:mod:`sailnmpc.guidance.set_drift`); ``True`` makes it blind to the current (it
        then steers as in still water), for comparison.
    leeward_tack : ``"tack"``: on a leg outside the no-go zone but closer to the wind than the
        close-hauled course over ground of the polar, a boat at least the corridor
        ``corridor_m`` to leeward of the path, not closing on it, whose LOS heading is clipped
        at the no-go boundary (it cannot point high enough to come back: close-hauled it
        makes leeway, its course over ground is wider than the leg) tacks onto the other board
        until the
        predicted cross-track error ``y_e + tack_lead_s dy_e/dt`` is back at the path, and
        LOS resumes (a deviation, :class:`sailnmpc.guidance.tracking.TrajectoryGuidance`);
        ``"none"``: the paper (LOS stays clipped, the boat keeps its offset).
    """

    lookahead_m: float = setting(3.0, gt=0.0)
    corridor_m: float = setting(10.0, gt=0.0)
    overshoot_rad: float = setting(math.radians(5.0), ge=0.0)
    k1: float = setting(0.1, ge=0.0)
    k2: float = setting(0.1, ge=0.0)
    k3: float = setting(0.1, ge=0.0)
    k4: float = setting(0.5, ge=0.0)  # paper 0.05 (README, Deviations; presets.PAPER)
    u_min_mps: float = setting(0.3, gt=0.0)
    no_go_half_rad: float = setting(math.radians(45.0), gt=0.0, lt=math.pi / 2)
    beta_max_rad: float = setting(math.radians(15.0), ge=0.0)
    beta_u_min_mps: float = setting(0.3, ge=0.0)
    denom_eps_m2: float = setting(1e-3, gt=0.0)
    zigzag_cos_min: float = setting(0.2, gt=0.0, le=1.0)
    zigzag_speed_floor: float = setting(0.5, ge=0.0, lt=1.0)  # paper 0
    zigzag_tack_speed_mps: float = setting(0.7, ge=0.0)  # paper 0
    min_tack_interval_s: float = setting(10.0, ge=0.0)
    tack_lead_s: float = setting(4.0, ge=0.0)  # paper 0
    tack_entry_s: float = setting(8.0, ge=0.0)
    corner_tack_s: float = setting(11.0, ge=0.0)  # paper 0
    corner_plan_s: float = setting(0.0, ge=0.0)
    tack_duration_s: float = setting(15.0, gt=0.0)
    corner_lead_s: float = setting(5.0, ge=0.0)  # paper 0
    los_lead_s: float = setting(1.5, ge=0.0)  # paper 0
    tack_complete_tol_rad: float = setting(math.radians(20.0), ge=0.0)
    zigzag_exit_margin_rad: float = setting(math.radians(5.0), ge=0.0)
    zigzag_entry: Literal["heading", "los"] = "heading"
    wind_filter_tau_s: float = setting(0.0, ge=0.0)
    target_fraction: float = setting(0.9, ge=0.0, le=1.0)  # paper 0
    tack_efficiency: float = setting(0.88, gt=0.0, le=1.0)
    nogo_setpoints: Literal["close-hauled", "as-given"] = "close-hauled"  # paper "as-given"
    ignore_current: bool = False
    leeward_tack: Literal["tack", "none"] = "tack"  # paper "none"

    def __post_init__(self) -> None:
        choices = {
            "zigzag_entry": ("heading", "los"),
            "nogo_setpoints": ("close-hauled", "as-given"),
            "leeward_tack": ("tack", "none"),
        }
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name in choices:
                if value not in choices[f.name]:
                    raise ValueError(f"guidance.{f.name}: expected one of {choices[f.name]}")
                continue
            if f.name == "ignore_current":
                if not isinstance(value, bool):
                    raise ValueError(f"guidance.{f.name}: expected true or false, got {value!r}")
                continue
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"guidance.{f.name}: expected a number, got {value!r}")
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"guidance.{f.name}: expected a finite value >= 0, got {value!r}")
        for name in ("lookahead_m", "corridor_m", "u_min_mps", "zigzag_cos_min"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"guidance.{name}: must be > 0")
        if self.zigzag_cos_min > 1.0:
            raise ValueError("guidance.zigzag_cos_min: must be <= 1")
        if not 0.0 < self.tack_efficiency <= 1.0 or self.target_fraction > 1.0:
            raise ValueError("guidance.tack_efficiency, target_fraction: must lie in (0, 1]")
        if self.zigzag_speed_floor >= 1.0:
            raise ValueError("guidance.zigzag_speed_floor: must be < 1")
        if not 0.0 < self.no_go_half_rad < math.pi / 2:
            raise ValueError("guidance.no_go_half_rad: must lie in (0, pi/2)")
        if self.no_go_half_rad + self.overshoot_rad >= math.pi:
            raise ValueError("guidance.overshoot_rad: no_go_half_rad + overshoot_rad must be < pi")


class LosCommand(NamedTuple):
    """Result of :func:`los_guidance`: desired total speed U_d (m/s), heading psi_d (rad,
    wrapped), whether the saturated-speed heading law was used and whether the no-go clip
    acted."""

    speed_mps: float
    heading_rad: float
    saturated: bool
    clipped: bool


def side(angle_rad: float) -> int:
    """Sign of an angle in {+1, -1} (0 counts as +1)."""
    return 1 if angle_rad >= 0.0 else -1


def drift_angle(u_mps: float, v_mps: float, phi_rad: float, params: GuidanceParams) -> float:
    """Drift (leeway) angle beta = atan2(v cos phi, u) (rad), spec 5.1, guarded as [A16]:
    0 when ``u < beta_u_min_mps`` and clamped to ``+-beta_max_rad``."""
    if u_mps < params.beta_u_min_mps:
        return 0.0
    beta = math.atan2(v_mps * math.cos(phi_rad), u_mps)
    lim = params.beta_max_rad
    return lim if beta > lim else (-lim if beta < -lim else beta)


def los_heading(psi_a_rad: float, beta_rad: float, y_e_m: float, lookahead_m: float) -> float:
    """LOS heading psi_d = psi_A - beta - atan(y_e / Delta) (rad, not wrapped), spec 5.2."""
    return psi_a_rad - beta_rad - math.atan(y_e_m / lookahead_m)


def saturated_heading(
    psi_a_rad: float,
    beta_rad: float,
    x_e_m: float,
    y_e_m: float,
    psi_a_dot_radps: float,
    u_max_mps: float,
    k3: float,
) -> float:
    """Heading for the saturated case U_d = U_max (rad, not wrapped), spec 5.2:
    psi_d = psi_A - beta - atan((k3 y_e - psi_A_dot x_e) / U_max)."""
    return psi_a_rad - beta_rad - math.atan((k3 * y_e_m - psi_a_dot_radps * x_e_m) / u_max_mps)


def lyapunov_speed(u_a_mps: float, x_e_m: float, y_e_m: float, params: GuidanceParams) -> float:
    """Unclamped Lyapunov/backstepping speed (m/s), spec 5.2 with the [A14] sign:

    U_d = (U_A x_e - k1 x_e^2 - k2 y_e^2) sqrt(y_e^2 + Delta^2) / (Delta x_e - y_e^2),

    replaced by U_A - k1 x_e when ``|Delta x_e - y_e^2| < denom_eps_m2`` (singular curve).
    """
    delta = params.lookahead_m
    y2 = y_e_m * y_e_m
    den = delta * x_e_m - y2
    if abs(den) < params.denom_eps_m2:
        return u_a_mps - params.k1 * x_e_m
    num = u_a_mps * x_e_m - params.k1 * x_e_m * x_e_m - params.k2 * y2
    return num * math.sqrt(y2 + delta * delta) / den


def clip_no_go(
    heading_rad: float, psi_a_rad: float, psi_tw_rad: float, params: GuidanceParams
) -> tuple[float, bool]:
    """Clip a heading that falls in the no-go zone to the *path-side* boundary (spec [A16]):
    psi_tw + s_A (half + theta), s_A = sign(wrap(psi_A - psi_tw)). Returns (heading, clipped)."""
    half = params.no_go_half_rad
    if not in_no_go(heading_rad, psi_tw_rad, half):
        return heading_rad, False
    s_a = side(wrap_angle(psi_a_rad - psi_tw_rad))
    return psi_tw_rad + s_a * (half + params.overshoot_rad), True


def los_guidance(
    x_e_m: float,
    y_e_m: float,
    psi_a_rad: float,
    psi_a_dot_radps: float,
    u_a_mps: float,
    beta_rad: float,
    psi_tw_rad: float,
    u_max_mps: float,
    params: GuidanceParams,
) -> LosCommand:
    """Desired total speed and heading outside the no-go zone (paper Section 4.1, spec 5.2).

    Parameters
    ----------
    x_e_m, y_e_m : along-track / cross-track errors (m), spec 5.1.
    psi_a_rad, psi_a_dot_radps : path course psi_A (rad) and its rate (rad/s).
    u_a_mps : path speed U_A (m/s).
    beta_rad : guarded drift angle (rad), :func:`drift_angle`.
    psi_tw_rad : true wind direction, coming from (rad).
    u_max_mps : maximum reachable speed U_max (m/s), spec [A15]; values below ``u_min_mps``
        are raised to ``u_min_mps`` so that the clamp interval is never empty.
    params : guidance parameters.

    Returns
    -------
    LosCommand
        U_d clamped to [U_min, U_max]; psi_d from the LOS law, or from the saturated law when
        the unclamped U_d exceeds U_max, then clipped out of the no-go zone ([A16]), wrapped
        to (-pi, pi]. The surge reference is u_d = U_d cos(beta) (left to the caller).
    """
    u_min = params.u_min_mps
    u_max = u_max_mps if u_max_mps > u_min else u_min
    u_d = lyapunov_speed(u_a_mps, x_e_m, y_e_m, params)
    if u_d > u_max:
        u_d = u_max
        psi_d = saturated_heading(
            psi_a_rad, beta_rad, x_e_m, y_e_m, psi_a_dot_radps, u_max, params.k3
        )
        saturated = True
    else:
        if u_d < u_min:
            u_d = u_min
        psi_d = los_heading(psi_a_rad, beta_rad, y_e_m, params.lookahead_m)
        saturated = False
    psi_d, clipped = clip_no_go(psi_d, psi_a_rad, psi_tw_rad, params)
    return LosCommand(u_d, wrap_angle(psi_d), saturated, clipped)
