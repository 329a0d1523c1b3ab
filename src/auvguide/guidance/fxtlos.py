"""Fixed-time LOS guidance: FxTLOS, AFxTLOS and TVLD-AFxTLOS (paper, Section "Controller Design").

Three registered laws share one fixed-time term, the function (paper, Section "Notations")

    sig^x(y)   = |y|^x sgn(y)
    ceil(z, mu) = sig^(1+1/mu)(z) + sig(z) + sig^(1-1/mu)(z)          (written  ⌈z, mu⌋  in the paper)

``fxtlos`` (eqs. (23)-(24)), crab angles (alpha, beta) supplied, e.g. from DVL body
velocities (:mod:`auvguide.vehicles.crab`):

    psi_d   = pi_h - beta  + atan(-k1 ceil(Y_e, mu) / Delta_h)
    theta_d = pi_v + alpha + atan( k2 ceil(Z_e, mu) / Delta_v)

``afxtlos`` replaces (alpha, beta) by estimates (eqs. (28)-(29)) adapted by
(eqs. (25)-(26)) with the parameter projection (eq. (27),
:mod:`auvguide.guidance.projection`, smooth form):

    d alpha_hat/dt = gamma_v Delta_v / sqrt(Delta_v^2 + (k2 ceil(Z_e))^2) Proj(alpha_hat, k2 ceil(Z_e))
    d beta_hat/dt  = gamma_h Delta_h / sqrt(Delta_h^2 + (k1 ceil(Y_e))^2) Proj(beta_hat,  k1 ceil(Y_e))

discretised by forward Euler with the guidance step ``dt``. As in MSS ``ALOS3D`` the command of step
k uses the pre-update estimates ``alpha_hat_k, beta_hat_k`` (these are what ``diag`` reports); the
state returned holds ``alpha_hat_{k+1}, beta_hat_{k+1}``.

``tvld-afxtlos`` is ``afxtlos`` with the exponential time-varying look-ahead distances (paper, eqs.
after Theorem 1), used both in the command and in the adaptation:

    Delta_h = (Delta_h_max - Delta_h_min) exp(-k_Delta_y Y_e^2) + Delta_h_min
    Delta_v = (Delta_v_max - Delta_v_min) exp(-k_Delta_z Z_e^2) + Delta_v_min

Choices the paper leaves open (documented in ``docs/guidance.md``, section "FxTLOS family"):

* Projection bounds ``M_alpha = M_beta = 20 deg`` (MSS ``ALOS3D`` uses ``M_theta = 20 deg``; the paper
  gives none) and margin ``epsilon = 1 deg``. With forward Euler the per-step change of an estimate is
  below ``dt gamma Delta``; the smooth projection then keeps ``|hat| <= M + epsilon`` whenever
  ``dt gamma Delta_max <= epsilon`` (approximately), and ``|hat| <= M + epsilon + dt gamma Delta_max``
  always (see ``tests/guidance/test_fxtlos_projection.py``). ``epsilon = 1 deg`` covers every gain set of
  the paper at 10 Hz (``dt gamma Delta <= 0.1 * 0.002 * 50 = 0.01 rad``).
* ``theta_d`` is clamped to ``[-THETA_D_MAX, THETA_D_MAX]`` (just inside ``(-pi/2, pi/2)``, contract
  item 4 of :mod:`auvguide.guidance.base`). It can only act when ``|pi_v + alpha|`` plus the LOS term
  reaches 90 deg (steep paths with large vertical errors); it never acts on the paper's scenarios.
* ``aux`` diagnostic: ``fxtlos`` reports ``V_1 = |Y_e| + |Z_e|`` (the Lyapunov function of Appendix A);
  the adaptive laws report which projection was active in the update (0 none, 1 alpha_hat, 2 beta_hat,
  3 both).

Kernel layouts (``params.to_kernel()``):

* fxtlos:       ``[Delta_h, Delta_v, k1, k2, mu]``
* afxtlos:      ``[Delta_h, Delta_v, k1, k2, mu, gamma_h, gamma_v, M_alpha, M_beta, epsilon]``
* tvld-afxtlos: ``[Delta_h_max, Delta_h_min, Delta_v_max, Delta_v_min, k_Delta_y, k_Delta_z,
  k1, k2, mu, gamma_h, gamma_v, M_alpha, M_beta, epsilon]``
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from auvguide.core.angles import wrap_scalar
from auvguide.core.errors import ConfigError
from auvguide.core.jit import njit
from auvguide.guidance.base import GuidanceLaw, GuidanceState, check_hold_fields, register
from auvguide.guidance.projection import projection_kernel
from auvguide.paths.segment import track_errors_kernel

THETA_D_MAX = 0.5 * math.pi - 1e-6
"""Safety clamp of the pitch command (rad), just inside the contract's open interval (-pi/2, pi/2)."""

