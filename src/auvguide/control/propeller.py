"""Propeller setting: MSS's rpm ramp, or a speed PI loop that holds the paper's ~2 m/s.

**Ramp** (``RpmRampParams``, MSS ``SIMremus100``): every update ``n += dn`` if ``n < n_d``,
``n -= dn`` if ``n > n_d`` with ``dn = rate * dt``, then ``n = sat(n, n_max)``. With HEAD's
0.1 rpm per 0.05 s step (``rate_rpm_per_s = 2``) from 1000 rpm the sum never hits 1300 exactly,
so n chatters between about 1300.0 and 1300.1, as in MSS (reproduced on purpose).

**Speed PI** (``SpeedPIParams``): ``e = U_d - U_meas``,
``n_cmd = c_ff U_d + K_p e + K_i int(e)``, then the command is rate limited (``rate_rpm_per_s``) and
clamped to ``[n_min, n_max]``; the integral is frozen while the clamp holds against it (anti-windup).
``U_meas`` is the speed over ground ``|[u v w]|`` (``speed="U"``) or the surge ``u`` (``speed="u"``).
The feed-forward ``c_ff = 600 rpm/(m/s)`` comes from the open-loop steady speeds of the HEAD model
(1300 rpm -> 2.165 m/s, 1000 rpm -> 1.664 m/s, measured on the model).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from auvguide.control._validate import choice, finite, fix, nonneg, positive
from auvguide.core.errors import ConfigError
from auvguide.core.jit import njit

PROP_P_N = 9
PROP_RAMP = 0.0
PROP_SPEED_PI = 1.0
#: ramp layout:     ``[0, n_d, rate_rpm_per_s, n_max, 0, 0, 0, 0, 0]``
#: speed-PI layout: ``[1, U_d, K_p, K_i, c_ff, n_min, n_max, rate_rpm_per_s, speed_mode]``


@njit
def propeller_kernel(pp, n, n_int, u, U, dt):
    """Next propeller command ``(n_rpm, n_int)`` after one update of length ``dt`` (s)."""
    if pp[0] == PROP_SPEED_PI:
        U_meas = u if pp[8] != 0.0 else U
        e = pp[1] - U_meas
        n_cmd = pp[4] * pp[1] + pp[2] * e + pp[3] * n_int
        dn = pp[7] * dt
        if n_cmd > n + dn:
            n_new = n + dn
        elif n_cmd < n - dn:
            n_new = n - dn
        else:
            n_new = n_cmd
        clamped = False
        if n_new > pp[6]:
            n_new = pp[6]
            clamped = e > 0.0
        elif n_new < pp[5]:
            n_new = pp[5]
            clamped = e < 0.0
        if not clamped:
            n_int = n_int + dt * e
        return n_new, n_int
    dn = pp[2] * dt
    if n < pp[1]:
        n = n + dn
    elif n > pp[1]:
        n = n - dn
    if n > pp[3]:
        n = pp[3]
    elif n < -pp[3]:
        n = -pp[3]
    return n, n_int


@dataclass(frozen=True)
class RpmRampParams:
    """MSS ramp: start ``n0_rpm``, target ``n_d_rpm``, ``rate_rpm_per_s`` (HEAD 2 = 0.1 rpm/step at
    h = 0.05 s; 2024 demos 20 = 1 rpm/step), limit ``n_max_rpm`` (1525)."""

    n0_rpm: float = 1000.0
    n_d_rpm: float = 1300.0
    rate_rpm_per_s: float = 2.0
    n_max_rpm: float = 1525.0

    def __post_init__(self):
        fix(self, "n0_rpm", finite("n0_rpm", self.n0_rpm))
        fix(self, "n_d_rpm", finite("n_d_rpm", self.n_d_rpm))
        fix(self, "rate_rpm_per_s", positive("rate_rpm_per_s", self.rate_rpm_per_s))
        fix(self, "n_max_rpm", positive("n_max_rpm", self.n_max_rpm))

    @classmethod
    def mss_head(cls, **kw) -> "RpmRampParams":
        return cls(**kw)

    @classmethod
    def mss_2024(cls, **kw) -> "RpmRampParams":
        base = dict(rate_rpm_per_s=20.0)
        base.update(kw)
        return cls(**base)

    @property
    def n0(self) -> float:
        return self.n0_rpm

    def to_kernel(self) -> np.ndarray:
        v = np.zeros(PROP_P_N)
        v[:4] = [PROP_RAMP, self.n_d_rpm, self.rate_rpm_per_s, self.n_max_rpm]
        return v


@dataclass(frozen=True)
class SpeedPIParams:
    """Speed PI: ``U_d`` (m/s), ``K_p`` (rpm s/m), ``K_i`` (rpm/m), feed-forward ``c_ff``
    (rpm s/m), clamp ``[n_min_rpm, n_max_rpm]``, ``rate_rpm_per_s`` slew limit, start ``n0_rpm``,
    measured ``speed`` ``"U"`` (over ground) or ``"u"`` (surge)."""

    U_d: float = 2.0
    K_p: float = 300.0
    K_i: float = 60.0
    c_ff: float = 600.0
    n_min_rpm: float = 0.0
    n_max_rpm: float = 1525.0
    rate_rpm_per_s: float = 200.0
    n0_rpm: float = 0.0
    speed: str = "U"

    def __post_init__(self):
        fix(self, "U_d", nonneg("U_d", self.U_d))
        for name in ("K_p", "K_i", "c_ff", "n_min_rpm"):
            fix(self, name, nonneg(name, getattr(self, name)))
        fix(self, "n_max_rpm", positive("n_max_rpm", self.n_max_rpm))
        if self.n_min_rpm >= self.n_max_rpm:
            raise ConfigError("n_min_rpm", f"must be < n_max_rpm ({self.n_max_rpm}), got {self.n_min_rpm}")
        fix(self, "rate_rpm_per_s", positive("rate_rpm_per_s", self.rate_rpm_per_s))
        fix(self, "n0_rpm", finite("n0_rpm", self.n0_rpm))
        choice("speed", self.speed, ("U", "u"))

    @property
    def n0(self) -> float:
        return self.n0_rpm

    def to_kernel(self) -> np.ndarray:
        return np.array([PROP_SPEED_PI, self.U_d, self.K_p, self.K_i, self.c_ff, self.n_min_rpm, self.n_max_rpm,
                         self.rate_rpm_per_s, 1.0 if self.speed == "u" else 0.0])


class PropellerState(NamedTuple):
    """Propeller command ``n_rpm`` (rpm) and the speed-error integral ``n_int`` (m)."""

    n_rpm: float = 0.0
    n_int: float = 0.0


def propeller_step(params, state: PropellerState, dt: float, *, u: float = 0.0, U: float = 0.0) -> PropellerState:
    """Pure step of either propeller setting."""
    dt = positive("dt", dt)
    n, i = propeller_kernel(params.to_kernel(), float(state.n_rpm), float(state.n_int), finite("u", u), finite("U", U), dt)
    return PropellerState(float(n), float(i))
