"""Plant integrators for the REMUS 100 model (compiled kernels; no allocation inside).

All step kernels share one signature and hold the inputs ``ui`` and the current
``(Vc, betaVc, w_c)`` constant over the step (zero-order hold, as MSS ``rk4.m``)::

    step(x, ui, Vc, betaVc, w_c, P, h, x_next, work) -> U

* ``x``: state at t_k (12 Euler or 13 quaternion entries, MSS order), not modified;
* ``P``: ``Remus100Params().to_kernel()``; ``h``: step (s);
* ``x_next``: output, same length as ``x`` (must not alias ``x``);
* ``work``: preallocated float64 scratch of at least ``WORK_N`` entries (contents are overwritten);
* returns ``U``, the speed over ground at ``x`` (t_k), from the first derivative evaluation.

Kernels:

* :func:`euler_step_kernel` -- forward Euler, ``x + h f(x)`` (any length).
* :func:`rk4_step_kernel` -- classic RK4 (MSS ``LIBRARY/numericalMethods/rk4.m``); MSS uses it for
  the 12-state Euler-angle form. It also runs on 13 states, but does not renormalise q.
* :func:`quat_step_kernel` -- the MSS ``SIMremus100.m`` unit-quaternion step (13 states only):
  ``nu_{k+1} = nu_k + h nu_dot_k`` (forward Euler); ``p_{k+1} = p_k + h R(q_k) v_{k+1}`` (old
  attitude, new linear velocity); ``q_{k+1} = expm(h T(omega_{k+1})) q_k`` with
  ``T(omega) = 1/2 [[0, -omega^T], [omega, -S(omega)]]`` evaluated in closed form, then normalised.
* :func:`step_kernel` -- dispatch on an integer ``method`` (``METHOD_EULER``, ``METHOD_RK4``,
  ``METHOD_QUAT``) for closed-loop kernels that take the method as data.
"""

from __future__ import annotations

import math

import numpy as np

from auvguide.core.errors import ConfigError
from auvguide.core.jit import njit
from auvguide.vehicles.remus100 import NX_EULER, NX_QUAT, remus100_xdot_kernel, remus100_xdot_ned_kernel, validate_input, validate_state

#: Largest state length the kernels handle.
NX_MAX = 13
#: Required length of the ``work`` scratch array (RK4: k1..k4 and a stage state, 5 x 13).
WORK_N = 5 * NX_MAX

METHOD_EULER = 0
METHOD_RK4 = 1
METHOD_QUAT = 2
METHODS = {"euler": METHOD_EULER, "rk4": METHOD_RK4, "quat": METHOD_QUAT}


@njit
def euler_step_kernel(x, ui, Vc, betaVc, w_c, P, h, x_next, work):
    """Forward Euler: ``x_next = x + h f(x)``. Uses ``work[0:n]``. Returns U at ``x``."""
    n = x.shape[0]
    k1 = work[0:n]
    U = remus100_xdot_kernel(x, ui, Vc, betaVc, w_c, P, k1)
    for i in range(n):
        x_next[i] = x[i] + h * k1[i]
    return U


@njit
def rk4_step_kernel(x, ui, Vc, betaVc, w_c, P, h, x_next, work):
    """Classic RK4 (MSS ``rk4.m``), inputs and current held over the step. Returns U at ``x``."""
    # the current is held over the step: its NED components once, not per stage
    return rk4_step_ned_kernel(x, ui, Vc * math.cos(betaVc), Vc * math.sin(betaVc), w_c, P, h, x_next, work)


@njit
def rk4_step_ned_kernel(x, ui, V_n, V_e, w_c, P, h, x_next, work):
    """:func:`rk4_step_kernel` with the horizontal current as its NED components
    ``V_n = Vc cos(betaVc)``, ``V_e = Vc sin(betaVc)`` (m/s), for a loop that keeps them while
    the current's samples are held over several steps."""
    n = x.shape[0]
    k1 = work[0:n]
    k2 = work[n:2 * n]
    k3 = work[2 * n:3 * n]
    k4 = work[3 * n:4 * n]
    xs = work[4 * n:5 * n]
    U = remus100_xdot_ned_kernel(x, ui, V_n, V_e, w_c, P, k1)
    for i in range(n):
        xs[i] = x[i] + h / 2 * k1[i]
    remus100_xdot_ned_kernel(xs, ui, V_n, V_e, w_c, P, k2)
    for i in range(n):
        xs[i] = x[i] + h / 2 * k2[i]
    remus100_xdot_ned_kernel(xs, ui, V_n, V_e, w_c, P, k3)
    for i in range(n):
        xs[i] = x[i] + h * k3[i]
    remus100_xdot_ned_kernel(xs, ui, V_n, V_e, w_c, P, k4)
    for i in range(n):
        x_next[i] = x[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i])
    return U


