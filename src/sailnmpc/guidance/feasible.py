"""What the boat can do in a given wind: reachable leg speeds and sailable set-point headings
(issue 14; a deviation from the paper, whose guidance asks for whatever the reference says).

A straight leg of course psi_A sailed in a mean wind (speed V, from psi_tw) can be made good
at most at

* outside the no-go zone (LOS mode): the polar speed at that course, ``V_polar(TWA) V / V0``
  (spec [A15], linear in the wind speed);
* inside it (the upwind zigzag, spec 5.3): the mix of the two close-hauled boards at
  ``psi_tw +- (psi_zone / 2 + theta)`` whose time shares cancel the cross-track velocity
  (so the mix follows the leg on average), times ``tack_efficiency``: the share of the
  boards' speed made good that the tacks leave. Measured on the comb's upwind leg (d = 10 m,
  paper-variable wind, target beyond reach): 0.34 / 0.51 / 0.66 m/s made good at 8 / 12 /
  16 m/s against 0.386 / 0.574 / 0.761 m/s for the boards alone, a share of 0.87-0.89.

A leg whose speed U_A is beyond that reach is given ``target_fraction`` of it instead, so that
the along-track speed law keeps a margin and x_e stays bounded. Velocities made good use the
earth-frame velocity of paper Eq. 2: along a direction at ``a`` from the heading,
``u cos(a) - v cos(phi) sin(a)``. Units: m/s, rad.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from sailnmpc.core.angles import wrap_angle

if TYPE_CHECKING:
    from sailnmpc.core.mission import Mark
    from sailnmpc.model.polar import Polar


@dataclass(frozen=True)
class ReducedTarget:
    """A reference speed beyond the boat's reach and what is tracked instead.

    Attributes
    ----------
    what : str
        The target's field, e.g. ``reference.legs[1].speed_mps``.
    requested_mps : float
        The reference speed asked for (m/s).
    reachable_mps : float
        The best speed the boat can make good along the course in the mean wind (m/s).
    target_mps : float
        The speed tracked instead, ``target_fraction * reachable_mps`` (m/s).
    best_vmg_mps : float
        The polar's best velocity made good to windward in that wind (m/s), for reference.
    upwind : bool
        Whether the course lies inside the no-go zone (sailed by tacking).
    wind_speed_mps, wind_from_rad : float
        The mean wind the reach was computed for (m/s, rad).
    current_mps, current_towards_rad : float
        The mean current the reach over ground was computed for (m/s, rad; 0: none,
        :func:`~sailnmpc.guidance.set_drift.reach_over_ground`). A reach of 0 is a course
        the boat cannot make good at all: the current sets it back faster than it sails.
    too_slow : bool
        The reference speed is *below* the slowest the boat can sail along the course with its
        wing fully eased (``reachable_mps``; a current setting it to windward makes it bear
        away, :func:`~sailnmpc.guidance.set_drift.slowest_over_ground`); ``target_mps`` is
        then above the request.
    leg : int
        The leg's index (-1: not a leg).
    """

    what: str
    requested_mps: float
    reachable_mps: float
    target_mps: float
    best_vmg_mps: float
    upwind: bool
    wind_speed_mps: float
    wind_from_rad: float
    current_mps: float = 0.0
    current_towards_rad: float = 0.0
    too_slow: bool = False
    leg: int = -1

    @property
    def unreachable(self) -> bool:
        """True when the course cannot be made good at all (reach 0)."""
        return self.reachable_mps <= 0.0 and not self.too_slow

    def notice(self) -> str:
        """One line for the run's warnings."""
        how = "by tacking" if self.upwind else "on that course"
        if self.current_mps > 0.0:
            how += (
                f" in a current of {self.current_mps:.3g} m/s towards "
                f"{math.degrees(self.current_towards_rad) % 360.0:.0f} deg"
            )
        if self.too_slow:
            return (
                f"{self.what} = {self.requested_mps:g} m/s is below the slowest the boat can "
                f"sail with its wing eased {how} in {self.wind_speed_mps:.3g} m/s of wind from "
                f"{math.degrees(self.wind_from_rad) % 360.0:.0f} deg "
                f"({self.reachable_mps:.3f} m/s): tracking {self.target_mps:.3f} m/s instead"
            )
        if self.unreachable:
            return (
                f"{self.what} = {self.requested_mps:g} m/s is unreachable: the boat cannot make "
                f"good any speed {how} in {self.wind_speed_mps:.3g} m/s of wind from "
                f"{math.degrees(self.wind_from_rad) % 360.0:.0f} deg: tracking "
                f"{self.target_mps:.3f} m/s"
            )
        return (
            f"{self.what} = {self.requested_mps:g} m/s is beyond what the boat can make good "
            f"{how} in {self.wind_speed_mps:.3g} m/s of wind from "
            f"{math.degrees(self.wind_from_rad) % 360.0:.0f} deg ({self.reachable_mps:.3f} m/s; "
            f"best VMG {self.best_vmg_mps:.3f} m/s): "
            + (
                "tracking it as given (guidance.target_fraction = 0)"
                if self.target_mps == self.requested_mps
                else f"tracking {self.target_mps:.3f} m/s instead"
            )
        )

    def to_json_dict(self) -> dict[str, float | str | bool]:
        """JSON-ready fields (``summary.json`` ``reduced_targets``; the current's only with
        one)."""
        out: dict[str, float | str | bool] = {
            "field": self.what,
            "requested_mps": self.requested_mps,
            "reachable_mps": round(self.reachable_mps, 6),
            "target_mps": round(self.target_mps, 6),
            "best_vmg_mps": round(self.best_vmg_mps, 6),
            "upwind": self.upwind,
            "wind_speed_mps": self.wind_speed_mps,
            "wind_from_deg": round(math.degrees(self.wind_from_rad), 6),
        }
        if self.current_mps > 0.0:
            out["current_mps"] = round(self.current_mps, 6)
            out["current_towards_deg"] = round(math.degrees(self.current_towards_rad), 6)
            out["unreachable"] = self.unreachable
            out["too_slow"] = self.too_slow
        return out


