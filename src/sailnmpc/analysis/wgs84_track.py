"""The WRSC trace format: ``track_wgs84.csv``, a run's track on the earth (issue 16).

The header line is ``time,latitude,longitude``; then one row per second of simulated time,
the time as ``YYYY-MM-DDTHH:MM:SSZ`` (UTC: the scenario's ``[geography] start_utc`` plus the
simulated seconds) and the WGS84 latitude and longitude in degrees with 10 decimals (about
0.01 mm). The positions are the logged ``x_m`` (north) and ``y_m`` (east) at whole seconds,
converted by the scenario's :class:`~sailnmpc.geo.LocalFrame`; a sample time that does not
divide 1 s is interpolated linearly between the logged samples.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import numpy as np

from sailnmpc.geo import GeoError, LocalFrame, check_latlon
from sailnmpc.scenarios.schema import ScenarioError

HEADER = "time,latitude,longitude"
TIME_FORMAT = "%Y-%m-%dT%H:%M:%SZ"
FILE_NAME = "track_wgs84.csv"


class TrackError(ScenarioError):
    """A track file that cannot be read; ``str(err)`` is one line naming the file."""


def per_second(t_s: Any, north_m: Any, east_m: Any) -> tuple[np.ndarray, ...]:
    """The track at every whole second from the first sample to the last (s, m, m)."""
    t = np.asarray(t_s, dtype=float)
    if t.size == 0:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    whole = np.arange(math.ceil(t[0] - 1e-9), math.floor(t[-1] + 1e-9) + 1, dtype=float)
    return whole, np.interp(whole, t, north_m), np.interp(whole, t, east_m)


def track_csv_text(t_s: Any, north_m: Any, east_m: Any, frame: LocalFrame, start: datetime) -> str:
    """``track_wgs84.csv`` of a logged track (module docstring); ``start`` is ``t = 0``."""
    whole, north, east = per_second(t_s, north_m, east_m)
    lat, lon = frame.to_wgs84(north, east)
    buf = io.StringIO()
    buf.write(HEADER + "\n")
    for t, a, b in zip(whole, np.atleast_1d(lat), np.atleast_1d(lon), strict=True):
        when = start + timedelta(seconds=int(t))
        buf.write(f"{when.strftime(TIME_FORMAT)},{a:.10f},{b:.10f}\n")
    return buf.getvalue()


@dataclass(frozen=True)
class WgsTrack:
    """A track read from a WRSC trace: ``start`` (UTC of the first row), ``t_s`` (s since
    it), ``lat_deg`` and ``lon_deg``."""

    start: datetime
    t_s: np.ndarray
    lat_deg: np.ndarray
    lon_deg: np.ndarray

    def local(self, frame: LocalFrame) -> tuple[np.ndarray, np.ndarray]:
        """North and east (m) of the samples in ``frame``."""
        north, east = frame.to_local(self.lat_deg, self.lon_deg)
        return np.atleast_1d(north), np.atleast_1d(east)


def read_track(path: Path) -> WgsTrack:
    """Read a WRSC trace (``time,latitude,longitude``; extra whitespace and a Windows line
    end are accepted).

    Raises
    ------
    TrackError
        ``FILE: line N: what is wrong`` (one line): no such file, another header, a bad time
        or number, a latitude or longitude out of range, times that do not increase, no rows.
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as err:
        raise TrackError(f"{path}: cannot read the track ({type(err).__name__})") from None
    if not lines or [c.strip() for c in lines[0].split(",")] != HEADER.split(","):
        raise TrackError(f"{path}: line 1: expected the header {HEADER!r}")
    times: list[datetime] = []
    lats: list[float] = []
    lons: list[float] = []
    for i, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        cells = [c.strip() for c in line.split(",")]
        if len(cells) != 3:
            raise TrackError(f"{path}: line {i}: expected 3 columns (got {len(cells)})")
        try:
            when = datetime.strptime(cells[0], TIME_FORMAT).replace(tzinfo=UTC)
        except ValueError:
            raise TrackError(
                f"{path}: line {i}: time: expected YYYY-MM-DDTHH:MM:SSZ (got {cells[0]!r})"
            ) from None
        try:
            lat, lon = float(cells[1]), float(cells[2])
        except ValueError:
            raise TrackError(f"{path}: line {i}: expected numbers (got {line!r})") from None
        try:
            check_latlon(lat, lon)
        except GeoError as err:
            raise TrackError(f"{path}: line {i}: {err}") from None
        if times and when <= times[-1]:
            raise TrackError(f"{path}: line {i}: time: not after the previous row's")
        times.append(when)
        lats.append(lat)
        lons.append(lon)
    if not times:
        raise TrackError(f"{path}: the track has no rows")
    t_s = np.array([(w - times[0]).total_seconds() for w in times])
    return WgsTrack(times[0], t_s, np.array(lats), np.array(lons))