DEG = math.pi / 180.0

# ---------------------------------------------------------------------------------------------
# scalar kernels
# ---------------------------------------------------------------------------------------------


@njit
def sig_kernel(y, x):
    """``sig^x(y) = |y|^x sgn(y)`` (paper, Notations); ``sig^x(0) = 0`` for x > 0."""
    if y == 0.0:
        return 0.0
    return math.copysign(abs(y) ** x, y)


@njit
def ceil_kernel(z, mu):
    """``ceil(z, mu) = sig^(1+1/mu)(z) + sig(z) + sig^(1-1/mu)(z)`` (paper, Notations; mu > 1)."""
    if z == 0.0:
        return 0.0
    a = abs(z)
    r = a ** (1.0 / mu)  # one pow: |z|^(1 +- 1/mu) = |z| r^(+-1)
    return math.copysign(a * r + a + a / r, z)


def ceil_mu(z, mu: float):
    """Vectorised ``ceil(z, mu)`` for scalars or arrays (analysis and plots)."""
    z = np.asarray(z, dtype=float)
    a = np.abs(z)
    return np.sign(z) * (a ** (1.0 + 1.0 / mu) + a + a ** (1.0 - 1.0 / mu))


@njit
def _los_gain(delta, tau):
    """``Delta tau / sqrt(Delta^2 + tau^2)``, finite for any finite or infinite ``tau``."""
    if abs(tau) > delta:
        r = delta / tau
        return math.copysign(delta, tau) / math.sqrt(1.0 + r * r)
    return delta * tau / math.sqrt(delta * delta + tau * tau)


@njit
def _clamp_theta(theta_d):
    if theta_d > THETA_D_MAX:
        return THETA_D_MAX
    if theta_d < -THETA_D_MAX:
        return -THETA_D_MAX
    return theta_d


@njit
def _fxt_core(seg, pos, alpha, beta, delta_h, delta_v, k1, k2, mu, diag):
    """Common command of the three laws. Returns ``(psi_d, theta_d, tau_h, tau_v)`` and fills diag[0:7].

    ``tau_h = k1 ceil(Y_e, mu)``, ``tau_v = k2 ceil(Z_e, mu)`` (the adaptation inputs).
    """
    x_e, y_e, z_e = track_errors_kernel(seg, pos[0], pos[1], pos[2])
    tau_h = k1 * ceil_kernel(y_e, mu)
    tau_v = k2 * ceil_kernel(z_e, mu)
    psi_d = wrap_scalar(seg[6] - beta + math.atan(-tau_h / delta_h))
    theta_d = _clamp_theta(seg[7] + alpha + math.atan(tau_v / delta_v))
    diag[0] = x_e
    diag[1] = y_e
    diag[2] = z_e
    diag[3] = alpha
    diag[4] = beta
    diag[5] = delta_h
    diag[6] = delta_v
    return psi_d, theta_d, tau_h, tau_v


@njit
def _adapt(s, s_next, dt, delta_h, delta_v, tau_h, tau_v, gamma_h, gamma_v, M_alpha, M_beta, epsilon):
    """Forward-Euler step of eqs. (25)-(26); returns the projection-activity code."""
    alpha_hat = s[0]
    beta_hat = s[1]
    g_v = _los_gain(delta_v, tau_v)  # Delta_v tau_v / sqrt(Delta_v^2 + tau_v^2)
    g_h = _los_gain(delta_h, tau_h)
    # Proj is positively homogeneous in tau, so Proj(hat, tau) * Delta / sqrt(...) = Proj(hat, g).
    code = 0.0
    if abs(alpha_hat) > M_alpha and alpha_hat * g_v > 0.0:
        code += 1.0
    if abs(beta_hat) > M_beta and beta_hat * g_h > 0.0:
        code += 2.0
    s_next[0] = alpha_hat + dt * gamma_v * projection_kernel(alpha_hat, g_v, M_alpha, epsilon, False)
    s_next[1] = beta_hat + dt * gamma_h * projection_kernel(beta_hat, g_h, M_beta, epsilon, False)
    s_next[2] = s[2]
    s_next[3] = s[3]
    return code


