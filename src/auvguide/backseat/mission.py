"""The backseat mission file (TOML, read with ``tomllib``) as frozen, validated config values.

Units: SI inside. In the file, keys carry their unit where it is not SI (``lat_deg``, ``max_pitch_deg``);
every error is a :class:`~auvguide.core.errors.ConfigError` naming the dotted key. ``example_config()``
is the complete file with the paper's field gains (Table "Setups ... in field tests").
"""

from __future__ import annotations

import math
from auvguide._compat import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from auvguide.backseat.geodesy import PROJECTIONS, LocalFrame
from auvguide.backseat.iver import IverConfig
from auvguide.core.errors import ConfigError

MODES = ("oms", "omp")
SAFE_ACTIONS = ("handback", "surface", "stop")
ON_COMPLETE = ("handback", "surface", "stop")


def _num(key: str, v: Any, *, lo: float = -math.inf, hi: float = math.inf, positive: bool = False,
         unit: str = "") -> float:
    """A finite number in ``[lo, hi]`` (``positive``: > 0). Bounds and value are in the key's unit
    (``unit`` is appended to the message)."""
    u = f" {unit}" if unit else ""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ConfigError(key, f"must be a number{' (' + unit + ')' if unit else ''}, got {v!r}")
    x = float(v)
    if not math.isfinite(x) or x < lo or x > hi or (positive and x <= 0.0):
        parts = []
        if positive and lo <= 0.0:
            parts.append("> 0")
        elif math.isfinite(lo):
            parts.append(f">= {lo:g}")
        if math.isfinite(hi):
            parts.append(f"<= {hi:g}")
        cond = " and ".join(parts)
        raise ConfigError(key, f"must be finite{' and ' + cond if cond else ''}{u}, got {v!r}")
    return x


def _bool(key: str, v: Any) -> bool:
    if not isinstance(v, bool):
        raise ConfigError(key, f"must be true or false (a TOML boolean), got {v!r}")
    return v


def _str(key: str, v: Any) -> str:
    if not isinstance(v, str) or not v:
        raise ConfigError(key, f"must be a non-empty string, got {v!r}")
    return v


