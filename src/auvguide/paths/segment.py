"""Straight segments between two waypoints and the path-frame track errors.

The path frame {p} of the segment from waypoint ``p_k`` to ``p_k1`` is NED rotated by the azimuth
``pi_h`` about z, then by the elevation ``pi_v`` about y (paper, eq. (track error)):

    [x_e, y_e, z_e]^T = R_y(pi_v)^T R_z(pi_h)^T (p - p_k)
    pi_h = atan2(dy, dx),  pi_v = atan2(-dz, sqrt(dx^2 + dy^2))   (pi_v > 0 when climbing)

``y_e > 0``: vehicle to starboard of the path; ``z_e > 0``: vehicle below the path.

Kernel layout of a segment (``SEG_N = 12`` floats), used by every compiled guidance kernel:
``[x_k, y_k, z_k, x_k1, y_k1, z_k1, pi_h, pi_v, cos pi_h, sin pi_h, cos pi_v, sin pi_v]``. The last
four are the rotation's entries, computed once with the segment (:func:`fill_segment_kernel`) for
:func:`track_errors_kernel`, which the laws call on every guidance step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from auvguide.core.errors import ConfigError
from auvguide.core.jit import njit

SEG_N = 12


@njit
def path_angles_kernel(x0, y0, z0, x1, y1, z1):
    """Azimuth ``pi_h`` and elevation ``pi_v`` (rad) of the segment p0 -> p1."""
    dx = x1 - x0
    dy = y1 - y0
    dz = z1 - z0
    pi_h = math.atan2(dy, dx)
    pi_v = math.atan2(-dz, math.sqrt(dx * dx + dy * dy))
    return pi_h, pi_v


@njit
def track_errors_kernel(seg, x, y, z):
    """Along-, cross- and vertical-track errors ``(x_e, y_e, z_e)`` of position (x, y, z) in {p}."""
    dx = x - seg[0]
    dy = y - seg[1]
    dz = z - seg[2]
    ch = seg[8]  # cos(pi_h), sin(pi_h), cos(pi_v), sin(pi_v) of fill_segment_kernel
    sh = seg[9]
    cv = seg[10]
    sv = seg[11]
    a = ch * dx + sh * dy
    x_e = cv * a - sv * dz
    y_e = -sh * dx + ch * dy
    z_e = sv * a + cv * dz
    return x_e, y_e, z_e


@njit
def fill_segment_kernel(seg, x0, y0, z0, x1, y1, z1):
    """Write the kernel layout of segment p0 -> p1 into ``seg`` (length ``SEG_N``)."""
    pi_h, pi_v = path_angles_kernel(x0, y0, z0, x1, y1, z1)
    seg[0] = x0
    seg[1] = y0
    seg[2] = z0
    seg[3] = x1
    seg[4] = y1
    seg[5] = z1
    seg[6] = pi_h
    seg[7] = pi_v
    seg[8] = math.cos(pi_h)
    seg[9] = math.sin(pi_h)
    seg[10] = math.cos(pi_v)
    seg[11] = math.sin(pi_v)


@dataclass(frozen=True)
class Segment:
    """A straight segment from ``start`` to ``end`` (NED, m); ``index`` is the start waypoint's index.

    ``pi_h`` (rad) azimuth, ``pi_v`` (rad) elevation (> 0 climbing), ``length`` (m, 3-D).
    ``extension`` is True for the virtual segment that continues past the last waypoint.
    """

    start: np.ndarray
    end: np.ndarray
    index: int = 0
    extension: bool = False

    def __post_init__(self):
        s = np.array(self.start, dtype=float).reshape(-1)
        e = np.array(self.end, dtype=float).reshape(-1)
        if s.shape != (3,) or e.shape != (3,):
            raise ConfigError("segment", "start and end must be 3-vectors (NED, m)")
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(e))):
            raise ConfigError("segment", "start and end must be finite")
        if np.array_equal(s, e):
            raise ConfigError("segment", "start and end coincide")
        s.flags.writeable = False
        e.flags.writeable = False
        object.__setattr__(self, "start", s)
        object.__setattr__(self, "end", e)
        seg = np.empty(SEG_N)
        fill_segment_kernel(seg, *s, *e)
        object.__setattr__(self, "_layout", seg)

    @property
    def pi_h(self) -> float:
        return float(self._layout[6])

    @property
    def pi_v(self) -> float:
        return float(self._layout[7])

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.end - self.start))

    def to_kernel(self) -> np.ndarray:
        """The ``SEG_N`` float layout used by compiled kernels (computed once; kernels only read it)."""
        return self._layout

    def track_errors(self, p_ned) -> tuple[float, float, float]:
        """``(x_e, y_e, z_e)`` (m) of ``p_ned`` in this segment's path frame."""
        p = np.asarray(p_ned, dtype=float)
        return track_errors_kernel(self._layout, p[0], p[1], p[2])
