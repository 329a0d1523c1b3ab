"""Settling-time theory of the fixed-time LOS laws: the paper's bound, its inverse, and what does hold.

**The paper's bound** (Appendix A with Lemma 1). With ``V_1 = |Y_e| + |Z_e|`` the proof derives

    V_1_dot <= -kappa (2^(-1/mu) V_1^(1+1/mu) + V_1^(1-1/mu)),
    kappa = min(k1 U_h,min / Delta_h, k2 U_v,min / Delta_v)

and Lemma 1 (k = 1, p = 1 - 1/mu, q = 1 + 1/mu) gives

    T_max = 1/(kappa (1 - p)) + 1/(kappa 2^(-1/mu) (q - 1)) = mu (1 + 2^(1/mu)) / kappa.

:func:`T_max` evaluates it; :func:`gains_for_T_max` and :func:`lookahead_for_T_max` invert it.

**What is wrong with it.** The proof uses ``Omega_1 = U_h / sqrt(Delta_h^2 + k1^2 ceil(Y_e)^2) >=
U_h,min / Delta_h``, but the inequality goes the other way: ``Omega_1 <= U_h / Delta_h``, and
``Omega_1 -> 0`` as ``|Y_e| -> inf``. Indeed ``|Y_e_dot| <= U_h``, so no law settles from an initial
error ``e0`` in less than ``e0 / U_h,max`` (:func:`transit_lower_bound`), whatever ``T_max`` says.

**What holds** (exact crab angles, decoupled planes: level path or zero perturbation; each plane obeys
``e_dot = -U k ceil(e) / sqrt(Delta^2 + k^2 ceil(e)^2)``, the first two equations of the paper's Appendix A):

1. Exact settling time (:func:`plane_settling_time`), by separation of variables and ``s = e^(1/mu)``:

       T(e0 -> tol) = (1/U) int_tol^e0 sqrt(1 + Delta^2 / (k ceil(e))^2) de
                    = (mu/U) int_{tol^(1/mu)}^{e0^(1/mu)} sqrt(s^(2 mu - 2) + (Delta/k)^2 / (s^2+s+1)^2) ds

2. A global bound, linear in the initial error (:func:`plane_settling_bound`): with
   ``sqrt(1 + a^2) <= 1 + a`` and ``int_0^inf de / ceil(e, mu) = mu int_0^inf ds / (s^2+s+1) =
   2 pi mu / (3 sqrt 3)``,

       e0 / U  <=  T(e0 -> 0)  <=  e0 / U  +  (2 pi mu / (3 sqrt 3)) Delta / (k U).

   So the laws are *not* fixed-time in the sense of a bound independent of the initial condition; they
   are "transit plus fixed time": the error is removed at (almost) full speed, then settles within a
   time that depends only on the gains. ``T(e0) - e0/U`` tends to a finite constant as ``e0 -> inf``.
3. A correct local version of the Lemma (:func:`T_max_local`): if ``V_1(0) <= R`` then ``|Y_e|, |Z_e|
   <= R`` for all t (V_1 does not increase), so ``Omega_1 >= U_h,min / sqrt(Delta_h^2 + k1^2 ceil(R)^2)``
   and the Lemma gives ``T <= T_max(kappa_R)`` with ``kappa_R = min(k1 U_h,min / sqrt(Delta_h^2 +
   k1^2 ceil(R)^2), ...)``, i.e. ``T_max * sqrt(1 + (k ceil(R) / Delta)^2)`` for equal planes.
4. The paper's ``T_max`` does bound the settling time of initial errors up to a radius
   (:func:`radius_within_T_max`), the root of ``T(e0 -> 0) = T_max``.

For ALOS with exact crab compensation (``e_dot = -U e / sqrt(Delta^2 + e^2)``) the settling time to a
tolerance has the closed form :func:`alos_plane_settling_time`; it grows like ``(Delta/U) ln(1/tol)``
as ``tol -> 0`` (asymptotic, never finite-time).

:func:`settling_study` regenerates the comparison table of ``docs/theory.md`` on the kinematic model.
"""

from __future__ import annotations

import math
from typing import Iterable

import numpy as np

from auvguide.core.errors import ConfigError