def made_good(polar: Polar, twa_rad: float, along_rad: float, scale: float = 1.0) -> float:
    """Steady speed made good (m/s) along the direction ``along_rad`` (relative to the wind's
    from-direction, like ``twa_rad``) when sailing at the polar's maximum speed on the
    true-wind angle ``twa_rad``; the polar's velocities are multiplied by ``scale``."""
    a = twa_rad - along_rad
    u = polar.speed_at(twa_rad) * scale
    v = polar.sway_at(twa_rad) * scale
    return u * math.cos(a) - v * math.cos(polar.roll_at(twa_rad)) * math.sin(a)


def tacking_made_good(
    polar: Polar, course_twa_rad: float, board_rad: float, scale: float, cross_mps: float = 0.0
) -> float:
    """Speed made good (m/s) through the water along a course ``course_twa_rad`` off the wind
    by boards at ``+-board_rad`` off the wind, their time shares chosen so that the
    cross-course velocities over ground cancel (no tack losses); ``cross_mps`` is a current
    across the course (m/s, positive to its right), which shifts the shares, not the boards'
    speed along it."""
    along, cross = [], []
    for twa in (board_rad, -board_rad):
        along.append(made_good(polar, twa, course_twa_rad, scale))
        cross.append(made_good(polar, twa, course_twa_rad + math.pi / 2, scale) + cross_mps)
    if cross[0] * cross[1] >= 0.0:  # both boards on one side: the better board alone
        return max(along)
    w = cross[1] / (cross[1] - cross[0])
    return w * along[0] + (1.0 - w) * along[1]


