"""A validated list of waypoints (NED, m) and the straight segments between them.

``Waypoints(points)`` holds an ``N x 3`` float64 array ``[x_n, y_n, z_n]`` (north, east, down; m)
with ``N >= 2``, every entry finite and no waypoint equal to the one before it (a zero-length segment
has no direction). Invalid input raises :class:`~auvguide.core.errors.ConfigError` with
``field == "waypoints"`` and a message naming the offending row (0-based).

Segments are indexed by their start waypoint ``k = 0 .. N-2``. Index ``k = N-1`` is the *extension*:
the virtual segment that starts at the last waypoint and continues along the last segment's
**horizontal** bearing at the last waypoint's depth (``pi_v = 0``), as MSS ``GNC/ALOS3D.m`` does
(its virtual point lies ``EXTENSION_LENGTH = 1e10`` m away). The switching policies in
:mod:`auvguide.paths.switching` use ``k == N-1`` to mean "path completed".

The kernel form of a waypoint list is the ``N x 3`` float64 array itself (``Waypoints.to_kernel()``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from auvguide.core.errors import ConfigError
from auvguide.core.jit import njit
from auvguide.paths.segment import SEG_N, Segment, fill_segment_kernel

EXTENSION_LENGTH = 1.0e10
"""Distance (m) of the virtual end point of the extension past the last waypoint (as MSS)."""


@njit
def extension_end_kernel(wpts):
    """End point of the extension: 1e10 m along the last segment's horizontal bearing, last depth.

    A last segment that is purely vertical has no horizontal bearing; the bearing is then
    ``atan2(0, 0) = 0`` (north), which is also what MSS computes.
    """
    n = wpts.shape[0]
    dx = wpts[n - 1, 0] - wpts[n - 2, 0]
    dy = wpts[n - 1, 1] - wpts[n - 2, 1]
    bearing = math.atan2(dy, dx)
    x1 = wpts[n - 1, 0] + EXTENSION_LENGTH * math.cos(bearing)
    y1 = wpts[n - 1, 1] + EXTENSION_LENGTH * math.sin(bearing)
    z1 = wpts[n - 1, 2]
    return x1, y1, z1


@njit
def segment_kernel(wpts, k, seg):
    """Fill ``seg`` (length ``SEG_N``) with the active segment ``k`` of ``wpts`` (N x 3).

    ``0 <= k <= N-2``: waypoint k to waypoint k+1. ``k >= N-1``: the extension past the last
    waypoint (see :func:`extension_end_kernel`). ``k`` may be an int or an integral float.
    """
    n = wpts.shape[0]
    ki = int(k)
    if ki < n - 1:
        fill_segment_kernel(
            seg, wpts[ki, 0], wpts[ki, 1], wpts[ki, 2], wpts[ki + 1, 0], wpts[ki + 1, 1], wpts[ki + 1, 2]
        )
    else:
        x1, y1, z1 = extension_end_kernel(wpts)
        fill_segment_kernel(seg, wpts[n - 1, 0], wpts[n - 1, 1], wpts[n - 1, 2], x1, y1, z1)


@dataclass(frozen=True)
class Waypoints:
    """Validated waypoints ``points`` (N x 3, NED, m). Immutable: the stored array is read-only."""

    points: np.ndarray

    def __post_init__(self):
        try:
            arr = np.array(self.points, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError("waypoints", f"must be an N x 3 array of numbers (NED, m), got {self.points!r}") from None
        if arr.ndim != 2 or arr.shape[1] != 3:
            raise ConfigError("waypoints", f"must be an N x 3 array (NED, m), got shape {arr.shape}")
        if arr.shape[0] < 2:
            raise ConfigError("waypoints", f"need at least 2 waypoints, got {arr.shape[0]}")
        bad = np.flatnonzero(~np.all(np.isfinite(arr), axis=1))
        if bad.size:
            i = int(bad[0])
            raise ConfigError("waypoints", f"row {i} must be finite, got {arr[i].tolist()}")
        rep = np.flatnonzero(np.all(arr[1:] == arr[:-1], axis=1))
        if rep.size:
            i = int(rep[0]) + 1
            raise ConfigError("waypoints", f"row {i} repeats row {i - 1} ({arr[i].tolist()}); consecutive waypoints must differ")
        arr = np.ascontiguousarray(arr)
        arr.flags.writeable = False
        object.__setattr__(self, "points", arr)

    @classmethod
    def from_columns(cls, x, y, z) -> "Waypoints":
        """From separate north, east, down columns (m), as MSS's ``wpt.pos.x/y/z``."""
        return cls(np.column_stack([np.asarray(x, float), np.asarray(y, float), np.asarray(z, float)]))

    def __len__(self) -> int:
        return int(self.points.shape[0])

    @property
    def n(self) -> int:
        """Number of waypoints N."""
        return len(self)

    @property
    def n_segments(self) -> int:
        """Number of real segments, N - 1 (the extension is not counted)."""
        return len(self) - 1

    def segment(self, k: int) -> Segment:
        """Segment ``k`` (0 <= k <= N-2) or, for ``k == N-1``, the extension past the last waypoint."""
        k = int(k)
        if not 0 <= k <= self.n - 1:
            raise ConfigError("k", f"segment index must be in [0, {self.n - 1}], got {k}")
        if k < self.n - 1:
            return Segment(start=self.points[k], end=self.points[k + 1], index=k)
        end = np.array(extension_end_kernel(self.points))
        return Segment(start=self.points[-1], end=end, index=k, extension=True)

    def segments(self) -> list[Segment]:
        """The N-1 real segments (no extension)."""
        return [self.segment(k) for k in range(self.n - 1)]

    def segment_lengths(self) -> np.ndarray:
        """3-D lengths (m) of the N-1 segments."""
        return np.linalg.norm(np.diff(self.points, axis=0), axis=1)

    def horizontal_lengths(self) -> np.ndarray:
        """Horizontal (north-east) lengths (m) of the N-1 segments."""
        return np.linalg.norm(np.diff(self.points[:, :2], axis=0), axis=1)

    @property
    def total_length(self) -> float:
        """Sum of the 3-D segment lengths (m)."""
        return float(self.segment_lengths().sum())

    def to_kernel(self) -> np.ndarray:
        """The ``N x 3`` float64 C-contiguous (writable copy) array passed to kernels."""
        return np.array(self.points, dtype=np.float64, order="C")

    def segment_layout(self, k: int) -> np.ndarray:
        """The ``SEG_N`` kernel layout of segment ``k`` (same numbers as ``segment_kernel``)."""
        seg = np.empty(SEG_N)
        segment_kernel(self.to_kernel(), int(k), seg)
        return seg

    def translated(self, offset) -> "Waypoints":
        """A copy moved by ``offset`` (3-vector, m)."""
        return Waypoints(self.points + np.asarray(offset, float).reshape(1, 3))
