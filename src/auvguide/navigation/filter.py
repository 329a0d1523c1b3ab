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

**One implementation.** The math lives in small compiled kernels (:mod:`auvguide.navigation.kernels`)
on one flat state vector; :class:`NavFilter` is a thin owner of that vector, and the closed-loop
simulator runs the same kernels inside its compiled loop, so the backseat, the ROS nodes, the
simulated frontseat and the simulator share one filter.

Why a small implementation and not ``filterpy``: the filter is four states and linear; the code is
shorter than the glue around a library object, it has no dependency, and the delayed-fix and
blending logic (the parts that matter here) would be written by hand either way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from auvguide.core.errors import ConfigError, require_positive
from auvguide.navigation import kernels as K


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

    def to_kernel(self) -> np.ndarray:
        """The kernels' params vector (layout ``auvguide.navigation.kernels.P_*``; ``COAST_STD`` last)."""
        return np.array([self.pos_walk, self.bias_walk, self.sigma_c0, self.sigma_p0, self.sigma_gps,
                         self.gate_chi2, self.blend_s, self.blend_hold_m, self.reject_hold_s, self.max_sigma_m,
                         self.delay_s, self.history_s, COAST_STD], dtype=np.float64)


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
    """The filter (module docstring). Explicit state: one float64 vector (``x`` (4), ``P`` (4 x 4),
    the corrections being blended in and their offset ``o`` (2), time ``t`` (s), the delayed-fix
    history; layout in :mod:`auvguide.navigation.kernels`), stepped by the compiled kernels the
    closed-loop simulator also runs. The ramp and history arrays have a fixed capacity; the vector
    is regrown (copied) before a step that could fill one, so nothing is ever dropped.
    Not thread-safe (one owner, the navigation loop)."""

    def __init__(self, params: NavFilterParams | None = None, p0=(0.0, 0.0), t0: float = 0.0):
        self.params = params if params is not None else NavFilterParams()
        self._pv = self.params.to_kernel()
        self._st = K.new_state(self._pv, float(p0[0]), float(p0[1]), float(t0), 16, 64)
        self._out = np.zeros(K.FIX_N)

    # -- state views (the vector is the state; these are views into it) -------------------------
    @property
    def state(self) -> np.ndarray:
        """The state vector (layout ``auvguide.navigation.kernels.S_*``)."""
        return self._st

    @property
    def x(self) -> np.ndarray:
        """``[n, e, c_n, c_e]`` (m, m/s): a view into the state."""
        return self._st[K.S_X:K.S_X + 4]

    @property
    def P(self) -> np.ndarray:
        """Covariance (4 x 4): a view into the state."""
        return self._st[K.S_P:K.S_P + 16].reshape(4, 4)

    @P.setter
    def P(self, value) -> None:
        self._st[K.S_P:K.S_P + 16] = np.asarray(value, dtype=float).reshape(16)

    @property
    def o(self) -> np.ndarray:
        """Offset being blended out of the output (m, NED): a view into the state."""
        return self._st[K.S_O:K.S_O + 2]

    @property
    def t(self) -> float:
        return float(self._st[K.S_T])

    @t.setter
    def t(self, value: float) -> None:
        self._st[K.S_T] = float(value)

    @property
    def t_last_reject(self) -> float:
        return float(self._st[K.S_T_REJECT])

    @property
    def t_last_fix(self) -> float:
        return float(self._st[K.S_T_FIX])

    @property
    def n_accepted(self) -> int:
        return int(self._st[K.S_N_ACC])

    @property
    def n_rejected(self) -> int:
        return int(self._st[K.S_N_REJ])

    @property
    def ramps(self) -> list[tuple[float, float, float]]:
        """The corrections being ramped out: ``(dp_n, dp_e, t applied)``, oldest first."""
        st = self._st
        return [(float(st[K.S_HDR + 3 * j]), float(st[K.S_HDR + 3 * j + 1]), float(st[K.S_HDR + 3 * j + 2]))
                for j in range(int(st[K.S_NR]))]

    # -- prediction ------------------------------------------------------------------------------
    def predict(self, dt: float, v_ned) -> None:
        """Advance by ``dt`` (s) with the measured horizontal NED velocity ``v_ned`` (m/s). ``None`` or
        non-finite (no bottom lock): the last valid measured velocity is used and the position
        uncertainty grows by an extra ``coast_std`` (0.5 m/s) velocity error."""
        if not (dt > 0 and math.isfinite(dt)):
            raise ConfigError("dt", f"must be finite and > 0, got {dt!r}")
        if v_ned is None:
            vn = ve = math.nan
        else:
            vn, ve = float(v_ned[0]), float(v_ned[1])
        st = self._st
        if st[K.S_HN] >= st[K.S_HCAP]:
            self._st = st = K.regrow(st, int(st[K.S_RCAP]), 2 * int(st[K.S_HCAP]))
        K.nav_predict_kernel(st, self._pv, float(dt), vn, ve)

    def _position_at(self, t: float) -> np.ndarray:
        """Filter position estimate at time ``t`` (linear interpolation in the history)."""
        return np.array(K.nav_position_at_kernel(self._st, float(t)))

    # -- correction ------------------------------------------------------------------------------
    def fix(self, z, sigma: float | None = None) -> FixResult:
        """A GPS fix ``z = (n, e)`` (m, NED) that is ``params.delay_s`` old, 1-sigma ``sigma`` (m,
        default ``params.sigma_gps``). Gated by the NIS; accepted fixes are blended in."""
        p = self.params
        zn, ze = float(z[0]), float(z[1])
        if not (math.isfinite(zn) and math.isfinite(ze)):
            raise ConfigError("fix", f"must be a finite (n, e) in m, got {z!r}")
        s = p.sigma_gps if sigma is None else require_positive("sigma", sigma)
        st = self._st
        if st[K.S_NR] >= st[K.S_RCAP]:
            self._st = st = K.regrow(st, 2 * int(st[K.S_RCAP]), int(st[K.S_HCAP]))
        out = self._out
        acc = bool(K.nav_fix_kernel(st, self._pv, zn, ze, float(s), out))
        return FixResult(acc, float(out[K.F_NIS]), (float(out[K.F_INNOV]), float(out[K.F_INNOV + 1])),
                         (float(out[K.F_CORR]), float(out[K.F_CORR + 1])))

    def reset(self, p, t: float | None = None) -> None:
        """Put the position at ``p`` (e.g. the first fix), covariance back to its initial value."""
        K.nav_reset_kernel(self._st, self._pv, float(p[0]), float(p[1]), math.nan if t is None else float(t))

    # -- outputs ---------------------------------------------------------------------------------
    @property
    def position(self) -> tuple[float, float]:
        """The filter's best estimate (m, NED): the state, corrections applied at once."""
        return float(self._st[K.S_X]), float(self._st[K.S_X + 1])

    @property
    def output(self) -> tuple[float, float]:
        """The position handed to the guidance (m, NED): the estimate plus the offset being blended out."""
        st = self._st
        return float(st[K.S_X] + st[K.S_O]), float(st[K.S_X + 1] + st[K.S_O + 1])

    @property
    def correction(self) -> tuple[float, float]:
        """Velocity correction estimate ``c`` (m/s, NED)."""
        return float(self._st[K.S_X + 2]), float(self._st[K.S_X + 3])

    @property
    def sigma_m(self) -> float:
        """1-sigma horizontal position uncertainty (m): sqrt of the trace of the position block."""
        return float(K.nav_sigma_kernel(self._st))

    def quality(self) -> NavQuality:
        code, sig, off = K.nav_quality_kernel(self._st, self._pv)
        return NavQuality(int(code) == K.Q_OK, K.QUALITY_REASONS[int(code)], float(sig), float(off))


def body_to_ned_horizontal(u: float, v: float, w: float, phi: float, theta: float, psi: float) -> tuple[float, float]:
    """Horizontal NED velocity (m/s) of body velocities ``(u, v, w)`` at zyx Euler angles (rad): the
    simulator's compiled :func:`~auvguide.navigation.kernels.body_to_ned_kernel`, so both dead-reckon alike."""
    vn, ve = K.body_to_ned_kernel(float(u), float(v), float(w), float(phi), float(theta), float(psi))
    return float(vn), float(ve)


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