def leeway_rad(polar: Polar, twa_rad: float) -> float:
    """Angle (rad) from the heading to the course over ground at the polar's trim on
    ``twa_rad``: ``atan2(v cos(phi), u)`` (paper Eq. 2; positive clockwise, i.e. away from a
    wind on the port side)."""
    u = float(polar.speed_at(twa_rad))
    v = float(polar.sway_at(twa_rad))
    return math.atan2(v * math.cos(float(polar.roll_at(twa_rad))), max(u, 1e-6))


def close_hauled_course(polar: Polar, board_rad: float) -> float:
    """Angle off the wind (rad, >= ``board_rad``) of the course over ground sailed at the
    heading ``board_rad`` off the wind (the zigzag's board and the LOS no-go clip,
    psi_zone / 2 + theta, spec 5.3 and [A16]): that heading plus its leeway in the polar's
    steady state, ``board + atan2(v cos(phi), u)`` (paper Eq. 2: the earth-frame velocity
    points ``atan2(v cos(phi), u)`` to leeward of the heading).

    A straight leg closer to the wind than this cannot be regained from leeward by the clipped
    LOS heading, and is made good by tacking. The angle does not depend on the wind speed in
    the polar's linear scaling (u and v scale alike).
    """
    leeway = leeway_rad(polar, board_rad) if float(polar.speed_at(board_rad)) > 0.0 else 0.0
    return board_rad + max(leeway, 0.0)


def reachable_speed(
    polar: Polar,
    course_rad: float,
    wind_speed_mps: float,
    wind_from_rad: float,
    upwind_half_rad: float,
    board_rad: float,
    tack_efficiency: float,
    cap_mps: float,
) -> tuple[float, bool]:
    """``(speed, upwind)``: the best speed (m/s) the boat can make good along ``course_rad``
    in a steady mean wind, and whether the course is sailed by tacking, i.e. lies within
    ``upwind_half_rad`` of the wind (psi_zone / 2, or the close-hauled course over ground of
    :func:`close_hauled_course`; module docstring).
    ``board_rad`` is the zigzag's close-hauled angle off the wind (``psi_zone / 2 + theta``),
    ``cap_mps`` the absolute speed bound (Table 1)."""
    scale = max(wind_speed_mps, 0.0) / polar.wind_speed_mps
    twa = wrap_angle(course_rad - wind_from_rad)
    if abs(twa) < upwind_half_rad:
        speed = tack_efficiency * tacking_made_good(polar, twa, board_rad, scale)
        return min(max(speed, 0.0), cap_mps), True
    return min(polar.speed_at(twa) * scale, cap_mps), False


def close_hauled(
    heading_rad: float, wind_from_rad: float, no_go_half_rad: float, board_rad: float, prefer: int
) -> float | None:
    """The close-hauled heading (rad, wrapped) that replaces a heading inside the no-go zone,
    ``psi_tw + s board_rad`` on the tack ``s`` nearer to ``heading_rad`` (``prefer``, +1 / -1,
    when it is dead upwind), or ``None`` when ``heading_rad`` is sailable
    (``|wrap(heading - psi_tw)| >= no_go_half_rad``, spec [A2])."""
    rel = wrap_angle(heading_rad - wind_from_rad)
    if abs(rel) >= no_go_half_rad:
        return None
    s = (1 if rel > 0.0 else -1) if abs(rel) > 1e-9 else (1 if prefer >= 0 else -1)
    return wrap_angle(wind_from_rad + s * board_rad)