CEIL_INV_INTEGRAL_PER_MU = 2.0 * math.pi / (3.0 * math.sqrt(3.0))
"""``int_0^inf de / ceil(e, mu) = mu * CEIL_INV_INTEGRAL_PER_MU`` (= 1.2092 mu)."""


def _pos(name: str, v) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ConfigError(name, f"must be a number, got {v!r}") from None
    if not (math.isfinite(f) and f > 0.0):
        raise ConfigError(name, f"must be finite and > 0, got {v!r}")
    return f


def _mu(mu) -> float:
    m = _pos("mu", mu)
    if m <= 1.0:
        raise ConfigError("mu", f"must be > 1, got {mu!r}")
    return m


def ceil_value(e: float, mu: float) -> float:
    """``ceil(e, mu)`` of a scalar (see :func:`auvguide.guidance.fxtlos.ceil_mu`)."""
    a = abs(float(e))
    return math.copysign(a ** (1 + 1 / mu) + a + a ** (1 - 1 / mu), float(e)) if a > 0 else 0.0


# ---------------------------------------------------------------------------------------------
# the paper's bound and its inverse
# ---------------------------------------------------------------------------------------------


def lemma_kappa(k1=1.0, k2=1.0, Delta_h=20.0, Delta_v=20.0, U_h_min=2.0, U_v_min=None) -> float:
    """``kappa = min(k1 U_h,min / Delta_h, k2 U_v,min / Delta_v)`` (1/s), Appendix A."""
    U_v_min = U_h_min if U_v_min is None else U_v_min
    return min(_pos("k1", k1) * _pos("U_h_min", U_h_min) / _pos("Delta_h", Delta_h),
               _pos("k2", k2) * _pos("U_v_min", U_v_min) / _pos("Delta_v", Delta_v))


def T_max_from_kappa(kappa: float, mu: float = 2.0) -> float:
    """Lemma 1 with ``V_dot <= -kappa (2^(-1/mu) V^(1+1/mu) + V^(1-1/mu))``: ``mu (1 + 2^(1/mu)) / kappa`` (s)."""
    mu = _mu(mu)
    return mu * (1.0 + 2.0 ** (1.0 / mu)) / _pos("kappa", kappa)


def T_max(k1=1.0, k2=1.0, mu=2.0, Delta_h=20.0, Delta_v=20.0, U_h_min=2.0, U_v_min=None) -> float:
    """The paper's settling-time bound (s) from Appendix A and Lemma 1 (see the module docstring).

    Defaults: the simulation table (k = 1, mu = 2, Delta = 20 m) at 2 m/s: ``20 (1 + sqrt 2) = 48.28 s``.
    """
    return T_max_from_kappa(lemma_kappa(k1, k2, Delta_h, Delta_v, U_h_min, U_v_min), mu)


def T_max_for(params, U_h_min: float, U_v_min: float | None = None) -> float:
    """``T_max`` for a params object of :mod:`auvguide.guidance.fxtlos` (TVLD: the worst case Delta_max)."""
    Dh = getattr(params, "Delta_h", None)
    Dv = getattr(params, "Delta_v", None)
    if Dh is None:
        Dh, Dv = params.Delta_h_max, params.Delta_v_max
    return T_max(params.k1, params.k2, params.mu, Dh, Dv, U_h_min, U_v_min)


def gains_for_T_max(T: float, mu=2.0, Delta_h=20.0, Delta_v=20.0, U_h_min=2.0, U_v_min=None) -> tuple[float, float]:
    """Gains ``(k1, k2)`` for which the paper's bound equals ``T`` (s): both planes at ``kappa = mu (1+2^(1/mu)) / T``.

    Caution (docs/theory.md): the bound holds only for initial errors within :func:`radius_within_T_max`
    of the returned gains; from larger errors settling takes at least ``e0 / U``.
    """
    U_v_min = U_h_min if U_v_min is None else U_v_min
    kappa = _mu(mu) * (1.0 + 2.0 ** (1.0 / mu)) / _pos("T", T)
    return kappa * _pos("Delta_h", Delta_h) / _pos("U_h_min", U_h_min), kappa * _pos("Delta_v", Delta_v) / _pos("U_v_min", U_v_min)