@njit
def fxtlos_kernel(p, s, seg, pos, crab, dt, s_next, diag):
    """FxTLOS step (eqs. (23)-(24)), crab angles from ``crab = (alpha, beta)``."""
    psi_d, theta_d, tau_h, tau_v = _fxt_core(seg, pos, crab[0], crab[1], p[0], p[1], p[2], p[3], p[4], diag)
    diag[7] = abs(diag[1]) + abs(diag[2])
    for i in range(s.shape[0]):
        s_next[i] = s[i]
    return psi_d, theta_d


@njit
def afxtlos_kernel(p, s, seg, pos, crab, dt, s_next, diag):
    """AFxTLOS step: command with the pre-update estimates, then the adaptation (forward Euler)."""
    delta_h = p[0]
    delta_v = p[1]
    psi_d, theta_d, tau_h, tau_v = _fxt_core(seg, pos, s[0], s[1], delta_h, delta_v, p[2], p[3], p[4], diag)
    diag[7] = _adapt(s, s_next, dt, delta_h, delta_v, tau_h, tau_v, p[5], p[6], p[7], p[8], p[9])
    return psi_d, theta_d


@njit
def tvld_delta_kernel(e, delta_max, delta_min, k_delta):
    """Time-varying look-ahead ``(Delta_max - Delta_min) exp(-k_Delta e^2) + Delta_min`` (m)."""
    return (delta_max - delta_min) * math.exp(-k_delta * e * e) + delta_min


@njit
def tvld_afxtlos_kernel(p, s, seg, pos, crab, dt, s_next, diag):
    """TVLD-AFxTLOS step: AFxTLOS with the exponential look-ahead distances in command and adaptation."""
    x_e, y_e, z_e = track_errors_kernel(seg, pos[0], pos[1], pos[2])
    delta_h = tvld_delta_kernel(y_e, p[0], p[1], p[4])
    delta_v = tvld_delta_kernel(z_e, p[2], p[3], p[5])
    psi_d, theta_d, tau_h, tau_v = _fxt_core(seg, pos, s[0], s[1], delta_h, delta_v, p[6], p[7], p[8], diag)
    diag[7] = _adapt(s, s_next, dt, delta_h, delta_v, tau_h, tau_v, p[9], p[10], p[11], p[12], p[13])
    return psi_d, theta_d


# ---------------------------------------------------------------------------------------------
# params
# ---------------------------------------------------------------------------------------------


def _positive(obj, *names: str) -> None:
    for name in names:
        v = getattr(obj, name)
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
            raise ConfigError(name, f"must be a number, got {v!r}")
        if not (math.isfinite(float(v)) and float(v) > 0.0):
            raise ConfigError(name, f"must be finite and > 0, got {v!r}")
        object.__setattr__(obj, name, float(v))


def _finite(obj, *names: str) -> None:
    for name in names:
        v = getattr(obj, name)
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
            raise ConfigError(name, f"must be a number, got {v!r}")
        if not math.isfinite(float(v)):
            raise ConfigError(name, f"must be finite, got {v!r}")
        object.__setattr__(obj, name, float(v))


def _check_mu(obj) -> None:
    _positive(obj, "mu")
    if obj.mu <= 1.0:
        raise ConfigError("mu", f"must be > 1 (paper: mu > 1), got {obj.mu!r}")


def _check_gammas_nonneg(obj) -> None:
    for name in ("gamma_h", "gamma_v"):
        v = getattr(obj, name)
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
            raise ConfigError(name, f"must be a number, got {v!r}")
        if not (math.isfinite(float(v)) and float(v) >= 0.0):
            raise ConfigError(name, f"must be finite and >= 0, got {v!r}")
        object.__setattr__(obj, name, float(v))


