"""Control-effort and energy metrics: pure functions over sampled signals (no plotting, no I/O).

Definitions (``docs/metrics.md``, "Effort and energy"):

* :func:`fin_activity`: ``integral |d delta / dt| dt`` of a fin angle (rad). For a sampled signal
  this is exactly the sum of the absolute sample-to-sample changes (a piecewise-linear signal
  through the samples has that integral), so it does not depend on how the derivative is estimated.
* :func:`saturation_time`: time (s) during which ``|delta| >= limit`` (within a relative ``1e-9``),
  each sample standing for the interval to the next one (the commands are held between autopilot
  ticks, zero-order hold); the last sample stands for the mean sample interval.
* :func:`propeller_thrust_torque`: thrust ``T`` (N) and torque ``Q`` (N m) of the REMUS 100
  propeller model of MSS ``remus100.m`` (linear ``K_T(J)``, ``K_Q(J)`` of a Wageningen B-series
  propeller, Allen et al. 2000): for ``n > 0``,
  ``T = rho D^4 (K_T0 |n| n + (K_Tmax - K_T0) / J_max (V_a / D) |n|)`` and ``Q`` the same with
  ``D^5`` and ``K_Q``; ``n`` in rev/s after the model's saturation at ``n_max``; ``V_a = 0.944 U``
  (MSS: the ground speed U; with ``propeller_relative_speed`` the speed through the water).
* :func:`propulsive_energy`: ``integral (1 - t) T u_r dt`` (J): the thrust the model applies to
  the hull (thrust deduction ``t = 0.1``) times the surge speed through the water ``u_r``.
* :func:`shaft_energy`: ``integral 2 pi n Q dt`` (J): the power the propeller absorbs from its shaft.
  The ratio propulsive / shaft energy is the propulsive efficiency of the model along the run
  (the hull and open-water efficiencies combined; motor and gearbox losses are not modelled).

Integrals use the same zero-order hold as :func:`saturation_time` (rectangles from each sample to
the next). NaN samples propagate to NaN results.
"""

from __future__ import annotations

import math

import numpy as np

from auvguide.core.errors import ConfigError


def _vec(name: str, x, *, min_len: int = 1) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        a = a.reshape(1)
    if a.ndim != 1:
        raise ConfigError(name, f"must be 1-D, got shape {a.shape}")
    if a.size < min_len:
        raise ConfigError(name, f"needs at least {min_len} sample(s), got {a.size}")
    return a


def _same(name: str, a: np.ndarray, ref: np.ndarray) -> None:
    if a.shape != ref.shape:
        raise ConfigError(name, f"has {a.size} samples, 't' has {ref.size}")


def hold_weights(t) -> np.ndarray:
    """Interval (s) each sample stands for under a zero-order hold: ``t[i+1] - t[i]``, and the
    mean interval for the last sample (a single sample: 0)."""
    ts = _vec("t", t)
    if ts.size == 1:
        return np.zeros(1)
    dt = np.diff(ts)
    if not np.all(dt > 0):
        raise ConfigError("t", "must be strictly increasing")
    return np.append(dt, (ts[-1] - ts[0]) / (ts.size - 1))


def fin_activity(delta) -> float:
    """``integral |d delta/dt| dt`` (rad) of a sampled fin angle: ``sum |delta[i+1] - delta[i]|``."""
    d = _vec("delta", delta)
    return float(np.sum(np.abs(np.diff(d)))) if d.size > 1 else 0.0


def saturation_time(t, delta, limit: float, *, rel_tol: float = 1e-9) -> float:
    """Time (s) with ``|delta| >= limit (1 - rel_tol)`` (zero-order hold between samples)."""
    ts = _vec("t", t)
    d = _vec("delta", delta)
    _same("delta", d, ts)
    lim = float(limit)
    if not (math.isfinite(lim) and lim > 0):
        raise ConfigError("limit", f"must be finite and > 0 (rad), got {limit!r}")
    if np.any(np.isnan(d)):
        return math.nan
    w = hold_weights(ts)
    return float(np.sum(w[np.abs(d) >= lim * (1.0 - rel_tol)]))


