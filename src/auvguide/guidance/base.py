"""The guidance-law protocol shared by every law, the simulator and the backseat.

Contract of a guidance law (checked for every registered law by ``tests/guidance/test_conformance.py``):

1. ``law.params_type`` is a frozen dataclass. Its ``__post_init__`` validates every field and raises
   :class:`~auvguide.core.errors.ConfigError` naming the field. ``law.default_params()`` returns the
   paper's simulation gains. ``params.to_kernel()`` returns a float64 vector for the compiled kernel.
2. ``law.initial_state(params)`` returns a :class:`GuidanceState` (estimates and integrators, all 0
   unless the params say otherwise). States are immutable values.
3. ``law.step(params, state, segment, p_ned, dt, crab=None)`` is pure: it returns
   ``(GuidanceCommand, Diagnostics, next_state)``, never mutates its inputs, prints nothing, keeps no
   globals and never switches waypoints (a :mod:`auvguide.paths.switching` policy owns the segment).
4. ``command.psi_d`` is wrapped to ``[-pi, pi)``; ``command.theta_d`` is in ``(-pi/2, pi/2)``; both rad.
5. ``diagnostics`` report the errors used (``x_e, y_e, z_e``), the crab-angle estimates or the supplied
   crab angles that entered the command (``alpha_hat, beta_hat``, rad), and the look-ahead distances
   used (``Delta_h, Delta_v``, m). ``aux`` is law-specific (documented on the law).
6. Laws with ``needs_crab = True`` (FxTLOS) read ``crab = (alpha, beta)`` (rad) and raise ConfigError
   when it is missing.
7. Fault tolerance (optional, off by default): ``step(..., nav_reliable=False)`` or
   ``saturated=(horizontal, vertical)`` *hold* the law's estimates and integrators exactly (the next
   state equals the current one in the held plane) when the law's params enable it
   (``freeze_unreliable``, ``freeze_saturated``; see :func:`apply_hold`). ``adapt_gain=(g_h, g_v)``
   (each in ``[0, 1]``) scales the update of each plane (``s + g (s_next - s)``); the
   :class:`~auvguide.guidance.runner.GuidanceRunner` uses it for the recovery ramp after a hold
   (``hold_recover_s``, :func:`recover_gain`). The command of the call is
   unchanged (it uses the pre-update state anyway); only the adaptation is stopped or scaled. The compiled
   kernels do not see these inputs: the hold is applied after the kernel. The closed-loop
   simulator's compiled loop applies the same hold and ramp (``_H_IDX``/``_V_IDX``) when the params
   enable them.
8. ``law.kernel`` is the compiled step with the signature

       kernel(p, s, seg, pos, crab, dt, s_next, diag) -> (psi_d, theta_d)

   ``p`` = ``params.to_kernel()``, ``s``/``s_next`` = state vectors of length ``STATE_N``,
   ``seg`` = segment layout of :mod:`auvguide.paths.segment` (``SEG_N``), ``pos`` = (x, y, z) NED,
   ``crab`` = (alpha, beta) (NaN when unknown), ``diag`` of length ``DIAG_N`` in ``DIAG_NAMES`` order.
   ``step`` is a thin wrapper around it, so both paths give identical numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Callable, NamedTuple

import numpy as np

from auvguide.core.errors import ConfigError
from auvguide.paths.segment import Segment

STATE_NAMES = ("alpha_hat", "beta_hat", "y_int", "z_int")
STATE_N = len(STATE_NAMES)
DIAG_NAMES = ("x_e", "y_e", "z_e", "alpha_hat", "beta_hat", "Delta_h", "Delta_v", "aux")
DIAG_N = len(DIAG_NAMES)


class GuidanceCommand(NamedTuple):
    """Desired heading ``psi_d`` (rad, wrapped) and pitch ``theta_d`` (rad, > 0 nose up)."""

    psi_d: float
    theta_d: float


class Diagnostics(NamedTuple):
    """What the law used to form its command (see contract item 5)."""

    x_e: float
    y_e: float
    z_e: float
    alpha_hat: float
    beta_hat: float
    Delta_h: float
    Delta_v: float
    aux: float


class GuidanceState(NamedTuple):
    """Explicit, immutable state of a law: crab-angle estimates (rad) and the ILOS integrators
    (see guidance/ilos.py for their unit). A NamedTuple: cheap to build at 5 Hz to 10 kHz."""

    alpha_hat: float = 0.0
    beta_hat: float = 0.0
    y_int: float = 0.0
    z_int: float = 0.0

    def to_kernel(self) -> np.ndarray:
        return np.array(self, dtype=float)

    @classmethod
    def from_kernel(cls, s: np.ndarray) -> "GuidanceState":
        return cls._make(s[:STATE_N].tolist())


class CrabAngles(NamedTuple):
    """Vertical ``alpha`` and horizontal ``beta`` crab angles (rad), e.g. from DVL velocities."""

    alpha: float
    beta: float


@dataclass(frozen=True)
class GuidanceLaw:
    """A registered law: its params type, its compiled kernel and the pure ``step`` around it."""

    name: str
    params_type: type
    kernel: Callable
    description: str
    needs_crab: bool = False

    def default_params(self, **overrides: Any):
        return self.params_type(**overrides)

    def initial_state(self, params) -> GuidanceState:
        init = getattr(params, "initial_state", None)
        return init() if callable(init) else GuidanceState()

    def step(self, params, state: GuidanceState, segment: Segment, p_ned, dt: float, crab=None,
             nav_reliable: bool = True, saturated=(False, False), adapt_gain=(1.0, 1.0)):
        """Pure step: ``(GuidanceCommand, Diagnostics, next_state)``. See the module contract.

        ``nav_reliable`` (False: the position is known to be unreliable) and ``saturated =
        (horizontal, vertical)`` (a fin or the commanded pitch at its limit in that plane) only act
        when the params enable the hold; ``adapt_gain = (horizontal, vertical)`` in ``[0, 1]`` scales
        the update of each plane's estimates (contract item 7; 1 = the law as it is)."""
        if not isinstance(params, self.params_type):
            raise ConfigError("params", f"{self.name} expects {self.params_type.__name__}, got {type(params).__name__}")
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise ConfigError("dt", f"must be finite and > 0, got {dt!r}")
        try:
            x, y, z = (float(v) for v in p_ned)
        except (TypeError, ValueError):
            raise ConfigError("p_ned", f"must be a finite NED 3-vector, got {p_ned!r}") from None
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            raise ConfigError("p_ned", f"must be a finite NED 3-vector, got {p_ned!r}")
        pos = np.array((x, y, z))
        if crab is None:
            if self.needs_crab:
                raise ConfigError("crab", f"{self.name} needs measured crab angles (alpha, beta)")
            crab_arr = np.array((math.nan, math.nan))
        else:
            try:
                a, b = (float(v) for v in crab)
            except (TypeError, ValueError):
                raise ConfigError("crab", f"must be (alpha, beta) in rad, got {crab!r}") from None
            if self.needs_crab and not (math.isfinite(a) and math.isfinite(b)):
                raise ConfigError("crab", f"must be finite (alpha, beta) in rad, got {crab!r}")
            crab_arr = np.array((a, b))
        s_next = np.empty(STATE_N)
        diag = np.empty(DIAG_N)
        psi_d, theta_d = self.kernel(
            params.to_kernel(), state.to_kernel(), segment.to_kernel(), pos, crab_arr, float(dt), s_next, diag
        )
        nxt = GuidanceState._make(s_next.tolist())
        gain = _check_gain(adapt_gain)
        if not nav_reliable or saturated[0] or saturated[1] or gain != (1.0, 1.0):
            nxt = apply_hold(params, state, nxt, nav_reliable, saturated, gain)
        return GuidanceCommand(float(psi_d), float(theta_d)), Diagnostics._make(diag.tolist()), nxt


