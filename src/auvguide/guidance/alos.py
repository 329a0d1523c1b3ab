"""3-D adaptive LOS (``alos``) of Fossen & Aguiar (2024), as MSS ``GNC/ALOS3D.m``.

Guidance (Fossen & Aguiar 2024, Automatica 163, 111556; paper, Section "Simulation", baseline):

    psi_d   = wrap(pi_h - beta_hat - atan(y_e / Delta_h))
    theta_d = pi_v + alpha_hat + atan(z_e / Delta_v)

Adaptation, forward Euler with step ``dt`` (the continuous law is
``d beta_hat/dt = gamma_h Delta_h / sqrt(Delta_h^2 + y_e^2) Proj(beta_hat, y_e)``):

    alpha_hat+ = alpha_hat + dt gamma_v Delta_v / sqrt(Delta_v^2 + z_e^2) Proj(alpha_hat, z_e)
    beta_hat+  = beta_hat  + dt gamma_h Delta_h / sqrt(Delta_h^2 + y_e^2) Proj(beta_hat,  y_e)

``Proj`` is :func:`auvguide.guidance.projection.projection_kernel` with bound ``M_theta`` and margin
``epsilon`` (paper eq. (27)). By default it is the paper's smooth projection;
``mss_projection=True`` reproduces MSS's hard freeze (a typo in ALOS3D makes its factor ``c`` identically 1).

As in ALOS3D, the command uses the estimates *before* this call's update, and the diagnostics
``alpha_hat``/``beta_hat`` report exactly those (pre-update) values. ``psi_d`` is wrapped to
``[-pi, pi)`` (MSS does not wrap ``psi_ref``); ``theta_d`` is clamped by
:func:`auvguide.guidance.los.clamp_pitch` (inactive on flyable paths).

``aux`` = projection activity of this call's update: ``1`` if active on ``alpha_hat``, ``+2`` if
active on ``beta_hat`` (active = ``|hat| > M_theta`` and ``hat * error > 0``), so 0..3.

Kernel params layout: ``[Delta_h, Delta_v, gamma_h, gamma_v, M_theta, epsilon, mss_projection]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from auvguide.core.angles import wrap_scalar
from auvguide.core.errors import ConfigError, require_positive
from auvguide.core.jit import njit
from auvguide.guidance.base import GuidanceLaw, check_hold_fields, params_to_kernel, register
from auvguide.guidance.los import clamp_pitch
from auvguide.guidance.projection import projection_kernel
from auvguide.paths.segment import track_errors_kernel


@dataclass(frozen=True)
class ALOSParams:
    """Parameters of 3-D ALOS. Defaults: the paper's simulation table (ALOS column), M_theta as MSS."""

    Delta_h: float = 20.0
    """``Delta_h`` (m, > 0): horizontal look-ahead distance in psi_d = pi_h - beta_hat - atan(y_e/Delta_h)."""
    Delta_v: float = 20.0
    """``Delta_v`` (m, > 0): vertical look-ahead distance in theta_d = pi_v + alpha_hat + atan(z_e/Delta_v)."""
    gamma_h: float = 0.002
    """``gamma_h`` (rad/(m s), >= 0): adaptation gain of beta_hat (horizontal crab angle), beta_hat update
    (0 freezes the estimate at its initial value)."""
    gamma_v: float = 0.002
    """``gamma_v`` (rad/(m s), >= 0): adaptation gain of alpha_hat (vertical crab angle), alpha_hat update."""
    M_theta: float = math.radians(20.0)
    """``M_theta`` (rad, > 0): projection bound of both estimates (MSS: 20 deg), eq. (27)."""
    epsilon: float = 1e-3
    """``epsilon`` (rad, > 0): projection margin, M_hat = M_theta + epsilon (MSS's value 0.001). With
    per-step increments larger than epsilon the smooth projection acts like the freeze."""
    mss_projection: bool = False
    """If True, MSS's projection (c = 1: the estimate freezes once |hat| > M_theta); else the paper's."""
    freeze_unreliable: bool = False
    """Fault tolerance (off = the paper): hold the estimates while the position is flagged unreliable
    (``step(..., nav_reliable=False)``; :func:`auvguide.guidance.base.apply_hold`)."""
    freeze_saturated: bool = False
    """Fault tolerance (off = the paper): no adaptation in a plane whose actuator or commanded pitch is
    at its limit (``step(..., saturated=(horizontal, vertical))``)."""
    hold_recover_s: float = 0.0
    """Fault tolerance (0 = off, the paper): after a hold ends in a plane, scale that plane's update by
    ``min(1, t / hold_recover_s)`` (``t``: s since the last held step; the recovery ramp of
    :class:`~auvguide.guidance.runner.GuidanceRunner`, :func:`auvguide.guidance.base.recover_gain`)."""

    def __post_init__(self):
        for name in ("Delta_h", "Delta_v", "M_theta", "epsilon"):
            object.__setattr__(self, name, require_positive(name, getattr(self, name)))
        for name in ("gamma_h", "gamma_v"):
            object.__setattr__(self, name, require_positive(name, getattr(self, name), allow_zero=True))
        if not isinstance(self.mss_projection, (bool, int)) or self.mss_projection not in (0, 1):
            raise ConfigError("mss_projection", f"must be a bool, got {self.mss_projection!r}")
        object.__setattr__(self, "mss_projection", bool(self.mss_projection))
        if self.M_theta >= 0.5 * math.pi:
            raise ConfigError("M_theta", f"must be < pi/2 rad, got {self.M_theta!r}")
        check_hold_fields(self)
        object.__setattr__(self, "_kernel", params_to_kernel(self))

    def to_kernel(self):
        """The kernel params vector (a fresh copy; computed once at construction)."""
        return self._kernel.copy()


