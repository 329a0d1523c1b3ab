"""Readable 6x6-matrix implementation of the REMUS 100 model, written like MSS ``remus100.m``.

This is the cross-check of the scalar kernel :func:`auvguide.vehicles.remus100.remus100_xdot_kernel`
(slow: it builds every matrix on each call). Same conventions, same flags (it reads
:class:`~auvguide.vehicles.remus100.Remus100Params`)::

    nu_dot = Dnu_c + M^-1 (tau + tau_liftdrag + tau_crossflow - C(nu_r) nu_r - D(nu) nu_r - g(eta))
    eta_dot = J(eta) nu

with ``M = M_RB + M_A``, ``C = C_RB(omega) + C_A(nu_r)`` (8 entries of ``C_A`` zeroed), ``D``
diagonal with the surge fade, ``g`` from the third row of the rotation matrix.
"""

from __future__ import annotations

import math

import numpy as np

from auvguide.vehicles.hydro import cylinder_cd_kernel
from auvguide.vehicles.remus100 import Remus100Params, hmtrx


def smtrx(a) -> np.ndarray:
    """Skew matrix S(a), a x b = S(a) b (MSS ``Smtrx``)."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def m2c(M: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """Coriolis-centripetal matrix from a 6x6 inertia matrix (MSS ``m2c``)."""
    M = 0.5 * (M + M.T)
    M11, M12 = M[0:3, 0:3], M[0:3, 3:6]
    M21, M22 = M12.T, M[3:6, 3:6]
    nu1, nu2 = nu[0:3], nu[3:6]
    d1 = M11 @ nu1 + M12 @ nu2
    d2 = M21 @ nu1 + M22 @ nu2
    C = np.zeros((6, 6))
    C[0:3, 3:6] = -smtrx(d1)
    C[3:6, 0:3] = -smtrx(d1)
    C[3:6, 3:6] = -smtrx(d2)
    return C


def crb_spheroid(P: Remus100Params, nu2: np.ndarray) -> np.ndarray:
    """C_RB(omega) of the spheroid, linear-velocity-independent form, at the CO (MSS ``spheroid``)."""
    m = P.m
    b, a = P.b, P.a
    Ig = np.diag([(2 / 5) * m * b**2, (1 / 5) * m * (a**2 + b**2), (1 / 5) * m * (a**2 + b**2)])
    C_CG = np.zeros((6, 6))
    C_CG[0:3, 0:3] = m * smtrx(nu2)
    C_CG[3:6, 3:6] = -smtrx(Ig @ nu2)
    H = hmtrx(P.r_bG)
    return H.T @ C_CG @ H


def rzyx(phi, theta, psi) -> np.ndarray:
    cph, sph = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cps, sps = math.cos(psi), math.sin(psi)
    return np.array([
        [cps * cth, -sps * cph + cps * sth * sph, sps * sph + cps * cph * sth],
        [sps * cth, cps * cph + sph * sth * sps, -cps * sph + sth * sps * cph],
        [-sth, cth * sph, cth * cph],
    ])


def tzyx(phi, theta) -> np.ndarray:
    cph, sph = math.cos(phi), math.sin(phi)
    cth, tth = math.cos(theta), math.tan(theta)
    return np.array([[1.0, sph * tth, cph * tth], [0.0, cph, -sph], [0.0, sph / cth, cph / cth]])


def rquat(q) -> np.ndarray:
    eta, eps = q[0], np.asarray(q[1:4])
    S = smtrx(eps)
    return np.eye(3) + 2 * eta * S + 2 * S @ S


def tquat(q) -> np.ndarray:
    eta, e1, e2, e3 = q
    return 0.5 * np.array([[-e1, -e2, -e3], [eta, -e3, e2], [e3, eta, -e1], [-e2, e1, eta]])


def g_rvect(W, B, R, r_bg, r_bb) -> np.ndarray:
    """Restoring forces from the third row of R (MSS ``gRvect``)."""
    xg, yg, zg = r_bg
    xb, yb, zb = r_bb
    return np.array([
        -(W - B) * R[2, 0],
        -(W - B) * R[2, 1],
        -(W - B) * R[2, 2],
        -(yg * W - yb * B) * R[2, 2] + (zg * W - zb * B) * R[2, 1],
        -(zg * W - zb * B) * R[2, 0] + (xg * W - xb * B) * R[2, 2],
        -(xg * W - xb * B) * R[2, 1] + (yg * W - yb * B) * R[2, 0],
    ])


def force_lift_drag(P: Remus100Params, alpha: float, U_r: float) -> np.ndarray:
    CL = P.CL_alpha * alpha
    AR = P.D_hull**2 / P.S
    CD = P.CD_0 + CL**2 / (math.pi * P.oswald_e * AR)
    F_drag = 0.5 * P.rho * U_r**2 * P.S * CD
    F_lift = 0.5 * P.rho * U_r**2 * P.S * CL
    return np.array([
        math.cos(alpha) * (-F_drag) - math.sin(alpha) * (-F_lift), 0.0,
        math.sin(alpha) * (-F_drag) + math.cos(alpha) * (-F_lift), 0.0, 0.0, 0.0,
    ])


def cross_flow_drag(P: Remus100Params, nu_r: np.ndarray) -> np.ndarray:
    L, T = P.L, P.D_hull
    Re = math.hypot(nu_r[1], nu_r[2]) * L * (1.0 / P.nu_water)
    kappa_sub, kappa_sup = P.kappa
    Cd_2D = float(cylinder_cd_kernel(Re)) * (kappa_sub if Re < 2e5 else kappa_sup)
    n = P.crossflow_strips
    dx = L / n
    if P.crossflow_midpoints:
        xs = -L / 2 + (np.arange(n) + 0.5) * dx
    else:
        xs = -L / 2 + np.arange(n + 1) * dx  # 21 points, -L/2 .. L/2, each weighted by dx
    vh = nu_r[1] + xs * nu_r[5]
    vv = nu_r[2] + xs * nu_r[4]
    k = 0.5 * P.rho_cf * T * Cd_2D * dx
    Uh = np.abs(vh) * vh
    Uv = np.abs(vv) * vv
    return np.array([0.0, -k * Uh.sum(), -k * Uv.sum(), 0.0, -k * (xs * Uv).sum(), -k * (xs * Uh).sum()])


def remus100_matrix(x, ui, Vc=0.0, betaVc=0.0, w_c=0.0, params: Remus100Params | None = None):
    """``(xdot, U)`` computed with explicit 6x6 matrices (the cross-check implementation)."""
    P = params if params is not None else Remus100Params()
    x = np.asarray(x, dtype=float)
    ui = np.asarray(ui, dtype=float)
    nu = x[0:6]
    quat = x.size == 13
    if quat:
        q4 = x[9:13]
        psi = math.atan2(2 * (q4[0] * q4[3] + q4[1] * q4[2]), 1 - 2 * (q4[2] ** 2 + q4[3] ** 2))
    else:
        psi = x[11]
    dmax = P.delta_max
    delta_r = min(max(ui[0], -dmax), dmax)
    delta_s = min(max(ui[1], -dmax), dmax) * (-1.0 if P.stern_plane_nose_up_positive else 1.0)
    n_p = min(max(ui[2], -P.n_max_rpm), P.n_max_rpm) / 60

    u_c = Vc * math.cos(betaVc - psi)
    v_c = Vc * math.sin(betaVc - psi)
    nu_c = np.array([u_c, v_c, w_c, 0, 0, 0])
    Dnu_c = np.array([nu[5] * v_c, -nu[5] * u_c, 0, 0, 0, 0])
    nu_r = nu - nu_c
    alpha = math.atan2(nu_r[2], nu_r[0])
    U_r = float(np.linalg.norm(nu_r[0:3]))
    U = float(np.linalg.norm(nu[0:3]))

    rho = P.rho
    Va = P.wake_factor * (U_r if P.propeller_relative_speed else U)
    Dp = P.D_prop
    if n_p > 0:
        X_prop = rho * Dp**4 * (P.KT_0 * abs(n_p) * n_p + (P.KT_max - P.KT_0) / P.Ja_max * (Va / Dp) * abs(n_p))
        K_prop = rho * Dp**5 * (P.KQ_0 * abs(n_p) * n_p + (P.KQ_max - P.KQ_0) / P.Ja_max * (Va / Dp) * abs(n_p))
    else:
        X_prop = rho * Dp**4 * P.KT_0 * abs(n_p) * n_p
        K_prop = rho * Dp**5 * P.KQ_0 * abs(n_p) * n_p

    MA = P.M_A
    CA = m2c(MA, nu_r)
    if not P.munk_moments:
        for i, j in ((4, 2), (2, 4), (4, 0), (0, 4), (5, 0), (0, 5), (5, 1), (1, 5)):
            CA[i, j] = 0.0
    C = crb_spheroid(P, nu[3:6]) + CA
    M = P.M
    D = np.array(P.D)
    if P.fix_surge_damping_speed:
        U_g = math.sqrt(nu[0] ** 2 + nu[1] ** 2)
    else:
        U_g = math.sqrt(max(nu[0] ** 1 + nu[1] ** 2, 0.0))  # MSS typo u^1; clamp instead of complex
    D[0, 0] = D[0, 0] * math.exp(-P.surge_fade_rate * U_g)

    tau_liftdrag = force_lift_drag(P, alpha, U_r)
    tau_crossflow = cross_flow_drag(P, nu_r)

    if quat:
        R = rquat(x[9:13])
        J = np.zeros((7, 6))
        J[0:3, 0:3] = R
        J[3:7, 3:6] = tquat(x[9:13])
    else:
        R = rzyx(x[9], x[10], x[11])
        J = np.zeros((6, 6))
        J[0:3, 0:3] = R
        J[3:6, 3:6] = tzyx(x[9], x[10])
    g = g_rvect(P.W, P.W, R, P.r_bG, P.r_bB)

    U_rh = math.hypot(nu_r[0], nu_r[1])
    U_rv = math.hypot(nu_r[0], nu_r[2])
    A_r = A_s = 2 * P.S_fin
    x_r = x_s = -P.a
    X_r = -0.5 * rho * U_rh**2 * A_r * P.CL_delta_r * delta_r**2
    X_s = -0.5 * rho * U_rv**2 * A_s * P.CL_delta_s * delta_s**2
    Y_r = -0.5 * rho * U_rh**2 * A_r * P.CL_delta_r * delta_r
    Z_s = -0.5 * rho * U_rv**2 * A_s * P.CL_delta_s * delta_s
    tau = np.array([
        (1 - P.t_prop) * X_prop + X_r + X_s,
        Y_r,
        Z_s,
        K_prop / P.K_prop_divisor,
        (x_s * Z_s) if P.stern_plane_moment_pre2024 else (-x_s * Z_s),
        x_r * Y_r,
    ])
    nu_dot = Dnu_c + np.linalg.solve(M, tau + tau_liftdrag + tau_crossflow - C @ nu_r - D @ nu_r - g)
    return np.concatenate([nu_dot, J @ nu]), U