HOLD_FIELDS = ("freeze_unreliable", "freeze_saturated", "hold_recover_s")
"""Params fields of the fault-tolerant hold (not part of any kernel layout)."""

# state entries of each plane: horizontal beta_hat, y_int; vertical alpha_hat, z_int
_H_IDX = (1, 2)
_V_IDX = (0, 3)


def _check_gain(adapt_gain) -> tuple[float, float]:
    try:
        g = (float(adapt_gain[0]), float(adapt_gain[1]))
    except (TypeError, ValueError, IndexError):
        raise ConfigError("adapt_gain", f"must be (horizontal, vertical) in [0, 1], got {adapt_gain!r}") from None
    if not all(0.0 <= v <= 1.0 for v in g):  # also rejects NaN
        raise ConfigError("adapt_gain", f"must be (horizontal, vertical) in [0, 1], got {adapt_gain!r}")
    return g


def held_planes(params, nav_reliable: bool = True, saturated=(False, False)) -> tuple[bool, bool]:
    """``(horizontal, vertical)``: which planes :func:`apply_hold` holds for these inputs."""
    unrel = bool(getattr(params, "freeze_unreliable", False)) and not nav_reliable
    sat = bool(getattr(params, "freeze_saturated", False))
    return unrel or (sat and bool(saturated[0])), unrel or (sat and bool(saturated[1]))


