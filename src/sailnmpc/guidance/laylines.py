"""Sailing towards a point: the polar's best-VMG angles, laylines and the board to sail
(issue 16; a deviation from the paper, whose guidance follows straight legs given in time).

A bearing ``b`` to the target (the direction of the course over ground wanted, rad, clockwise
from north) lies ``a = wrap(b - psi_tw)`` off the wind. Over ground the boat sails at
``TWA + lambda(TWA)`` off the wind, where the leeway ``lambda = atan2(v cos(phi), u)`` comes
from the polar's steady sway, roll and speed (paper Eq. 2: the earth-frame velocity turns by
that angle from the heading).

* **Beat.** The best velocity made good to windward among the headings the controller may
  sail (``|TWA| >= no-go half-angle + overshoot``) is at ``beat_rad`` off the wind; over
  ground that board makes ``beat_cog_rad``. A bearing with ``|a| < beat_cog_rad`` is not
  sailable directly: the boat sails the board on the target's side and tacks when the target
  lies on the other board's layline (``s a <= -beat_cog_rad`` on board ``s``), i.e. when the
  other board fetches it.
* **Run.** Downwind the best velocity made good among ``|TWA| <= pi - dead_downwind_rad`` is at
  ``run_rad``; a bearing closer to dead downwind than ``run_cog_rad`` is sailed by gybing on
  the two run boards the same way.

Boards persist (no tack back and forth when the target is dead upwind); a new board is taken
only once the target has crossed the other layline, and not sooner than
``min_tack_interval_s`` after the previous manoeuvre. Units: rad, m, s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum
from typing import TYPE_CHECKING

import numpy as np

from sailnmpc.core.angles import wrap_angle
from sailnmpc.guidance.feasible import leeway_rad, made_good

if TYPE_CHECKING:
    from sailnmpc.model.polar import Polar


class Leg(IntEnum):
    """How the boat heads for its target: the logged ``mode`` of the waypoint guidance."""

    DIRECT = 3
    BEAT = 4
    RUN = 5
    HOVE = 6  # station keeping: stopped, hove to


@dataclass(frozen=True)
class SailingAngles:
    """The polar's best-VMG headings and their courses over ground (rad off the wind, > 0).

    Attributes
    ----------
    beat_rad, beat_cog_rad : heading and course over ground of the best windward board.
    run_rad, run_cog_rad : heading and course over ground of the best leeward board.
    """

    beat_rad: float
    beat_cog_rad: float
    run_rad: float
    run_cog_rad: float


def sailing_angles(polar: Polar, beat_min_rad: float, run_max_rad: float) -> SailingAngles:
    """Best windward board among ``|TWA|`` in ``[beat_min_rad, pi/2]`` and best leeward board
    among ``[pi/2, run_max_rad]`` (0.1 deg grid, :func:`~sailnmpc.guidance.feasible.made_good`
    along the wind's axis)."""
    step = math.radians(0.1)
    up = np.arange(beat_min_rad, math.pi / 2 + 1e-12, step)
    down = np.arange(math.pi / 2, run_max_rad + 1e-12, step)
    beat = float(max(up, key=lambda a: made_good(polar, float(a), 0.0)))
    run = float(max(down, key=lambda a: made_good(polar, float(a), math.pi)))
    return SailingAngles(
        beat, beat + leeway_rad(polar, beat), run, min(run + leeway_rad(polar, run), math.pi)
    )


def heading_for_course(polar: Polar, course_twa_rad: float) -> float:
    """The heading off the wind (rad) whose polar course over ground is ``course_twa_rad``
    (off the wind): ``h + leeway(h) = course``, by fixed-point iteration (the leeway changes
    slowly with the heading)."""
    h = course_twa_rad
    for _ in range(4):
        h = wrap_angle(course_twa_rad - leeway_rad(polar, h))
    return h


@dataclass
class Board:
    """The board being sailed: ``leg`` and side ``side`` (+1: heading clockwise of the wind's
    axis, -1: anticlockwise; 0 when direct) and when the last manoeuvre was commanded (s)."""

    leg: Leg = Leg.DIRECT
    side: int = 0
    since_s: float = -math.inf
    #: the course over ground measured on each kind of board, off its axis (rad; low-passed,
    #: NaN before any): the laylines use it once known, the polar's before
    measured: dict[Leg, float] = field(
        default_factory=lambda: {Leg.BEAT: math.nan, Leg.RUN: math.nan}
    )

    def observe(self, cog_off_axis_rad: float, weight: float) -> None:
        """Blend a measured course over ground off the current board's axis (rad) into
        :attr:`measured` with ``weight`` (0..1)."""
        old = self.measured.get(self.leg, math.nan)
        a = abs(cog_off_axis_rad)
        self.measured[self.leg] = a if math.isnan(old) else old + weight * (a - old)


def _side(a: float, prefer: int) -> int:
    if abs(a) > 1e-9:
        return 1 if a > 0.0 else -1
    return 1 if prefer >= 0 else -1


def first_board(heading_rad: float, axis_rad: float, half_rad: float, exit_rad: float) -> int:
    """The side (+1 / -1) of the first of two boards at ``axis_rad +- half_rad`` (rad).

    A boat heading outside the boards' sector keeps its side (no manoeuvre now). One heading
    between them, as into the no-go zone, takes the board that turns it least in all: onto
    it now, and at the target from the other board (the one the target is fetched on after
    the manoeuvre on the layline) onto the next leg's bearing ``exit_rad`` (rad; each turn
    the short way).
    """
    off = wrap_angle(heading_rad - axis_rad)
    if abs(off) >= half_rad:
        return 1 if off > 0.0 else -1

    def cost(s: int) -> float:
        now = abs(wrap_angle(axis_rad + s * half_rad - heading_rad))
        out = abs(wrap_angle(exit_rad - (axis_rad - s * half_rad)))
        return now + out

    return 1 if cost(1) <= cost(-1) else -1


def steer(
    t: float,
    bearing_rad: float,
    psi_tw_rad: float,
    heading_rad: float,
    angles: SailingAngles,
    polar: Polar,
    board: Board,
    min_interval_s: float,
    fetch_rad: float = 0.0,
    exit_bearing_rad: float | None = None,
) -> float:
    """The heading (rad, wrapped) towards ``bearing_rad``; updates ``board`` in place.

    ``fetch_rad`` widens the layline by the angle within which the target counts as reached
    (its acceptance radius seen from the boat): the boat tacks once the other board passes
    within it. ``heading_rad`` (the measured heading) breaks the tie of a dead-upwind start.
    ``exit_bearing_rad`` (the bearing of the leg after the target, rad; ``None``: none)
    chooses the first board of a beat or a run by :func:`first_board`: the boat reaches the
    target on the other one after its manoeuvre on the layline, and leaves it from there.
    """
    a_up = wrap_angle(bearing_rad - psi_tw_rad)  # off the wind
    a_down = wrap_angle(bearing_rad - psi_tw_rad - math.pi)  # off dead downwind
    zones = (
        (Leg.BEAT, a_up, angles.beat_cog_rad, angles.beat_rad, 0.0),
        (Leg.RUN, a_down, math.pi - angles.run_cog_rad, math.pi - angles.run_rad, math.pi),
    )
    free = t - board.since_s >= min_interval_s
    for leg, a, polar_cog, half_heading, axis in zones:
        seen = board.measured.get(leg, math.nan)
        half_cog = polar_cog if math.isnan(seen) else seen
        if board.leg == leg:
            crossed = board.side * a <= -(half_cog - fetch_rad)
            if crossed and free:  # the other board fetches the target: go for it
                board.leg, board.side, board.since_s = Leg.DIRECT, 0, t
            elif board.side * a >= half_cog:  # the target is sailable on this side
                board.leg, board.side = Leg.DIRECT, 0
            else:
                return wrap_angle(psi_tw_rad + axis + board.side * half_heading)
        if abs(a) < half_cog and board.leg == Leg.DIRECT:
            # the board on the side of the heading: no manoeuvre to start it (either board
            # fetches in the same distance on laylines), unless a manoeuvre was just made
            side = _side(wrap_angle(heading_rad - psi_tw_rad - axis), 1)
            if t - board.since_s < min_interval_s:
                side = _side(a, side)
            elif exit_bearing_rad is not None:
                side = first_board(heading_rad, psi_tw_rad + axis, half_heading, exit_bearing_rad)
            board.leg, board.side = leg, side
            return wrap_angle(psi_tw_rad + axis + board.side * half_heading)
    return wrap_angle(psi_tw_rad + heading_for_course(polar, a_up))
