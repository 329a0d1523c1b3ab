"""Where the backseat's setpoints come from: the seam between the driver and its guidance.

The :class:`~auvguide.backseat.driver.BackseatDriver` asks a *setpoint source* once per active tick
for the desired heading, pitch and speed. The default source, :class:`GuidanceSource`, runs the
in-process guidance (:class:`~auvguide.guidance.runner.GuidanceRunner`: the registered law and the
waypoint switching). Another source (e.g. setpoints arriving from another process) plugs in with
the same three members, and gets exactly the same watchdog and safe actions:

* ``name: str`` (logged in the ``start`` event),
* ``needs_crab: bool`` (the driver trips ``no_crab`` when the DVL crab angles are missing),
* ``setpoints(sol, tick, dt) -> Setpoints``; raising :class:`SetpointFault` trips the watchdog with
  the fault's ``reason`` (e.g. ``"guidance_stale"``); any other exception, or a non-finite
  ``psi_d``/``theta_d``/``speed``, trips it with ``guidance_failed``.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Protocol

from auvguide.backseat.navigation import NavSolution


class Setpoints(NamedTuple):
    """One tick's setpoints (SI, NED/FRD).

    ``psi_d`` desired heading (rad), ``theta_d`` desired pitch (rad, positive nose up), ``speed``
    (m/s through the water); ``depth_d`` (m, down) the ``$OMS`` depth target, NaN = derive it from the
    pitch as ``z - L tan(theta_d)``; ``k_active`` the active leg (0-based start waypoint);
    ``completed`` the waypoint list is done (the driver then takes ``on_complete``);
    ``diagnostics`` floats written to the ``cycles.csv`` columns of the same name
    (``x_e, y_e, z_e, alpha_hat, beta_hat, Delta_h, Delta_v, aux``)."""

    psi_d: float
    theta_d: float
    speed: float
    depth_d: float = math.nan
    k_active: int = 0
    completed: bool = False
    diagnostics: dict = {}


class SetpointFault(Exception):
    """Raised by a setpoint source: the watchdog trips with ``reason`` (a short identifier) and
    ``detail`` (free text)."""

    def __init__(self, reason: str, detail: str = ""):
        super().__init__(f"{reason}: {detail}" if detail else reason)
        self.reason = str(reason)
        self.detail = str(detail)


class SetpointSource(Protocol):
    name: str
    needs_crab: bool

    def setpoints(self, sol: NavSolution, tick: int, dt: float) -> Setpoints: ...


class GuidanceSource:
    """The default source: the mission's guidance law and waypoint switching, run in process.

    ``crab`` angles come from ``sol.alpha, sol.beta`` for laws that need them. ``speed`` is the
    mission's commanded speed. ``completed`` is the switcher's state after this tick's update."""

    def __init__(self, law, params, waypoints_ned, policy, speed: float):
        from auvguide.guidance.runner import GuidanceRunner

        self.law, self.params = law, params
        self.name = law.name
        self.needs_crab = bool(law.needs_crab)
        self.speed = float(speed)
        self._wp = waypoints_ned
        self._policy = policy
        self.runner = GuidanceRunner(law, waypoints_ned, policy, params=params)
        # fault-tolerant hold inputs (docs/navigation.md), set by the driver before each tick
        self.nav_reliable = True
        self.saturated = (False, False)

    def warm_up(self, dt: float) -> None:
        """Compile the law's kernel (numba) on a throw-away runner."""
        import numpy as np

        from auvguide.guidance.runner import GuidanceRunner

        r = GuidanceRunner(self.law, self._wp, self._policy, params=self.params)
        r.update(self._wp[0] + np.array([1.0, 1.0, 0.5]), dt, crab=(0.0, 0.0) if self.needs_crab else None)

    def setpoints(self, sol: NavSolution, tick: int, dt: float) -> Setpoints:
        crab = (sol.alpha, sol.beta) if self.needs_crab else None
        out = self.runner.update(sol.p_ned, dt, crab=crab, nav_reliable=self.nav_reliable, saturated=self.saturated)
        return Setpoints(psi_d=out.command.psi_d, theta_d=out.command.theta_d, speed=self.speed,
                         k_active=int(out.k_active), completed=bool(self.runner.completed),
                         diagnostics=out.diagnostics._asdict())


__all__ = ["Setpoints", "SetpointFault", "SetpointSource", "GuidanceSource"]