def recover_gain(params, since_hold_s: float) -> float:
    """The recovery ramp after a hold: ``min(1, since_hold_s / params.hold_recover_s)``.

    ``since_hold_s``: time (s) from the last held step of the plane to the end of this step (``k dt``
    on the ``k``-th free step after the hold; ``inf``: never held). ``hold_recover_s = 0`` (the
    default, the paper) or params without the field: 1, the law unchanged."""
    rec = float(getattr(params, "hold_recover_s", 0.0))
    if rec <= 0.0 or not since_hold_s < rec:
        return 1.0
    return max(0.0, since_hold_s / rec)


def apply_hold(params, state: GuidanceState, next_state: GuidanceState, nav_reliable: bool = True,
               saturated=(False, False), gain=(1.0, 1.0)) -> GuidanceState:
    """The fault-tolerant hold (contract item 7): ``next_state`` with the held entries of ``state``.

    * ``params.freeze_unreliable`` and not ``nav_reliable``: both planes held (the position feeds
      both the cross-track and the vertical-track error; depth comes from the pressure sensor, but
      the along-track position and the active leg do not);
    * ``params.freeze_saturated`` and ``saturated[0]`` (rudder at its limit): the horizontal estimate
      ``beta_hat`` / integrator ``y_int`` held; ``saturated[1]`` (stern plane or commanded pitch at
      its limit): ``alpha_hat`` / ``z_int`` held. An integrator that keeps integrating while the
      actuator cannot follow winds up (classic anti-windup by conditional integration).
    * ``gain = (g_h, g_v)``: a plane that is not held moves by ``g`` times the law's update,
      ``state + g (next_state - state)`` (the recovery ramp, :func:`recover_gain`); ``g = 1`` leaves
      ``next_state`` bit-identical.

    Params without these fields (non-adaptive laws) are never held or scaled."""
    if not any(f in HOLD_FIELDS for f in getattr(params, "__dataclass_fields__", ())):
        return next_state
    hold_h, hold_v = held_planes(params, nav_reliable, saturated)
    g_h, g_v = float(gain[0]), float(gain[1])
    if not (hold_h or hold_v or g_h != 1.0 or g_v != 1.0):
        return next_state
    out = list(next_state)
    for idx, hold, g in ((_H_IDX, hold_h, g_h), (_V_IDX, hold_v, g_v)):
        for i in idx:
            if hold:
                out[i] = state[i]
            elif g != 1.0:
                out[i] = state[i] + g * (next_state[i] - state[i])
    return GuidanceState._make(out)


def check_hold_fields(params) -> None:
    """Validate the hold options of a params object (bools; ``hold_recover_s`` a finite number >= 0
    in s; ConfigError naming the field)."""
    for name in HOLD_FIELDS:
        if hasattr(params, name):
            v = getattr(params, name)
            if name == "hold_recover_s":
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v >= 0.0):
                    raise ConfigError(name, f"must be a finite number of seconds >= 0, got {v!r}")
                object.__setattr__(params, name, float(v))
            elif isinstance(v, (bool, np.bool_)) or (isinstance(v, int) and v in (0, 1)):
                object.__setattr__(params, name, bool(v))
            else:
                raise ConfigError(name, f"must be a bool, got {v!r}")


def params_to_kernel(params) -> np.ndarray:
    """Default ``to_kernel``: the dataclass fields in declaration order as float64 (hold options excluded)."""
    return np.array([float(getattr(params, f.name)) for f in fields(params) if f.name not in HOLD_FIELDS],
                    dtype=float)


_REGISTRY: dict[str, GuidanceLaw] = {}


def register(law: GuidanceLaw) -> GuidanceLaw:
    """Add a law to the registry (names are unique and never change meaning)."""
    if law.name in _REGISTRY and _REGISTRY[law.name] is not law:
        raise ValueError(f"guidance law {law.name!r} is already registered")
    _REGISTRY[law.name] = law
    return law


def get_law(name: str) -> GuidanceLaw:
    """The registered law called ``name``; ConfigError listing the known names otherwise."""
    _load_builtin_laws()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ConfigError("guidance", f"unknown guidance law {name!r}; known: {', '.join(sorted(_REGISTRY))}") from None


def law_names() -> list[str]:
    _load_builtin_laws()
    return sorted(_REGISTRY)


def _load_builtin_laws() -> None:
    # Importing the package registers the built-in laws (each module calls ``register``).
    import auvguide.guidance  # noqa: F401
