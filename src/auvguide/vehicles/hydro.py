"""Hydrodynamic coefficient tables and small kernels used by the REMUS 100 model.

Cylinder cross-flow drag coefficient (MSS ``HYDRO/cylinderDrag.m``, M. Seidl, 2025-06-09, after
DNV-RP-C205 "Environmental conditions and environmental loads", edition 2025-04). The digitised values
below are copied from the MSS source at commit ``736a3d128ccd5ecb3736eba231bbf046de7bdafa``; they
are identical to ``tests/data/mss/cylinder_drag.csv`` (a test checks this).

How MSS uses the table (and how :func:`cylinder_cd2d` evaluates it):

* cross-flow speed ``U_cf = sqrt(v_r^2 + w_r^2)``; Reynolds number ``Re = U_cf * L / nu_w`` with the
  **hull length** ``L`` (not the diameter) and ``nu_w = 1e-6`` m^2/s (MSS writes ``U_cf * L * 1e6``);
* ``Cd`` = first/last table value outside the tabulated Re range, linear interpolation inside;
* ``kappa``: aspect-ratio (``L/B``) reduction factor, from the sub-critical table when ``Re < 2e5``,
  else from the super-critical table, linear in ``L/B`` and clamped to the table ends;
* ``Cd_2D = Cd * kappa``. The switch of kappa tables at ``Re = 2e5`` makes the force discontinuous
  at a cross-flow speed of 0.125 m/s for the REMUS hull (as in MSS).
"""

from __future__ import annotations

import math

import numpy as np

from auvguide.core.jit import njit

#: Reynolds numbers of the digitised Cd curve (-).
CYL_RE = np.array([
    10211.0405297256, 15543.5423211490, 24434.8681540938, 35719.8807222993, 60880.7508493947,
    86174.7436190610, 118086.431856986, 149262.255516420, 214708.876786124, 230940.445891927,
    271581.385758833, 297098.185911873, 325252.018159382, 361942.848517458, 409798.156149477,
    475302.392082697, 524734.960427919, 578921.928291835, 638292.879987135, 744046.366191920,
    853237.628592033, 1068685.70450627, 1393381.37138896, 1831850.38455424, 2258395.50114555,
    2899011.91287642, 3663279.03082383, 4937305.49552761,
])
#: 2-D drag coefficient of a circular cylinder at ``CYL_RE`` (-).
CYL_CD = np.array([
    1.20769, 1.20369, 1.20823, 1.21060, 1.21093, 1.20901, 1.21134, 1.21148, 1.21171, 1.20109,
    1.16918, 1.11163, 1.00926, 0.89411, 0.70855, 0.53155, 0.40785, 0.32683, 0.28422, 0.29711,
    0.32280, 0.38909, 0.47033, 0.53878, 0.58372, 0.62868, 0.64803, 0.67808,
])
#: Aspect ratios L/B of the kappa tables (-).
KAPPA_AR = np.array([2.0, 5.0, 10.0, 20.0, 40.0, 50.0, 100.0])
#: Aspect-ratio reduction factor, sub-critical regime (Re < 2e5) (-).
KAPPA_SUBCRITICAL = np.array([0.58, 0.62, 0.68, 0.74, 0.82, 0.87, 0.98])
#: Aspect-ratio reduction factor, super-critical regime (Re >= 2e5) (-).
KAPPA_SUPERCRITICAL = np.array([0.80, 0.80, 0.82, 0.90, 0.98, 0.99, 1.00])
#: Reynolds number at which MSS switches from the sub- to the super-critical kappa table.
RE_CRITICAL = 2e5

# Tuples are compile-time constants for numba (and plain tuples in interpreted mode).
_RE_T = tuple(float(v) for v in CYL_RE)
_CD_T = tuple(float(v) for v in CYL_CD)
_N_CD = len(_RE_T)


def _interp1_clamped(x: float, xs: np.ndarray, ys: np.ndarray) -> float:
    """Linear interpolation clamped to the end values (MSS ``interp1`` inside, end values outside)."""
    if x < xs[0]:
        return float(ys[0])
    if x > xs[-1]:
        return float(ys[-1])
    return float(np.interp(x, xs, ys))


def kappa_factor(aspect_ratio: float, Re: float) -> float:
    """Aspect-ratio reduction factor kappa(L/B) for Reynolds number ``Re`` (MSS ``cylinderDrag``)."""
    table = KAPPA_SUBCRITICAL if Re < RE_CRITICAL else KAPPA_SUPERCRITICAL
    return _interp1_clamped(aspect_ratio, KAPPA_AR, table)


