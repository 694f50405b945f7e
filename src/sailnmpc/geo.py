"""Geodesy at the edges: WGS84 latitude/longitude <-> the run's local north/east metres.

The simulation works in a local NED frame (``x`` north, ``y`` east, metres; docs/model.md).
A scenario may place that frame on the earth with an origin (latitude, longitude); this module
converts marks given in degrees into it and the logged track back out (the WRSC trace format).

The conversion is pyproj's topocentric (east-north-up) transformation on the WGS84 ellipsoid
at the origin: exact (to floating point) for the geodetic-to-tangent-plane map at height 0,
so a round trip returns the metres to well below a millimetre over a few kilometres. pyproj is
imported only when a frame is built, so ``import sailnmpc`` stays light.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: the WGS84 mean earth radius (m), used only to refuse marks too far away to be local
_EARTH_RADIUS_M = 6_371_008.8
#: the farthest a point may lie from the origin and still be a local course (m)
MAX_LOCAL_DISTANCE_M = 100_000.0


class GeoError(ValueError):
    """A latitude/longitude that cannot be placed in the local frame (out of range, non-finite,
    or too far from the origin to be a local course)."""


def check_latlon(lat_deg: float, lon_deg: float) -> None:
    """Raise :class:`GeoError` unless ``lat_deg`` is in [-90, 90] and ``lon_deg`` in
    [-180, 180] (degrees) and both are finite."""
    if not (math.isfinite(lat_deg) and math.isfinite(lon_deg)):
        raise GeoError(f"latitude/longitude must be finite, got ({lat_deg}, {lon_deg})")
    if not -90.0 <= lat_deg <= 90.0:
        raise GeoError(f"latitude {lat_deg} deg is outside [-90, 90]")
    if not -180.0 <= lon_deg <= 180.0:
        raise GeoError(f"longitude {lon_deg} deg is outside [-180, 180]")


def great_circle_m(lat1_deg: float, lon1_deg: float, lat2_deg: float, lon2_deg: float) -> float:
    """Haversine distance on the mean sphere (m); used only to judge "local"."""
    p1, p2 = math.radians(lat1_deg), math.radians(lat2_deg)
    dp, dl = p2 - p1, math.radians(lon2_deg - lon1_deg)
    a = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2.0 * _EARTH_RADIUS_M * math.asin(min(1.0, math.sqrt(a)))


@dataclass(frozen=True)
class LocalFrame:
    """The run's local tangent plane at ``origin`` (degrees, WGS84, height 0).

    ``to_local`` maps latitude/longitude (deg) to north/east (m); ``to_wgs84`` the reverse.
    Both accept floats or arrays.
    """

    lat_deg: float
    lon_deg: float
    _fwd: Any = field(init=False, repr=False, compare=False)
    _inv: Any = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        check_latlon(self.lat_deg, self.lon_deg)
        if abs(self.lat_deg) > 89.9:
            raise GeoError(f"origin latitude {self.lat_deg} deg is too close to a pole")
        from pyproj import Transformer

        pipeline = (
            "+proj=pipeline +step +proj=cart +ellps=WGS84 "
            f"+step +proj=topocentric +ellps=WGS84 +lat_0={self.lat_deg!r} +lon_0={self.lon_deg!r}"
            " +h_0=0"
        )
        fwd = Transformer.from_pipeline(pipeline)
        object.__setattr__(self, "_fwd", fwd)
        object.__setattr__(self, "_inv", fwd)

    def to_local(self, lat_deg: Any, lon_deg: Any) -> tuple[Any, Any]:
        """North and east (m) of points given in degrees.

        Raises
        ------
        GeoError
            If a point is out of range or more than :data:`MAX_LOCAL_DISTANCE_M` from the origin
            (a mark at the origin's antipode, say).
        """
        lat = np.asarray(lat_deg, dtype=float)
        lon = np.asarray(lon_deg, dtype=float)
        for a, b in zip(np.atleast_1d(lat).ravel(), np.atleast_1d(lon).ravel(), strict=True):
            check_latlon(float(a), float(b))
            d = great_circle_m(self.lat_deg, self.lon_deg, float(a), float(b))
            if d > MAX_LOCAL_DISTANCE_M:
                raise GeoError(
                    f"({float(a)}, {float(b)}) lies {d / 1000:.0f} km from the origin "
                    f"({self.lat_deg}, {self.lon_deg}); a local course must stay within "
                    f"{MAX_LOCAL_DISTANCE_M / 1000:.0f} km"
                )
        east, north, _up = self._fwd.transform(lon, lat, np.zeros_like(lat))
        return _like(north, lat_deg), _like(east, lat_deg)

    def to_wgs84(self, north_m: Any, east_m: Any) -> tuple[Any, Any]:
        """Latitude and longitude (deg) of local points (m), on the ellipsoid (height 0).

        The tangent plane's point at height ``-h`` below it is what lies on the ellipsoid; the
        inverse pipeline is solved for the ellipsoid point whose topocentric east/north are the
        given ones (two fixed-point passes on the up offset; the residual is below 1e-9 m for
        points within a few kilometres).
        """
        n = np.asarray(north_m, dtype=float)
        e = np.asarray(east_m, dtype=float)
        up = np.zeros_like(n)
        for _ in range(3):
            lon, lat, h = self._inv.transform(e, n, up, direction="INVERSE")
            up = up - np.asarray(h)
        lon, lat, _h = self._inv.transform(e, n, up, direction="INVERSE")
        return _like(lat, north_m), _like(lon, north_m)


def _like(value: Any, template: Any) -> Any:
    arr = np.asarray(value, dtype=float)
    return float(arr) if np.ndim(template) == 0 else arr