def lookahead_for_T_max(T: float, mu=2.0, k1=1.0, k2=1.0, U_h_min=2.0, U_v_min=None) -> tuple[float, float]:
    """Look-ahead distances ``(Delta_h, Delta_v)`` (m) for which the paper's bound equals ``T`` (s)."""
    U_v_min = U_h_min if U_v_min is None else U_v_min
    kappa = _mu(mu) * (1.0 + 2.0 ** (1.0 / mu)) / _pos("T", T)
    return _pos("k1", k1) * _pos("U_h_min", U_h_min) / kappa, _pos("k2", k2) * _pos("U_v_min", U_v_min) / kappa


# ---------------------------------------------------------------------------------------------
# what holds
# ---------------------------------------------------------------------------------------------


def transit_lower_bound(e0: float, U_max: float) -> float:
    """``|e0| / U_max`` (s): no law settles sooner, since ``|Y_e_dot| <= U_h`` and ``|Z_e_dot| <= U`` ."""
    return abs(float(e0)) / _pos("U_max", U_max)


def plane_settling_time(e0: float, *, k=1.0, mu=2.0, Delta=20.0, U=2.0, tol=0.0) -> float:
    """Exact settling time (s) of ``e_dot = -U k ceil(e) / sqrt(Delta^2 + k^2 ceil(e)^2)`` from ``|e0|`` to ``tol``.

    FxTLOS with exact crab angles on a level path (continuous time, attitude = command).
    """
    from scipy.integrate import quad

    mu = _mu(mu)
    k = _pos("k", k)
    Delta = _pos("Delta", Delta)
    U = _pos("U", U)
    e0 = abs(float(e0))
    tol = float(tol)
    if not (math.isfinite(e0) and math.isfinite(tol) and tol >= 0):
        raise ConfigError("tol", "e0 and tol must be finite, tol >= 0")
    if e0 <= tol:
        return 0.0
    a = (Delta / k) ** 2

    def f(s):
        return math.sqrt(s ** (2 * mu - 2) + a / (s * s + s + 1.0) ** 2)

    s0 = tol ** (1.0 / mu)
    s1 = e0 ** (1.0 / mu)
    # split at the knee s = 1 for accuracy over many orders of magnitude
    pts = [s0] + [p for p in (1.0, 10.0) if s0 < p < s1] + [s1]
    total = 0.0
    for lo, hi in zip(pts[:-1], pts[1:]):
        total += quad(f, lo, hi, epsabs=1e-12, epsrel=1e-11, limit=200)[0]
    return mu * total / U


def plane_settling_bound(e0: float, *, k=1.0, mu=2.0, Delta=20.0, U=2.0) -> float:
    """``|e0| / U + (2 pi mu / (3 sqrt 3)) Delta / (k U)`` (s): upper bound of :func:`plane_settling_time`."""
    return abs(float(e0)) / _pos("U", U) + _mu(mu) * CEIL_INV_INTEGRAL_PER_MU * _pos("Delta", Delta) / (_pos("k", k) * U)


def settling_bound(Y0: float, Z0: float, *, k1=1.0, k2=1.0, mu=2.0, Delta_h=20.0, Delta_v=20.0,
                   U_h_min=2.0, U_v_min=None) -> float:
    """Both planes, decoupled (level path, independent speeds): ``max`` of the two :func:`plane_settling_bound`."""
    U_v_min = U_h_min if U_v_min is None else U_v_min
    return max(plane_settling_bound(Y0, k=k1, mu=mu, Delta=Delta_h, U=U_h_min),
               plane_settling_bound(Z0, k=k2, mu=mu, Delta=Delta_v, U=U_v_min))


def T_max_local(R: float, *, k1=1.0, k2=1.0, mu=2.0, Delta_h=20.0, Delta_v=20.0, U_h_min=2.0, U_v_min=None) -> float:
    """Corrected Lemma bound (s), valid for ``|Y_e(0)| + |Z_e(0)| <= R``.

    Inside that set ``Omega_1 >= U_h,min / sqrt(Delta_h^2 + k1^2 ceil(R)^2)`` (and the same vertically),
    so ``kappa_R = min(k1 U_h,min / sqrt(Delta_h^2 + (k1 ceil(R))^2), k2 U_v,min / sqrt(Delta_v^2 +
    (k2 ceil(R))^2))`` and ``T <= mu (1 + 2^(1/mu)) / kappa_R``. Tends to the paper's ``T_max`` as R -> 0.
    """
    U_v_min = U_h_min if U_v_min is None else U_v_min
    mu = _mu(mu)
    c = ceil_value(_pos("R", R), mu)
    kappa = min(_pos("k1", k1) * _pos("U_h_min", U_h_min) / math.hypot(_pos("Delta_h", Delta_h), k1 * c),
                _pos("k2", k2) * _pos("U_v_min", U_v_min) / math.hypot(_pos("Delta_v", Delta_v), k2 * c))
    return T_max_from_kappa(kappa, mu)


