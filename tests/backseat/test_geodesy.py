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


def test_ltp_matches_pymap3d_to_a_millimetre():
    pymap3d = pytest.importorskip("pymap3d")  # a test dependency only: the vehicle install does without
    import numpy as np

    rng = np.random.default_rng(7)
    for lat0, lon0 in ((40.4237, -86.9212), (-33.9, 151.2), (69.6, 18.9), (0.1, -179.9)):
        fr = LocalFrame(lat0, lon0, projection="ltp")
        for _ in range(50):
            d, az = rng.uniform(0, 10_000), rng.uniform(0, 2 * math.pi)
            lat, lon = pymap3d.ned2geodetic(d * math.cos(az), d * math.sin(az), 0.0, lat0, lon0, 0.0)[:2]
            n_ref, e_ref, _ = pymap3d.geodetic2ned(lat, lon, 0.0, lat0, lon0, 0.0)
            n, e = fr.to_ne(lat, lon)
            assert math.hypot(n - n_ref, e - e_ref) < 1e-3
            lat2, lon2 = fr.to_geodetic(n_ref, e_ref)
            assert math.hypot(*fr.to_ne(lat2, lon2)) == pytest.approx(math.hypot(n_ref, e_ref), abs=1e-3)


def test_the_backseat_mission_uses_the_exact_plane_by_default():
    import tomllib

    from auvguide.backseat.mission import example_config, mission_from_dict

    doc = tomllib.loads(example_config())
    assert mission_from_dict(doc).frame.projection == "ltp"
    del doc["mission"]["geodesy"]
    assert mission_from_dict(doc).frame.projection == "ltp"
