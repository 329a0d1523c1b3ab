"""Classic 3-D line-of-sight guidance (``los``): proportional LOS with no crab-angle compensation.

    psi_d   = wrap(pi_h - atan(y_e / Delta_h))            (Fossen 2021, eq. (12.79), horizontal)
    theta_d = pi_v + atan(z_e / Delta_v)                    (vertical analogue, z_e > 0 below path)

``(x_e, y_e, z_e)`` are the path-frame errors of :mod:`auvguide.paths.segment` and ``pi_h``,
``pi_v`` the segment's azimuth and elevation. The law is stateless (``next_state == state``) and
ignores supplied crab angles; diagnostics report ``alpha_hat = beta_hat = 0`` (no compensation)
and ``aux = 0``. With a current it leaves a steady cross-track error ``y_e = Delta_h tan(beta)``.

This module also holds helpers shared by the LOS family (``clamp_pitch``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from auvguide.core.angles import wrap_scalar
from auvguide.core.errors import require_positive
from auvguide.core.jit import njit
from auvguide.guidance.base import GuidanceLaw, params_to_kernel, register
from auvguide.paths.segment import track_errors_kernel

THETA_D_MAX = 0.5 * math.pi - 1e-6
"""Pitch commands are clamped to ``[-THETA_D_MAX, THETA_D_MAX]`` (rad) so that contract item 4
(``theta_d`` in the open interval ``(-pi/2, pi/2)``) holds even on (near-)vertical segments where
``pi_v + atan(.)`` would pass +-90 deg. The clamp is inactive on any path an AUV can fly."""


@njit
def clamp_pitch(theta):
    """Clamp a pitch command (rad) to ``[-THETA_D_MAX, THETA_D_MAX]``."""
    if theta > THETA_D_MAX:
        return THETA_D_MAX
    if theta < -THETA_D_MAX:
        return -THETA_D_MAX
    return theta


@dataclass(frozen=True)
class LOSParams:
    """Parameters of classic 3-D LOS. Kernel layout: ``[Delta_h, Delta_v]``."""

    Delta_h: float = 20.0
    """``Delta_h`` (m, > 0): horizontal look-ahead distance, psi_d = pi_h - atan(y_e / Delta_h)."""
    Delta_v: float = 20.0
    """``Delta_v`` (m, > 0): vertical look-ahead distance, theta_d = pi_v + atan(z_e / Delta_v)."""

    def __post_init__(self):
        for name in ("Delta_h", "Delta_v"):
            object.__setattr__(self, name, require_positive(name, getattr(self, name)))
        object.__setattr__(self, "_kernel", params_to_kernel(self))

    def to_kernel(self):
        """The kernel params vector (a fresh copy; computed once at construction)."""
        return self._kernel.copy()


@njit
def los_kernel(p, s, seg, pos, crab, dt, s_next, diag):
    """Classic LOS step (see module docstring); contract in :mod:`auvguide.guidance.base`."""
    Delta_h = p[0]
    Delta_v = p[1]
    x_e, y_e, z_e = track_errors_kernel(seg, pos[0], pos[1], pos[2])
    psi_d = wrap_scalar(seg[6] - math.atan(y_e / Delta_h))
    theta_d = clamp_pitch(seg[7] + math.atan(z_e / Delta_v))
    for i in range(s_next.shape[0]):
        s_next[i] = s[i]
    diag[0] = x_e
    diag[1] = y_e
    diag[2] = z_e
    diag[3] = 0.0
    diag[4] = 0.0
    diag[5] = Delta_h
    diag[6] = Delta_v
    diag[7] = 0.0
    return psi_d, theta_d


LOS = register(
    GuidanceLaw(
        name="los",
        params_type=LOSParams,
        kernel=los_kernel,
        description="classic 3-D LOS, no crab compensation (Fossen 2021)",
    )
)
