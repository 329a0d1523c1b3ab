"""Angles. One wrap function for the whole library.

``wrap`` is Fossen's ``ssa`` (smallest signed angle): ``mod(a + pi, 2 pi) - pi`` with the MATLAB /
numpy ``mod`` (result has the sign of the divisor), so the range is ``[-pi, pi)``. The paper writes
the same function as ``wrap`` (eq. (39)).
"""

from __future__ import annotations

import math

import numpy as np

from auvguide.core.jit import njit

TWO_PI = 2.0 * math.pi


@njit
def wrap_scalar(a: float) -> float:
    """Wrap one angle (rad) to ``[-pi, pi)``. Python's float ``%`` has numpy ``mod`` semantics.

    Bit for bit ``(a + pi) % TWO_PI - pi``; the modulo (a division's worth of work) is skipped when
    ``a + pi`` already lies in ``[0, TWO_PI)``, where it returns its argument exactly."""
    t = a + math.pi
    if t >= 0.0 and t < TWO_PI:
        return t - math.pi
    return t % TWO_PI - math.pi


def wrap(a):
    """Wrap angles (rad, scalar or array) to ``[-pi, pi)``; MSS ``ssa``."""
    if np.ndim(a) == 0:
        return (float(a) + math.pi) % TWO_PI - math.pi
    return np.mod(np.asarray(a, dtype=float) + math.pi, TWO_PI) - math.pi


@njit
def sat_scalar(x: float, x_max: float) -> float:
    """Symmetric saturation ``min(max(x, -x_max), x_max)`` (MSS ``sat``)."""
    return min(max(x, -x_max), x_max)


def sat(x, x_max):
    """Symmetric saturation of a scalar or array (MSS ``sat``)."""
    return np.minimum(np.maximum(x, -x_max), x_max)


def deg(rad):
    """Radians to degrees (for plots, configs and the CLI only)."""
    return np.degrees(rad)


def rad(deg_):
    """Degrees to radians (for configs and the CLI only)."""
    return np.radians(deg_)
