"""3-D integral LOS (``ilos``): Borhaug, Pavlov & Pettersen (2008), as MSS ``GNC/ILOSpsi.m``,
extended to the vertical plane with a second integrator.

Horizontal (MSS ILOSpsi, ``K_p = 1/Delta_h``):

    psi_d    = wrap(pi_h - atan(K_p (y_e + kappa_h y_int)))
    y_int+   = y_int + dt Delta_h y_e / (Delta_h^2 + (y_e + kappa_h y_int)^2)

Vertical (same structure, ``K_v = 1/Delta_v``; ``z_e > 0`` below the path asks for nose up):

    theta_d  = pi_v + atan(K_v (z_e + kappa_v z_int))
    z_int+   = z_int + dt Delta_v z_e / (Delta_v^2 + (z_e + kappa_v z_int)^2)

Units: ``y_int``/``z_int`` integrate a dimensionless rate, so they are in s, and ``kappa`` is in
m/s. Linearised about the path at speed U with a constant crab angle the cross-track loop is
``s^2 + (U/Delta) s + U kappa / Delta^2 = 0``, i.e. damping ``zeta = sqrt(U/kappa) / 2``; the
default ``kappa = 0.5 m/s`` is critically damped at U = 2 m/s (MSS's Otter demo uses 0.001, which
makes the integral action very slow).

Diagnostics: ``alpha_hat``/``beta_hat`` report the *equivalent* crab compensation that entered the
command, written in the ALOS form ``psi_d = pi_h - beta_hat - atan(y_e/Delta_h)``:
``beta_hat = atan(K_p (y_e + kappa_h y_int)) - atan(K_p y_e)`` and
``alpha_hat = atan(K_v (z_e + kappa_v z_int)) - atan(K_v z_e)``; ``aux = y_int`` (s) before the
update (``z_int`` is in the state).

Kernel params layout: ``[Delta_h, Delta_v, kappa_h, kappa_v]``; state uses ``y_int``, ``z_int``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from auvguide.core.angles import wrap_scalar
from auvguide.core.errors import require_positive
from auvguide.core.jit import njit
from auvguide.guidance.base import GuidanceLaw, check_hold_fields, params_to_kernel, register
from auvguide.guidance.los import clamp_pitch
from auvguide.paths.segment import track_errors_kernel


@dataclass(frozen=True)
class ILOSParams:
    """Parameters of 3-D ILOS. Kernel layout: ``[Delta_h, Delta_v, kappa_h, kappa_v]``."""

    Delta_h: float = 20.0
    """``Delta_h`` (m, > 0): horizontal look-ahead distance, K_p = 1/Delta_h (ILOSpsi)."""
    Delta_v: float = 20.0
    """``Delta_v`` (m, > 0): vertical look-ahead distance, K_v = 1/Delta_v."""
    kappa_h: float = 0.5
    """``kappa_h`` (m/s, > 0): horizontal integral gain, psi_d = pi_h - atan(K_p (y_e + kappa_h y_int))."""
    kappa_v: float = 0.5
    """``kappa_v`` (m/s, > 0): vertical integral gain, theta_d = pi_v + atan(K_v (z_e + kappa_v z_int))."""
    freeze_unreliable: bool = False
    """Fault tolerance (off = the paper): hold the integrators while the position is flagged unreliable
    (``step(..., nav_reliable=False)``; :func:`auvguide.guidance.base.apply_hold`)."""
    freeze_saturated: bool = False
    """Fault tolerance (off = the paper): no integration in a plane whose actuator or commanded pitch is
    at its limit (``step(..., saturated=(horizontal, vertical))``)."""
    hold_recover_s: float = 0.0
    """Fault tolerance (0 = off, the paper): after a hold ends in a plane, scale that plane's update by
    ``min(1, t / hold_recover_s)`` (``t``: s since the last held step; the recovery ramp of
    :class:`~auvguide.guidance.runner.GuidanceRunner`, :func:`auvguide.guidance.base.recover_gain`)."""

    def __post_init__(self):
        for name in ("Delta_h", "Delta_v", "kappa_h", "kappa_v"):
            object.__setattr__(self, name, require_positive(name, getattr(self, name)))
        check_hold_fields(self)
        object.__setattr__(self, "_kernel", params_to_kernel(self))

    def to_kernel(self):
        """The kernel params vector (a fresh copy; computed once at construction)."""
        return self._kernel.copy()


@njit
def ilos_kernel(p, s, seg, pos, crab, dt, s_next, diag):
    """ILOS step (see module docstring); contract in :mod:`auvguide.guidance.base`."""
    Delta_h = p[0]
    Delta_v = p[1]
    kappa_h = p[2]
    kappa_v = p[3]
    y_int = s[2]
    z_int = s[3]
    x_e, y_e, z_e = track_errors_kernel(seg, pos[0], pos[1], pos[2])
    K_p = 1.0 / Delta_h
    K_v = 1.0 / Delta_v
    ey = y_e + kappa_h * y_int
    ez = z_e + kappa_v * z_int
    chi_h = math.atan(K_p * ey)
    chi_v = math.atan(K_v * ez)
    psi_d = wrap_scalar(seg[6] - chi_h)
    theta_d = clamp_pitch(seg[7] + chi_v)
    s_next[0] = s[0]
    s_next[1] = s[1]
    s_next[2] = y_int + dt * Delta_h * y_e / (Delta_h * Delta_h + ey * ey)
    s_next[3] = z_int + dt * Delta_v * z_e / (Delta_v * Delta_v + ez * ez)
    for i in range(4, s_next.shape[0]):
        s_next[i] = s[i]
    diag[0] = x_e
    diag[1] = y_e
    diag[2] = z_e
    diag[3] = chi_v - math.atan(K_v * z_e)
    diag[4] = chi_h - math.atan(K_p * y_e)
    diag[5] = Delta_h
    diag[6] = Delta_v
    diag[7] = y_int
    return psi_d, theta_d


ILOS = register(
    GuidanceLaw(
        name="ilos",
        params_type=ILOSParams,
        kernel=ilos_kernel,
        description="3-D integral LOS (Borhaug, Pavlov & Pettersen 2008; MSS ILOSpsi + vertical)",
    )
)
