"""Geodesy: flat-earth against the exact local tangent plane (the figures quoted in geodesy.py)."""

from __future__ import annotations

import math

import pytest

from auvguide.backseat.geodesy import LocalFrame, ecef_to_geodetic, geodetic_to_ecef
from auvguide.core.errors import ConfigError

LAT0, LON0 = 40.4, -86.9


def _worst_flat_earth_error(d: float) -> float:
    fe, lt = LocalFrame(LAT0, LON0), LocalFrame(LAT0, LON0, projection="ltp")
    worst = 0.0
    for az in range(0, 360, 5):
        x, y = d * math.cos(math.radians(az)), d * math.sin(math.radians(az))
        lat, lon = lt.to_geodetic(x, y)
        n, e = lt.to_ne(lat, lon)
        assert n == pytest.approx(x, abs=1e-6) and e == pytest.approx(y, abs=1e-6)
        fn, fe_ = fe.to_ne(lat, lon)
        worst = max(worst, math.hypot(fn - x, fe_ - y))
    return worst


@pytest.mark.parametrize("d, bound", [(100.0, 0.001), (1000.0, 0.08), (2000.0, 0.32), (5000.0, 2.0), (10000.0, 7.8)])
def test_flat_earth_error_against_exact_tangent_plane(d, bound):
    err = _worst_flat_earth_error(d)
    assert err < bound
    assert err > 0.5 * bound  # the documented figure is the measured one, not a loose bound


def test_round_trips():
    for proj in ("flat-earth", "ltp"):
        fr = LocalFrame(LAT0, LON0, projection=proj)
        for x, y in [(0, 0), (100, -50), (-3000, 2500)]:
            lat, lon = fr.to_geodetic(x, y)
            assert fr.to_ne(lat, lon) == pytest.approx((x, y), abs=1e-6)
    p = geodetic_to_ecef(LAT0, LON0, 12.0)
    lat, lon, h = ecef_to_geodetic(p)
    assert (lat, lon, h) == pytest.approx((LAT0, LON0, 12.0), abs=1e-7)


def test_one_degree_of_latitude_is_the_meridian_arc():
    # WGS-84 meridian radius at 40.4 deg: 1 deg ~ 111.04 km
    fr = LocalFrame(LAT0, LON0)
    x, y = fr.to_ne(LAT0 + 0.01, LON0)
    assert x == pytest.approx(1110.4, abs=0.5) and y == 0.0


def test_bad_origin_names_the_field():
    with pytest.raises(ConfigError, match="origin.lat_deg"):
        LocalFrame(95.0, 0.0)
    with pytest.raises(ConfigError, match="geodesy"):
        LocalFrame(40.0, 0.0, projection="utm")