def propeller_thrust_torque(n_rpm, V_a, vehicle=None) -> tuple[np.ndarray, np.ndarray]:
    """Thrust ``T`` (N) and torque ``Q`` (N m) of the REMUS 100 propeller at ``n_rpm`` (rpm, the
    command; saturated at the model's ``n_max``) and advance speed ``V_a`` (m/s), element-wise.
    ``vehicle``: :class:`~auvguide.vehicles.remus100.Remus100Params` (default MSS HEAD)."""
    from auvguide.vehicles import remus100 as R

    veh = vehicle if vehicle is not None else R.Remus100Params()
    if not isinstance(veh, R.Remus100Params):
        raise ConfigError("vehicle", f"must be Remus100Params, got {type(veh).__name__}")
    return thrust_torque_kernel_params(n_rpm, V_a, veh.to_kernel())


def thrust_torque_kernel_params(n_rpm, V_a, P) -> tuple[np.ndarray, np.ndarray]:
    """:func:`propeller_thrust_torque` with the model's parameter vector ``P`` (``to_kernel()``)."""
    from auvguide.vehicles import remus100 as R

    n = np.asarray(n_rpm, dtype=float)
    va = np.asarray(V_a, dtype=float)
    if n.shape != va.shape:
        raise ConfigError("V_a", f"shape {va.shape} differs from n_rpm's {n.shape}")
    nmax = P[R.P_NMAX]
    n_p = np.clip(n, -nmax, nmax) / 60.0
    rho, D = P[R.P_RHO], P[R.P_DP]
    slope_t = (P[R.P_KTMAX] - P[R.P_KT0]) / P[R.P_JAMAX] * (va / D) * np.abs(n_p)
    slope_q = (P[R.P_KQMAX] - P[R.P_KQ0]) / P[R.P_JAMAX] * (va / D) * np.abs(n_p)
    pos = n_p > 0.0
    T = rho * P[R.P_DP4] * (P[R.P_KT0] * np.abs(n_p) * n_p + np.where(pos, slope_t, 0.0))
    Q = rho * P[R.P_DP5] * (P[R.P_KQ0] * np.abs(n_p) * n_p + np.where(pos, slope_q, 0.0))
    return T, Q


def propulsive_energy(t, thrust, u_r, thrust_deduction: float = 0.1) -> float:
    """``integral (1 - t_d) T u_r dt`` (J): applied thrust times surge speed through the water."""
    ts = _vec("t", t)
    T = _vec("thrust", thrust)
    u = _vec("u_r", u_r)
    _same("thrust", T, ts)
    _same("u_r", u, ts)
    td = float(thrust_deduction)
    if not (math.isfinite(td) and 0.0 <= td < 1.0):
        raise ConfigError("thrust_deduction", f"must be in [0, 1), got {thrust_deduction!r}")
    return float(np.sum(hold_weights(ts) * (1.0 - td) * T * u))


def shaft_energy(t, n_rpm, torque) -> float:
    """``integral 2 pi n Q dt`` (J) with ``n`` in rev/s (``n_rpm / 60``) and ``Q`` in N m."""
    ts = _vec("t", t)
    n = _vec("n_rpm", n_rpm)
    Q = _vec("torque", torque)
    _same("n_rpm", n, ts)
    _same("torque", Q, ts)
    return float(np.sum(hold_weights(ts) * 2.0 * math.pi * (n / 60.0) * Q))


def water_relative_velocity(u, v, w, psi, Vc, betaVc, w_c) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Body velocities through the water ``(u_r, v_r, w_r)`` (m/s) as the REMUS model forms them:
    ``u_c = Vc cos(betaVc - psi)``, ``v_c = Vc sin(betaVc - psi)``, heave ``w_c``."""
    psi = np.asarray(psi, dtype=float)
    Vc = np.asarray(Vc, dtype=float)
    b = np.asarray(betaVc, dtype=float) - psi
    return (np.asarray(u, dtype=float) - Vc * np.cos(b), np.asarray(v, dtype=float) - Vc * np.sin(b),
            np.asarray(w, dtype=float) - np.asarray(w_c, dtype=float))


__all__ = [
    "fin_activity",
    "saturation_time",
    "hold_weights",
    "propeller_thrust_torque",
    "propulsive_energy",
    "shaft_energy",
    "water_relative_velocity",
]
