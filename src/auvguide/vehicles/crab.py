"""Crab angles and amplitude speeds of the amplitude-phase kinematic form (paper, Section II-C).

With body velocities (u, v, w) and roll/pitch (phi, theta):

    alpha = atan((v sin(phi) + w cos(phi)) / u)                 vertical crab angle
    U_v   = u sqrt(1 + tan^2(alpha))
    beta  = atan((v cos(phi) - w sin(phi)) / (U_v cos(theta - alpha)))   horizontal crab angle
    U_h   = U_v cos(theta - alpha) sqrt(1 + tan^2(beta))

so that  x_dot = U_h cos(psi + beta),  y_dot = U_h sin(psi + beta),  z_dot = -U_v sin(theta - alpha).

The ratios are evaluated with ``atan2`` so the functions stay finite at u <= 0 (they equal the
paper's ``atan`` whenever u > 0 and |theta - alpha| < pi/2). These are also the 2024 MSS
(Fossen & Aguiar) definitions. :func:`crab_angles_mss_head` gives the HEAD MSS plot formulas
(Coates & Fossen 2026) that fill the ``alpha_c``/``beta_c`` columns of the MSS reference trajectory.
"""

from __future__ import annotations

import math

from auvguide.core.jit import njit


@njit
def crab_angles_kernel(u, v, w, phi, theta):
    """``(alpha, beta, U_v, U_h)``: crab angles (rad) and amplitude speeds (m/s), paper definitions."""
    return crab_angles_trig_kernel(u, v, w, math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta))


@njit
def crab_angles_trig_kernel(u, v, w, sph, cph, sth, cth):
    """:func:`crab_angles_kernel` from the sines and cosines of roll and pitch (a loop that has them
    already). ``U_v cos(theta - alpha)`` is evaluated as ``cos(theta) u + sin(theta) (v sin(phi) +
    w cos(phi))``, the same quantity (``U_v cos(alpha) = u``, ``U_v sin(alpha) = v sin(phi) + w cos(phi)``)."""
    num_a = v * sph + w * cph
    alpha = math.atan2(num_a, u)
    U_v = math.sqrt(u * u + num_a * num_a)
    den_b = cth * u + sth * num_a
    num_b = v * cph - w * sph
    beta = math.atan2(num_b, den_b)
    U_h = math.sqrt(den_b * den_b + num_b * num_b)
    return alpha, beta, U_v, U_h


def crab_angles(u: float, v: float, w: float, phi: float, theta: float) -> tuple[float, float]:
    """Vertical and horizontal crab angles ``(alpha, beta)`` (rad), paper definitions."""
    a, b, _, _ = crab_angles_kernel(float(u), float(v), float(w), float(phi), float(theta))
    return a, b


@njit
def crab_angles_mss_head_kernel(u, v, w, phi, theta):
    """HEAD MSS (SIMremus100 plot section): ``(alpha_c, beta_c)`` with alpha_c = theta - gamma."""
    sph = math.sin(phi)
    cph = math.cos(phi)
    U = math.sqrt(u * u + v * v + w * w)
    s = v * sph + w * cph
    if U > 0.0:
        arg = (u * math.sin(theta) - s * math.cos(theta)) / U
        arg = min(1.0, max(-1.0, arg))
        gamma = math.asin(arg)
    else:
        gamma = 0.0
    alpha_c = theta - gamma
    beta_c = math.atan2(v * cph - w * sph, u * math.cos(theta) + s * math.sin(theta))
    return alpha_c, beta_c


def crab_angles_mss_head(u: float, v: float, w: float, phi: float, theta: float) -> tuple[float, float]:
    """HEAD MSS crab-angle formulas (as in the reference trajectory CSV columns)."""
    return crab_angles_mss_head_kernel(float(u), float(v), float(w), float(phi), float(theta))