@njit
def alos_kernel(p, s, seg, pos, crab, dt, s_next, diag):
    """ALOS3D step (see module docstring); contract in :mod:`auvguide.guidance.base`."""
    Delta_h = p[0]
    Delta_v = p[1]
    gamma_h = p[2]
    gamma_v = p[3]
    M_theta = p[4]
    epsilon = p[5]
    mss_freeze = p[6] != 0.0
    alpha_hat = s[0]
    beta_hat = s[1]
    x_e, y_e, z_e = track_errors_kernel(seg, pos[0], pos[1], pos[2])
    pi_h = seg[6]
    pi_v = seg[7]
    psi_d = wrap_scalar(pi_h - beta_hat - math.atan(y_e / Delta_h))
    theta_d = clamp_pitch(pi_v + alpha_hat + math.atan(z_e / Delta_v))
    proj_a = projection_kernel(alpha_hat, z_e, M_theta, epsilon, mss_freeze)
    proj_b = projection_kernel(beta_hat, y_e, M_theta, epsilon, mss_freeze)
    s_next[0] = alpha_hat + dt * gamma_v * Delta_v / math.sqrt(Delta_v * Delta_v + z_e * z_e) * proj_a
    s_next[1] = beta_hat + dt * gamma_h * Delta_h / math.sqrt(Delta_h * Delta_h + y_e * y_e) * proj_b
    for i in range(2, s_next.shape[0]):
        s_next[i] = s[i]
    aux = 0.0
    if abs(alpha_hat) > M_theta and alpha_hat * z_e > 0.0:
        aux += 1.0
    if abs(beta_hat) > M_theta and beta_hat * y_e > 0.0:
        aux += 2.0
    diag[0] = x_e
    diag[1] = y_e
    diag[2] = z_e
    diag[3] = alpha_hat
    diag[4] = beta_hat
    diag[5] = Delta_h
    diag[6] = Delta_v
    diag[7] = aux
    return psi_d, theta_d


ALOS = register(
    GuidanceLaw(
        name="alos",
        params_type=ALOSParams,
        kernel=alos_kernel,
        description="3-D adaptive LOS of Fossen & Aguiar (2024), MSS ALOS3D (baseline)",
    )
)
