"""Scoring a track by the World Robotic Sailing Championship's published rules (issue 16).

Both scores work on samples of a track: times ``t_s`` (s, increasing) and positions
``north_m``, ``east_m`` (m, in any local frame the marks are given in), such as the 1 s rows
of ``track_wgs84.csv`` (:mod:`sailnmpc.analysis.wgs84_track`) converted back to metres.

* Fleet race (WRSC 2019): the marks are taken in order; a mark is reached at the first sample,
  not before the previous mark's, within its acceptance radius (5 m in 2019); the elapsed time
  runs from the first mark to the last.
* Station keeping (WRSC 2019, part A): the window of 5 minutes starts at the first sample
  within 20 m of the centre; Pc, the mean position of the window's samples, must lie within
  20 m of the centre; the score is the radius around Pc holding 95 % of the window's samples
  (the smallest distance that at least that share of them does not exceed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from sailnmpc.core.mission import Mark, Station, StationRules


@dataclass(frozen=True)
class FleetRaceScore:
    """Attributes
    ----------
    arrivals_s : tuple of float
        The time (s) each mark was reached, NaN for a mark not reached (and every later one).
    names : tuple of str
        The marks' names (for the summary).
    """

    arrivals_s: tuple[float, ...]
    names: tuple[str, ...]

    @property
    def marks_reached(self) -> int:
        """How many marks were reached (in order)."""
        return sum(1 for t in self.arrivals_s if math.isfinite(t))

    @property
    def finished(self) -> bool:
        """Whether every mark was reached."""
        return self.marks_reached == len(self.arrivals_s)

    @property
    def elapsed_s(self) -> float:
        """Time (s) from the first mark to the last; NaN unless finished."""
        return self.arrivals_s[-1] - self.arrivals_s[0] if self.finished else math.nan

    def to_json_dict(self) -> dict[str, Any]:
        """JSON-ready fields (``summary.json`` ``metrics.score``; NaN as ``None``)."""
        return {
            "task": "fleet-race",
            "finished": self.finished,
            "marks_reached": self.marks_reached,
            "marks": len(self.arrivals_s),
            "elapsed_s": _json_float(self.elapsed_s),
            "arrivals": [
                {"mark": name or str(i + 1), "t_s": _json_float(t)}
                for i, (name, t) in enumerate(zip(self.names, self.arrivals_s, strict=True))
            ],
        }


@dataclass(frozen=True)
class StationScore:
    """Attributes
    ----------
    entered_s : float
        Time (s) of the first sample within the entry radius (NaN: never).
    window_end_s : float
        ``entered_s`` plus the window's length (s).
    complete : bool
        Whether the track lasts the whole window.
    samples : int
        The window's samples (``entered_s <= t < window_end_s``).
    pc_north_m, pc_east_m : float
        Pc, their mean position (m).
    pc_offset_m : float
        Pc's distance from the centre (m).
    pc_ok : bool
        Whether Pc lies within the rules' ``centre_radius_m``.
    radius_m : float
        The score: the radius around Pc holding the rules' fraction of the samples (m).
    """

    entered_s: float
    window_end_s: float
    complete: bool
    samples: int
    pc_north_m: float
    pc_east_m: float
    pc_offset_m: float
    pc_ok: bool
    radius_m: float

    @property
    def valid(self) -> bool:
        """Whether the attempt counts: entered, the whole window sailed, Pc within bounds."""
        return math.isfinite(self.entered_s) and self.complete and self.pc_ok

    def to_json_dict(self) -> dict[str, Any]:
        """JSON-ready fields (``summary.json`` ``metrics.score``; NaN as ``None``)."""
        return {
            "task": "station-keeping",
            "valid": self.valid,
            "entered_s": _json_float(self.entered_s),
            "window_end_s": _json_float(self.window_end_s),
            "complete": self.complete,
            "samples": self.samples,
            "pc_north_m": _json_float(self.pc_north_m),
            "pc_east_m": _json_float(self.pc_east_m),
            "pc_offset_m": _json_float(self.pc_offset_m),
            "pc_ok": self.pc_ok,
            "radius_m": _json_float(self.radius_m),
        }


def _json_float(v: float) -> float | None:
    return round(float(v), 6) if math.isfinite(v) else None


def _track(t_s: Any, north_m: Any, east_m: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.asarray(t_s, dtype=float)
    n = np.asarray(north_m, dtype=float)
    e = np.asarray(east_m, dtype=float)
    if not t.ndim == n.ndim == e.ndim == 1 or not t.size == n.size == e.size:
        raise ValueError("t_s, north_m and east_m must be 1-D arrays of one length")
    if not (np.isfinite(t).all() and np.isfinite(n).all() and np.isfinite(e).all()):
        raise ValueError("the track must hold finite numbers only")
    if t.size > 1 and not (np.diff(t) > 0.0).all():
        raise ValueError("the track's times must increase")
    return t, n, e


def score_fleet_race(
    t_s: Any, north_m: Any, east_m: Any, marks: tuple[Mark, ...] | list[Mark]
) -> FleetRaceScore:
    """Score a fleet race (module docstring): the marks in order, each reached at the first
    sample (at or after the previous mark's) within its radius.

    Raises
    ------
    ValueError
        If there are no marks or the track is malformed.
    """
    if not marks:
        raise ValueError("a fleet race needs at least one mark")
    t, n, e = _track(t_s, north_m, east_m)
    arrivals: list[float] = []
    k = 0
    for mark in marks:
        inside = np.flatnonzero(
            np.hypot(n[k:] - mark.north_m, e[k:] - mark.east_m) <= mark.radius_m
        )
        if inside.size == 0:
            arrivals += [math.nan] * (len(marks) - len(arrivals))
            break
        k += int(inside[0])
        arrivals.append(float(t[k]))
    return FleetRaceScore(tuple(arrivals), tuple(m.name for m in marks))


def score_station_keeping(
    t_s: Any, north_m: Any, east_m: Any, station: Station, rules: StationRules | None = None
) -> StationScore:
    """Score station keeping (module docstring) about ``station``'s centre; ``rules``
    default to the station's radius (entry and Pc) and duration (window), 95 %.

    A track that never enters the circle scores NaN; one that ends inside the window is
    scored on the samples it has and marked incomplete (not valid).
    """
    rules = rules or StationRules.for_station(station)
    t, n, e = _track(t_s, north_m, east_m)
    dist = np.hypot(n - station.north_m, e - station.east_m)
    inside = np.flatnonzero(dist <= rules.entry_radius_m)
    if inside.size == 0:
        nan = math.nan
        return StationScore(nan, nan, False, 0, nan, nan, nan, False, nan)
    t0 = float(t[inside[0]])
    end = t0 + rules.window_s
    window = (t >= t0) & (t < end)
    step = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    complete = bool(t[-1] + step >= end - 1e-9)
    pn, pe = float(n[window].mean()), float(e[window].mean())
    offset = math.hypot(pn - station.north_m, pe - station.east_m)
    around = np.sort(np.hypot(n[window] - pn, e[window] - pe))
    count = int(around.size)
    radius = float(around[max(math.ceil(rules.fraction * count - 1e-9), 1) - 1])
    return StationScore(
        entered_s=t0,
        window_end_s=end,
        complete=complete,
        samples=count,
        pc_north_m=pn,
        pc_east_m=pe,
        pc_offset_m=offset,
        pc_ok=offset <= rules.centre_radius_m,
        radius_m=radius,
    )