@dataclass(frozen=True)
class FxTLOSParams:
    """FxTLOS gains (paper, eqs. (23)-(24); defaults = simulation table, Table I).

    Attributes:
        Delta_h: horizontal look-ahead distance ``Delta_h`` (m), eq. (23). Default 20.
        Delta_v: vertical look-ahead distance ``Delta_v`` (m), eq. (24). Default 20.
        k1: horizontal fixed-time gain ``k_1`` (-), eq. (23). Default 1.
        k2: vertical fixed-time gain ``k_2`` (-), eq. (24). Default 1.
        mu: fixed-time exponent parameter ``mu`` (-, > 1) of ``ceil(z, mu)``, Notations. Default 2.
    """

    Delta_h: float = 20.0
    Delta_v: float = 20.0
    k1: float = 1.0
    k2: float = 1.0
    mu: float = 2.0

    def __post_init__(self):
        _positive(self, "Delta_h", "Delta_v", "k1", "k2")
        _check_mu(self)

    def to_kernel(self) -> np.ndarray:
        """``[Delta_h, Delta_v, k1, k2, mu]``."""
        return np.array([self.Delta_h, self.Delta_v, self.k1, self.k2, self.mu], dtype=float)


@dataclass(frozen=True)
class AFxTLOSParams:
    """AFxTLOS gains (paper, eqs. (28)-(29), (25)-(26), (27)).

    Attributes:
        Delta_h: horizontal look-ahead distance ``Delta_h`` (m), eq. (28),
            (26). Default 20 (Table I).
        Delta_v: vertical look-ahead distance ``Delta_v`` (m), eq. (29),
            (25). Default 20.
        k1: horizontal fixed-time gain ``k_1`` (-). Default 1.
        k2: vertical fixed-time gain ``k_2`` (-). Default 1.
        mu: fixed-time exponent parameter ``mu`` (-, > 1). Default 2.
        gamma_h: adaptation gain ``gamma_h`` (rad/(m s)), eq. (26). Default 0.002
            (Table I). 0 freezes ``beta_hat``.
        gamma_v: adaptation gain ``gamma_v`` (rad/(m s)), eq. (25). Default 0.002.
        M_alpha: projection bound ``M_alpha`` (rad) on ``alpha_hat`` (Assumption 3, eq. (27)). Not given by the paper; default 20 deg (MSS ``ALOS3D``'s M_theta).
        M_beta: projection bound ``M_beta`` (rad) on ``beta_hat``. Default 20 deg.
        epsilon: projection margin ``epsilon`` (rad), ``M_hat = M + epsilon`` (eq. (27)).
            Not given by the paper; default 1 deg (see the module docstring).
        alpha_hat0: initial estimate ``alpha_hat(0)`` (rad), ``|alpha_hat0| <= M_alpha``. Default 0.
        beta_hat0: initial estimate ``beta_hat(0)`` (rad), ``|beta_hat0| <= M_beta``. Default 0.
        freeze_unreliable: fault tolerance (default False = the paper): hold ``alpha_hat``/``beta_hat``
            while the position is flagged unreliable (``step(..., nav_reliable=False)``).
        freeze_saturated: fault tolerance (default False): no adaptation in a plane whose actuator or
            commanded pitch is at its limit (``step(..., saturated=(horizontal, vertical))``).
        hold_recover_s: fault tolerance (default 0 = off): after a hold ends in a plane, that plane's
            update is scaled by ``min(1, t / hold_recover_s)``, ``t`` the time since the last held step
            (the recovery ramp of :class:`~auvguide.guidance.runner.GuidanceRunner`).
    """

    Delta_h: float = 20.0
    Delta_v: float = 20.0
    k1: float = 1.0
    k2: float = 1.0
    mu: float = 2.0
    gamma_h: float = 0.002
    gamma_v: float = 0.002
    M_alpha: float = 20.0 * DEG
    M_beta: float = 20.0 * DEG
    epsilon: float = 1.0 * DEG
    alpha_hat0: float = 0.0
    beta_hat0: float = 0.0
    freeze_unreliable: bool = False
    freeze_saturated: bool = False
    hold_recover_s: float = 0.0

    def __post_init__(self):
        _positive(self, "Delta_h", "Delta_v", "k1", "k2")
        _check_mu(self)
        _check_gammas_nonneg(self)
        _positive(self, "M_alpha", "M_beta", "epsilon")
        _finite(self, "alpha_hat0", "beta_hat0")
        _check_bounds(self)
        check_hold_fields(self)

    def to_kernel(self) -> np.ndarray:
        """``[Delta_h, Delta_v, k1, k2, mu, gamma_h, gamma_v, M_alpha, M_beta, epsilon]``."""
        return np.array(
            [self.Delta_h, self.Delta_v, self.k1, self.k2, self.mu, self.gamma_h, self.gamma_v,
             self.M_alpha, self.M_beta, self.epsilon],
            dtype=float,
        )

    def initial_state(self) -> GuidanceState:
        return GuidanceState(alpha_hat=self.alpha_hat0, beta_hat=self.beta_hat0)


