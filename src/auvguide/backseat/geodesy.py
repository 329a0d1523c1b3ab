"""Latitude/longitude <-> local NED about the mission origin.

Two projections, selected by name in the mission file (``[mission] geodesy``):

``flat-earth`` (default, what the driver uses on the vehicle)
    Fossen (2021), section 2.5.2: with the WGS-84 meridian radius ``R_M`` and prime-vertical radius
    ``R_N`` evaluated once at the origin latitude ``lat0``,

        x_n = (lat - lat0) (R_M + h0),    y_n = (lon - lon0) (R_N + h0) cos(lat0),    z_n = depth.

    Error, measured against the exact local tangent plane below by
    ``tests/backseat/test_geodesy.py`` at latitude 40.4 deg (the paper's lakes are at 40-41 deg N),
    worst azimuth (about 55 deg): 0.8 mm at 100 m, 0.08 m at 1 km, 0.31 m at 2 km, 1.9 m at 5 km,
    7.7 m at 10 km -- it grows with the square of the distance (first order in ``lat - lat0``).
    For the paper's ~100 m legs it is far below GPS noise.

``ltp``
    Exact local tangent plane: WGS-84 geodetic -> ECEF -> NED rotation at the origin; the inverse
    projects the surface point (at the origin's height) onto the tangent plane; the inverse iterates.
    Use it for missions of tens of km.

Latitudes and longitudes are in degrees (``_deg``): this is the NMEA boundary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from auvguide.core.errors import ConfigError

WGS84_A = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)

PROJECTIONS = ("flat-earth", "ltp")


def radii_of_curvature(lat_rad: float) -> tuple[float, float]:
    """WGS-84 meridian ``R_M`` and prime-vertical ``R_N`` radii (m) at a latitude (rad)."""
    s2 = math.sin(lat_rad) ** 2
    R_N = WGS84_A / math.sqrt(1.0 - WGS84_E2 * s2)
    R_M = R_N * (1.0 - WGS84_E2) / (1.0 - WGS84_E2 * s2)
    return R_M, R_N


def geodetic_to_ecef(lat_deg: float, lon_deg: float, h: float = 0.0) -> np.ndarray:
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    _, R_N = radii_of_curvature(lat)
    cl = math.cos(lat)
    return np.array([(R_N + h) * cl * math.cos(lon), (R_N + h) * cl * math.sin(lon),
                     (R_N * (1.0 - WGS84_E2) + h) * math.sin(lat)])


def ecef_to_geodetic(p: np.ndarray) -> tuple[float, float, float]:
    """``(lat_deg, lon_deg, h)`` of an ECEF point (Bowring iteration)."""
    x, y, z = float(p[0]), float(p[1]), float(p[2])
    lon = math.atan2(y, x)
    r = math.hypot(x, y)
    lat = math.atan2(z, r * (1.0 - WGS84_E2))
    h = 0.0
    for _ in range(6):
        _, R_N = radii_of_curvature(lat)
        h = r / math.cos(lat) - R_N if abs(lat) < math.radians(89.0) else z / math.sin(lat) - R_N * (1.0 - WGS84_E2)
        lat = math.atan2(z, r * (1.0 - WGS84_E2 * R_N / (R_N + h)))
    return math.degrees(lat), math.degrees(lon), h


def _r_ned_ecef(lat_deg: float, lon_deg: float) -> np.ndarray:
    """Rotation from ECEF to NED at (lat, lon)."""
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    sl, cl, so, co = math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)
    return np.array([[-sl * co, -sl * so, cl], [-so, co, 0.0], [-cl * co, -cl * so, -sl]])


@dataclass(frozen=True)
class LocalFrame:
    """NED frame at ``(lat0_deg, lon0_deg)`` (height ``h0`` m above the ellipsoid) with a projection.

    ``to_ned(lat_deg, lon_deg, depth)`` -> ``(x, y, z)`` m; ``to_geodetic(x, y)`` -> ``(lat_deg, lon_deg)``.
    """

    lat0_deg: float
    lon0_deg: float
    h0: float = 0.0
    projection: str = "flat-earth"

    def __post_init__(self):
        if not (math.isfinite(self.lat0_deg) and -85.0 <= self.lat0_deg <= 85.0):
            raise ConfigError("origin.lat_deg", f"must be within [-85, 85] deg, got {self.lat0_deg!r}")
        if not (math.isfinite(self.lon0_deg) and -180.0 <= self.lon0_deg <= 180.0):
            raise ConfigError("origin.lon_deg", f"must be within [-180, 180] deg, got {self.lon0_deg!r}")
        if not math.isfinite(self.h0):
            raise ConfigError("origin.h0", "must be finite")
        if self.projection not in PROJECTIONS:
            raise ConfigError("geodesy", f"must be one of {PROJECTIONS}, got {self.projection!r}")
        R_M, R_N = radii_of_curvature(math.radians(self.lat0_deg))
        object.__setattr__(self, "_kx", (R_M + self.h0))
        object.__setattr__(self, "_ky", (R_N + self.h0) * math.cos(math.radians(self.lat0_deg)))
        object.__setattr__(self, "_ecef0", geodetic_to_ecef(self.lat0_deg, self.lon0_deg, self.h0))
        object.__setattr__(self, "_R", _r_ned_ecef(self.lat0_deg, self.lon0_deg))

    def to_ne(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """North and east (m) of a surface point at (lat, lon)."""
        if self.projection == "flat-earth":
            dlon = (lon_deg - self.lon0_deg + 180.0) % 360.0 - 180.0
            return (math.radians(lat_deg - self.lat0_deg) * self._kx, math.radians(dlon) * self._ky)
        ned = self._R @ (geodetic_to_ecef(lat_deg, lon_deg, self.h0) - self._ecef0)
        return float(ned[0]), float(ned[1])

    def to_ned(self, lat_deg: float, lon_deg: float, depth: float) -> tuple[float, float, float]:
        x, y = self.to_ne(lat_deg, lon_deg)
        return x, y, float(depth)

    def to_geodetic(self, x: float, y: float) -> tuple[float, float]:
        """(lat_deg, lon_deg) of the point ``x`` m north, ``y`` m east of the origin (in the plane)."""
        if self.projection == "flat-earth":
            lat = self.lat0_deg + math.degrees(x / self._kx)
            lon = self.lon0_deg + math.degrees(y / self._ky)
            return lat, (lon + 180.0) % 360.0 - 180.0
        # Newton-like correction with the flat-earth Jacobian: converges to < 1e-9 m in a few steps.
        lat = self.lat0_deg + math.degrees(x / self._kx)
        lon = self.lon0_deg + math.degrees(y / self._ky)
        for _ in range(8):
            n, e = self.to_ne(lat, lon)
            lat += math.degrees((x - n) / self._kx)
            lon += math.degrees((y - e) / self._ky)
        return lat, (lon + 180.0) % 360.0 - 180.0
