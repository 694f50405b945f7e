"""Mission value types shared by the guidance (waypoint courses, station keeping) and the
scoring (:mod:`sailnmpc.analysis.scoring`): marks and stations in the run's local frame
(``x`` north, ``y`` east, metres; docs/model.md), and which WRSC task a run is scored as.

Degrees (latitude/longitude) exist only in the TOML files; the scenario layer converts them
with the scenario's geography (:func:`sailnmpc.scenarios.geo_schema.local_frame`) before
building these.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum


def _check(obj: object, what: str, finite: tuple[str, ...], positive: tuple[str, ...]) -> None:
    """Raise ``ValueError`` naming the first of ``obj``'s fields ``finite`` that is not a
    finite number or of its fields ``positive`` that is not a positive finite one."""
    for name in finite + positive:
        value = getattr(obj, name)
        if not math.isfinite(value) or (name in positive and value <= 0.0):
            kind = "a positive finite number" if name in positive else "finite"
            raise ValueError(f"{what} {name} must be {kind}, got {value}")


class Side(Enum):
    """The side on which a mark is left when it is rounded: ``ANY`` when only the acceptance
    radius counts (the WRSC fleet race), ``PORT`` / ``STARBOARD`` otherwise."""

    ANY = "any"
    PORT = "port"
    STARBOARD = "starboard"


class Task(Enum):
    """The WRSC task a run is scored as (``[mission] task`` in a scenario)."""

    FLEET_RACE = "fleet-race"
    STATION_KEEPING = "station-keeping"


@dataclass(frozen=True)
class Mark:
    """One mark of a course: its position (m, local north/east), its acceptance radius (m,
    positive: the mark is reached when the boat is within it) and the side it is left on.

    ``name`` is only a label for summaries and figures (e.g. ``"A"``).

    Raises
    ------
    ValueError
        If a coordinate is not finite or the radius is not a positive finite number.
    """

    north_m: float
    east_m: float
    radius_m: float
    side: Side = Side.ANY
    name: str = ""

    def __post_init__(self) -> None:
        _check(self, "mark", ("north_m", "east_m"), ("radius_m",))

    def distance_m(self, north_m: float, east_m: float) -> float:
        """Horizontal distance (m) from the point (``north_m``, ``east_m``) to the mark."""
        return math.hypot(north_m - self.north_m, east_m - self.east_m)


@dataclass(frozen=True)
class Station:
    """A station-keeping target: centre (m, local north/east), the circle's radius (m) and
    how long to hold it (s). The defaults are the WRSC 2019 rules: 20 m, 5 minutes."""

    north_m: float
    east_m: float
    radius_m: float = 20.0
    duration_s: float = 300.0

    def __post_init__(self) -> None:
        _check(self, "station", ("north_m", "east_m"), ("radius_m", "duration_s"))


@dataclass(frozen=True)
class StationRules:
    """How a station-keeping track is scored (WRSC 2019 part A, the defaults).

    The window of ``window_s`` (s) starts at the first sample within ``entry_radius_m`` (m) of
    the centre; Pc, the mean position over the window, must lie within ``centre_radius_m``
    (m) of the centre; the score is the radius around Pc holding ``fraction`` of the window's
    samples.
    """

    entry_radius_m: float = 20.0
    window_s: float = 300.0
    centre_radius_m: float = 20.0
    fraction: float = 0.95

    def __post_init__(self) -> None:
        _check(self, "station rules", (), ("entry_radius_m", "window_s", "centre_radius_m"))
        if not 0.0 < self.fraction <= 1.0:
            raise ValueError(f"fraction must be in (0, 1], got {self.fraction}")

    @classmethod
    def for_station(cls, station: Station) -> StationRules:
        """The rules with the station's radius (entry and Pc) and duration (window)."""
        return cls(
            entry_radius_m=station.radius_m,
            window_s=station.duration_s,
            centre_radius_m=station.radius_m,
        )
