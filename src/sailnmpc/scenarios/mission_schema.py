"""The ``[reference]`` tables of missions (issue 16): ``kind = "waypoints"`` (marks rounded in
order, :class:`~sailnmpc.guidance.waypoints.WaypointGuidance`) and ``kind = "station"``
(station keeping, :class:`~sailnmpc.guidance.station.StationKeeping`). Their steering keys are
generated from the settings dataclasses; positions are
:class:`~sailnmpc.scenarios.geo_schema.PointSpec` / :class:`~sailnmpc.scenarios.geo_schema.
MarkSpec` (metres, or degrees with ``[geography]``)."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from sailnmpc.guidance.station import StationSettings
from sailnmpc.guidance.waypoints import WaypointSettings
from sailnmpc.scenarios.geo_schema import MarkSpec, PointSpec
from sailnmpc.scenarios.sections import CheckedSection, settings_section

PositiveFloat = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]


@settings_section(
    WaypointSettings,
    kind="waypoints",
    extra={"marks": (Annotated[list[MarkSpec], Field(min_length=1)], ...)},
)
class WaypointsSection(CheckedSection):
    """``[reference] kind = "waypoints"``: ``marks`` (each ``north_m``/``east_m`` or
    ``lat_deg``/``lon_deg``, ``radius_m``, ``side``, ``name``) and the steering keys of
    :class:`~sailnmpc.guidance.waypoints.WaypointSettings` (angles in degrees)."""


@settings_section(
    StationSettings,
    kind="station",
    extra={
        "centre": (PointSpec, ...),
        "radius_m": (PositiveFloat, 20.0),
        "duration_s": (PositiveFloat, 300.0),
        "leave": (MarkSpec | None, None),
    },
)
class StationSection(CheckedSection):
    """``[reference] kind = "station"``: ``centre``, ``radius_m`` (default 20 m, WRSC 2019),
    ``duration_s`` (default 300 s), an optional ``leave`` mark sailed for afterwards, and the
    loiter keys of :class:`~sailnmpc.guidance.station.StationSettings` (``[reference.sailing]``:
    the waypoint steering)."""