def radius_within_T_max(*, k=1.0, mu=2.0, Delta=20.0, U=2.0, T=None) -> float:
    """The initial error ``e0`` (m) at which :func:`plane_settling_time` (to 0) equals ``T`` (default: the paper's ``T_max``).

    From ``|e0|`` below this radius the plane settles within ``T``; from above it does not.
    """
    from scipy.optimize import brentq

    if T is None:
        T = T_max(k, k, mu, Delta, Delta, U, U)
    T = _pos("T", T)

    def g(e):
        return plane_settling_time(e, k=k, mu=mu, Delta=Delta, U=U) - T

    hi = T * U  # T(e) >= e/U, so g(T U) >= 0
    if g(hi) <= 0.0:
        return hi
    return brentq(g, 0.0, hi, xtol=1e-9, rtol=1e-12)


def alos_plane_settling_time(e0: float, *, Delta=20.0, U=2.0, tol=0.1) -> float:
    """Settling time (s) of ALOS with exact crab compensation, ``e_dot = -U e / sqrt(Delta^2 + e^2)``, to ``tol`` > 0.

    ``(1/U) [F(e0) - F(tol)]`` with ``F(e) = sqrt(e^2 + Delta^2) - Delta ln((Delta + sqrt(e^2 + Delta^2)) / e)``.
    """
    Delta = _pos("Delta", Delta)
    U = _pos("U", U)
    tol = _pos("tol", tol)
    e0 = abs(float(e0))
    if e0 <= tol:
        return 0.0

    def F(e):
        r = math.hypot(e, Delta)
        return r - Delta * math.log((Delta + r) / e)

    return (F(e0) - F(tol)) / U


def vertical_residual(pi_v: float, beta: float, *, k2=1.0, mu=2.0, Delta_v=20.0) -> float:
    """Steady vertical-track error ``Z_e`` (m) of FxTLOS with exact crab angles on a path of elevation ``pi_v``.

    In the amplitude speed mode (``U_h = U_v cos(theta - alpha) / cos(beta)``) with ``Y_e = 0`` the
    perturbation ``d(0, 0)`` of eq. (perturbation) vanishes only if ``beta = 0`` or ``pi_v = 0``;
    otherwise ``Z_e_dot = 0`` needs ``tan(theta - alpha) = tan(pi_v) / cos(beta)``, i.e.
    ``k2 ceil(Z_e) / Delta_v = tan(atan(tan(pi_v) / cos(beta)) - pi_v)`` (practical fixed-time, Lemma 2).
    """
    from scipy.optimize import brentq

    mu = _mu(mu)
    target = math.tan(math.atan(math.tan(float(pi_v)) / math.cos(float(beta))) - float(pi_v)) * _pos("Delta_v", Delta_v) / _pos("k2", k2)
    if target == 0.0:
        return 0.0
    hi = 1.0
    while ceil_value(hi, mu) < abs(target):
        hi *= 2.0
    z = brentq(lambda e: ceil_value(e, mu) - abs(target), 0.0, hi, xtol=1e-15, rtol=1e-13)
    return math.copysign(z, target)


def settling_time(t, y_e, z_e=None, *, tol: float = 0.1) -> float:
    """First recorded time after which ``|y_e|`` (and ``|z_e|``) stay ``<= tol`` to the end of the record (s).

    ``nan`` if an error is above ``tol`` at the last sample; ``t[0]`` if never above ``tol``.
    """
    t = np.asarray(t, dtype=float)
    bad = np.abs(np.asarray(y_e, dtype=float)) > tol
    if z_e is not None:
        bad = bad | (np.abs(np.asarray(z_e, dtype=float)) > tol)
    if bad.size == 0 or bad[-1]:
        return math.nan
    idx = np.flatnonzero(bad)
    if idx.size == 0:
        return float(t[0])
    return float(t[idx[-1] + 1])


