"""Waypoint switching policies. A switcher owns the active segment; guidance laws never switch.

Contract of a switching policy (checked by ``tests/paths/test_switching*.py``):

1. A policy is a frozen dataclass validated in ``__post_init__`` (``R`` finite and > 0, ConfigError
   naming the field). ``policy.validate_for(waypoints)`` additionally raises ``ConfigError("R", ...)``
   when ``R`` is not smaller than the shortest segment (as MSS ``ALOS3D`` does); the
   :class:`WaypointSwitcher` calls it.
2. ``policy.to_kernel()`` returns the float64 vector (layout ``SW_*`` below) read by
   :func:`switch_kernel`.
3. ``switch_kernel(sw, wpts, k, pending, x, y, z) -> (k_new, pending_new)``: ``k`` is the index of the
   active segment's start waypoint (0-based), ``pending`` (0/1) a switch decided on an earlier call and
   not yet applied (delayed policies only). The returned ``k_new`` is the segment to use for **this**
   call's guidance command. The index never decreases and grows by at most one per call (no
   waypoint is ever skipped). ``k == N-1`` is the extension past the last waypoint: the path is
   completed and no further switch happens.
4. ``segment_kernel(wpts, k, seg)`` (from :mod:`auvguide.paths.waypoints`) fills the active segment.

Policies (``R`` = acceptance radius, m; ``p`` = vehicle position; ``p_{k+1}`` = end of the active
segment; ``x_e`` = along-track error on the active segment; ``L_k`` = its 3-D length):

=========================  ============================================  =========  ==============
policy                     switch when                                   applied    source
=========================  ============================================  =========  ==============
``AcceptanceSphere``       ``|p - p_{k+1}| <= R``                        this call  paper eq. (40)
``AcceptanceCircle``       horizontal distance ``<= R``                  this call  docs/reproduction.md (acceptance rule)
``MssAcceptanceSphere``    ``|p - p_{k+1}| < R``                         next call  MSS ``GNC/ALOS3D.m``
``PassedEnd``              ``x_e >= L_k - R``                            this call  MSS ``ALOSpsi`` style
``SphereOrPassedEnd``      sphere ``<= R`` OR ``x_e >= L_k - R_pass``    this call  fallback
``CircleOrPassedEnd``      circle ``<= R`` OR ``x_e >= L_k - R_pass``    this call  fallback
=========================  ============================================  =========  ==============

The "OR passed the end" fallbacks keep a vehicle that misses the sphere from orbiting a waypoint
forever (with MSS's sphere alone it follows the old segment past its end for ever). ``R_pass``
(default 0: the vehicle crossed the plane through ``p_{k+1}`` normal to the segment) must differ
from ``R``: with ``R_pass = R`` the sphere test adds nothing, since ``|p - p_{k+1}| <= R`` implies
``x_e >= L_k - R``.

MSS's ALOSpsi itself switches on ``L_k - x_e < R`` applied on the next call; ``PassedEnd`` uses
``x_e >= L_k - R`` in the same call, the form the project chose (`docs/guidance.md`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np

from auvguide.core.errors import ConfigError
from auvguide.core.jit import njit
from auvguide.paths.segment import Segment, path_angles_kernel
from auvguide.paths.waypoints import Waypoints, segment_kernel

__all__ = [
    "SW_SPHERE",
    "SW_CIRCLE",
    "SW_ALONG",
    "SW_R",
    "SW_R_PASS",
    "SW_STRICT",
    "SW_DELAYED",
    "SW_N",
    "switch_kernel",
    "switch_table_kernel",
    "segment_table",
    "switch_condition_kernel",
    "segment_kernel",
    "SwitchingPolicy",
    "AcceptanceSphere",
    "AcceptanceCircle",
    "MssAcceptanceSphere",
    "PassedEnd",
    "SphereOrPassedEnd",
    "CircleOrPassedEnd",
    "POLICIES",
    "POLICY_ALIASES",
    "make_policy",
    "SwitchState",
    "SwitchUpdate",
    "WaypointSwitcher",
]

# Kernel layout of a policy (float64 vector of length SW_N).
SW_SPHERE = 0  # 1.0: test the 3-D distance to the next waypoint against R
SW_CIRCLE = 1  # 1.0: test the horizontal (north-east) distance against R
SW_ALONG = 2  # 1.0: test "passed the end": x_e >= L_k - R_pass
SW_R = 3  # acceptance radius R (m)
SW_R_PASS = 4  # along-track margin R_pass (m)
SW_STRICT = 5  # 1.0: distance < R (MSS); 0.0: distance <= R (paper)
SW_DELAYED = 6  # 1.0: a switch decided in this call takes effect on the next call (MSS)
SW_N = 7


# Per-segment geometry of the along-track test (float64 table of N-1 rows, columns GEO_*): what
# "passed the end" needs of segment k, computed once per run by a loop instead of on every call.
GEO_CH = 0  # cos(pi_h)
GEO_SH = 1  # sin(pi_h)
GEO_CV = 2  # cos(pi_v)
GEO_SV = 3  # sin(pi_v)
GEO_L = 4  # 3-D length L_k (m)
GEO_N = 5

# the table of "no table": the geometry is computed on each call
_NO_TABLE = np.zeros((0, GEO_N))


@njit
def segment_geometry_kernel(wpts, k):
    """``(cos pi_h, sin pi_h, cos pi_v, sin pi_v, L_k)`` of the real segment ``k`` of ``wpts``."""
    x0 = wpts[k, 0]
    y0 = wpts[k, 1]
    z0 = wpts[k, 2]
    x1 = wpts[k + 1, 0]
    y1 = wpts[k + 1, 1]
    z1 = wpts[k + 1, 2]
    pi_h, pi_v = path_angles_kernel(x0, y0, z0, x1, y1, z1)
    L = math.sqrt((x1 - x0) ** 2 + (y1 - y0) ** 2 + (z1 - z0) ** 2)
    return math.cos(pi_h), math.sin(pi_h), math.cos(pi_v), math.sin(pi_v), L


@njit
def segment_table_kernel(wpts, geo):
    """Fill ``geo`` (``N-1`` x ``GEO_N``) with :func:`segment_geometry_kernel` of every real segment."""
    for k in range(wpts.shape[0] - 1):
        ch, sh, cv, sv, L = segment_geometry_kernel(wpts, k)
        geo[k, GEO_CH] = ch
        geo[k, GEO_SH] = sh
        geo[k, GEO_CV] = cv
        geo[k, GEO_SV] = sv
        geo[k, GEO_L] = L


def segment_table(wpts) -> np.ndarray:
    """The ``GEO_*`` table of the ``N x 3`` float64 waypoint array ``wpts`` (for :func:`switch_table_kernel`)."""
    w = np.ascontiguousarray(wpts, dtype=np.float64)
    geo = np.empty((max(w.shape[0] - 1, 0), GEO_N))
    segment_table_kernel(w, geo)
    return geo


@njit
def switch_condition_table_kernel(sw, wpts, geo, k, x, y, z):
    """:func:`switch_condition_kernel` with the along-track geometry of segment ``k`` read from the
    table ``geo`` (:func:`segment_table`), or computed when ``geo`` has no rows. The same numbers
    either way: the table holds what :func:`segment_geometry_kernel` returns."""
    x1 = wpts[k + 1, 0]
    y1 = wpts[k + 1, 1]
    z1 = wpts[k + 1, 2]
    R = sw[SW_R]
    strict = sw[SW_STRICT] != 0.0
    if sw[SW_SPHERE] != 0.0:
        d = math.sqrt((x1 - x) ** 2 + (y1 - y) ** 2 + (z1 - z) ** 2)
        if (d < R) if strict else (d <= R):
            return True
    if sw[SW_CIRCLE] != 0.0:
        d = math.sqrt((x1 - x) ** 2 + (y1 - y) ** 2)
        if (d < R) if strict else (d <= R):
            return True
    if sw[SW_ALONG] != 0.0:
        if geo.shape[0] > k:
            ch = geo[k, GEO_CH]
            sh = geo[k, GEO_SH]
            cv = geo[k, GEO_CV]
            sv = geo[k, GEO_SV]
            L = geo[k, GEO_L]
        else:
            ch, sh, cv, sv, L = segment_geometry_kernel(wpts, k)
        # x_e exactly as paths.segment.track_errors_kernel computes it
        a = ch * (x - wpts[k, 0]) + sh * (y - wpts[k, 1])
        x_e = cv * a - sv * (z - wpts[k, 2])
        if x_e >= L - sw[SW_R_PASS]:
            return True
    return False


@njit
def switch_condition_kernel(sw, wpts, k, x, y, z):
    """True when the policy ``sw`` says the vehicle at (x, y, z) has reached the end of segment ``k``.

    ``k`` must be a real segment (``0 <= k <= N-2``).
    """
    return switch_condition_table_kernel(sw, wpts, _NO_TABLE, k, x, y, z)


@njit
def switch_table_kernel(sw, wpts, geo, k, pending, x, y, z):
    """:func:`switch_kernel` with the along-track geometry from the table ``geo`` (:func:`segment_table`;
    a table without rows: computed on each call). Same decisions as :func:`switch_kernel`."""
    n = wpts.shape[0]
    last = n - 1
    ki = int(k)
    if ki < 0:
        ki = 0
    delayed = sw[SW_DELAYED] != 0.0
    if pending != 0:
        if ki < last:
            ki += 1
        if not delayed:
            return ki, 0
    if ki >= last:
        return last, 0
    if switch_condition_table_kernel(sw, wpts, geo, ki, x, y, z):
        if delayed:
            return ki, 1
        return ki + 1, 0
    return ki, 0


@njit
def switch_kernel(sw, wpts, k, pending, x, y, z):
    """One switching decision: ``(k_new, pending_new)`` (ints); see the module contract.

    Order within a call: (1) a pending switch from the previous call is applied; (2) unless the
    path is completed (``k == N-1``) the policy's condition is tested on the (possibly new) active
    segment; (3) immediate policies switch now, delayed ones return ``pending_new = 1`` and keep
    the old segment for this call. Immediate policies never test again in a call in which a
    pending switch was applied, so the index grows by at most one per call.
    """
    return switch_table_kernel(sw, wpts, _NO_TABLE, k, pending, x, y, z)


def _finite_nonneg(field: str, value, *, positive: bool) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(field, f"must be a number (m), got {value!r}") from None
    if not math.isfinite(v) or v < 0.0 or (positive and v == 0.0):
        raise ConfigError(field, f"must be finite and {'> 0' if positive else '>= 0'} (m), got {value!r}")
    return v


@dataclass(frozen=True)
class SwitchingPolicy:
    """Base of the switching policies. ``R`` (m): acceptance radius (paper eq. (40)).

    Subclasses set the class-level flags; see the module docstring for the table.
    """

    R: float = 4.0

    name: ClassVar[str] = ""
    sphere: ClassVar[bool] = False
    circle: ClassVar[bool] = False
    along: ClassVar[bool] = False
    strict: ClassVar[bool] = False
    delayed: ClassVar[bool] = False

    def __post_init__(self):
        object.__setattr__(self, "R", _finite_nonneg("R", self.R, positive=True))

    @property
    def along_margin(self) -> float:
        """The margin of the along-track test ``x_e >= L_k - margin`` (m)."""
        return float(getattr(self, "R_pass", self.R))

    def to_kernel(self) -> np.ndarray:
        """Float64 vector in the ``SW_*`` layout for :func:`switch_kernel`."""
        sw = np.zeros(SW_N)
        sw[SW_SPHERE] = float(self.sphere)
        sw[SW_CIRCLE] = float(self.circle)
        sw[SW_ALONG] = float(self.along)
        sw[SW_R] = self.R
        sw[SW_R_PASS] = self.along_margin if self.along else 0.0
        sw[SW_STRICT] = float(self.strict)
        sw[SW_DELAYED] = float(self.delayed)
        return sw

    def validate_for(self, waypoints) -> None:
        """Raise ConfigError("R") unless R is smaller than the shortest segment (MSS's check).

        The 3-D lengths are used, and also the horizontal lengths for circle policies (a circle
        around a waypoint straight below the previous one would be entered at once).
        """
        wp = waypoints if isinstance(waypoints, Waypoints) else Waypoints(waypoints)
        checks = [("3-D", wp.segment_lengths())]
        if self.circle:
            checks.append(("horizontal", wp.horizontal_lengths()))
        for kind, lengths in checks:
            i = int(np.argmin(lengths))
            if not self.R < lengths[i]:
                raise ConfigError(
                    "R",
                    f"acceptance radius {self.R:g} m must be smaller than the shortest {kind} segment "
                    f"length ({lengths[i]:.6g} m, segment {i} -> {i + 1})",
                )
        if self.along and hasattr(self, "R_pass"):
            lengths = wp.segment_lengths()
            i = int(np.argmin(lengths))
            if not self.R_pass < lengths[i]:
                raise ConfigError(
                    "R_pass", f"{self.R_pass:g} m must be smaller than the shortest segment ({lengths[i]:.6g} m)"
                )


@dataclass(frozen=True)
class AcceptanceSphere(SwitchingPolicy):
    """Paper eq. (40): switch when ``sqrt((x-x_n)^2+(y-y_n)^2+(z-z_n)^2) <= R``,
    in the same call. ``R`` (m, default 4 m as the paper's simulations)."""

    name: ClassVar[str] = "sphere"
    sphere: ClassVar[bool] = True


@dataclass(frozen=True)
class AcceptanceCircle(SwitchingPolicy):
    """Horizontal acceptance circle: switch when ``sqrt((x-x_n)^2+(y-y_n)^2) <= R`` (depth ignored),
    in the same call. ``R`` (m)."""

    name: ClassVar[str] = "circle"
    circle: ClassVar[bool] = True


@dataclass(frozen=True)
class MssAcceptanceSphere(SwitchingPolicy):
    """MSS ``GNC/ALOS3D.m``: switch when the 3-D distance to the next waypoint is ``< R``; the switch
    is decided in this call and the new segment is used from the next call. ``R`` (m, default 5 m,
    MSS's ``R_switch``)."""

    R: float = 5.0

    name: ClassVar[str] = "mss-sphere"
    sphere: ClassVar[bool] = True
    strict: ClassVar[bool] = True
    delayed: ClassVar[bool] = True


@dataclass(frozen=True)
class PassedEnd(SwitchingPolicy):
    """Along-track rule: switch when ``x_e >= L_k - R`` (the vehicle is within ``R`` of, or past, the
    plane through the segment's end normal to it), in the same call. ``R`` (m)."""

    name: ClassVar[str] = "passed-end"
    along: ClassVar[bool] = True


@dataclass(frozen=True)
class SphereOrPassedEnd(SwitchingPolicy):
    """Sphere ``<= R`` OR passed the end ``x_e >= L_k - R_pass``, in the same call.

    ``R`` (m): sphere radius. ``R_pass`` (m, >= 0, default 0): along-track margin of the fallback.
    """

    R_pass: float = 0.0

    name: ClassVar[str] = "sphere-or-passed-end"
    sphere: ClassVar[bool] = True
    along: ClassVar[bool] = True

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "R_pass", _finite_nonneg("R_pass", self.R_pass, positive=False))


@dataclass(frozen=True)
class CircleOrPassedEnd(SphereOrPassedEnd):
    """Horizontal circle ``<= R`` OR passed the end ``x_e >= L_k - R_pass``, in the same call."""

    name: ClassVar[str] = "circle-or-passed-end"
    sphere: ClassVar[bool] = False
    circle: ClassVar[bool] = True


POLICIES: dict[str, type[SwitchingPolicy]] = {
    cls.name: cls
    for cls in (AcceptanceSphere, AcceptanceCircle, MssAcceptanceSphere, PassedEnd, SphereOrPassedEnd, CircleOrPassedEnd)
}


POLICY_ALIASES: dict[str, str] = {
    "mss": "mss-sphere",
    "along-track": "passed-end",
    "sphere-or-passed": "sphere-or-passed-end",
    "circle-or-passed": "circle-or-passed-end",
}
"""Short names accepted by :func:`make_policy` (the scenario schema's spellings)."""


def make_policy(name: str, **kwargs) -> SwitchingPolicy:
    """The policy called ``name`` (see :data:`POLICIES`, :data:`POLICY_ALIASES`) built with ``kwargs``
    (``R``, ``R_pass``)."""
    try:
        cls = POLICIES[POLICY_ALIASES.get(name, name)]
    except (KeyError, TypeError):
        known = ", ".join([*POLICIES, *POLICY_ALIASES])
        raise ConfigError("switching", f"unknown switching policy {name!r}; known: {known}") from None
    try:
        return cls(**kwargs)
    except TypeError as exc:
        raise ConfigError("switching", f"{name}: {exc}") from None


class SwitchState(NamedTuple):
    """Immutable switching state: active segment index ``k`` (0-based) and a ``pending`` switch."""

    k: int = 0
    pending: bool = False


class SwitchUpdate(NamedTuple):
    """Result of :meth:`WaypointSwitcher.update`: the active segment for this call, its index,
    whether the path is completed (``k == N-1``, on the extension), and the next state."""

    segment: Segment
    k: int
    completed: bool
    state: SwitchState


@dataclass(frozen=True)
class WaypointSwitcher:
    """Owns the active segment of ``waypoints`` under ``policy`` (pure; the state is a value).

    >>> sw = WaypointSwitcher(Waypoints([[0, 0, 0], [100, 0, 0], [100, 100, 0]]), AcceptanceSphere(R=4))
    >>> st = sw.initial_state()
    >>> seg, k, completed, st = sw.update(st, [98.0, 0.0, 0.0])
    >>> k, completed
    (1, False)
    """

    waypoints: Waypoints
    policy: SwitchingPolicy

    def __post_init__(self):
        wp = self.waypoints if isinstance(self.waypoints, Waypoints) else Waypoints(self.waypoints)
        if not isinstance(self.policy, SwitchingPolicy):
            raise ConfigError("policy", f"must be a SwitchingPolicy, got {type(self.policy).__name__}")
        self.policy.validate_for(wp)
        object.__setattr__(self, "waypoints", wp)
        object.__setattr__(self, "_wpts", wp.to_kernel())
        object.__setattr__(self, "_sw", self.policy.to_kernel())
        object.__setattr__(self, "_segments", tuple(wp.segment(k) for k in range(wp.n)))

    @property
    def last_index(self) -> int:
        """``N - 1``: the index of the extension (path completed)."""
        return self.waypoints.n - 1

    def initial_state(self) -> SwitchState:
        return SwitchState(0, False)

    def segment(self, k: int) -> Segment:
        """Segment ``k`` (``k == N-1``: the extension)."""
        return self._segments[int(k)]

    def completed(self, state: SwitchState) -> bool:
        return int(state.k) >= self.last_index

    def update(self, state: SwitchState, p_ned) -> SwitchUpdate:
        """Apply the policy at position ``p_ned`` (NED, m); returns the segment for this call."""
        try:
            x, y, z = (float(v) for v in p_ned)
        except (TypeError, ValueError):
            raise ConfigError("p_ned", f"must be a finite NED 3-vector, got {p_ned!r}") from None
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            raise ConfigError("p_ned", f"must be a finite NED 3-vector, got {p_ned!r}")
        k_new, pend = switch_kernel(self._sw, self._wpts, int(state.k), int(bool(state.pending)), x, y, z)
        k_new = int(k_new)
        return SwitchUpdate(self._segments[k_new], k_new, k_new >= self.last_index, SwitchState(k_new, bool(pend)))
