"""Metric primitives: pure functions over 1-D arrays (no plotting, no I/O, no state).

Every function takes array-likes, returns a Python ``float`` and raises
:class:`~auvguide.core.errors.ConfigError` for empty or mismatched inputs. NaN entries propagate
(a NaN sample gives a NaN metric), so a diverged run cannot look good by accident. Means are over
samples, which is the time average when the samples are equally spaced (``SimulationResult``
channels are: one sample every ``record_every`` base steps).

Angles are in rad; differences of angles are wrapped with :func:`auvguide.core.angles.wrap`
(``[-pi, pi)``) wherever ``angular=True`` or the name says so.
"""

from __future__ import annotations

import math

import numpy as np

from auvguide.core.angles import wrap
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


def _pair(name_a: str, a, name_b: str, b, *, min_len: int = 1) -> tuple[np.ndarray, np.ndarray]:
    x = _vec(name_a, a, min_len=min_len)
    y = _vec(name_b, b, min_len=min_len)
    if x.shape != y.shape:
        raise ConfigError(name_b, f"length {y.size} differs from {name_a}'s {x.size}")
    return x, y


def rmse(e) -> float:
    """Root-mean-square of the error samples ``e``: ``sqrt(mean(e^2))`` (unit of ``e``)."""
    x = _vec("e", e)
    return float(np.sqrt(np.mean(x * x)))


def mae(e) -> float:
    """Mean absolute error ``mean(|e|)`` (unit of ``e``)."""
    return float(np.mean(np.abs(_vec("e", e))))


def max_abs(e) -> float:
    """Maximum absolute error ``max(|e|)`` (unit of ``e``); NaN if any sample is NaN."""
    x = _vec("e", e)
    return float(np.max(np.abs(x))) if not np.any(np.isnan(x)) else math.nan


def rms(x) -> float:
    """Root-mean-square value of a signal, ``sqrt(mean(x^2))`` (same as :func:`rmse`)."""
    a = _vec("x", x)
    return float(np.sqrt(np.mean(a * a)))


def settling_time(t, e, threshold: float) -> float:
    """First sample time after which ``|e|`` stays strictly below ``threshold`` to the last sample.

    Returns ``t[i]`` for the smallest ``i`` with ``|e[j]| < threshold`` for every ``j >= i``:
    ``t[0]`` if the error is below the threshold throughout, NaN if it is not below at the last
    sample (never settled). NaN samples count as not settled. For a continuous error the true
    settling instant lies in ``(t[i-1], t[i]]``: the result is late by less than one sample.
    The time is on the signal's own clock (s), not relative to ``t[0]``.
    """
    tt, x = _pair("t", t, "e", e)
    thr = float(threshold)
    if not (math.isfinite(thr) and thr > 0.0):
        raise ConfigError("threshold", f"must be finite and > 0, got {threshold!r}")
    outside = ~(np.abs(x) < thr)
    if not np.any(outside):
        return float(tt[0])
    last = int(np.flatnonzero(outside)[-1])
    if last == x.size - 1:
        return math.nan
    return float(tt[last + 1])


def angle_error(est, true) -> np.ndarray:
    """Wrapped difference ``wrap(est - true)`` (rad), elementwise."""
    a, b = _pair("est", est, "true", true)
    return wrap(a - b)


def angle_rmse_deg(est, true) -> float:
    """RMSE in degrees of an angle estimate against the true angle (both rad), differences wrapped."""
    return float(np.degrees(rmse(angle_error(est, true))))


def _diff(x: np.ndarray, angular: bool) -> np.ndarray:
    d = np.diff(x)
    return wrap(d) if angular else d


def total_variation(x, *, angular: bool = False) -> float:
    """Total variation ``sum |x[k+1] - x[k]|`` (unit of ``x``); differences wrapped if ``angular``.

    A measure of control effort that does not depend on the signal's offset (e.g. the path
    azimuth in ``psi_d``). One sample gives 0.
    """
    a = _vec("x", x)
    return float(np.sum(np.abs(_diff(a, angular))))


def rms_rate(t, x, *, angular: bool = False) -> float:
    """RMS of the finite-difference rate ``(x[k+1] - x[k]) / (t[k+1] - t[k])`` (unit of x per s).

    Differences of ``x`` are wrapped if ``angular``. Needs two samples and increasing ``t``.
    """
    tt, a = _pair("t", t, "x", x, min_len=2)
    dt = np.diff(tt)
    if not np.all(dt > 0):
        raise ConfigError("t", "must be strictly increasing")
    rate = _diff(a, angular) / dt
    return float(np.sqrt(np.mean(rate * rate)))


__all__ = [
    "rmse",
    "mae",
    "max_abs",
    "rms",
    "settling_time",
    "angle_error",
    "angle_rmse_deg",
    "total_variation",
    "rms_rate",
]