@njit
def cylinder_cd_kernel(Re):
    """Cd(Re) of the digitised cylinder curve: clamped outside, linear inside (``Re`` >= 0)."""
    if Re < _RE_T[0]:
        return _CD_T[0]
    if Re > _RE_T[_N_CD - 1]:
        return _CD_T[_N_CD - 1]
    # linear search: 28 entries, the hull mostly sits in the first few
    k = 0
    while k < _N_CD - 2 and Re > _RE_T[k + 1]:
        k += 1
    x0 = _RE_T[k]
    x1 = _RE_T[k + 1]
    y0 = _CD_T[k]
    y1 = _CD_T[k + 1]
    return y0 + (Re - x0) * (y1 - y0) / (x1 - x0)


@njit
def _power_sums(i0, i1, x0, dx):
    """``(m, sum x_i, sum x_i^2, sum x_i^3)`` over ``x_i = x0 + i dx``, ``i = i0 .. i1 - 1``
    (closed forms of the integer power sums)."""
    m = i1 - i0
    if m <= 0:
        return 0.0, 0.0, 0.0, 0.0
    a0 = float(i0)
    a1 = float(i1)
    t1 = 0.5 * (a1 * (a1 - 1.0) - a0 * (a0 - 1.0))
    t2 = ((a1 - 1.0) * a1 * (2.0 * a1 - 1.0) - (a0 - 1.0) * a0 * (2.0 * a0 - 1.0)) / 6.0
    t3 = 0.25 * ((a1 * (a1 - 1.0)) ** 2 - (a0 * (a0 - 1.0)) ** 2)
    fm = float(m)
    s1 = fm * x0 + dx * t1
    s2 = fm * x0 * x0 + 2.0 * x0 * dx * t1 + dx * dx * t2
    s3 = fm * x0 * x0 * x0 + 3.0 * x0 * x0 * dx * t1 + 3.0 * x0 * dx * dx * t2 + dx * dx * dx * t3
    return fm, s1, s2, s3


@njit
def strip_sums_kernel(a, b, x0, dx, n):
    """``(sum_i |f_i| f_i, sum_i x_i |f_i| f_i)`` for ``f_i = a + b x_i`` at the ``n`` strip points
    ``x_i = x0 + i dx`` (the cross-flow integrals of MSS ``crossFlowDrag.m``), in O(1).

    ``f`` is linear in ``x``, so it changes sign at most once along the hull; on each side
    ``|f| f = +-f^2`` and the sums are polynomials in the power sums of ``x_i``. Equal to the strip
    loop to round-off (a strip that round-off puts on the wrong side has ``f`` within round-off of 0)."""
    if b == 0.0:
        fm, s1, _, _ = _power_sums(0, n, x0, dx)
        sa = abs(a) * a
        return fm * sa, s1 * sa
    # strips i < k lie on the side x < -a/b
    c = (-a / b - x0) / dx
    if c <= 0.0:
        k = 0
    elif c >= n:
        k = n
    else:
        k = int(math.ceil(c))
    sign_low = -1.0 if b > 0.0 else 1.0
    q0 = 0.0
    q1 = 0.0
    for part in range(2):
        if part == 0:
            i0 = 0
            i1 = k
            sg = sign_low
        else:
            i0 = k
            i1 = n
            sg = -sign_low
        fm, s1, s2, s3 = _power_sums(i0, i1, x0, dx)
        if fm == 0.0:
            continue
        q0 += sg * (fm * a * a + 2.0 * a * b * s1 + b * b * s2)
        q1 += sg * (a * a * s1 + 2.0 * a * b * s2 + b * b * s3)
    return q0, q1


def cylinder_cd2d(L: float, B: float, v_r: float, w_r: float, nu_w: float = 1e-6) -> float:
    """2-D cross-flow drag coefficient ``Cd(Re) * kappa(L/B)`` of MSS ``cylinderDrag(L, B, nu_r)``.

    ``L`` hull length (m), ``B`` beam (m), ``v_r``/``w_r`` relative sway/heave velocity (m/s),
    ``nu_w`` kinematic viscosity of water (m^2/s).
    """
    Re = math.sqrt(v_r * v_r + w_r * w_r) * L / nu_w
    return float(cylinder_cd_kernel(Re)) * kappa_factor(L / B, Re)
