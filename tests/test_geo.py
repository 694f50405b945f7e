"""Geodesy at the edges: the local tangent plane against pyproj's geodesic, and round trips."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import Geod

from sailnmpc.geo import GeoError, LocalFrame

WRSC_CENTRE = (29.86710, 121.53870)


def test_origin_maps_to_zero() -> None:
    frame = LocalFrame(*WRSC_CENTRE)
    north, east = frame.to_local(*WRSC_CENTRE)
    assert abs(north) < 1e-9 and abs(east) < 1e-9


@settings(max_examples=40, deadline=None)
@given(
    lat=st.floats(-70.0, 70.0),
    lon=st.floats(-179.0, 179.0),
    north=st.floats(-3000.0, 3000.0),
    east=st.floats(-3000.0, 3000.0),
)
def test_round_trip_and_geodesic_agreement(
    lat: float, lon: float, north: float, east: float
) -> None:
    """metres -> degrees -> metres returns the point to 1e-6 m; the distance and bearing from
    the origin agree with the WGS84 geodesic to the tangent plane's own curvature error
    (below 1 mm per km at these distances)."""
    frame = LocalFrame(lat, lon)
    plat, plon = frame.to_wgs84(north, east)
    n2, e2 = frame.to_local(plat, plon)
    assert abs(n2 - north) < 1e-6 and abs(e2 - east) < 1e-6
    dist = math.hypot(north, east)
    az, _back, geo_dist = Geod(ellps="WGS84").inv(lon, lat, plon, plat)
    assert abs(geo_dist - dist) < 1e-3 * max(dist, 1.0) / 1000.0 + 1e-6
    if dist > 1.0:
        bearing = math.degrees(math.atan2(east, north))
        assert abs((az - bearing + 180.0) % 360.0 - 180.0) < 0.01


def test_arrays_round_trip() -> None:
    frame = LocalFrame(*WRSC_CENTRE)
    north = np.linspace(-500.0, 500.0, 11)
    east = np.linspace(300.0, -300.0, 11)
    lat, lon = frame.to_wgs84(north, east)
    n2, e2 = frame.to_local(lat, lon)
    np.testing.assert_allclose(n2, north, atol=1e-6)
    np.testing.assert_allclose(e2, east, atol=1e-6)


@pytest.mark.parametrize(
    ("lat", "lon", "word"),
    [
        (-29.86710, -58.46130, "km from the origin"),
        (91.0, 0.0, "latitude"),
        (0.0, 181.0, "longitude"),
        (math.nan, 0.0, "finite"),
    ],
)
def test_far_or_invalid_points_are_refused(lat: float, lon: float, word: str) -> None:
    with pytest.raises(GeoError, match=word):
        LocalFrame(*WRSC_CENTRE).to_local(lat, lon)


def test_origin_at_a_pole_is_refused() -> None:
    with pytest.raises(GeoError, match="pole"):
        LocalFrame(90.0, 0.0)
