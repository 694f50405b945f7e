"""Scenario sections that place a run on the earth and say how it is scored (issue 16).

``[geography]`` gives the origin of the local frame (latitude, longitude in degrees, WGS84) and
the UTC time of ``t = 0``; with it, positions may be given in degrees and every run writes
``track_wgs84.csv`` (:mod:`sailnmpc.analysis.wgs84_track`). ``[mission]`` names the WRSC task
a run is scored as (:mod:`sailnmpc.analysis.scoring`), with its marks or station, or takes
them from the ``[reference]``.

A position is a :class:`PointSpec` (a mark: :class:`MarkSpec`), given either in local metres
(``north_m``, ``east_m``) or in degrees (``lat_deg``, ``lon_deg``); :func:`check_geography`
converts every one in a scenario at load time, so that a point that cannot be placed (no
origin, too far away, the origin's antipode) is a one-line error naming its field.
"""

from __future__ import annotations

from collections.abc import Iterator
from datetime import UTC, datetime
from typing import Annotated, Any, Literal

from pydantic import BaseModel, Field, field_validator, model_validator

from sailnmpc.core.mission import Mark, Side, Station
from sailnmpc.geo import GeoError, LocalFrame
from sailnmpc.scenarios.sections import StrictModel

#: a validated :class:`sailnmpc.scenarios.schema.Scenario` (which imports this module)
Scenario = Any

#: ``t = 0`` of a run whose ``[geography]`` gives no ``start_utc``
DEFAULT_START_UTC = "2000-01-01T00:00:00Z"
#: the acceptance radius of a mark when none is given: WRSC 2019's fleet race (m)
DEFAULT_MARK_RADIUS_M = 5.0

Latitude = Annotated[float, Field(ge=-90.0, le=90.0, allow_inf_nan=False)]
Longitude = Annotated[float, Field(ge=-180.0, le=180.0, allow_inf_nan=False)]
Metres = Annotated[float, Field(allow_inf_nan=False)]
PositiveFloat = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]


def parse_utc(text: str) -> datetime:
    """The UTC instant of an ISO 8601 time in whole seconds (``2019-08-25T10:00:00Z``; an
    offset ``+00:00`` is accepted too).

    Raises
    ------
    ValueError
        If the text is not such a time, has no UTC designator or has fractions of a second.
    """
    try:
        when = datetime.fromisoformat(text)
    except ValueError:
        raise ValueError(f"expected an ISO 8601 UTC time like {DEFAULT_START_UTC}") from None
    if when.tzinfo is None or when.utcoffset() != UTC.utcoffset(None):
        raise ValueError(f"expected a UTC time ending in Z, like {DEFAULT_START_UTC}")
    if when.microsecond:
        raise ValueError("expected a time in whole seconds")
    return when.astimezone(UTC)


class GeographySection(StrictModel):
    """``[geography]``: the local frame's origin (deg, WGS84) and the UTC time of ``t = 0``
    (ISO 8601 in whole seconds, ``Z``; default :data:`DEFAULT_START_UTC`)."""

    origin_lat_deg: Latitude
    origin_lon_deg: Longitude
    start_utc: str = DEFAULT_START_UTC

    @field_validator("origin_lat_deg")
    @classmethod
    def _not_a_pole(cls, v: float) -> float:
        if abs(v) > 89.9:
            raise ValueError("the origin must be at least 0.1 deg from a pole")
        return v

    @field_validator("start_utc")
    @classmethod
    def _utc(cls, v: str) -> str:
        parse_utc(v)
        return v

    @property
    def start(self) -> datetime:
        """``start_utc`` as an aware :class:`~datetime.datetime` (UTC)."""
        return parse_utc(self.start_utc)


class PointSpec(StrictModel):
    """A position: ``north_m`` and ``east_m`` (local metres) or ``lat_deg`` and ``lon_deg``
    (degrees, WGS84; needs ``[geography]``), exactly one pair."""

    north_m: Metres | None = None
    east_m: Metres | None = None
    lat_deg: Latitude | None = None
    lon_deg: Longitude | None = None

    @model_validator(mode="after")
    def _one_pair(self) -> PointSpec:
        metres = (self.north_m is not None, self.east_m is not None)
        degrees = (self.lat_deg is not None, self.lon_deg is not None)
        if metres == (True, True) and degrees == (False, False):
            return self
        if degrees == (True, True) and metres == (False, False):
            return self
        raise ValueError("expected either north_m and east_m or lat_deg and lon_deg")

    def local(self, frame: LocalFrame | None) -> tuple[float, float]:
        """North and east (m) in the run's frame; raises ``ValueError`` if the point is in
        degrees and there is no frame or it cannot be placed in it (:class:`GeoError`)."""
        if self.north_m is not None and self.east_m is not None:
            return float(self.north_m), float(self.east_m)
        if frame is None:
            raise ValueError("a position in degrees needs a [geography] origin")
        assert self.lat_deg is not None and self.lon_deg is not None
        north, east = frame.to_local(self.lat_deg, self.lon_deg)
        return float(north), float(east)


