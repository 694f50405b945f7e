"""Station keeping: reach a circle, stay as close to its centre as the boat can for a while,
then optionally leave (issue 16).

The boat cannot stop. :class:`StationKeeping` (a :class:`~sailnmpc.core.types.ReferenceSource`)
sails round the circle (at most ``approach_speed_mps``) to the start of its final run, a
close-hauled line through the centre, and on it for the hold point ``hold_from_centre_m``
before the centre, slowing down (:class:`~sailnmpc.guidance.waypoints.PointSteering` steers).
There it stops, ``pattern = "heave-to"`` (the default):

it heads into the wind with the wing feathered (psi_d = the wind's direction, u_d = 0): the
flat-plate wing (spec 2.2) then pushes only as much as it lags the wind's shifts, and the
rudder, which cannot steer a boat without way on, is not asked to.

A water current is not modelled: hove to, the boat drifts with it. Stemming it (sailing
through the water against it at its speed) needs a slow heading with the apparent wind
forward of the beam; with the apparent wind abaft it the wing, eased at most 90 deg
(Table 1), still drives the boat (README, station keeping).

The loiter patterns measured against it: ``pattern = "reach"``, back and forth on a beam
reach through the centre, steering for the point ``loiter_half_m`` across the wind on one
side, then on the other once within ``loiter_switch_m`` of it; ``pattern = "pursuit"``,
always for the centre itself (a figure of eight whose size the turning circle sets).

The hold starts at the first sample within the station's radius and lasts its duration;
then the boat sails for the ``leave`` mark if there is one (else it goes on holding).
:attr:`StationKeeping.entered_s` records when the hold started.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from sailnmpc.core.angles import wrap_angle
from sailnmpc.core.mission import Mark, Station
from sailnmpc.core.settings import setting
from sailnmpc.core.state import S
from sailnmpc.core.types import CurrentSample, Reference, WindSample
from sailnmpc.guidance.laylines import Leg
from sailnmpc.guidance.waypoints import (
    PointSteering,
    WaypointSettings,
    aim_point,
    angles_for,
    mark_reached,
)
from sailnmpc.model.polar import Polar


class LoiterPattern(Enum):
    """How the boat stays near its hold point (module docstring)."""

    HEAVE_TO = "heave-to"
    REACH = "reach"
    PURSUIT = "pursuit"


@dataclass(frozen=True)
class StationSettings:
    """How the station is kept (``[reference]`` keys of ``kind = "station"``).

    Attributes
    ----------
    pattern : :class:`LoiterPattern`.
    approach_sector_rad : after a drift, the boat sails back to the hold point directly when it
        lies within this angle of the wind's eye, else via a point downwind of it (rad).
    approach_margin_m : the boat stays this far outside the circle (m) until its final run:
        it sails round the circle to the run's start, ``approach_margin_m`` outside it on the
        close-hauled line (``run_off_rad`` freer than the best windward board) that ends at
        the hold point, and enters the circle only on that line, slowing down.
    approach_speed_mps : the speed asked for on the way round the circle to the final run's
        start is at most this (m/s): a boat running at the polar's speed heels past 25 deg
        when it gybes onto the run.
    run_off_rad : the final run is this much further off the wind than the best windward
        board (rad), so that it is sailable in the wind's shifts and the boat heaves to on it
        without a turn.
    run_capture_m : the final run starts within this distance of its start point (m).
    run_lookahead_m : on the final run the boat steers for the point of its line this far
        ahead of where it is abeam (m; for the hold point itself, on boards, when that point
        is not sailable directly); the run ends when the hold point is less than
        ``stop_radius_m`` ahead and the boat at most that much further from the centre.
    hold_from_centre_m : the hold point lies this far from the centre, on the final run's line
        before the centre (m; at most the radius less ``stop_radius_m``): the window (which
        starts at the circle) then holds only the last ``radius - hold_from_centre_m`` of the
        run. The run ends abeam of it (within ``stop_radius_m`` along the line), and the boat
        heaves to and holds where the run ended.
    approach_gain_per_s : towards the hold point the speed asked for is this gain times the
        distance left (1/s), at most the polar's.
    stop_radius_m : heave-to: within this distance of the hold point the boat stops: it
        heads into the wind with the wing feathered (psi_d = the wind's direction, u_d = 0).
    creep_speed_mps : heave-to: while hove to, the speed asked for is ``approach_gain_per_s``
        times how far the hold point lies to windward, between 0 and this (m/s). 0 (the
        default) turns the creep off: asked for way on while head to wind, the NMPC bears
        away for it, and the boat then sags further than it crept (the wrsc-station-keeping
        campaign, 8 directions x 4 seeds: 95 % radius median 4.14 m with 0.3 m/s, 3.92 m
        with 0).
    drift_radius_m : heave-to: beyond this distance it sails back to the hold point (m).
    loiter_half_m : reach pattern: half its length across the wind (m).
    loiter_switch_m : reach pattern: it turns for the other end within this distance of the
        current one (m).
    loiter_speed_mps : reach and pursuit patterns: the speed asked for (m/s).
    sailing : the waypoint steering's settings (:class:`WaypointSettings`).
    """

    pattern: LoiterPattern = LoiterPattern.HEAVE_TO
    approach_sector_rad: float = setting(math.radians(90.0), ge=0.0, le=math.pi)
    approach_margin_m: float = setting(12.0, ge=0.0)
    approach_speed_mps: float = setting(1.5, gt=0.0)
    run_off_rad: float = setting(math.radians(10.0), ge=0.0, lt=math.pi / 2)
    run_capture_m: float = setting(6.0, gt=0.0)
    run_lookahead_m: float = setting(15.0, gt=0.0)
    hold_from_centre_m: float = setting(10.0, ge=0.0)
    approach_gain_per_s: float = setting(0.15, gt=0.0)
    stop_radius_m: float = setting(2.0, gt=0.0)
    creep_speed_mps: float = setting(0.0, ge=0.0)
    drift_radius_m: float = setting(10.0, gt=0.0)
    loiter_half_m: float = setting(3.0, gt=0.0)
    loiter_switch_m: float = setting(1.5, gt=0.0)
    loiter_speed_mps: float = setting(0.6, gt=0.0)
    sailing: WaypointSettings = field(default_factory=WaypointSettings)


class StationKeeping:
    """Reach ``station``, hold it, then sail for ``leave`` (a ``ReferenceSource``).

    Parameters
    ----------
    station : centre (m), radius (m) and duration (s).
    polar : the boat's speed polar.
    no_go_half_rad : the no-go half-angle of ``[limits]`` (rad).
    settings : :class:`StationSettings`.
    cap_mps : the absolute speed bound (m/s).
    leave : the mark to sail for after the hold, if any.
    """

    def __init__(
        self,
        station: Station,
        polar: Polar,
        no_go_half_rad: float,
        settings: StationSettings | None = None,
        cap_mps: float = 3.0,
        leave: Mark | None = None,
    ) -> None:
        self.station = station
        self.polar = polar
        self.leave = leave
        self.settings = settings or StationSettings()
        sailing = self.settings.sailing
        angles = angles_for(polar, no_go_half_rad, sailing)
        self.steering = PointSteering(polar, angles, sailing, cap_mps)
        self.reset()

    def reset(self) -> None:
        """Before the circle again; forget the board, the wind filter and the pattern's end."""
        self.steering.reset()
        self.entered_s: float | None = None
        self.left_s: float | None = None
        self._end = 1
        self._side = 0
        self._hold: tuple[float, float] | None = None
        self._run: tuple[float, float, float] | None = None  # far end (m), heading (rad)
        self._hove = False
        self._stopped = False

    def mission_summary(self) -> dict[str, object]:
        """``summary.json`` ``metrics.mission``: when the hold started and when the boat left
        (s; ``None`` if not), the hold point (north, east, m) and the times of the tacks and
        gybes (s)."""
        c = self.station
        return {
            "station": {"north_m": c.north_m, "east_m": c.east_m, "radius_m": c.radius_m},
            "entered_s": None if self.entered_s is None else round(self.entered_s, 6),
            "left_s": None if self.left_s is None else round(self.left_s, 6),
            "hold_point_m": None if self._hold is None else [round(v, 6) for v in self._hold],
            "manoeuvres_s": [round(t, 6) for t in self.steering.manoeuvres_s],
        }

    def _loiter_target(self, x: float, y: float, wind_from_rad: float) -> tuple[float, float]:
        c = self.station
        st = self.settings
        if st.pattern is LoiterPattern.PURSUIT:
            return c.north_m, c.east_m
        across = wind_from_rad + math.pi / 2  # the wind's normal
        un, ue = math.cos(across), math.sin(across)
        along = (x - c.north_m) * un + (y - c.east_m) * ue
        end_n = c.north_m + self._end * st.loiter_half_m * un
        end_e = c.east_m + self._end * st.loiter_half_m * ue
        near = math.hypot(end_n - x, end_e - y) <= st.loiter_switch_m
        if near or self._end * along >= st.loiter_half_m:
            self._end = -self._end
        k = self._end * st.loiter_half_m
        return c.north_m + k * un, c.east_m + k * ue

    def __call__(
        self, t: float, state: np.ndarray, wind: WindSample, current: CurrentSample | None = None
    ) -> Reference:
        """The reference for the sample starting at ``t`` (s); a water current is not
        modelled by this guidance (module docstring)."""
        x, y, psi = float(state[S.X]), float(state[S.Y]), float(state[S.PSI])
        c = self.station
        dist = math.hypot(x - c.north_m, y - c.east_m)
        if self.entered_s is None and dist <= c.radius_m:
            self.entered_s = t
        holding = self.entered_s is not None and t < self.entered_s + c.duration_s
        if not holding and self.entered_s is not None and self.leave is not None:
            if self.left_s is None:
                self.left_s = t
            if not mark_reached(self.leave, x, y, psi):
                target = aim_point(self.leave, x, y)
                return self.steering.toward(t, state, wind, target, self.leave.radius_m)
        if self._hold is None:
            start, hold, run = self._run_line(x, y, self.steering.wind(t, wind).from_rad)
            if self.entered_s is None and math.hypot(start[0] - x, start[1] - y) > (
                self.settings.run_capture_m
            ):  # outside the circle: round it to the final run's start, at speed
                target = self._approach_target(x, y, start)
                ref = self.steering.toward(t, state, wind, target, self.settings.run_capture_m)
                return dataclasses.replace(
                    ref, u_mps=min(ref.u_mps, self.settings.approach_speed_mps)
                )
            self._hold, self._run = hold, run
        return self._keep(t, state, wind, x, y, psi)

    def _run_line(
        self, x: float, y: float, wind_from_rad: float
    ) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float, float]]:
        """The final run's start (``approach_margin_m`` outside the circle), its end, the
        hold point (``hold_from_centre_m`` before the centre), and the point it steers for
        (as far beyond the centre as the start is before it, m) with its heading (rad), all on
        the line through the centre at the close-hauled heading ``run_off_rad`` freer than the
        best board; on the tack whose start is nearer the boat (kept unless the other is
        nearer by the margin)."""
        c = self.station
        st = self.settings
        off = self.steering.angles.beat_rad + st.run_off_rad
        r_out = c.radius_m + st.approach_margin_m
        r_in = self._hold_radius()
        lines = {}
        for side in (1, -1):
            h = wind_from_rad + side * off  # the run's heading
            un, ue = math.cos(h), math.sin(h)
            start = (c.north_m - r_out * un, c.east_m - r_out * ue)
            hold = (c.north_m - r_in * un, c.east_m - r_in * ue)
            far = (c.north_m + r_out * un, c.east_m + r_out * ue, h)
            lines[side] = (start, hold, far, math.hypot(start[0] - x, start[1] - y))
        best = min(lines, key=lambda k: lines[k][3])
        if self._side == 0 or lines[self._side][3] > lines[best][3] + st.approach_margin_m:
            self._side = best
        start, hold, far, _ = lines[self._side]
        return start, hold, far

    def _hold_radius(self) -> float:
        """``hold_from_centre_m``, at most the radius less ``stop_radius_m`` (m)."""
        c = self.station
        return min(
            self.settings.hold_from_centre_m, max(c.radius_m - self.settings.stop_radius_m, 0.0)
        )

    def _approach_target(
        self, x: float, y: float, start: tuple[float, float]
    ) -> tuple[float, float]:
        """``start`` if the straight line to it stays outside the circle, else a point
        ``approach_margin_m`` outside it, at most 30 deg further round it towards ``start``
        (the boat sails round the circle, not through it)."""
        c = self.station
        st = self.settings
        theta = math.atan2(y - c.east_m, x - c.north_m)  # from the centre to the boat
        goal = math.atan2(start[1] - c.east_m, start[0] - c.north_m)
        turn = wrap_angle(goal - theta)
        if abs(turn) <= math.pi / 6:
            return start
        aim = theta + math.copysign(math.pi / 6, turn)
        r = c.radius_m + st.approach_margin_m
        return c.north_m + r * math.cos(aim), c.east_m + r * math.sin(aim)

    def _keep(
        self, t: float, state: np.ndarray, wind: WindSample, x: float, y: float, psi: float
    ) -> Reference:
        """The reference of the hold (pattern)."""
        st = self.settings
        assert self._hold is not None
        w = self.steering.wind(t, wind)
        if st.pattern is not LoiterPattern.HEAVE_TO:
            target = self._loiter_target(x, y, w.from_rad)
            return self.steering.toward(
                t, state, wind, target, st.loiter_switch_m, st.loiter_speed_mps
            )
        d = math.hypot(self._hold[0] - x, self._hold[1] - y)
        if not self._stopped and self._run is not None:  # the final run: along its line
            n, e, h = self._run
            un, ue = math.cos(h), math.sin(h)
            ahead = (self._hold[0] - x) * un + (self._hold[1] - y) * ue
            to_centre = math.hypot(x - self.station.north_m, y - self.station.east_m)
            left = max(ahead, to_centre - self._hold_radius())
            if left > st.stop_radius_m:  # line of sight: a point on the line ahead
                k = ahead - st.run_lookahead_m
                target = (self._hold[0] - k * un, self._hold[1] - k * ue)
                bearing = math.atan2(target[1] - y, target[0] - x)
                if abs(wrap_angle(bearing - w.from_rad)) < self.steering.angles.beat_rad:
                    target = self._hold  # to leeward of the line: boards to the hold point
                ref = self.steering.toward(t, state, wind, target, st.stop_radius_m)
                speed = min(st.approach_gain_per_s * left, ref.u_mps)
                return dataclasses.replace(ref, u_mps=speed)
            self._hold = (x, y)  # the run ends abeam of the hold point: it holds there
            d = 0.0
        if self._hove and d > st.drift_radius_m:
            self._hove = False
        elif not self._hove and d <= st.stop_radius_m:
            self._hove = self._stopped = True
        if self._hove:
            return self._hove_to(state, w.from_rad)
        speed = min(st.approach_gain_per_s * d, self.steering.cap_mps)
        target = self._hold
        bearing = math.atan2(target[1] - y, target[0] - x)
        off = abs(wrap_angle(bearing - w.from_rad))
        if self._stopped and off > st.approach_sector_rad:  # back from leeward after a drift
            down = w.from_rad + math.pi
            r = st.drift_radius_m
            target = (target[0] + r * math.cos(down), target[1] + r * math.sin(down))
        ref = self.steering.toward(t, state, wind, target, st.stop_radius_m)
        return dataclasses.replace(ref, u_mps=min(ref.u_mps, speed))

    def _hove_to(self, state: np.ndarray, wind_from_rad: float) -> Reference:
        """Hove to head to wind, the wing feathered: psi_d is the wind's direction (rad) and
        u_d is ``approach_gain_per_s`` times how far the hold point lies to windward, between
        0 and ``creep_speed_mps`` (m/s)."""
        st = self.settings
        assert self._hold is not None
        x, y, psi = float(state[S.X]), float(state[S.Y]), float(state[S.PSI])
        side = 1 if wrap_angle(psi - wind_from_rad) >= 0.0 else -1
        gap = (self._hold[0] - x) * math.cos(wind_from_rad) + (self._hold[1] - y) * math.sin(
            wind_from_rad
        )  # how far the hold point lies to windward (m)
        creep = min(max(st.approach_gain_per_s * gap, 0.0), st.creep_speed_mps)
        return Reference(
            creep, wind_from_rad, self._hold[0], self._hold[1], mode=int(Leg.HOVE), tack=side
        )
