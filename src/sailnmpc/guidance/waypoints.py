"""Waypoint courses: marks rounded in order, each within its acceptance radius (issue 16).

:class:`WaypointGuidance` is a :class:`~sailnmpc.core.types.ReferenceSource`. At every
sample it takes the next mark not yet reached, the bearing to it from the boat, and the
heading of :func:`~sailnmpc.guidance.laylines.steer`: straight (with the polar's leeway
allowed for) when the bearing is sailable, otherwise the best-VMG boards with a tack (or a
gybe) on the layline. The speed asked for is the polar's at the commanded heading in the
(filtered) wind (at the measured heading with ``speed_at_heading``), times
``polar_fraction`` (``speed_mps`` replaces it when given).

A mark without a side is steered for at the point of the circle of ``rounding_share`` of its
radius round it that the polar reaches soonest on the way to the next mark
(:func:`~sailnmpc.guidance.rounding.rounding_point`): a mark is reached anywhere within its
radius, so the corner is cut at the circle, not sailed to the centre. A beat or a run to a
mark starts on the board that turns the boat least now and at the mark onto the next leg
(:func:`~sailnmpc.guidance.laylines.first_board`).

A mark counts as reached at the first sample within its radius (and, for a side, with the
mark on that side of the boat's heading); :attr:`WaypointGuidance.arrivals_s` records when.
After the last mark the boat sails on with the last reference.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sailnmpc.core.angles import wrap_angle
from sailnmpc.core.mission import Mark, Side
from sailnmpc.core.settings import setting
from sailnmpc.core.state import S
from sailnmpc.core.types import CurrentSample, Reference, WindSample
from sailnmpc.guidance.laylines import Board, Leg, SailingAngles, sailing_angles, steer
from sailnmpc.guidance.rounding import MadeGood, rounding_point
from sailnmpc.model.polar import Polar


@dataclass(frozen=True)
class WaypointSettings:
    """How the waypoint and station guidance sail (``[reference]`` keys, degrees there).

    Attributes
    ----------
    overshoot_rad : the windward boards are sailed at least this far outside the no-go zone
        of ``[limits]`` (rad); the best-VMG heading beyond it is used.
    dead_downwind_rad : no board is sailed within this angle of dead downwind (rad); the run
        boards stay a further ``run_margin_rad`` out (rad), for the wind's fluctuations.
    wind_filter_tau_s : time constant of the circular low-pass filter on the wind direction and
        of the filter on its speed (s), so that the noise does not trigger tacks.
    min_tack_interval_s : the least time between two manoeuvres (s).
    fetch_share : the layline counts as fetching a mark when it passes within this share of the
        mark's radius (0: only the centre).
    polar_fraction : the speed asked for, as a fraction of the polar's speed at the commanded
        heading in the filtered wind.
    speed_mps : a fixed speed to ask for instead (m/s); ``None``: the polar's.
    turn_speed_share : while the heading is off the commanded one by ``e``, the polar speed is
        asked for times ``max(cos(e), turn_speed_share)`` (1: no slowing down in turns).
    arrival_period_s : a mark counts as reached only at the samples every this many seconds
        (s; 0: every sample): the 1 Hz rows of the WRSC trace (``track_wgs84.csv``) that the
        fleet race is scored on, so that the guidance never leaves a mark the score misses.
    turn_rate_radps : the heading asked for turns towards the steering's at most this fast
        (rad/s; 0: at once), from the measured heading at the start: the controller sees a
        heading error it can follow instead of a step of up to 180 deg (with a step, its short
        horizon turns the wrong way or stalls).
    rounding_share : a mark without a side is steered for at the point of the circle of this
        share of its radius round it that is quickest to reach and leave for the next mark
        (:func:`rounding_point`; 0: its centre). A mark is reached anywhere within its radius,
        so the edge, not the centre, is what the course is sailed to; the share left inside
        keeps the boat in the circle for a scored (1 s) sample.
    plan_exit : a beat or a run to a mark starts on the board that turns the boat least, now
        and at the mark onto the next leg (:func:`~sailnmpc.guidance.laylines.first_board`);
        off: on the board of the heading.
    speed_at_heading : the waypoint course asks for the polar's speed at the boat's measured
        heading, not at the commanded one: in a turn the speed asked for changes with the
        heading as the boat turns, instead of stepping to the new course's (a luff from a
        run onto a beat asked at once for half the speed: the NMPC depowered first and
        turned late, or stalled head to wind).
    """

    overshoot_rad: float = setting(math.radians(5.0), ge=0.0)
    dead_downwind_rad: float = setting(math.radians(15.0), ge=0.0, lt=math.pi / 2)
    run_margin_rad: float = setting(math.radians(5.0), ge=0.0)
    wind_filter_tau_s: float = setting(5.0, ge=0.0)
    min_tack_interval_s: float = setting(8.0, ge=0.0)
    fetch_share: float = setting(0.5, ge=0.0, le=1.0)
    polar_fraction: float = setting(0.95, gt=0.0, le=1.0)
    speed_mps: float | None = setting(None, gt=0.0)
    turn_speed_share: float = setting(1.0, gt=0.0, le=1.0)
    arrival_period_s: float = setting(1.0, ge=0.0)
    turn_rate_radps: float = setting(0.0, ge=0.0)
    rounding_share: float = setting(0.5, ge=0.0, lt=1.0)
    plan_exit: bool = setting(True)
    speed_at_heading: bool = setting(True)


class WindFilter:
    """First-order low-pass of the wind: direction as a unit vector, speed as it is."""

    def __init__(self, tau_s: float) -> None:
        self.tau_s = tau_s
        self.reset()

    def reset(self) -> None:
        """Forget the filtered wind."""
        self._c = self._s = self._v = math.nan
        self._t = math.nan

    def __call__(self, t: float, wind: WindSample) -> WindSample:
        """The filtered wind at time ``t`` (s)."""
        c, s = math.cos(wind.from_rad), math.sin(wind.from_rad)
        if math.isnan(self._c) or self.tau_s <= 0.0 or not t > self._t:
            if math.isnan(self._c) or self.tau_s <= 0.0:
                self._c, self._s, self._v = c, s, wind.speed_mps
        else:
            k = (t - self._t) / (self.tau_s + t - self._t)
            self._c += k * (c - self._c)
            self._s += k * (s - self._s)
            self._v += k * (wind.speed_mps - self._v)
        self._t = t
        return WindSample(self._v, math.atan2(self._s, self._c))


def angles_for(polar: Polar, no_go_half_rad: float, settings: WaypointSettings) -> SailingAngles:
    """The boards this guidance sails: beat beyond ``no_go_half_rad + overshoot``, run at most
    ``pi - dead_downwind - run_margin`` off the wind."""
    run_max = math.pi - settings.dead_downwind_rad - settings.run_margin_rad
    return sailing_angles(polar, no_go_half_rad + settings.overshoot_rad, run_max)


def mark_reached(mark: Mark, x: float, y: float, psi: float) -> bool:
    """Whether the boat at (``x``, ``y``) heading ``psi`` has reached ``mark``: within its
    radius and, for a side, with the mark on that side of the heading."""
    dn, de = mark.north_m - x, mark.east_m - y
    if math.hypot(dn, de) > mark.radius_m:
        return False
    if mark.side is Side.ANY:
        return True
    right = math.sin(math.atan2(de, dn) - psi) > 0.0
    return right == (mark.side is Side.STARBOARD)


def aim_point(mark: Mark, x: float, y: float) -> tuple[float, float]:
    """Where to steer for ``mark``: the mark itself, or for a side the point half its radius
    beside it on the other side of the line from the boat (so that it is passed on that
    side)."""
    if mark.side is Side.ANY:
        return mark.north_m, mark.east_m
    dn, de = mark.north_m - x, mark.east_m - y
    d = math.hypot(dn, de) or 1.0
    right = (-de / d, dn / d)  # to the right of the line from the boat to the mark
    k = 0.5 * mark.radius_m * (1.0 if mark.side is Side.PORT else -1.0)
    return mark.north_m + k * right[0], mark.east_m + k * right[1]


class PointSteering:
    """Steer for points one after another: the board memory, the wind filter and the speed
    target shared by the waypoint and station guidance."""

    def __init__(
        self, polar: Polar, angles: SailingAngles, settings: WaypointSettings, cap_mps: float
    ) -> None:
        self.polar = polar
        self.angles = angles
        self.settings = settings
        self.cap_mps = cap_mps
        self.wind = WindFilter(settings.wind_filter_tau_s)
        self.reset()

    def reset(self) -> None:
        """Forget the board and the filtered wind."""
        self.board = Board()
        self._t_obs = math.nan
        self._ref_psi = self._ref_t = math.nan
        self.wind.reset()
        self.manoeuvres_s: list[float] = []

    def polar_speed(self, heading_rad: float, wind: WindSample) -> float:
        """``polar_fraction`` of the polar speed at ``heading_rad`` in ``wind`` (m/s, capped)."""
        twa = wrap_angle(heading_rad - wind.from_rad)
        scale = max(wind.speed_mps, 0.0) / self.polar.wind_speed_mps
        v = self.settings.polar_fraction * self.polar.speed_at(twa) * scale
        return min(v, self.cap_mps)

    def _slew(self, t: float, psi: float, heading: float) -> float:
        """The heading reference turned from the last one towards ``heading`` at
        ``turn_rate_radps`` at most (from the measured ``psi`` at the first call)."""
        rate = self.settings.turn_rate_radps
        if rate <= 0.0:
            return heading
        if math.isnan(self._ref_psi) or not t > self._ref_t:
            self._ref_psi = psi if math.isnan(self._ref_psi) else self._ref_psi
        step = rate * (t - self._ref_t) if t > self._ref_t else 0.0
        err = wrap_angle(heading - self._ref_psi)
        self._ref_psi = wrap_angle(self._ref_psi + max(-step, min(step, err)))
        self._ref_t = t
        return self._ref_psi

    def turn_factor(self, heading_rad: float, psi_rad: float) -> float:
        """The share of the polar speed asked for while turning: ``cos`` of the heading error,
        at least ``turn_speed_share`` (a slower boat turns on a tighter circle, so that it does
        not circle round a mark outside its radius)."""
        c = math.cos(wrap_angle(heading_rad - psi_rad))
        return max(c, self.settings.turn_speed_share)

    def _observe(self, t: float, state: np.ndarray, heading: float, wind: WindSample) -> None:
        """Measure the course over ground on a board once the boat sails it (heading within
        ``settle_rad`` of the board's, ``settle_s`` after the manoeuvre): the laylines of the
        next boards (:class:`~sailnmpc.guidance.laylines.Board`)."""
        b = self.board
        if b.leg is Leg.DIRECT or t - b.since_s < self.settings.min_tack_interval_s:
            return
        psi = float(state[S.PSI])
        if abs(wrap_angle(psi - heading)) > math.radians(10.0):
            return
        u, v, phi = float(state[S.U]), float(state[S.V]), float(state[S.PHI])
        cog = psi + math.atan2(v * math.cos(phi), u)
        axis = wind.from_rad + (0.0 if b.leg is Leg.BEAT else math.pi)
        dt = 0.1 if math.isnan(self._t_obs) else max(t - self._t_obs, 0.0)
        self._t_obs = t
        b.observe(wrap_angle(cog - axis), min(dt / 10.0, 1.0))

    def toward(
        self,
        t: float,
        state: np.ndarray,
        wind: WindSample,
        target: tuple[float, float],
        radius_m: float,
        speed_mps: float | None = None,
        exit_bearing_rad: float | None = None,
        speed_at_measured: bool = False,
    ) -> Reference:
        """The reference towards ``target`` (north, east, m); ``speed_mps`` overrides the
        speed target (else ``settings.speed_mps`` or the polar's); ``exit_bearing_rad``, the
        bearing on from the target (rad), chooses the first board of a beat or a run
        (:func:`~sailnmpc.guidance.laylines.first_board`); ``speed_at_measured`` asks for
        the polar's speed at the measured heading instead of the commanded one."""
        x, y, psi = float(state[S.X]), float(state[S.Y]), float(state[S.PSI])
        w = self.wind(t, wind)
        dn, de = target[0] - x, target[1] - y
        dist = math.hypot(dn, de)
        fetch = math.asin(min(1.0, self.settings.fetch_share * radius_m / max(dist, 1e-6)))
        before = (self.board.leg, self.board.side)
        heading = steer(
            t,
            math.atan2(de, dn),
            w.from_rad,
            psi,
            self.angles,
            self.polar,
            self.board,
            self.settings.min_tack_interval_s,
            fetch,
            exit_bearing_rad,
        )
        if self.board.since_s == t and before != (self.board.leg, self.board.side):
            self.manoeuvres_s.append(t)
        self._observe(t, state, heading, w)
        if speed_mps is None:
            speed_mps = self.settings.speed_mps
        if speed_mps is None:
            at = psi if speed_at_measured else heading
            speed_mps = self.polar_speed(at, w) * self.turn_factor(heading, psi)
        heading = self._slew(t, psi, heading)
        return Reference(
            u_mps=speed_mps,
            psi_rad=heading,
            x_d_m=target[0],
            y_d_m=target[1],
            mode=int(self.board.leg),
            tack=self.board.side,
        )


class WaypointGuidance:
    """Round ``marks`` in order (a ``ReferenceSource``; module docstring).

    Parameters
    ----------
    marks : the course (:class:`~sailnmpc.core.mission.Mark`, at least one).
    polar : the boat's speed polar (its leeway and speeds).
    no_go_half_rad : the no-go half-angle of ``[limits]`` (rad).
    settings : :class:`WaypointSettings`.
    cap_mps : the absolute speed bound (m/s, Table 1).
    """

    def __init__(
        self,
        marks: Sequence[Mark],
        polar: Polar,
        no_go_half_rad: float,
        settings: WaypointSettings | None = None,
        cap_mps: float = 3.0,
    ) -> None:
        if not marks:
            raise ValueError("reference.marks: at least one mark is required")
        self.marks = tuple(marks)
        self.polar = polar
        self.settings = settings or WaypointSettings()
        self.angles = angles_for(polar, no_go_half_rad, self.settings)
        self.steering = PointSteering(polar, self.angles, self.settings, cap_mps)
        self.made_good = MadeGood(polar)
        self.reset()

    def reset(self) -> None:
        """Back to the first mark; forget the arrivals, the board and the wind filter."""
        self.steering.reset()
        self.index = 0
        self.arrivals_s: list[float] = []
        self._last: Reference | None = None

    @property
    def finished(self) -> bool:
        """Whether every mark has been reached."""
        return self.index >= len(self.marks)

    def __call__(
        self, t: float, state: np.ndarray, wind: WindSample, current: CurrentSample | None = None
    ) -> Reference:
        """The reference for the sample starting at ``t`` (s); a water current is not
        modelled by this guidance (it steers for the mark from where the boat is)."""
        x, y, psi = float(state[S.X]), float(state[S.Y]), float(state[S.PSI])
        period = self.settings.arrival_period_s
        checked = period <= 0.0 or abs(math.remainder(t, period)) < 1e-6
        while checked and not self.finished and mark_reached(self.marks[self.index], x, y, psi):
            self.arrivals_s.append(t)
            self.index += 1
        if self.finished and self._last is not None:
            return self._last
        target, inside, exit_bearing = self._target(t, wind, x, y)
        ref = self.steering.toward(
            t,
            state,
            wind,
            target,
            inside,
            exit_bearing_rad=exit_bearing,
            speed_at_measured=self.settings.speed_at_heading,
        )
        self._last = ref
        return ref

    def _target(
        self, t: float, wind: WindSample, x: float, y: float
    ) -> tuple[tuple[float, float], float, float | None]:
        """The point steered for (north, east, m), the radius (m) round it within which the
        mark counts as fetched, and the bearing (rad) from it to the next mark's centre
        (``None`` for the last mark, or with ``plan_exit`` off): :func:`rounding_point` for
        a mark without a side (on the way to the next mark), else :func:`aim_point`."""
        i = min(self.index, len(self.marks) - 1)
        mark = self.marks[i]
        nxt = self.marks[i + 1] if i + 1 < len(self.marks) else None
        after = None if nxt is None else (nxt.north_m, nxt.east_m)
        share = self.settings.rounding_share
        if mark.side is not Side.ANY or share <= 0.0:
            target, inside = aim_point(mark, x, y), mark.radius_m
        else:
            w = self.steering.wind(t, wind)  # the same filtered wind as the steering's at t
            target = rounding_point(mark, x, y, after, w.from_rad, self.made_good, share)
            inside = (1.0 - share) * mark.radius_m
        if after is None or not self.settings.plan_exit:
            return target, inside, None
        return target, inside, math.atan2(after[1] - target[1], after[0] - target[0])

    def mission_summary(self) -> dict[str, object]:
        """``summary.json`` ``metrics.mission``: ``marks`` (:meth:`mark_summary`), whether all
        were reached, and the times of the tacks and gybes (s)."""
        return {
            "marks": self.mark_summary(),
            "all_marks_reached": self.finished,
            "manoeuvres_s": [round(t, 6) for t in self.steering.manoeuvres_s],
        }

    def mark_summary(self) -> list[dict[str, float | str | None]]:
        """One entry per mark for ``summary.json``: name, position (m), radius (m) and the
        arrival time (s; ``None`` if not reached)."""
        out: list[dict[str, float | str | None]] = []
        for i, m in enumerate(self.marks):
            t = self.arrivals_s[i] if i < len(self.arrivals_s) else None
            out.append(
                {
                    "name": m.name or str(i + 1),
                    "north_m": m.north_m,
                    "east_m": m.east_m,
                    "radius_m": m.radius_m,
                    "side": m.side.value,
                    "arrival_s": None if t is None else round(t, 6),
                }
            )
        return out
