"""Heading autopilots on the rudder: PID (paper eq. (38), or the MSS 2024 form) and MSS's
integral sliding-mode controller (``GNC/integralSMCheading.m``).

Both share one kernel layout (``HEADING_P_N`` floats, entry 0 = controller type) so the closed loop
takes either through :func:`heading_kernel`. Both keep one integral state,
``psi_int_{k+1} = psi_int_k + dt wrap(psi_k - psi_d)``, updated *after* the command (as MSS).

**PID** (``HeadingPIDParams``)::

    delta_r = sat(-K_p wrap(psi - psi_d) - K_d D - K_i psi_int, delta_max)

``derivative="paper"``: ``D = psi_dot - psi_d_dot`` (Euler-angle rate
``psi_dot = (q sin(phi) + r cos(phi)) / cos(theta)`` and the desired rate from the caller);
``derivative="mss"``: ``D = r`` (MSS v2024-04 ``SimRemus100ALOS``). Presets: :meth:`HeadingPIDParams.mss_2024`
(K_p = m66 w_b^2 = 1.875, K_d = 2 m66 w_b = 7.5, K_i = K_p w_b / 10 = 0.09375; m66 = 7.5, w_b = 0.5) and
:meth:`HeadingPIDParams.reproduction` (K_p = 5, K_d = 2, K_i = 0.3; docs/reproduction.md says why).
A positive ``delta_r`` gives a positive yaw acceleration on the MSS REMUS model.

**Integral SMC** (``IntegralSMCParams``; Fossen 2021 eq. 16.479, MSS ``integralSMCheading``)::

    e_psi = wrap(psi - psi_d),  e_r = r - r_d
    r_r     = r_d - 2 lambda e_psi - lambda^2 psi_int
    r_r_dot = a_d - 2 lambda e_r   - lambda^2 e_psi
    sigma   = r - r_r
    delta_r = (T r_r_dot + r_r - K_d sigma - K_sigma sat(sigma / phi_b)) / K

with the Nomoto gain ``K`` (1/s) and time constant ``T`` (s); ``sat`` clips to [-1, 1]. MSS returns the
command unsaturated; the demo then saturates it at ``delta_max``. Preset
:meth:`IntegralSMCParams.mss_method4` = the HEAD 3-D ALOS demo (K_d = 0, K_sigma = 0.05, lambda = 1,
phi_b = 0.1, K = 5/20, T = 1, 20 deg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from auvguide.control._validate import choice, finite, fix, nonneg, positive
from auvguide.core.angles import sat_scalar, wrap_scalar
from auvguide.core.jit import njit

HEADING_P_N = 8
HEADING_PID = 0.0
HEADING_SMC = 1.0
DERIV_MSS = 0.0
DERIV_PAPER = 1.0
#: PID layout: ``[0, Kp, Kd, Ki, delta_max, deriv_mode, 0, 0]``
#: SMC layout: ``[1, K_d, K_sigma, lambda, phi_b, K_nomoto, T_nomoto, delta_max]``


@njit
def integral_smc_kernel(K_d, K_sigma, lam, phi_b, K_nomoto, T_nomoto, psi, r, psi_d, r_d, a_d, psi_int):
    """Unsaturated rudder command of MSS ``integralSMCheading`` (rad)."""
    e_psi = wrap_scalar(psi - psi_d)
    e_r = r - r_d
    r_r = r_d - 2.0 * lam * e_psi - lam * lam * psi_int
    r_r_dot = a_d - 2.0 * lam * e_r - lam * lam * e_psi
    sigma = r - r_r
    s = sigma / phi_b
    if s > 1.0:
        s = 1.0
    elif s < -1.0:
        s = -1.0
    return (T_nomoto * r_r_dot + r_r - K_d * sigma - K_sigma * s) / K_nomoto


@njit
def heading_kernel(hp, psi, psi_d, r, psi_dot, psi_d_dot, a_d, psi_int):
    """Saturated rudder command ``delta_r`` (rad) of the controller described by ``hp``.

    PID: uses ``r`` (MSS form) or ``psi_dot - psi_d_dot`` (paper form). SMC: ``psi_d_dot`` is r_d and
    ``a_d`` the desired yaw acceleration.
    """
    if hp[0] == HEADING_SMC:
        d = integral_smc_kernel(hp[1], hp[2], hp[3], hp[4], hp[5], hp[6], psi, r, psi_d, psi_d_dot, a_d, psi_int)
        return sat_scalar(d, hp[7])
    if hp[5] == DERIV_PAPER:
        dd = psi_dot - psi_d_dot
    else:
        dd = r
    d = -hp[1] * wrap_scalar(psi - psi_d) - hp[2] * dd - hp[3] * psi_int
    return sat_scalar(d, hp[4])


@dataclass(frozen=True)
class HeadingPIDParams:
    """Heading PID gains: ``Kp`` (k_{p_h}, 1), ``Kd`` (k_{d_h}, s), ``Ki`` (k_{i_h}, 1/s), eq. (38); ``delta_max`` (rad) rudder limit; ``derivative`` ``"paper"`` or ``"mss"``."""

    Kp: float = 5.0
    Kd: float = 2.0
    Ki: float = 0.3
    delta_max: float = math.radians(20.0)
    derivative: str = "paper"

    def __post_init__(self):
        for name in ("Kp", "Kd", "Ki"):
            fix(self, name, nonneg(name, getattr(self, name)))
        fix(self, "delta_max", positive("delta_max", self.delta_max))
        choice("derivative", self.derivative, ("mss", "paper"))

    @classmethod
    def mss_2024(cls, **kw) -> "HeadingPIDParams":
        """MSS v2024-04 demo: m66 = 7.5, w_b = 0.5: K_p = 1.875, K_d = 7.5, K_i = 0.09375; -K_d r; 15 deg."""
        m66, wb = 7.5, 0.5
        Kp = m66 * wb * wb
        base = dict(Kp=Kp, Kd=2 * m66 * wb, Ki=Kp * wb / 10, delta_max=math.radians(15.0), derivative="mss")
        base.update(kw)
        return cls(**base)

    @classmethod
    def reproduction(cls, **kw) -> "HeadingPIDParams":
        """K_p = 5, K_d = 2, K_i = 0.3 (omega_n ~ 2.6 rad/s, zeta ~ 0.7 on the HEAD model; docs/reproduction.md), 20 deg."""
        base = dict(Kp=5.0, Kd=2.0, Ki=0.3, delta_max=math.radians(20.0), derivative="paper")
        base.update(kw)
        return cls(**base)

    def to_kernel(self) -> np.ndarray:
        mode = DERIV_PAPER if self.derivative == "paper" else DERIV_MSS
        return np.array([HEADING_PID, self.Kp, self.Kd, self.Ki, self.delta_max, mode, 0.0, 0.0])


@dataclass(frozen=True)
class IntegralSMCParams:
    """Integral SMC (MSS ``integralSMCheading``): ``K_d`` (1), ``K_sigma`` (rad/s), ``lam`` (lambda,
    rad/s), ``phi_b`` (boundary layer, rad/s), ``K_nomoto`` (1/s), ``T_nomoto`` (s), ``delta_max`` (rad)."""

    K_d: float = 0.0
    K_sigma: float = 0.05
    lam: float = 1.0
    phi_b: float = 0.1
    K_nomoto: float = 0.25
    T_nomoto: float = 1.0
    delta_max: float = math.radians(20.0)

    def __post_init__(self):
        for name in ("K_d", "K_sigma", "lam", "T_nomoto"):
            fix(self, name, nonneg(name, getattr(self, name)))
        for name in ("phi_b", "K_nomoto", "delta_max"):
            fix(self, name, positive(name, getattr(self, name)))

    @classmethod
    def mss_method4(cls, **kw) -> "IntegralSMCParams":
        """HEAD ``SIMremus100`` control method 4 (the literal lambda = 1 of that branch)."""
        return cls(**kw)

    def to_kernel(self) -> np.ndarray:
        return np.array([HEADING_SMC, self.K_d, self.K_sigma, self.lam, self.phi_b, self.K_nomoto,
                         self.T_nomoto, self.delta_max])


class HeadingState(NamedTuple):
    """Integral ``psi_int`` (rad s) of ``wrap(psi - psi_d)`` (PID and SMC alike)."""

    psi_int: float = 0.0


def integral_smc_step(
    params: IntegralSMCParams,
    state: HeadingState,
    psi: float,
    r: float,
    psi_d: float,
    r_d: float,
    a_d: float,
    h: float,
    *,
    saturate: bool = False,
) -> tuple[float, HeadingState]:
    """One call of MSS ``integralSMCheading``: ``(delta_r, next_state)``; unsaturated unless asked."""
    h = positive("h", h)
    v = [finite(n, x) for n, x in (("psi", psi), ("r", r), ("psi_d", psi_d), ("r_d", r_d), ("a_d", a_d))]
    p = params
    d = float(integral_smc_kernel(p.K_d, p.K_sigma, p.lam, p.phi_b, p.K_nomoto, p.T_nomoto, *v, float(state.psi_int)))
    if saturate:
        d = sat_scalar(d, p.delta_max)
    return d, HeadingState(state.psi_int + h * wrap_scalar(v[0] - v[2]))


def heading_pid_step(
    params: HeadingPIDParams,
    state: HeadingState,
    psi: float,
    psi_d: float,
    r: float,
    dt: float,
    *,
    psi_dot: float | None = None,
    psi_d_dot: float = 0.0,
) -> tuple[float, HeadingState]:
    """Pure PID step: ``(delta_r, next_state)``. ``psi_dot`` defaults to ``r`` (level attitude)."""
    dt = positive("dt", dt)
    pd = r if psi_dot is None else psi_dot
    v = [finite(n, x) for n, x in (("psi", psi), ("psi_d", psi_d), ("r", r), ("psi_dot", pd), ("psi_d_dot", psi_d_dot))]
    d = float(heading_kernel(params.to_kernel(), v[0], v[1], v[2], v[3], v[4], 0.0, float(state.psi_int)))
    return d, HeadingState(state.psi_int + dt * wrap_scalar(v[0] - v[1]))