@dataclass(frozen=True)
class TVLDAFxTLOSParams:
    """TVLD-AFxTLOS gains: AFxTLOS with exponential time-varying look-ahead (paper, eqs. after Theorem 1).

    Attributes:
        Delta_h_max: ``Delta_{h,max}`` (m), look-ahead on the path (Y_e = 0). Default 30 (Table I).
        Delta_h_min: ``Delta_{h,min}`` (m), look-ahead far from the path. Default 10.
        Delta_v_max: ``Delta_{v,max}`` (m). Default 30.
        Delta_v_min: ``Delta_{v,min}`` (m). Default 10.
        k_Delta_y: ``k_{Delta_y}`` (1/m^2), decay rate in ``exp(-k_Delta_y Y_e^2)``. Default 1.
        k_Delta_z: ``k_{Delta_z}`` (1/m^2), decay rate in ``exp(-k_Delta_z Z_e^2)``. Default 1.
        k1, k2, mu, gamma_h, gamma_v, M_alpha, M_beta, epsilon, alpha_hat0, beta_hat0,
            freeze_unreliable, freeze_saturated, hold_recover_s: as
            :class:`AFxTLOSParams` (same defaults).
    """

    Delta_h_max: float = 30.0
    Delta_h_min: float = 10.0
    Delta_v_max: float = 30.0
    Delta_v_min: float = 10.0
    k_Delta_y: float = 1.0
    k_Delta_z: float = 1.0
    k1: float = 1.0
    k2: float = 1.0
    mu: float = 2.0
    gamma_h: float = 0.002
    gamma_v: float = 0.002
    M_alpha: float = 20.0 * DEG
    M_beta: float = 20.0 * DEG
    epsilon: float = 1.0 * DEG
    alpha_hat0: float = 0.0
    beta_hat0: float = 0.0
    freeze_unreliable: bool = False
    freeze_saturated: bool = False
    hold_recover_s: float = 0.0

    def __post_init__(self):
        _positive(self, "Delta_h_max", "Delta_h_min", "Delta_v_max", "Delta_v_min", "k1", "k2")
        _check_mu(self)
        _finite(self, "k_Delta_y", "k_Delta_z")
        for name in ("k_Delta_y", "k_Delta_z"):
            if getattr(self, name) < 0.0:
                raise ConfigError(name, f"must be >= 0, got {getattr(self, name)!r}")
        if self.Delta_h_min > self.Delta_h_max:
            raise ConfigError("Delta_h_min", f"must be <= Delta_h_max = {self.Delta_h_max}, got {self.Delta_h_min}")
        if self.Delta_v_min > self.Delta_v_max:
            raise ConfigError("Delta_v_min", f"must be <= Delta_v_max = {self.Delta_v_max}, got {self.Delta_v_min}")
        _check_gammas_nonneg(self)
        _positive(self, "M_alpha", "M_beta", "epsilon")
        _finite(self, "alpha_hat0", "beta_hat0")
        _check_bounds(self)
        check_hold_fields(self)

    def to_kernel(self) -> np.ndarray:
        """``[Delta_h_max, Delta_h_min, Delta_v_max, Delta_v_min, k_Delta_y, k_Delta_z, k1, k2, mu,
        gamma_h, gamma_v, M_alpha, M_beta, epsilon]``."""
        return np.array(
            [self.Delta_h_max, self.Delta_h_min, self.Delta_v_max, self.Delta_v_min, self.k_Delta_y,
             self.k_Delta_z, self.k1, self.k2, self.mu, self.gamma_h, self.gamma_v, self.M_alpha,
             self.M_beta, self.epsilon],
            dtype=float,
        )

    def initial_state(self) -> GuidanceState:
        return GuidanceState(alpha_hat=self.alpha_hat0, beta_hat=self.beta_hat0)