class MarkSpec(PointSpec):
    """A mark: a :class:`PointSpec` with an acceptance radius (m, > 0; default 5 m, WRSC
    2019), the side it is left on and an optional name."""

    radius_m: PositiveFloat = DEFAULT_MARK_RADIUS_M
    side: Literal["any", "port", "starboard"] = "any"
    name: Annotated[str, Field(max_length=40)] = ""

    def mark(self, frame: LocalFrame | None) -> Mark:
        """The :class:`~sailnmpc.core.mission.Mark` in the run's frame (see :meth:`local`)."""
        north, east = self.local(frame)
        return Mark(north, east, float(self.radius_m), Side(self.side), self.name)


class MissionSection(StrictModel):
    """``[mission]``: the WRSC task the run is scored as (``summary.json`` ``score``).

    ``fleet-race`` takes ``marks`` (else the reference's marks); ``station-keeping`` takes
    ``centre``, ``radius_m`` (default 20 m) and ``duration_s`` (default 300 s) (else the
    reference's station).
    """

    task: Literal["fleet-race", "station-keeping"]
    marks: Annotated[list[MarkSpec], Field(min_length=1)] | None = None
    centre: PointSpec | None = None
    radius_m: PositiveFloat | None = None
    duration_s: PositiveFloat | None = None

    @model_validator(mode="after")
    def _fields_of_the_task(self) -> MissionSection:
        station = ("centre", "radius_m", "duration_s")
        if self.task == "fleet-race":
            given = [n for n in station if getattr(self, n) is not None]
            if given:
                raise ValueError(f"{given[0]} belongs to a station-keeping task, not fleet-race")
        elif self.marks is not None:
            raise ValueError("marks belong to a fleet-race task, not station-keeping")
        return self


def local_frame(scen: Scenario) -> LocalFrame | None:
    """The scenario's local frame on the earth, or ``None`` without ``[geography]``."""
    geo = getattr(scen, "geography", None)
    if geo is None:
        return None
    return LocalFrame(geo.origin_lat_deg, geo.origin_lon_deg)


def _points(obj: Any, path: str) -> Iterator[tuple[str, PointSpec]]:
    """Every :class:`PointSpec` inside a section, with its field path."""
    if isinstance(obj, PointSpec):
        yield path, obj
    elif isinstance(obj, BaseModel):
        for name in type(obj).model_fields:
            yield from _points(getattr(obj, name), f"{path}.{name}" if path else name)
    elif isinstance(obj, list | tuple):
        for i, item in enumerate(obj):
            yield from _points(item, f"{path}[{i}]")


def check_geography(scen: Scenario) -> None:
    """Place every position of the scenario in its local frame; raises
    ``ValueError("FIELD: message")`` (one line) for one that cannot be placed, and for a
    ``[mission]`` that finds no marks or station (in itself or in the ``[reference]``)."""
    frame = local_frame(scen)
    for path, point in _points(scen, ""):
        try:
            point.local(frame)
        except (GeoError, ValueError) as err:
            raise ValueError(f"{path}: {err}") from None
    mission = getattr(scen, "mission", None)
    if mission is not None:
        try:
            if mission.task == "fleet-race":
                mission_marks(scen)
            else:
                mission_station(scen)
        except ValueError as err:
            raise ValueError(f"mission: {err}") from None


def mission_marks(scen: Scenario) -> tuple[Mark, ...]:
    """The fleet-race marks (m): ``[mission] marks``, else the ``[reference]``'s ``marks``.

    Raises
    ------
    ValueError
        If neither gives a non-empty list of marks.
    """
    frame = local_frame(scen)
    mission = getattr(scen, "mission", None)
    specs = mission.marks if mission is not None and mission.marks is not None else None
    if specs is None:
        specs = getattr(scen.reference, "marks", None)
    if not specs:
        raise ValueError("a fleet-race needs marks, in [mission] or in a waypoint [reference]")
    return tuple(s.mark(frame) for s in specs)


def mission_station(scen: Scenario) -> Station:
    """The station (m): ``[mission] centre`` (with its radius and duration), else the
    ``[reference]``'s ``centre``, ``radius_m`` and ``duration_s``; 20 m and 300 s (WRSC 2019)
    where neither gives one.

    Raises
    ------
    ValueError
        If neither gives a centre.
    """
    mission = getattr(scen, "mission", None)
    source: Any = mission if mission is not None and mission.centre is not None else None
    if source is None:
        source = scen.reference if getattr(scen.reference, "centre", None) is not None else None
    if source is None:
        raise ValueError(
            "a station-keeping task needs a centre, in [mission] or in a station [reference]"
        )
    north, east = source.centre.local(local_frame(scen))
    radius = getattr(source, "radius_m", None)
    duration = getattr(source, "duration_s", None)
    return Station(
        north,
        east,
        20.0 if radius is None else float(radius),
        300.0 if duration is None else float(duration),
    )
