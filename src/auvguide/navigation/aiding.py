"""The navigation filter as a per-tick step for a guidance loop (the backseat driver, the ROS nodes).

:class:`NavAiding` takes, each tick, what a backseat receives: the frontseat's own position (used
once, to start the filter, and again only if the filter is reset), the DVL body velocities and the
attitude (dead reckoning), and a GPS fix when a new valid one arrived (NED, m). It returns the
position handed to the guidance and its :class:`~auvguide.navigation.filter.NavQuality`.

Mission file (``[navigation]`` table, :func:`navigation_from_table`)::

    [navigation]
    filter = true            # pass the navigation solution through the filter
    sigma_gps_m = 2.5        # any NavFilterParams field, SI; _m / _s / _mps suffixes accepted
    blend_s = 20.0
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, NamedTuple

from auvguide.core.errors import ConfigError
from auvguide.navigation.filter import FixResult, NavFilter, NavFilterParams, NavQuality, body_to_ned_horizontal


@dataclass(frozen=True)
class NavigationConfig:
    """``filter``: whether the loop uses the filter; ``params``: its :class:`NavFilterParams`."""

    filter: bool = False
    params: NavFilterParams = field(default_factory=NavFilterParams)

    def __post_init__(self):
        if not isinstance(self.filter, bool):
            raise ConfigError("navigation.filter", f"must be true or false, got {self.filter!r}")


def navigation_from_table(table: Mapping[str, Any] | None) -> NavigationConfig:
    """Parse the ``[navigation]`` table (unknown keys and bad values raise ConfigError naming the key)."""
    if table is None:
        return NavigationConfig()
    if not isinstance(table, Mapping):
        raise ConfigError("navigation", "must be a table")
    known = {f.name for f in fields(NavFilterParams)}
    kw: dict[str, float] = {}
    enabled = False
    for key, v in table.items():
        if key == "filter":
            if not isinstance(v, bool):
                raise ConfigError("navigation.filter", f"must be true or false, got {v!r}")
            enabled = v
            continue
        name = key
        if name not in known:
            for suf in ("_m", "_s", "_mps"):
                if key.endswith(suf) and key[: -len(suf)] in known:
                    name = key[: -len(suf)]
                    break
            else:
                raise ConfigError(f"navigation.{key}", f"unknown key (known: filter, {', '.join(sorted(known))})")
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ConfigError(f"navigation.{key}", f"must be a number, got {v!r}")
        kw[name] = float(v)
    try:
        params = NavFilterParams(**kw)
    except ConfigError as exc:
        raise ConfigError(f"navigation.{exc.field}", str(exc).split(": ", 1)[-1]) from None
    return NavigationConfig(enabled, params)


class AidedPosition(NamedTuple):
    """One tick's output: the position for the guidance (m, NED), its quality, the fix result (or None)."""

    x: float
    y: float
    quality: NavQuality
    fix: FixResult | None


class NavAiding:
    """Per-tick filter step at a fixed period ``dt`` (s)."""

    def __init__(self, params: NavFilterParams, dt: float):
        if not (dt > 0 and math.isfinite(dt)):
            raise ConfigError("dt", f"must be finite and > 0, got {dt!r}")
        self.params = params
        self.dt = float(dt)
        self.filter: NavFilter | None = None

    def warm_up(self) -> None:
        """Compile (or load from numba's cache) the filter's kernels on a throw-away filter with these
        params: a start, predictions, fixes (accepted and rejected), a reset, the quality. A loop with a watchdog calls it before its
        schedule starts, so that the first prediction or fix of a mission does not stall the loop
        (a cold compile takes seconds). This object's own filter is untouched."""
        a = NavAiding(self.params, self.dt)
        a.step((0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        a.step((0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.5, 0.0))
        a.step((0.0, 0.0), None, (0.0, 0.0, 0.0), (1e6, 0.0))  # coasting, and a rejected fix
        a.filter.reset((0.0, 0.0))
        a.filter.quality()

    def step(self, p_frontseat, uvw, attitude, gps_ne=None) -> AidedPosition:
        """``p_frontseat``: the frontseat's (n, e) (m); ``uvw``: DVL body velocities (m/s, NaN/None:
        no bottom lock); ``attitude``: (phi, theta, psi) (rad); ``gps_ne``: a new GPS fix (n, e) (m)
        or None."""
        fix = None
        if self.filter is None:
            start = gps_ne if gps_ne is not None else p_frontseat
            self.filter = NavFilter(self.params, p0=start)
        else:
            v = None
            if uvw is not None and all(c is not None and math.isfinite(c) for c in uvw):
                v = body_to_ned_horizontal(uvw[0], uvw[1], uvw[2], *attitude)
            self.filter.predict(self.dt, v)
            if gps_ne is not None:
                fix = self.filter.fix(gps_ne)
        x, y = self.filter.output
        return AidedPosition(x, y, self.filter.quality(), fix)