# ---------------------------------------------------------------------------------------------
# the study behind docs/theory.md
# ---------------------------------------------------------------------------------------------

STUDY_DEFAULTS = dict(U=2.0, alpha=0.05, beta=0.1, dt=0.1, tol=0.1)


def _run_case(law_name, params, e0, plane, *, U, alpha, beta, dt, tol, crab, state0, speed_mode, duration):
    from auvguide.paths.segment import Segment
    from auvguide.sim.kinematic import simulate

    p0 = {"h": (0.0, e0, 0.0), "v": (0.0, 0.0, e0), "hv": (0.0, e0, e0)}[plane]
    run = simulate(law_name, Segment([0.0, 0.0, 0.0], [1000.0, 0.0, 0.0]), duration=duration, dt=dt,
                   params=params, p0=p0, U_h=U, U_v=U, alpha=alpha, beta=beta, crab=crab, state0=state0,
                   speed_mode=speed_mode)
    return settling_time(run["t"], run["y_e"], run["z_e"], tol=tol), run


def settling_study(errors: Iterable[float] = (1.0, 10.0, 100.0, 1000.0), *, plane: str = "h",
                   speed_mode: str = "independent", U=2.0, alpha=0.05, beta=0.1, dt=0.1, tol=0.1,
                   laws: Iterable[str] = ("fxtlos", "alos-exact", "alos", "afxtlos", "tvld-afxtlos")):
    """Settling times (s) on the kinematic model (level straight path, paper's simulation gains).

    ``plane``: ``"h"`` initial cross-track error only, ``"v"`` vertical only, ``"hv"`` both equal.
    Laws: ``fxtlos`` (exact crab angles supplied), ``alos-exact`` (ALOS with its estimates initialised
    at the true crab angles and adaptation off), ``alos``, ``afxtlos``, ``tvld-afxtlos`` (adapting from
    zero estimates). Returns a list of dict rows with the measured times and the theory columns.
    """
    from auvguide.guidance.base import GuidanceState, get_law

    rows = []
    kw = dict(U=U, alpha=alpha, beta=beta, dt=dt, tol=tol, speed_mode=speed_mode)
    Tm = T_max(U_h_min=U)
    for e0 in errors:
        e0 = float(e0)
        duration = e0 / U + 1500.0
        row = {"e0": e0, "lower e0/U": e0 / U, "T_max (paper)": Tm,
               "FxTLOS theory": plane_settling_time(e0, tol=tol, U=U),
               "bound e0/U+1.21 mu Delta/(kU)": plane_settling_bound(e0, U=U),
               "T_max_local(R=V1(0))": T_max_local(e0 * (2.0 if plane == "hv" else 1.0), U_h_min=U),
               "ALOS theory": alos_plane_settling_time(e0, tol=tol, U=U)}
        for name in laws:
            if name == "fxtlos":
                T, _ = _run_case("fxtlos", None, e0, plane, crab="exact", state0=None, duration=duration, **kw)
            elif name == "alos-exact":
                params = alos_exact_params()
                T, _ = _run_case("alos", params, e0, plane, crab=None,
                                 state0=GuidanceState(alpha_hat=alpha, beta_hat=beta), duration=duration, **kw)
            else:
                get_law(name)
                T, _ = _run_case(name, None, e0, plane, crab=None, state0=None, duration=duration, **kw)
            row[name] = T
        rows.append(row)
    return rows


ALOS_FROZEN_GAMMA = 1e-12
"""Adaptation gain used for "ALOS with gamma = 0": ``ALOSParams`` requires gamma > 0, and 1e-12 moves
the estimate by less than 1e-7 rad in 1500 s from a 1000 m error (effectively frozen)."""


def alos_exact_params():
    """ALOS params with (effectively) no adaptation: ``gamma_h = gamma_v = ALOS_FROZEN_GAMMA``."""
    from auvguide.guidance.base import get_law

    law = get_law("alos")
    try:
        return law.default_params(gamma_h=0.0, gamma_v=0.0)
    except ConfigError:
        return law.default_params(gamma_h=ALOS_FROZEN_GAMMA, gamma_v=ALOS_FROZEN_GAMMA)