def _check_bounds(obj) -> None:
    for name in ("M_alpha", "M_beta"):
        if getattr(obj, name) >= 0.5 * math.pi:
            raise ConfigError(name, f"must be < pi/2 rad, got {getattr(obj, name)!r}")
    if abs(obj.alpha_hat0) > obj.M_alpha:
        raise ConfigError("alpha_hat0", f"must satisfy |alpha_hat0| <= M_alpha = {obj.M_alpha}, got {obj.alpha_hat0}")
    if abs(obj.beta_hat0) > obj.M_beta:
        raise ConfigError("beta_hat0", f"must satisfy |beta_hat0| <= M_beta = {obj.M_beta}, got {obj.beta_hat0}")


# ---------------------------------------------------------------------------------------------
# presets (the paper's two parameter tables)
# ---------------------------------------------------------------------------------------------


def fxtlos_field_params(**overrides) -> FxTLOSParams:
    """FxTLOS with the field-experiment table (Table of the Iver 3 trials): Delta_h = Delta_v = 30 m."""
    return FxTLOSParams(**{"Delta_h": 30.0, "Delta_v": 30.0, **overrides})


def afxtlos_field_params(**overrides) -> AFxTLOSParams:
    """AFxTLOS with the field-experiment table: Delta 30 m, gamma 0.002, k1 = k2 = 1, mu = 2."""
    return AFxTLOSParams(**{"Delta_h": 30.0, "Delta_v": 30.0, **overrides})


def tvld_afxtlos_field_params(**overrides) -> TVLDAFxTLOSParams:
    """TVLD-AFxTLOS with the field-experiment table: Delta_max = 50 m, Delta_min = 30 m (both planes)."""
    base = {"Delta_h_max": 50.0, "Delta_h_min": 30.0, "Delta_v_max": 50.0, "Delta_v_min": 30.0}
    return TVLDAFxTLOSParams(**{**base, **overrides})


_PRESETS = {
    ("fxtlos", "simulation"): FxTLOSParams,
    ("afxtlos", "simulation"): AFxTLOSParams,
    ("tvld-afxtlos", "simulation"): TVLDAFxTLOSParams,
    ("fxtlos", "field"): fxtlos_field_params,
    ("afxtlos", "field"): afxtlos_field_params,
    ("tvld-afxtlos", "field"): tvld_afxtlos_field_params,
}


def paper_preset(law: str, table: str = "simulation", **overrides):
    """Params of ``law`` from the paper's ``"simulation"`` table (default) or ``"field"`` table."""
    try:
        factory = _PRESETS[(law, table)]
    except KeyError:
        laws = sorted({k[0] for k in _PRESETS})
        raise ConfigError("preset", f"no preset for law {law!r} / table {table!r}; laws {laws}, tables "
                          "['simulation', 'field']") from None
    return factory(**overrides)


def param_names(params_type) -> list[str]:
    """Field names of a params class (declaration order)."""
    return [f.name for f in fields(params_type)]


# ---------------------------------------------------------------------------------------------
# registration
# ---------------------------------------------------------------------------------------------

FXTLOS = register(
    GuidanceLaw(
        name="fxtlos",
        params_type=FxTLOSParams,
        kernel=fxtlos_kernel,
        description="fixed-time LOS with supplied crab angles (paper eqs. (23)-(24))",
        needs_crab=True,
    )
)

AFXTLOS = register(
    GuidanceLaw(
        name="afxtlos",
        params_type=AFxTLOSParams,
        kernel=afxtlos_kernel,
        description="adaptive fixed-time LOS, crab angles estimated with projection (paper)",
    )
)

TVLD_AFXTLOS = register(
    GuidanceLaw(
        name="tvld-afxtlos",
        params_type=TVLDAFxTLOSParams,
        kernel=tvld_afxtlos_kernel,
        description="AFxTLOS with exponential time-varying look-ahead distances (paper)",
    )
)