def _steady_velocities(polar: Polar, scale: float, step_rad: float) -> np.ndarray:
    """Earth-frame steady velocities (m/s) at headings all round the wind, as rows
    ``(towards the wind, to its right)`` in a frame whose x axis points at the wind's
    from-direction (paper Eq. 2 with the polar's sway and roll), plus the polar's best-VMG
    trim on both tacks (its cross component taken from the maximum-speed trim there)."""
    twa = np.arange(-math.pi, math.pi, step_rad)
    u = polar.speed_at(twa) * scale
    v = polar.sway_at(twa) * scale * np.cos(polar.roll_at(twa))
    rows = [np.column_stack((u * np.cos(twa) - v * np.sin(twa), u * np.sin(twa) + v * np.cos(twa)))]
    if math.isfinite(polar.best_vmg_mps):
        a = polar.no_go_half_rad
        cross = made_good(polar, a, math.pi / 2, scale)
        vmg = polar.best_vmg_mps * scale
        rows.append(np.array([[vmg, cross], [vmg, -cross]]))
    return np.vstack(rows)


def best_made_good(
    polar: Polar, bearing_twa_rad: float, scale: float = 1.0, step_rad: float = math.radians(0.5)
) -> float:
    """The best speed (m/s) a boat can make good along a bearing ``bearing_twa_rad`` off the
    wind's from-direction, tacking or gybing freely between any two steady headings with no
    manoeuvre losses: the largest ``s`` with ``s b`` in the convex hull of the polar's steady
    velocities (:func:`_steady_velocities`, headings every ``step_rad``), i.e. the best mix of
    two headings whose cross-bearing velocities cancel. Velocities are multiplied by
    ``scale`` (the wind speed over the polar's, spec [A15])."""
    vel = _steady_velocities(polar, scale, step_rad)
    c, s = math.cos(bearing_twa_rad), math.sin(bearing_twa_rad)
    along = vel[:, 0] * c + vel[:, 1] * s
    cross = -vel[:, 0] * s + vel[:, 1] * c
    pos, neg = cross >= 0.0, cross < 0.0
    if not (pos.any() and neg.any()):
        return float(max(along.max(), 0.0))
    cp, ap = cross[pos][:, None], along[pos][:, None]
    cn, an = cross[neg][None, :], along[neg][None, :]
    w = -cn / (cp - cn)  # the share of the right-hand heading that cancels the cross velocity
    return float(max((w * ap + (1.0 - w) * an).max(), 0.0))


def leg_lower_bounds_s(
    polar: Polar,
    points: Sequence[tuple[float, float]],
    wind_from_rad: float,
    wind_speed_mps: float | None = None,
) -> list[float]:
    """Each leg's least time (s) between consecutive ``points`` (north, east in m): its length
    over :func:`best_made_good` along its bearing, in a steady wind from ``wind_from_rad``
    (rad) of ``wind_speed_mps`` (m/s; default: the polar's). ``inf`` for a leg no steady
    heading makes good."""
    scale = 1.0 if wind_speed_mps is None else max(wind_speed_mps, 0.0) / polar.wind_speed_mps
    out = []
    for (n0, e0), (n1, e1) in itertools.pairwise(points):
        length = math.hypot(n1 - n0, e1 - e0)
        if length == 0.0:
            out.append(0.0)
            continue
        vmg = best_made_good(polar, math.atan2(e1 - e0, n1 - n0) - wind_from_rad, scale)
        out.append(length / vmg if vmg > 0.0 else math.inf)
    return out


def lower_bound_s(
    polar: Polar,
    marks: Sequence[Mark],
    start: tuple[float, float] | None,
    wind_from_rad: float,
    wind_speed_mps: float | None = None,
) -> float:
    """The polar's lower bound (s) of the time to sail a course (issue 16): the sum of
    :func:`leg_lower_bounds_s` from ``start`` (north, east in m) through the marks' centres,
    or from the first mark to the last when ``start`` is ``None`` (the WRSC fleet race's
    timed part). No boat of this model beats it in that steady wind, except by cutting
    inside the acceptance circles (the legs run centre to centre) or riding gusts."""
    points = [(m.north_m, m.east_m) for m in marks]
    if start is not None:
        points.insert(0, (float(start[0]), float(start[1])))
    return float(sum(leg_lower_bounds_s(polar, points, wind_from_rad, wind_speed_mps)))
