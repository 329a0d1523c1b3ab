"""A linear Kalman filter on horizontal position and dead-reckoning velocity error.

State (local NED, SI): ``x = [n, e, c_n, c_e]``: horizontal position (m) and the correction (m/s)
to add to the dead-reckoned horizontal velocity (the net of a DVL bias, a heading bias, or the
current when the DVL tracks the water instead of the bottom; all look alike between fixes).

Prediction over ``dt`` with the measured NED velocity ``v_m`` (DVL body velocities rotated by the
compass attitude)::

    p+ = p + dt (v_m + c),    c+ = c
    F  = [[I, dt I], [0, I]],  Q = diag(q_p dt I, q_c dt I)

with ``q_p = pos_walk^2`` (m^2/s, the integrated white velocity noise) and ``q_c = bias_walk^2``
((m/s)^2/s, the drift of the correction). A GPS fix ``z`` (m, NED) with covariance ``R = sigma_gps^2 I``
is tested by its normalised innovation squared ``NIS = y^T S^-1 y`` (``y = z - H x``, ``S = H P H^T + R``,
``H = [I 0]``) against the chi-square quantile ``gate_chi2`` (2 degrees of freedom; 13.82 = 99.9 %):
above it the fix is *rejected* (it cannot be explained by the filter's own uncertainty and the GPS
noise: a multipath jump, a fix from the wrong antenna, a corrupted sentence that passed the checksum).
Accepted fixes update ``x`` and ``P`` (Joseph form, symmetric).

A fix that is ``delay_s`` old (receiver latency) is compared with the estimate of ``delay_s`` ago
(kept in a short history) and the correction is applied to the present state: exact for the
position part, since the prediction between then and now does not depend on the position.

**Spreading the correction.** The filter state jumps at an accepted fix by ``dp = K y`` (position part).
The position handed to the guidance is ``p_out = p + o`` with ``o = -sum_i dp_i max(0, 1 - (t - t_i) /
blend_s)``: each accepted correction ``dp_i`` (applied at ``t_i``) is taken out of the output at once
and then let in linearly over ``blend_s`` seconds, each on its own ramp. So the tracking errors the
guidance sees move by at most ``sum_i |dp_i| dt / blend_s`` per step instead of stepping by ``|dp|``.

**Reliability.** :meth:`NavFilter.quality` reports the position as *unreliable* while a correction
larger than ``blend_hold_m`` is being blended in (smaller ones, the filter's steady response to GPS
noise at the surface, are blended without a flag), for ``reject_hold_s`` after a rejected fix, and while
the filter's 1-sigma horizontal uncertainty exceeds ``max_sigma_m`` (no fix for long). The adaptive
guidance laws hold their estimates while it is unreliable (``freeze_unreliable``, guidance docs).

Why a small implementation and not ``filterpy``: the filter is four states and linear; the code is
shorter than the glue around a library object, it has no dependency, and the delayed-fix and
blending logic (the parts that matter here) would be written by hand either way.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from auvguide.core.errors import ConfigError, require_positive


COAST_STD = 0.5
"""Velocity error 1-sigma (m/s) assumed while coasting without a DVL velocity."""


@dataclass(frozen=True)
class NavFilterParams:
    """Parameters of :class:`NavFilter` (SI). Defaults: a DVL-aided AUV with a consumer GPS.

    Attributes:
        pos_walk: position random walk (m/sqrt(s)): white DR velocity noise integrated. 0.05 covers a
            DVL with 0.3 % of 1.5 m/s single-ping noise at 5 Hz with margin (typical datasheet value).
        bias_walk: random walk of the velocity correction (m/s/sqrt(s)), 1e-3.
        sigma_c0: initial 1-sigma of the velocity correction (m/s), 0.05: a 1 deg heading bias at
            1.5 m/s is 0.026 m/s, a DVL scale error of 0.5 % is 0.0075 m/s (typical datasheet values).
        sigma_p0: initial 1-sigma of the position (m), 3.
        sigma_gps: 1-sigma per axis of a GPS fix (m), 2.5 (a consumer receiver, about 3 m CEP;
            typical datasheet value).
        gate_chi2: rejection threshold on the NIS (2 dof); 13.82 = 99.9 % quantile.
        blend_s: time (s) over which an accepted correction is spread, 20.
        blend_hold_m: a correction larger than this (m) flags the position unreliable while it is
            blended in, 1.5 (at the surface with 1 Hz fixes of 2.5 m noise the filter's steady
            per-fix correction is about 0.3-0.7 m; a surfacing after minutes of dead reckoning moves
            it by metres).
        reject_hold_s: the position is flagged unreliable this long (s) after a rejected fix, 10.
        max_sigma_m: 1-sigma horizontal uncertainty (m) above which it is flagged unreliable, 20.
        delay_s: age (s) of a fix when it arrives (receiver latency), 0.
        history_s: how far back (s) the estimate history reaches for delayed fixes, 10.
    """

    pos_walk: float = 0.05
    bias_walk: float = 1e-3
    sigma_c0: float = 0.05
    sigma_p0: float = 3.0
    sigma_gps: float = 2.5
    gate_chi2: float = 13.82
    blend_s: float = 20.0
    blend_hold_m: float = 1.5
    reject_hold_s: float = 10.0
    max_sigma_m: float = 20.0
    delay_s: float = 0.0
    history_s: float = 10.0

    def __post_init__(self):
        for name in ("pos_walk", "bias_walk", "delay_s"):
            object.__setattr__(self, name, require_positive(name, getattr(self, name), allow_zero=True))
        for name in ("sigma_c0", "sigma_p0", "sigma_gps", "gate_chi2", "blend_s", "blend_hold_m",
                     "reject_hold_s", "max_sigma_m", "history_s"):
            object.__setattr__(self, name, require_positive(name, getattr(self, name)))
        if self.delay_s > self.history_s:
            raise ConfigError("delay_s", f"must be <= history_s = {self.history_s}, got {self.delay_s}")


class FixResult(NamedTuple):
    """What :meth:`NavFilter.fix` did: ``accepted``, the NIS, the innovation (m, NED) and the
    position correction applied to the filter state (m; zeros when rejected)."""

    accepted: bool
    nis: float
    innovation: tuple[float, float]
    correction: tuple[float, float]


class NavQuality(NamedTuple):
    """Reliability of the position handed to the guidance. ``reason``: ``ok``, ``blending``,
    ``rejected_fix``, ``uncertain``; ``sigma_m``: 1-sigma horizontal uncertainty (m);
    ``offset_m``: the corrections still being blended in (m, ``|o|``)."""

    reliable: bool
    reason: str
    sigma_m: float
    offset_m: float


class NavFilter:
    """The filter (module docstring). Explicit state: ``x`` (4), ``P`` (4 x 4), the corrections being
    blended in (and their offset ``o``, 2), time ``t`` (s). Not thread-safe (one owner, the navigation loop)."""

    def __init__(self, params: NavFilterParams | None = None, p0=(0.0, 0.0), t0: float = 0.0):
        self.params = params if params is not None else NavFilterParams()
        p = self.params
        self.x = np.array([float(p0[0]), float(p0[1]), 0.0, 0.0])
        self.P = np.diag([p.sigma_p0 ** 2, p.sigma_p0 ** 2, p.sigma_c0 ** 2, p.sigma_c0 ** 2])
        self.o = np.zeros(2)
        self._ramps: list[tuple[float, float, float]] = []  # (dp_n, dp_e, t applied) being ramped out
        self.t = float(t0)
        self.t_last_reject = -math.inf
        self.t_last_fix = -math.inf
        self.n_accepted = 0
        self.n_rejected = 0
        self._v_last = np.zeros(2)
        self._hist: deque[tuple[float, float, float]] = deque()
        self._push()

    # -- prediction ------------------------------------------------------------------------------
    def predict(self, dt: float, v_ned) -> None:
        """Advance by ``dt`` (s) with the measured horizontal NED velocity ``v_ned`` (m/s). ``None`` or
        non-finite (no bottom lock): the last valid measured velocity is used and the position
        uncertainty grows by an extra ``coast_std`` (0.5 m/s) velocity error."""
        if not (dt > 0 and math.isfinite(dt)):
            raise ConfigError("dt", f"must be finite and > 0, got {dt!r}")
        p = self.params
        if v_ned is None or not (math.isfinite(v_ned[0]) and math.isfinite(v_ned[1])):
            v = self._v_last
            q_extra = COAST_STD ** 2
        else:
            v = np.array([float(v_ned[0]), float(v_ned[1])])
            self._v_last = v
            q_extra = 0.0
        x = self.x
        x[0:2] += dt * (v + x[2:4])
        F = np.eye(4)
        F[0, 2] = F[1, 3] = dt
        q_p = p.pos_walk ** 2 * dt + q_extra * dt * dt
        Q = np.diag([q_p, q_p, p.bias_walk ** 2 * dt, p.bias_walk ** 2 * dt])
        self.P = F @ self.P @ F.T + Q
        self.t += dt
        self._update_offset()
        self._push()

    def _update_offset(self) -> None:
        """``o = -sum_i dp_i max(0, 1 - (t - t_i) / blend_s)``: each correction ramps out on its own."""
        b = self.params.blend_s
        self._ramps = [r for r in self._ramps if self.t - r[2] < b - 1e-12]
        o = np.zeros(2)
        for dn, de, ti in self._ramps:
            w = 1.0 - (self.t - ti) / b
            o[0] -= dn * w
            o[1] -= de * w
        self.o = o

    def _push(self) -> None:
        self._hist.append((self.t, self.x[0], self.x[1]))
        while self._hist and self._hist[0][0] < self.t - self.params.history_s - 1e-9:
            self._hist.popleft()

    def _position_at(self, t: float) -> np.ndarray:
        """Filter position estimate at time ``t`` (linear interpolation in the history)."""
        h = self._hist
        if t >= h[-1][0]:
            return np.array(h[-1][1:])
        if t <= h[0][0]:
            return np.array(h[0][1:])
        for (t0, n0, e0), (t1, n1, e1) in zip(h, list(h)[1:]):
            if t0 <= t <= t1:
                w = 0.0 if t1 == t0 else (t - t0) / (t1 - t0)
                return np.array([n0 + w * (n1 - n0), e0 + w * (e1 - e0)])
        return np.array(h[-1][1:])

    # -- correction ------------------------------------------------------------------------------
    def fix(self, z, sigma: float | None = None) -> FixResult:
        """A GPS fix ``z = (n, e)`` (m, NED) that is ``params.delay_s`` old, 1-sigma ``sigma`` (m,
        default ``params.sigma_gps``). Gated by the NIS; accepted fixes are blended in."""
        p = self.params
        zf = np.array([float(z[0]), float(z[1])])
        if not np.all(np.isfinite(zf)):
            raise ConfigError("fix", f"must be a finite (n, e) in m, got {z!r}")
        s = p.sigma_gps if sigma is None else require_positive("sigma", sigma)
        ref = self._position_at(self.t - p.delay_s) if p.delay_s > 0 else self.x[0:2]
        y = zf - ref
        S = self.P[0:2, 0:2] + s * s * np.eye(2)
        Sinv = np.linalg.inv(S)
        nis = float(y @ Sinv @ y)
        if not (nis <= p.gate_chi2):
            self.t_last_reject = self.t
            self.n_rejected += 1
            return FixResult(False, nis, (float(y[0]), float(y[1])), (0.0, 0.0))
        K = self.P[:, 0:2] @ Sinv  # 4 x 2
        dx = K @ y
        self.x += dx
        IKH = np.eye(4)
        IKH[:, 0:2] -= K
        self.P = IKH @ self.P @ IKH.T + (s * s) * (K @ K.T)
        self.P = 0.5 * (self.P + self.P.T)
        # keep the output where it was; ramp this correction out over blend_s
        self._ramps.append((float(dx[0]), float(dx[1]), self.t))
        self._update_offset()
        self.t_last_fix = self.t
        self.n_accepted += 1
        # the history moves with the state (a later delayed fix compares with the corrected track)
        self._hist = deque((t, n + dx[0], e + dx[1]) for t, n, e in self._hist)
        return FixResult(True, nis, (float(y[0]), float(y[1])), (float(dx[0]), float(dx[1])))

    def reset(self, p, t: float | None = None) -> None:
        """Put the position at ``p`` (e.g. the first fix), covariance back to its initial value."""
        pr = self.params
        self.x[0:2] = (float(p[0]), float(p[1]))
        self.P[0:2, :] = 0.0
        self.P[:, 0:2] = 0.0
        self.P[0, 0] = self.P[1, 1] = pr.sigma_p0 ** 2
        self.o = np.zeros(2)
        self._ramps = []
        if t is not None:
            self.t = float(t)
        self._hist.clear()
        self._push()

    # -- outputs ---------------------------------------------------------------------------------
    @property
    def position(self) -> tuple[float, float]:
        """The filter's best estimate (m, NED): the state, corrections applied at once."""
        return float(self.x[0]), float(self.x[1])

    @property
    def output(self) -> tuple[float, float]:
        """The position handed to the guidance (m, NED): the estimate plus the offset being blended out."""
        return float(self.x[0] + self.o[0]), float(self.x[1] + self.o[1])

    @property
    def correction(self) -> tuple[float, float]:
        """Velocity correction estimate ``c`` (m/s, NED)."""
        return float(self.x[2]), float(self.x[3])

    @property
    def sigma_m(self) -> float:
        """1-sigma horizontal position uncertainty (m): sqrt of the trace of the position block."""
        return math.sqrt(max(0.0, self.P[0, 0] + self.P[1, 1]))

    def quality(self) -> NavQuality:
        p = self.params
        off = float(math.hypot(self.o[0], self.o[1]))
        sig = self.sigma_m
        if any(math.hypot(dn, de) > p.blend_hold_m for dn, de, _ in self._ramps):
            return NavQuality(False, "blending", sig, off)
        if self.t - self.t_last_reject < p.reject_hold_s:
            return NavQuality(False, "rejected_fix", sig, off)
        if sig > p.max_sigma_m:
            return NavQuality(False, "uncertain", sig, off)
        return NavQuality(True, "ok", sig, off)


def body_to_ned_horizontal(u: float, v: float, w: float, phi: float, theta: float, psi: float) -> tuple[float, float]:
    """Horizontal NED velocity (m/s) of body velocities ``(u, v, w)`` at zyx Euler angles (rad)."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    vn = cpsi * cth * u + (cpsi * sth * sphi - spsi * cphi) * v + (spsi * sphi + cpsi * cphi * sth) * w
    ve = spsi * cth * u + (cpsi * cphi + sphi * sth * spsi) * v + (spsi * sth * cphi - cpsi * sphi) * w
    return vn, ve


def rzyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """Rotation matrix body -> NED of zyx Euler angles (rad), Fossen (2021) eq. (2.18)."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    return np.array([
        [cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth],
        [spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi],
        [-sth, cth * sphi, cth * cphi],
    ])
