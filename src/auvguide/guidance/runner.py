"""A thin runner: one guidance law + its state + a switching policy over a waypoint list.

For the backseat driver and Python users who step guidance one sample at a time (the closed-loop
simulator calls the kernels directly). The runner is the only stateful object here; it stores the
law's :class:`~auvguide.guidance.base.GuidanceState` and the switcher's
:class:`~auvguide.paths.switching.SwitchState` as immutable values and replaces them each call.

>>> from auvguide.paths.switching import AcceptanceSphere
>>> r = GuidanceRunner("alos", [[0, 0, 0], [100, 0, 10], [200, 50, 10]], AcceptanceSphere(R=4.0))
>>> cmd, diag, k, completed = r.update([0.0, 5.0, 0.0], dt=0.1)
>>> k, completed, round(diag.y_e, 3)
(0, False, 5.0)

Each ``update`` (1) lets the policy pick the active segment for this position, (2) runs the law's
pure ``step`` on it, (3) stores the next states. ``k_active`` is the segment used for this call's
command (0-based start waypoint; ``N-1`` = extension, ``completed``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from auvguide.core.errors import ConfigError
from auvguide.guidance.base import (Diagnostics, GuidanceCommand, GuidanceLaw, GuidanceState, get_law, held_planes,
                                    recover_gain)
from auvguide.paths.segment import Segment
from auvguide.paths.switching import AcceptanceSphere, SwitchingPolicy, SwitchState, WaypointSwitcher
from auvguide.paths.waypoints import Waypoints


class RunnerOutput(NamedTuple):
    """What :meth:`GuidanceRunner.update` returns."""

    command: GuidanceCommand
    diagnostics: Diagnostics
    k_active: int
    completed: bool


class GuidanceRunner:
    """Holds ``law`` (a :class:`GuidanceLaw` or its registered name), ``params`` (default: the law's
    defaults), the law state and a :class:`WaypointSwitcher` built from ``waypoints`` and
    ``policy`` (default: the paper's :class:`AcceptanceSphere` with R = 4 m)."""

    def __init__(
        self,
        law: GuidanceLaw | str,
        waypoints: Waypoints | np.ndarray | list,
        policy: SwitchingPolicy | None = None,
        params=None,
        state: GuidanceState | None = None,
    ):
        self.law = get_law(law) if isinstance(law, str) else law
        if not isinstance(self.law, GuidanceLaw):
            raise ConfigError("law", f"must be a GuidanceLaw or a registered name, got {law!r}")
        self.params = self.law.default_params() if params is None else params
        if not isinstance(self.params, self.law.params_type):
            raise ConfigError(
                "params", f"{self.law.name} expects {self.law.params_type.__name__}, got {type(self.params).__name__}"
            )
        self.switcher = WaypointSwitcher(waypoints, policy if policy is not None else AcceptanceSphere())
        self._initial_state = self.law.initial_state(self.params) if state is None else state
        self.reset()

    @property
    def waypoints(self) -> Waypoints:
        return self.switcher.waypoints

    @property
    def policy(self) -> SwitchingPolicy:
        return self.switcher.policy

    @property
    def state(self) -> GuidanceState:
        """The law state that the next ``update`` will use."""
        return self._state

    @property
    def switch_state(self) -> SwitchState:
        """The switching state after the last ``update`` (``k``, ``pending``)."""
        return self._switch_state

    @property
    def segment(self) -> Segment:
        """The segment the last ``update`` used (before any pending switch)."""
        return self.switcher.segment(self._switch_state.k)

    @property
    def completed(self) -> bool:
        return self.switcher.completed(self._switch_state)

    def reset(self, state: GuidanceState | None = None) -> None:
        """Back to the first segment and the initial (or given) law state."""
        self._state = self._initial_state if state is None else state
        self._switch_state = self.switcher.initial_state()
        self._since_hold = (math.inf, math.inf)  # s from each plane's last held step (the recovery ramp)

    def update(self, p_ned, dt: float, crab=None, nav_reliable: bool = True, saturated=(False, False)) -> RunnerOutput:
        """One guidance sample at NED position ``p_ned`` (m) with step ``dt`` (s).

        ``crab = (alpha, beta)`` (rad, body-relative crab angles) for laws that need them.
        ``nav_reliable``/``saturated = (horizontal, vertical)``: the fault-tolerant hold inputs
        (:func:`auvguide.guidance.base.apply_hold`; they act only if the params enable the hold).
        With ``params.hold_recover_s > 0`` the runner also keeps, per plane, the time since its last
        held step, and the ``k``-th step after a hold adapts with gain ``min(1, k dt / hold_recover_s)``
        (:func:`auvguide.guidance.base.recover_gain`).
        Returns ``(command, diagnostics, k_active, completed)``.
        """
        seg, k, completed, sw_next = self.switcher.update(self._switch_state, p_ned)
        held = held_planes(self.params, nav_reliable, saturated)
        gain = (1.0, 1.0)
        if getattr(self.params, "hold_recover_s", 0.0) > 0.0:
            gain = tuple(1.0 if h else recover_gain(self.params, s + dt) for h, s in zip(held, self._since_hold))
        command, diag, next_state = self.law.step(self.params, self._state, seg, p_ned, dt, crab=crab,
                                                  nav_reliable=nav_reliable, saturated=saturated, adapt_gain=gain)
        # commit only after both succeeded, so a bad input leaves the runner unchanged
        self._switch_state = sw_next
        self._state = next_state
        self._since_hold = tuple(0.0 if h else s + dt for h, s in zip(held, self._since_hold))
        return RunnerOutput(command, diag, k, completed)