@njit
def quat_step_kernel(x, ui, Vc, betaVc, w_c, P, h, x_next, work):
    """MSS unit-quaternion step (13 states). Uses ``work[0:13]``. Returns U at ``x``.

    Forward Euler for nu, position with ``R(q_k)`` and the new velocity, exact exponential for q
    (closed form of ``expm(h T(omega_{k+1}))``), then ``q / |q|``.
    """
    k1 = work[0:13]
    U = remus100_xdot_kernel(x, ui, Vc, betaVc, w_c, P, k1)
    for i in range(6):
        x_next[i] = x[i] + h * k1[i]
    u = x_next[0]
    v = x_next[1]
    w = x_next[2]
    p = x_next[3]
    q = x_next[4]
    r = x_next[5]
    eta = x[9]
    e1 = x[10]
    e2 = x[11]
    e3 = x[12]
    # R(q_k) = I + 2 eta S(eps) + 2 S(eps)^2  (MSS Rquat)
    R11 = 1.0 - 2.0 * (e2 * e2 + e3 * e3)
    R12 = 2.0 * (e1 * e2 - eta * e3)
    R13 = 2.0 * (e1 * e3 + eta * e2)
    R21 = 2.0 * (e1 * e2 + eta * e3)
    R22 = 1.0 - 2.0 * (e1 * e1 + e3 * e3)
    R23 = 2.0 * (e2 * e3 - eta * e1)
    R31 = 2.0 * (e1 * e3 - eta * e2)
    R32 = 2.0 * (e2 * e3 + eta * e1)
    R33 = 1.0 - 2.0 * (e1 * e1 + e2 * e2)
    x_next[6] = x[6] + h * (R11 * u + R12 * v + R13 * w)
    x_next[7] = x[7] + h * (R21 * u + R22 * v + R23 * w)
    x_next[8] = x[8] + h * (R31 * u + R32 * v + R33 * w)
    # expm(h A), A = 1/2 [[0, -w^T], [w, -S(w)]]; A^2 = -(|w|/2)^2 I, so
    # expm(h A) = cos(phi) I + (sin(phi) / phi) h A with phi = h |w| / 2.
    wn = math.sqrt(p * p + q * q + r * r)
    phi = 0.5 * h * wn
    c = math.cos(phi)
    if phi > 1e-8:
        s = math.sin(phi) / wn  # = (sin(phi)/phi) * h/2
    else:
        s = 0.5 * h * (1.0 - phi * phi / 6.0)
    # (h A) q / (h/2): [-w.eps, eta w - w x eps]
    n0 = c * eta + s * (-p * e1 - q * e2 - r * e3)
    n1 = c * e1 + s * (p * eta + r * e2 - q * e3)
    n2 = c * e2 + s * (q * eta + p * e3 - r * e1)
    n3 = c * e3 + s * (r * eta + q * e1 - p * e2)
    nq = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2 + n3 * n3)
    x_next[9] = n0 / nq
    x_next[10] = n1 / nq
    x_next[11] = n2 / nq
    x_next[12] = n3 / nq
    return U


@njit
def step_kernel(method, x, ui, Vc, betaVc, w_c, P, h, x_next, work):
    """One plant step with ``method`` = ``METHOD_EULER`` (0), ``METHOD_RK4`` (1) or ``METHOD_QUAT`` (2)."""
    if method == 2:
        return quat_step_kernel(x, ui, Vc, betaVc, w_c, P, h, x_next, work)
    if method == 1:
        return rk4_step_kernel(x, ui, Vc, betaVc, w_c, P, h, x_next, work)
    return euler_step_kernel(x, ui, Vc, betaVc, w_c, P, h, x_next, work)


def step(x, ui, h, current=(0.0, 0.0, 0.0), method: str = "rk4", params=None):
    """Python entry point: one validated plant step; returns ``(x_next, U)`` (new arrays).

    ``method``: ``"rk4"`` (MSS Euler-angle runs), ``"quat"`` (MSS quaternion runs, 13 states)
    or ``"euler"``.
    """
    from auvguide.vehicles.remus100 import default_params

    xa = validate_state(x)
    ua = validate_input(ui)
    if method not in METHODS:
        raise ConfigError("method", f"must be one of {sorted(METHODS)}, got {method!r}")
    if method == "quat" and xa.size != NX_QUAT:
        raise ConfigError("x", f"method 'quat' needs {NX_QUAT} states, got {xa.size}")
    try:
        hv = float(h)
    except (TypeError, ValueError):
        raise ConfigError("h", f"must be a number, got {h!r}") from None
    if not (math.isfinite(hv) and hv > 0):
        raise ConfigError("h", f"must be finite and > 0, got {h!r}")
    try:
        Vc, betaVc, w_c = (float(c) for c in current)
    except (TypeError, ValueError):
        raise ConfigError("current", f"must be (Vc, betaVc, w_c), got {current!r}") from None
    if not all(math.isfinite(c) for c in (Vc, betaVc, w_c)):
        raise ConfigError("current", f"must be finite, got {current!r}")
    P = (params if params is not None else default_params())._kernel
    x_next = np.empty_like(xa)
    work = np.empty(WORK_N)
    U = step_kernel(METHODS[method], xa, ua, Vc, betaVc, w_c, P, hv, x_next, work)
    return x_next, float(U)


__all__ = [
    "NX_MAX", "WORK_N", "METHOD_EULER", "METHOD_RK4", "METHOD_QUAT", "METHODS",
    "euler_step_kernel", "rk4_step_kernel", "quat_step_kernel", "step_kernel", "step",
    "NX_EULER",
]