def rows_to_markdown(rows, columns=None, fmt="{:.1f}") -> str:
    """A markdown table of :func:`settling_study` rows (NaN shown as '-': not settled or not applicable)."""
    if not rows:
        return ""
    columns = list(columns or rows[0].keys())
    out = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for r in rows:
        cells = []
        for c in columns:
            v = r[c]
            if isinstance(v, float) and math.isnan(v):
                cells.append("-")
            elif isinstance(v, float) and math.isinf(v):
                cells.append("inf")
            elif c in ("e0", "tol (m)", "k1 = k2"):
                cells.append(f"{v:g}")
            else:
                cells.append(fmt.format(v))
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def settling_table_markdown(**kwargs) -> str:
    """A markdown table of every column of :func:`settling_study` (``kwargs`` passed on)."""
    return rows_to_markdown(settling_study(**kwargs))


def _tolerance_rows(e0=10.0, tols=(0.1, 0.01, 1e-3, 1e-4), U=2.0, alpha=0.05, beta=0.1, dt=0.1):
    from auvguide.guidance.base import GuidanceState

    _, f = _run_case("fxtlos", None, e0, "h", U=U, alpha=alpha, beta=beta, dt=dt, tol=0.1, crab="exact",
                     state0=None, speed_mode="independent", duration=400.0)
    _, a = _run_case("alos", alos_exact_params(), e0, "h", U=U, alpha=alpha, beta=beta, dt=dt, tol=0.1,
                     crab=None, state0=GuidanceState(alpha_hat=alpha, beta_hat=beta), speed_mode="independent",
                     duration=400.0)
    rows = []
    for tol in tols:
        rows.append({"tol (m)": tol,
                     "FxTLOS measured": settling_time(f["t"], f["y_e"], f["z_e"], tol=tol),
                     "FxTLOS theory": plane_settling_time(e0, tol=tol, U=U),
                     "ALOS exact-crab measured": settling_time(a["t"], a["y_e"], a["z_e"], tol=tol),
                     "ALOS theory": alos_plane_settling_time(e0, tol=tol, U=U)})
    rows.append({"tol (m)": 0.0, "FxTLOS measured": math.nan, "FxTLOS theory": plane_settling_time(e0, U=U),
                 "ALOS exact-crab measured": math.nan, "ALOS theory": math.inf})
    return rows


def _gain_rows(e0=100.0, ks=(0.5, 1.0, 2.0, 10.0), U=2.0, alpha=0.05, beta=0.1, dt=0.1):
    from auvguide.guidance.fxtlos import FxTLOSParams

    rows = []
    for k in ks:
        T, _ = _run_case("fxtlos", FxTLOSParams(k1=k, k2=k), e0, "h", U=U, alpha=alpha, beta=beta, dt=dt, tol=0.1,
                         crab="exact", state0=None, speed_mode="independent", duration=e0 / U + 600.0)
        rows.append({"k1 = k2": k, "T_max (paper)": T_max(k, k, U_h_min=U), "radius within T_max (m)":
                     radius_within_T_max(k=k, U=U), "measured from 100 m": T, "e0/U": e0 / U,
                     "bound e0/U+1.21 mu Delta/(kU)": plane_settling_bound(e0, k=k, U=U)})
    return rows


def doc_tables() -> str:
    """Every table of ``docs/theory.md``, regenerated (about 5 s): paste the output into the doc."""
    cols1 = ["e0", "lower e0/U", "T_max (paper)", "fxtlos", "FxTLOS theory", "bound e0/U+1.21 mu Delta/(kU)",
             "alos-exact", "ALOS theory", "alos", "afxtlos", "tvld-afxtlos"]
    t1 = rows_to_markdown(settling_study(), cols1)
    cols2 = ["e0", "T_max (paper)", "fxtlos", "alos-exact", "alos", "afxtlos", "tvld-afxtlos"]
    t2 = rows_to_markdown(settling_study(plane="hv", speed_mode="amplitude"), cols2)
    t3 = rows_to_markdown(_tolerance_rows(), fmt="{:.1f}").replace("| 0 |", "| 0 (exactly) |")
    t4 = rows_to_markdown(_gain_rows())
    return "\n\n".join([
        "Table 1 (cross-track error only, independent speeds):", t1,
        "Table 2 (both planes, amplitude speed mode):", t2,
        "Table 3 (settling to a tolerance, e0 = 10 m, exact crab):", t3,
        "Table 4 (gains, e0 = 100 m, FxTLOS exact crab):", t4,
    ])