def _int(key: str, v: Any, *, lo: int, hi: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not (lo <= v <= hi):
        raise ConfigError(key, f"must be an integer in [{lo}, {hi}], got {v!r}")
    return int(v)


def _choice(key: str, v: Any, options: tuple[str, ...]) -> str:
    if not isinstance(v, str) or v not in options:
        raise ConfigError(key, f"must be one of {', '.join(map(repr, options))}, got {v!r}")
    return v


def _table(key: str, v: Any) -> Mapping:
    if not isinstance(v, Mapping):
        raise ConfigError(key, f"must be a table, got {type(v).__name__}")
    return v


def _no_unknown(prefix: str, table: Mapping, allowed) -> None:
    extra = sorted(set(table) - set(allowed))
    if extra:
        raise ConfigError(f"{prefix}.{extra[0]}" if prefix else extra[0], f"unknown key (known: {', '.join(sorted(allowed))})")


@dataclass(frozen=True)
class Waypoint:
    """A mission waypoint: latitude, longitude (deg, WGS-84) and depth (m, down)."""

    lat_deg: float
    lon_deg: float
    depth: float


@dataclass(frozen=True)
class WatchdogConfig:
    """Safety limits (s) and the safe action.

    ``nav_timeout_s``: position (``$OSI``) or attitude (``$C``) older than this trips the watchdog.
    ``loop_timeout_s``: the guidance loop not completing a cycle for this long (wall time divided by
    the time scale) trips it from a monitor thread; a guidance step that raises or returns a
    non-finite command trips it at once. ``action``: ``handback`` (stop commanding; the frontseat
    resumes its own mission when the last command's timeout expires), ``surface`` (command depth 0
    at the last heading, zero speed... re-sent every cycle while the link is up) or ``stop``
    (``$OMSTOP``). ``exit_after_s``: keep logging (and re-sending the safe action every cycle) this long after a
    trip, then exit. ``min_rate_fraction``, ``rate_alarm_s``: the loop running below this fraction
    of ``rate_hz`` for longer than ``rate_alarm_s`` trips ``cycle_rate``. ``clock_tolerance``,
    ``clock_window_s``: the frontseat's navigation clock (``$GPRMC`` UTC) advancing at a rate that
    differs from the backseat's by more than this fraction in two consecutive windows of
    ``clock_window_s`` trips ``clock_mismatch`` (e.g. the two run at different ``--time-scale``).
    All times are s on the backseat's monotonic clock (times the time scale).
    """

    nav_timeout_s: float = 2.0
    loop_timeout_s: float = 1.0
    action: str = "handback"
    exit_after_s: float = 10.0
    min_rate_fraction: float = 0.8
    rate_alarm_s: float = 3.0
    clock_tolerance: float = 0.2
    clock_window_s: float = 10.0

    def __post_init__(self):
        _num("watchdog.nav_timeout_s", self.nav_timeout_s, positive=True, hi=3600.0, unit="s")
        _num("watchdog.loop_timeout_s", self.loop_timeout_s, positive=True, hi=3600.0, unit="s")
        _choice("watchdog.action", self.action, SAFE_ACTIONS)
        _num("watchdog.exit_after_s", self.exit_after_s, lo=0.0, hi=3600.0, unit="s")
        _num("watchdog.min_rate_fraction", self.min_rate_fraction, positive=True, hi=1.0)
        _num("watchdog.rate_alarm_s", self.rate_alarm_s, positive=True, hi=3600.0, unit="s")
        _num("watchdog.clock_tolerance", self.clock_tolerance, positive=True, hi=0.9)
        _num("watchdog.clock_window_s", self.clock_window_s, positive=True, hi=3600.0, unit="s")


@dataclass(frozen=True)
class GateConfig:
    """The navigation plausibility gate (:mod:`auvguide.backseat.gate`).

    ``max_speed``: fastest plausible speed over ground (m/s); ``jump_allowance``: a one-off
    position step (m) allowed on top (a GPS fix correcting dead reckoning at the surface);
    ``area_margin``: fixes farther than the farthest waypoint plus this (m) from the origin are
    rejected."""

    max_speed: float = 4.0
    jump_allowance: float = 25.0
    area_margin: float = 1000.0

    def __post_init__(self):
        _num("gate.max_speed_mps", self.max_speed, positive=True, hi=100.0, unit="m/s")
        _num("gate.jump_allowance_m", self.jump_allowance, positive=True, hi=1e5, unit="m")
        _num("gate.area_margin_m", self.area_margin, positive=True, hi=1e6, unit="m")


@dataclass(frozen=True)
class OmpConfig:
    """``omp`` mode: the backseat's own heading and pitch PIDs (paper eqs. (38) and
    (37), derivative on the rate error) and the byte mapping of fins and motor.

    Fin bytes: ``128 + round(127 * delta / fin_max)`` (controller sign, ``delta_s > 0`` nose down;
    ``rudder_sign``/``stern_sign`` flip the byte direction for a vehicle wired the other way).
    Motor byte: ``128 + round(motor_byte_per_mps * speed)``, clamped to 0..255.
    """

    heading_Kp: float = 2.0
    heading_Kd: float = 1.0
    heading_Ki: float = 0.05
    pitch_Kp: float = 2.0
    pitch_Kd: float = 1.0
    pitch_Ki: float = 0.05
    fin_max: float = math.radians(20.0)
    rudder_sign: int = 1
    stern_sign: int = 1
    motor_byte_per_mps: float = 40.0

    def __post_init__(self):
        for f in ("heading_Kp", "heading_Kd", "heading_Ki", "pitch_Kp", "pitch_Kd", "pitch_Ki"):
            _num(f"omp.{f}", getattr(self, f), lo=0.0)
        _num("omp.fin_max_deg", math.degrees(self.fin_max), positive=True, hi=90.0, unit="deg")
        for f in ("rudder_sign", "stern_sign"):
            if getattr(self, f) not in (1, -1):
                raise ConfigError(f"omp.{f}", f"must be 1 or -1, got {getattr(self, f)!r}")
        _num("omp.motor_byte_per_mps", self.motor_byte_per_mps, positive=True)


@dataclass(frozen=True)
class DriverConfig:
    """The 5 Hz loop and its commands.

    ``rate_hz``: guidance rate; the loop is scheduled by integer tick counts of ``1 / rate_hz``.
    ``command_every``: re-send the motion command every this many ticks (default every tick);
    it must be at most a quarter of ``command_timeout_s`` ("well before" the timeout).
    ``command_timeout_s``: the timeout field of ``$OMS``/``$OMP`` (0-120 s).
    ``osd_every``: send ``$OSD`` (data request) every this many ticks.
    ``osd_requests``: letters of ``$OSD`` (G GPS, C compass, S state, P power, D DVL).
    ``max_pitch``: ``$OMS`` max pitch (rad). ``oms_depth_lookahead``: horizontal distance (m) over
    which the desired pitch is turned into an ``$OMS`` depth target,
    ``z_cmd = z - L tan(theta_d)``, clamped to ``[0, max_depth]``.
    ``startup_timeout_s``: wait this long for the first navigation before giving up.
    ``max_duration_s``: mission time limit.
    """

    rate_hz: float = 5.0
    mode: str = "oms"
    command_every: int = 1
    command_timeout_s: int = 5
    osd_every: int = 1
    osd_requests: tuple[str, ...] = ("G", "C", "S", "P", "D")
    max_pitch: float = math.radians(20.0)
    oms_depth_lookahead: float = 10.0
    max_depth: float = 10.0
    startup_timeout_s: float = 30.0
    max_duration_s: float = 1800.0

    def __post_init__(self):
        _num("driver.rate_hz", self.rate_hz, positive=True, hi=100.0, unit="Hz")
        _choice("driver.mode", self.mode, MODES)
        _int("driver.command_every", self.command_every, lo=1, hi=10000)
        _int("driver.command_timeout_s", self.command_timeout_s, lo=1, hi=120)
        _int("driver.osd_every", self.osd_every, lo=1, hi=10000)
        if not isinstance(self.osd_requests, (tuple, list)) or not self.osd_requests:
            raise ConfigError("driver.osd_requests", f"must be a non-empty array of letters, got {self.osd_requests!r}")
        for r in self.osd_requests:
            _choice("driver.osd_requests", r, ("G", "C", "S", "P", "Y", "D"))
        _num("driver.max_pitch_deg", math.degrees(self.max_pitch), positive=True, hi=90.0, unit="deg")
        _num("driver.oms_depth_lookahead_m", self.oms_depth_lookahead, positive=True, hi=1000.0, unit="m")
        _num("driver.max_depth_m", self.max_depth, positive=True, hi=6000.0, unit="m")
        _num("driver.startup_timeout_s", self.startup_timeout_s, positive=True, hi=86400.0, unit="s")
        _num("driver.max_duration_s", self.max_duration_s, positive=True, hi=7 * 86400.0, unit="s")
        if self.command_every * self.period > self.command_timeout_s / 4.0:
            raise ConfigError(
                "driver.command_every",
                f"{self.command_every} ticks = {self.command_every * self.period:g} s is not well before the "
                f"{self.command_timeout_s} s command timeout (at most a quarter of it)",
            )

    @property
    def period(self) -> float:
        return 1.0 / self.rate_hz


@dataclass(frozen=True)
class MissionConfig:
    """A complete backseat mission."""

    name: str
    waypoints: tuple[Waypoint, ...]
    speed: float = 1.5
    acceptance_radius: float = 5.0
    switching: str = "sphere-or-passed-end"
    origin: tuple[float, float] | None = None
    geodesy: str = "ltp"
    on_complete: str = "handback"
    law: str = "afxtlos"
    law_params: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    driver: DriverConfig = field(default_factory=DriverConfig)
    watchdog: WatchdogConfig = field(default_factory=WatchdogConfig)
    iver: IverConfig = field(default_factory=IverConfig)
    omp: OmpConfig = field(default_factory=OmpConfig)
    gate: GateConfig = field(default_factory=GateConfig)
    fsync: bool = True
    max_leg: float = 2000.0
    max_start_distance: float = 500.0
    navigation: Any = None  # auvguide.navigation.aiding.NavigationConfig ([navigation] table); None = off

    def __post_init__(self):
        if len(self.waypoints) < 2:
            raise ConfigError("mission.waypoints", f"need at least 2 waypoints, got {len(self.waypoints)}")
        _num("mission.speed_mps", self.speed, positive=True, hi=10.0, unit="m/s")
        _num("mission.acceptance_radius_m", self.acceptance_radius, positive=True, hi=1000.0, unit="m")
        _num("mission.max_leg_m", self.max_leg, positive=True, hi=1e6, unit="m")
        _num("mission.max_start_distance_m", self.max_start_distance, positive=True, hi=1e6, unit="m")
        _choice("mission.geodesy", self.geodesy, PROJECTIONS)
        _choice("mission.on_complete", self.on_complete, ON_COMPLETE)
        _bool("log.fsync", self.fsync)
        for i, wp in enumerate(self.waypoints):
            _num(f"mission.waypoints[{i}].lat_deg", wp.lat_deg, lo=-85.0, hi=85.0, unit="deg")
            _num(f"mission.waypoints[{i}].lon_deg", wp.lon_deg, lo=-180.0, hi=180.0, unit="deg")
            _num(f"mission.waypoints[{i}].depth_m", wp.depth, lo=0.0, hi=self.driver.max_depth, unit="m")
        # timeouts of at least one cycle
        per = self.driver.period
        for key, v in (("watchdog.nav_timeout_s", self.watchdog.nav_timeout_s),
                       ("watchdog.loop_timeout_s", self.watchdog.loop_timeout_s),
                       ("watchdog.rate_alarm_s", self.watchdog.rate_alarm_s),
                       ("driver.startup_timeout_s", self.driver.startup_timeout_s)):
            if v < per:
                raise ConfigError(key, f"must be at least one cycle (1 / driver.rate_hz = {per:g} s), got {v!r}")
        if self.watchdog.clock_window_s < 5 * per:
            raise ConfigError("watchdog.clock_window_s", f"must be at least 5 cycles ({5 * per:g} s), "
                                                         f"got {self.watchdog.clock_window_s!r}")
        fr = self.frame
        ned = [fr.to_ned(w.lat_deg, w.lon_deg, w.depth) for w in self.waypoints]
        for i in range(1, len(ned)):
            d = math.dist(ned[i - 1][:2], ned[i][:2])
            if d > self.max_leg:
                raise ConfigError(f"mission.waypoints[{i}]",
                                  f"leg {i} from waypoint {i - 1} is {d:.0f} m long, more than mission.max_leg_m = "
                                  f"{self.max_leg:g} m (a sign or digit error in lat_deg/lon_deg?)")
        if self.origin is not None:
            d = math.hypot(*ned[0][:2])
            if d > self.max_leg:
                raise ConfigError("mission.origin", f"is {d:.0f} m from the first waypoint, more than "
                                                    f"mission.max_leg_m = {self.max_leg:g} m")

    @property
    def area_radius(self) -> float:
        """Radius (m) about the origin within which a fix is plausible (farthest waypoint + margin)."""
        wp = self.waypoints_ned()
        return float(np.max(np.hypot(wp[:, 0], wp[:, 1]))) + self.gate.area_margin

    @property
    def frame(self) -> LocalFrame:
        lat0, lon0 = self.origin if self.origin is not None else (self.waypoints[0].lat_deg, self.waypoints[0].lon_deg)
        return LocalFrame(lat0, lon0, projection=self.geodesy)

    def waypoints_ned(self) -> np.ndarray:
        fr = self.frame
        return np.array([fr.to_ned(w.lat_deg, w.lon_deg, w.depth) for w in self.waypoints])

    def make_law(self, name: str | None = None):
        """``(law, params)`` of the registered law ``name`` (default: the mission's) with the file's gains."""
        from auvguide.guidance import get_law

        name = self.law if name is None else name
        law = get_law(name)
        overrides = dict(self.law_params.get(name, {}))
        known = {f.name for f in fields(law.params_type)}
        for k in overrides:
            if k not in known:
                raise ConfigError(f"guidance.{name}.{k}", f"unknown parameter (known: {', '.join(sorted(known))})")
        try:
            return law, law.default_params(**overrides)
        except ConfigError as exc:
            raise ConfigError(f"guidance.{name}.{exc.field}", str(exc).split(": ", 1)[-1]) from None

    def make_policy(self):
        from auvguide.paths.switching import make_policy

        return make_policy(self.switching, R=self.acceptance_radius)


_DEG_KEYS = {"M_alpha", "M_beta", "M_theta", "epsilon", "alpha_hat0", "beta_hat0"}


def _law_params(table: Mapping) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    for law, params in table.items():
        if law == "law":
            continue
        params = _table(f"guidance.{law}", params)
        d: dict[str, float] = {}
        for k, v in params.items():
            if k.endswith("_deg"):
                base = k[: -len("_deg")]
                d[base] = math.radians(_num(f"guidance.{law}.{k}", v))
            else:
                if k in _DEG_KEYS:
                    raise ConfigError(f"guidance.{law}.{k}", f"is an angle: write it as {k}_deg")
                d[k] = v if isinstance(v, bool) else _num(f"guidance.{law}.{k}", v)
        out[law] = d
    return out


def mission_from_dict(doc: Mapping) -> MissionConfig:
    """Build and validate a :class:`MissionConfig` from a parsed TOML document."""
    _no_unknown("", doc, ("mission", "guidance", "driver", "watchdog", "iver", "omp", "log", "gate", "navigation"))
    m = _table("mission", doc.get("mission", {}))
    _no_unknown("mission", m, ("name", "speed_mps", "acceptance_radius_m", "switching", "origin", "geodesy",
                               "on_complete", "waypoints", "max_leg_m", "max_start_distance_m"))
    wps_raw = m.get("waypoints")
    if not isinstance(wps_raw, list):
        raise ConfigError("mission.waypoints", "must be an array of tables {lat_deg, lon_deg, depth_m}")
    wps = []
    for i, w in enumerate(wps_raw):
        w = _table(f"mission.waypoints[{i}]", w)
        _no_unknown(f"mission.waypoints[{i}]", w, ("lat_deg", "lon_deg", "depth_m"))
        for k in ("lat_deg", "lon_deg", "depth_m"):
            if k not in w:
                raise ConfigError(f"mission.waypoints[{i}].{k}", "is required")
        wps.append(Waypoint(_num(f"mission.waypoints[{i}].lat_deg", w["lat_deg"]),
                            _num(f"mission.waypoints[{i}].lon_deg", w["lon_deg"]),
                            _num(f"mission.waypoints[{i}].depth_m", w["depth_m"])))
    origin = None
    if "origin" in m:
        o = _table("mission.origin", m["origin"])
        _no_unknown("mission.origin", o, ("lat_deg", "lon_deg"))
        origin = (_num("mission.origin.lat_deg", o.get("lat_deg")), _num("mission.origin.lon_deg", o.get("lon_deg")))
    g = _table("guidance", doc.get("guidance", {}))
    d = dict(_table("driver", doc.get("driver", {})))
    dkw: dict[str, Any] = {}
    for k, v in d.items():
        if k in ("max_pitch_deg",):
            dkw["max_pitch"] = math.radians(_num(f"driver.{k}", v))
        elif k in ("oms_depth_lookahead_m", "max_depth_m"):
            dkw[k[:-2]] = v
        elif k == "osd_requests":
            if not isinstance(v, list) or not all(isinstance(r, str) for r in v):
                raise ConfigError("driver.osd_requests", f"must be an array of letters (G, C, S, P, Y, D), got {v!r}")
            dkw[k] = tuple(v)
        elif k in {f.name for f in fields(DriverConfig)} and k not in ("max_pitch", "oms_depth_lookahead", "max_depth"):
            dkw[k] = v
        else:
            raise ConfigError(f"driver.{k}", "unknown key")
    wd = _table("watchdog", doc.get("watchdog", {}))
    _no_unknown("watchdog", wd, [f.name for f in fields(WatchdogConfig)])
    iv = _table("iver", doc.get("iver", {}))
    _no_unknown("iver", iv, [f.name for f in fields(IverConfig)])
    if "require_checksum" in iv:
        _bool("iver.require_checksum", iv["require_checksum"])
    gt = _table("gate", doc.get("gate", {}))
    _no_unknown("gate", gt, ("max_speed_mps", "jump_allowance_m", "area_margin_m"))
    gkw = {k.rsplit("_", 1)[0]: v for k, v in gt.items()}
    om = dict(_table("omp", doc.get("omp", {})))
    okw: dict[str, Any] = {}
    for k, v in om.items():
        if k == "fin_max_deg":
            okw["fin_max"] = math.radians(_num("omp.fin_max_deg", v))
        elif k in {f.name for f in fields(OmpConfig)} and k != "fin_max":
            okw[k] = v
        else:
            raise ConfigError(f"omp.{k}", "unknown key")
    lg = _table("log", doc.get("log", {}))
    _no_unknown("log", lg, ("fsync",))
    for k in ("max_leg_m", "max_start_distance_m", "speed_mps", "acceptance_radius_m"):
        if k in m:
            _num(f"mission.{k}", m[k])
    try:
        iver = IverConfig(**iv)
    except ConfigError as exc:
        raise ConfigError(f"iver.{exc.field}", str(exc).split(": ", 1)[-1]) from None
    name = _str("mission.name", m.get("name", "mission"))
    law = g.get("law", "afxtlos")
    if not isinstance(law, str):
        raise ConfigError("guidance.law", "must be a law name")
    _str("mission.switching", m.get("switching", "sphere-or-passed-end"))
    cfg = MissionConfig(
        name=name,
        waypoints=tuple(wps),
        speed=m.get("speed_mps", 1.5),
        acceptance_radius=m.get("acceptance_radius_m", 5.0),
        switching=m.get("switching", "sphere-or-passed-end"),
        origin=origin,
        geodesy=m.get("geodesy", "ltp"),
        on_complete=m.get("on_complete", "handback"),
        law=law,
        law_params=_law_params(g),
        driver=DriverConfig(**dkw),
        watchdog=WatchdogConfig(**wd),
        iver=iver,
        omp=OmpConfig(**okw),
        gate=GateConfig(**gkw),
        fsync=_bool("log.fsync", lg.get("fsync", True)),
        max_leg=m.get("max_leg_m", 2000.0),
        max_start_distance=m.get("max_start_distance_m", 500.0),
        navigation=_navigation(doc.get("navigation")),
    )
    cfg.make_law()  # unknown law or bad gains fail here, naming the key
    cfg.make_policy()
    return cfg


def _navigation(table):
    from auvguide.navigation.aiding import navigation_from_table

    return navigation_from_table(table)


def load_mission(path: str | Path) -> MissionConfig:
    p = Path(path)
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError("--mission", f"file not found: {p}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError("--mission", f"{p} is not UTF-8 text (byte {exc.start}: {exc.reason})") from None
    except OSError as exc:
        raise ConfigError("--mission", f"cannot read {p}: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("--mission", f"{p}: not valid TOML: {exc}") from None
    return mission_from_dict(doc)


def field_mission_waypoints(lat0: float = 40.4237, lon0: float = -86.9212, leg: float = 100.0,
                            depth: float = 2.0) -> list[tuple[float, float, float]]:
    """The paper's field mission shape: surface start, two waypoints at ``depth``, surface end,
    legs of ``leg`` m (north, east, south), as (lat_deg, lon_deg, depth_m)."""
    fr = LocalFrame(lat0, lon0, projection="ltp")
    ned = [(0.0, 0.0, 0.0), (leg, 0.0, depth), (leg, leg, depth), (0.0, leg, 0.0)]
    out = []
    for x, y, z in ned:
        lat, lon = fr.to_geodetic(x, y)
        out.append((round(lat, 7), round(lon, 7), z))
    return out


def example_config(law: str = "afxtlos", mode: str = "oms") -> str:
    """A complete mission file: the paper's field mission shape and field-table gains."""
    wps = "\n".join(
        f"  {{ lat_deg = {lat:.7f}, lon_deg = {lon:.7f}, depth_m = {z:.1f} }},"
        for lat, lon, z in field_mission_waypoints()
    )
    return f'''# auvguide backseat mission (TOML). Units: SI unless the key says otherwise (_deg, _kn, _ft).
# Waypoints are WGS-84 latitude/longitude and depth; local NED about the origin (default: first waypoint).

[mission]
name = "field-straight"
speed_mps = 1.5              # commanded speed through the water (OMS speed is sent in knots)
acceptance_radius_m = 5.0    # waypoint acceptance sphere (paper eq. (40))
switching = "sphere-or-passed-end"  # auvguide.paths.switching policy: the sphere, or passing the leg's end
geodesy = "ltp"              # exact WGS-84 local tangent plane (or "flat-earth"; see docs/backseat.md)
max_leg_m = 2000.0           # a longer leg is refused (a sign or digit error in a waypoint)
max_start_distance_m = 500.0 # first fix farther than this from the first waypoint: refuse to start
on_complete = "handback"     # handback | surface | stop
# origin = {{ lat_deg = 40.4237, lon_deg = -86.9212 }}
waypoints = [
{wps}
]

[guidance]
law = "{law}"                # los | ilos | alos | fxtlos | afxtlos | tvld-afxtlos

# Gains: the paper's field table ("Setups of ALOS, AFxTLOS, and TVLD-AFxTLOS guidance in field tests").
[guidance.alos]
Delta_h = 30.0
Delta_v = 30.0
gamma_h = 0.002
gamma_v = 0.002
freeze_unreliable = true     # hold the estimates while the position is unreliable (docs/navigation.md)
freeze_saturated = true      # no adaptation while a fin or the commanded pitch is at its limit
hold_recover_s = 20.0        # after a hold, adapt with a gain ramped from 0 to 1 over this time (s)

[guidance.afxtlos]
Delta_h = 30.0
Delta_v = 30.0
gamma_h = 0.002
gamma_v = 0.002
k1 = 1.0
k2 = 1.0
mu = 2.0
freeze_unreliable = true     # hold the estimates while the position is unreliable (docs/navigation.md)
freeze_saturated = true      # no adaptation while a fin or the commanded pitch is at its limit
hold_recover_s = 20.0        # after a hold, adapt with a gain ramped from 0 to 1 over this time (s)

[guidance.tvld-afxtlos]
Delta_h_max = 50.0
Delta_h_min = 30.0
Delta_v_max = 50.0
Delta_v_min = 30.0
k_Delta_y = 1.0
k_Delta_z = 1.0
gamma_h = 0.002
gamma_v = 0.002
k1 = 1.0
k2 = 1.0
mu = 2.0
freeze_unreliable = true     # hold the estimates while the position is unreliable (docs/navigation.md)
freeze_saturated = true      # no adaptation while a fin or the commanded pitch is at its limit
hold_recover_s = 20.0        # after a hold, adapt with a gain ramped from 0 to 1 over this time (s)

[guidance.fxtlos]            # crab angles measured from the DVL
Delta_h = 30.0
Delta_v = 30.0
k1 = 1.0
k2 = 1.0
mu = 2.0

[guidance.los]
Delta_h = 30.0
Delta_v = 30.0

[guidance.ilos]
Delta_h = 30.0
Delta_v = 30.0
freeze_unreliable = true     # hold the estimates while the position is unreliable (docs/navigation.md)
freeze_saturated = true      # no adaptation while a fin or the commanded pitch is at its limit
hold_recover_s = 20.0        # after a hold, adapt with a gain ramped from 0 to 1 over this time (s)

[driver]
rate_hz = 5.0                # the paper ran its guidance at 5 Hz
mode = "{mode}"                # oms: heading/depth/speed to the frontseat's loops; omp: backseat PIDs, fin bytes
command_every = 1            # ticks between motion commands (<= timeout / 4)
command_timeout_s = 5        # OMS/OMP timeout field (0-120 s)
osd_every = 1                # ticks between $OSD data requests
osd_requests = ["G", "C", "S", "P", "D"]
max_pitch_deg = 20.0         # OMS max pitch
oms_depth_lookahead_m = 10.0 # OMS depth target z - L tan(theta_d)
max_depth_m = 10.0
startup_timeout_s = 30.0
max_duration_s = 1800.0

[watchdog]
nav_timeout_s = 2.0          # navigation older than this -> safe action
loop_timeout_s = 1.0         # guidance loop stalled this long -> safe action
action = "handback"          # handback | surface | stop
exit_after_s = 10.0          # keep re-sending the safe action this long after a trip, then exit
min_rate_fraction = 0.8      # loop below 80 % of rate_hz ...
rate_alarm_s = 3.0           # ... for longer than this -> safe action (cycle_rate)
clock_tolerance = 0.2        # frontseat navigation clock rate off by > 20 % ...
clock_window_s = 10.0        # ... in two consecutive windows of this -> safe action (clock_mismatch)

[gate]                       # navigation plausibility gate: rejected fixes are counted and logged
max_speed_mps = 4.0          # implied speed over ground since the last accepted fix
jump_allowance_m = 25.0      # plus a one-off step (GPS correcting dead reckoning at the surface)
area_margin_m = 1000.0       # fixes farther than the farthest waypoint + this from the origin

[iver]
remote_helm_major = 5        # OMS depth in feet below version 5, metres from 5
osi_depth_unit = "ft"
compass_depth_unit = "ft"
require_checksum = true

[omp]                        # only for mode = "omp"
heading_Kp = 2.0
heading_Kd = 1.0
heading_Ki = 0.05
pitch_Kp = 2.0
pitch_Kd = 1.0
pitch_Ki = 0.05
fin_max_deg = 20.0
rudder_sign = 1
stern_sign = 1
motor_byte_per_mps = 40.0

[navigation]                 # docs/navigation.md
filter = true                # DVL/compass dead reckoning + GPS fixes in a Kalman filter, chi-square gate,
                             # corrections spread over blend_s; false = the frontseat's position as sent
sigma_gps_m = 2.5            # GPS fix 1-sigma per axis
gate_chi2 = 13.82            # reject fixes whose normalised innovation exceeds this (99.9 %, 2 dof)
blend_s = 20.0               # an accepted correction is spread over this time
blend_hold_m = 1.5           # position unreliable while a correction larger than this is blended in
reject_hold_s = 10.0         # ... and this long after a rejected fix
max_sigma_m = 20.0           # ... and while the 1-sigma uncertainty exceeds this

[log]
fsync = true                 # fsync every cycle: a power cut loses at most the last cycle
'''
