"""Navigation plausibility gate: a position fix the vehicle cannot have reached is rejected.

The frontseat's ``$OSI`` position is checked before it reaches the navigation state (and any
filter that sits after this gate). A fix is rejected when

* ``no_fix``: latitude and longitude are both 0 (the "no fix" value of many GPS receivers);
* ``outside_area``: it is farther than ``area_radius`` from the mission origin (the radius is the
  farthest waypoint's distance plus ``area_margin_m`` of the mission file);
* ``implied_speed``: the distance from the last *accepted* fix is more than
  ``jump_allowance + max_speed * (t - t_last)``: faster than the vehicle can move, beyond a
  one-off allowance for the legitimate correction of dead-reckoning by a GPS fix at the surface.

A rejected fix never moves the accepted one, so one impossible fix cannot change the mission. As
the allowance grows with the time since the last accepted fix, a real position change (a large
GPS correction) is accepted once it becomes physically possible; meanwhile the navigation ages,
and the watchdog's ``nav_timeout`` trips if no fix is accepted for that long.

Sans-IO and pure of clocks: the caller passes the fix's arrival time ``t`` (s, any monotonic
clock) and its local north/east position (m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from auvguide.core.errors import ConfigError

GATE_REASONS = ("no_fix", "outside_area", "implied_speed")


@dataclass(frozen=True)
class GateParams:
    """``max_speed`` (m/s over ground), ``jump_allowance`` (m), ``area_radius`` (m from the origin)."""

    max_speed: float = 4.0
    jump_allowance: float = 25.0
    area_radius: float = 2000.0

    def __post_init__(self):
        for name, v in (("max_speed_mps", self.max_speed), ("jump_allowance_m", self.jump_allowance),
                        ("area_radius_m", self.area_radius)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
                raise ConfigError(f"gate.{name}", f"must be a finite number > 0, got {v!r}")


class GateVerdict(NamedTuple):
    """``accepted``; for a rejection ``reason`` (one of :data:`GATE_REASONS`) and ``detail``."""

    accepted: bool
    reason: str = ""
    detail: str = ""


class NavGate:
    """Stateful gate: :meth:`check` a fix, then it is remembered if accepted.

    ``accepted``/``rejected`` count the verdicts; ``by_reason`` counts the rejections."""

    def __init__(self, params: GateParams):
        self.p = params
        self.last: tuple[float, float, float] | None = None  # (t, x, y) of the last accepted fix
        self.accepted = 0
        self.rejected = 0
        self.by_reason: dict[str, int] = {r: 0 for r in GATE_REASONS}

    def verdict(self, t: float, lat_deg: float, lon_deg: float, x: float, y: float) -> GateVerdict:
        """The verdict on one fix, without changing the gate."""
        p = self.p
        if lat_deg == 0.0 and lon_deg == 0.0:
            return GateVerdict(False, "no_fix", "lat = lon = 0")
        r = math.hypot(x, y)
        if not (r <= p.area_radius):
            return GateVerdict(False, "outside_area", f"{r:.0f} m from the origin > {p.area_radius:.0f} m")
        if self.last is not None:
            t0, x0, y0 = self.last
            d = math.hypot(x - x0, y - y0)
            dt = max(0.0, t - t0)
            bound = p.jump_allowance + p.max_speed * dt
            if d > bound:
                return GateVerdict(False, "implied_speed",
                                   f"{d:.1f} m from the last accepted fix {dt:.2f} s ago > {bound:.1f} m "
                                   f"({p.jump_allowance:g} m + {p.max_speed:g} m/s)")
        return GateVerdict(True)

    def check(self, t: float, lat_deg: float, lon_deg: float, x: float, y: float) -> GateVerdict:
        """:meth:`verdict`, counted; an accepted fix becomes the reference of the next."""
        v = self.verdict(t, lat_deg, lon_deg, x, y)
        if v.accepted:
            self.accepted += 1
            self.last = (t, x, y)
        else:
            self.rejected += 1
            self.by_reason[v.reason] += 1
        return v


__all__ = ["GATE_REASONS", "GateParams", "GateVerdict", "NavGate"]
