"""Typed, validated scenario files (TOML).

A scenario file has the sections below; every key carries its unit in its name (``_m``, ``_s``,
``_deg``, ``_m_s``, ``_hz``, ``_rpm``) and angles are degrees *only in the file*. Loading converts
nothing: the runner converts to SI/radians when it builds the simulation. Unknown keys, a key with the
wrong unit suffix, wrong types and out-of-range values raise :class:`ConfigError` whose ``field`` is
the dotted path (``switching.radius_m``) — the CLI prints it as one line and exits with code 2.

``auvguide example-config`` prints a complete commented file (:data:`EXAMPLE_TOML`).
"""

from __future__ import annotations

import difflib
import math
from auvguide._compat import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping, get_args, get_origin, get_type_hints

from auvguide.core.errors import ConfigError

_UNIT_SUFFIXES = ("_m_s", "_deg_s", "_deg", "_rad", "_m", "_s", "_hz", "_rpm", "_kn", "_ft")


def _doc(text: str, **kw) -> Any:
    return field(metadata={"doc": text}, **kw)


def _unit_hint(key: str, allowed: list[str]) -> str:
    stem = key
    for suf in _UNIT_SUFFIXES:
        if key.endswith(suf):
            stem = key[: -len(suf)]
            break
    same_stem = [a for a in allowed if a == stem or any(a == stem + s for s in _UNIT_SUFFIXES)]
    if same_stem:
        return f"wrong unit; use {same_stem[0]!r}"
    close = difflib.get_close_matches(key, allowed, n=1)
    return f"unknown key; did you mean {close[0]!r}?" if close else f"unknown key; allowed: {', '.join(allowed)}"


def _check_type(path: str, value: Any, hint: Any) -> Any:
    origin = get_origin(hint)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(path, f"must be a number, got {value!r}")
        v = float(value)
        if not math.isfinite(v):
            raise ConfigError(path, f"must be finite, got {value!r}")
        return v
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(path, f"must be an integer, got {value!r}")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(path, f"must be true or false, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(path, f"must be a string, got {value!r}")
        return value
    if origin is tuple:  # tuple[tuple[float, ...], ...] or tuple[float, ...]
        args = get_args(hint)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(path, f"must be a list, got {value!r}")
        inner = args[0]
        return tuple(_check_type(f"{path}[{i}]", v, inner) for i, v in enumerate(value))
    if origin is type(None) or hint is Any:
        return value
    # Optional[X] / X | None
    args = get_args(hint)
    if args and type(None) in args:
        if value is None:
            return None
        inner = [a for a in args if a is not type(None)][0]
        return _check_type(path, value, inner)
    return value


def from_mapping(cls, data: Mapping[str, Any] | None, path: str):
    """Build dataclass ``cls`` from a TOML table, strictly (unknown keys and bad types rejected)."""
    data = {} if data is None else data
    if not isinstance(data, Mapping):
        raise ConfigError(path, f"must be a table, got {data!r}")
    hints = get_type_hints(cls)
    names = [f.name for f in fields(cls)]
    for key in data:
        if key not in names:
            raise ConfigError(f"{path}.{key}" if path else key, _unit_hint(key, names))
    kwargs = {}
    for f in fields(cls):
        if f.name not in data:
            continue
        hint = hints[f.name]
        sub = f.metadata.get("section")
        fpath = f"{path}.{f.name}" if path else f.name
        if sub is not None:
            kwargs[f.name] = from_mapping(sub, data[f.name], fpath)
        elif f.metadata.get("free_table"):
            if not isinstance(data[f.name], Mapping):
                raise ConfigError(fpath, "must be a table")
            kwargs[f.name] = MappingProxyType(dict(data[f.name]))
        else:
            kwargs[f.name] = _check_type(fpath, data[f.name], hint)
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        if path and not exc.field.startswith(path):
            raise ConfigError(f"{path}.{exc.field}", str(exc).split(": ", 1)[1]) from None
        raise


def _positive(path: str, value: float, allow_zero: bool = False) -> None:
    if value < 0 or (value == 0 and not allow_zero):
        raise ConfigError(path, f"must be {'>= 0' if allow_zero else '> 0'}, got {value!r}")


def _choice(path: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ConfigError(path, f"must be one of {', '.join(choices)}; got {value!r}")


@dataclass(frozen=True)
class ScenarioInfo:
    id: str = _doc("versioned id, e.g. 'paper/straight-v1'; an id never changes meaning", default="custom/unnamed-v1")
    description: str = _doc("free text", default="")

    def __post_init__(self):
        if not self.id or " " in self.id:
            raise ConfigError("id", f"must be a non-empty id without spaces, got {self.id!r}")


PATH_KINDS = ("waypoints", "dubins")


@dataclass(frozen=True)
class PathSpec:
    kind: str = _doc("'waypoints' (explicit list) or 'dubins' (3-D Dubins path sampled into waypoints)", default="waypoints")
    waypoints_ned_m: tuple[tuple[float, ...], ...] = _doc("N x 3 NED waypoints (m), for kind = 'waypoints'", default=())
    start_ned_m: tuple[float, ...] = _doc("dubins: start position (m)", default=(0.0, 0.0, 0.0))
    start_heading_deg: float = _doc("dubins: start heading (deg from north)", default=0.0)
    goal_ned_m: tuple[float, ...] = _doc("dubins: goal position (m)", default=(0.0, 0.0, 100.0))
    goal_heading_deg: float = _doc("dubins: goal heading (deg from north)", default=180.0)
    turn_radius_m: float = _doc("dubins: minimum turning radius (m)", default=20.0)
    max_flight_path_angle_deg: float = _doc("dubins: bound on the climb/descent angle (deg)", default=15.0)
    spacing_m: float = _doc("dubins: distance between sampled waypoints (m); must exceed the acceptance radius", default=10.0)
    word: str = _doc("dubins: 2-D word ('shortest' or LSL, RSR, LSR, RSL, RLR, LRL)", default="shortest")
    helix: str = _doc("dubins: where extra helical turns go when the descent needs length ('first', 'middle' or 'last' arc)", default="first")

    def __post_init__(self):
        _choice("kind", self.kind, PATH_KINDS)
        if self.kind == "waypoints":
            if len(self.waypoints_ned_m) < 2:
                raise ConfigError("waypoints_ned_m", f"needs at least 2 waypoints, got {len(self.waypoints_ned_m)}")
            for i, w in enumerate(self.waypoints_ned_m):
                if len(w) != 3:
                    raise ConfigError(f"waypoints_ned_m[{i}]", f"must be [north, east, down] (m), got {list(w)}")
        for name in ("start_ned_m", "goal_ned_m"):
            if len(getattr(self, name)) != 3:
                raise ConfigError(name, "must be [north, east, down] (m)")
        _positive("turn_radius_m", self.turn_radius_m)
        _positive("spacing_m", self.spacing_m)
        if not 0 < self.max_flight_path_angle_deg < 90:
            raise ConfigError("max_flight_path_angle_deg", f"must be in (0, 90), got {self.max_flight_path_angle_deg}")
        _choice("word", self.word, ("shortest", "LSL", "RSR", "LSR", "RSL", "RLR", "LRL"))
        _choice("helix", self.helix, ("first", "middle", "last"))


SWITCH_POLICIES = ("sphere", "circle", "mss", "along-track", "sphere-or-passed", "circle-or-passed")


@dataclass(frozen=True)
class SwitchingSpec:
    policy: str = _doc(
        "'sphere' (paper eq. (40)), 'mss' (ALOS3D: applied one call late), 'along-track' (passed the end), "
        "'sphere-or-passed' (sphere, with a passed-the-end fallback), 'circle' (horizontal circle), 'circle-or-passed'",
        default="sphere",
    )
    radius_m: float = _doc("acceptance radius R (m)", default=4.0)

    def __post_init__(self):
        _choice("policy", self.policy, SWITCH_POLICIES)
        _positive("radius_m", self.radius_m)


@dataclass(frozen=True)
class VehicleSpec:
    model: str = _doc("vehicle model: 'remus100'", default="remus100")
    initial_heading: str = _doc("'first-segment' (along the first segment) or 'fixed' (use initial_heading_deg)", default="first-segment")
    initial_heading_deg: float = _doc("initial heading when initial_heading = 'fixed' (deg)", default=0.0)
    initial_speed_m_s: float = _doc("initial surge speed (m/s); the paper starts at rest", default=0.0)
    mss_quirks: bool = _doc("reproduce MSS's model quirks (true) or use the corrected variants (false)", default=True)

    def __post_init__(self):
        _choice("model", self.model, ("remus100",))
        _choice("initial_heading", self.initial_heading, ("first-segment", "fixed"))
        _positive("initial_speed_m_s", self.initial_speed_m_s, allow_zero=True)


@dataclass(frozen=True)
class PidSpec:
    kind: str = _doc("'pid' (paper eqs. (37)/(38)) or, for heading, 'smc' (MSS integral SMC)", default="pid")
    kp: float = _doc("proportional gain (rad/rad)", default=5.0)
    kd: float = _doc("derivative gain (rad s/rad)", default=2.0)
    ki: float = _doc("integral gain (rad/(rad s))", default=0.3)

    def __post_init__(self):
        _choice("kind", self.kind, ("pid", "smc"))
        for n in ("kp", "kd", "ki"):
            _positive(n, getattr(self, n), allow_zero=True)


@dataclass(frozen=True)
class SpeedSpec:
    kind: str = _doc("'speed-pi' (PI loop on the speed U = |[u v w]|) or 'rpm' (fixed propeller rpm with MSS's ramp)", default="speed-pi")
    u_d_m_s: float = _doc("desired speed U = |[u v w]| (m/s) for 'speed-pi' (the body velocity's norm, not the surge u alone)", default=2.0)
    n_rpm: float = _doc("propeller speed (rpm) for 'rpm'", default=1200.0)

    def __post_init__(self):
        _choice("kind", self.kind, ("speed-pi", "rpm"))
        _positive("u_d_m_s", self.u_d_m_s)
        if not 0 < self.n_rpm <= 1525:
            raise ConfigError("n_rpm", f"must be in (0, 1525], got {self.n_rpm}")


@dataclass(frozen=True)
class AutopilotSpec:
    rate_hz: float = _doc("autopilot rate (Hz); 1/(sim.h_s * rate_hz) must be a whole number of steps", default=20.0)
    fin_limit_deg: float = _doc("rudder and stern-plane limit (deg)", default=20.0)
    los_observer: bool = _doc("filter the guidance commands through MSS's LOS observer", default=False)
    los_observer_K_f: float = _doc("LOS observer gain K_f (1/s)", default=0.5)
    pitch: PidSpec = field(default_factory=lambda: PidSpec(kp=5.0, kd=2.0, ki=0.3), metadata={"section": PidSpec, "doc": "pitch PID"})
    heading: PidSpec = field(default_factory=lambda: PidSpec(kp=5.0, kd=2.0, ki=0.3), metadata={"section": PidSpec, "doc": "heading PID"})
    speed: SpeedSpec = field(default_factory=SpeedSpec, metadata={"section": SpeedSpec, "doc": "speed loop"})

    def __post_init__(self):
        _positive("rate_hz", self.rate_hz)
        if not 0 < self.fin_limit_deg <= 20:
            raise ConfigError("fin_limit_deg", f"must be in (0, 20] (the model saturates at 20), got {self.fin_limit_deg}")
        _positive("los_observer_K_f", self.los_observer_K_f)
        if self.pitch.kind != "pid":
            raise ConfigError("pitch.kind", "the pitch autopilot is a PID ('pid')")


CURRENT_KINDS = ("paper", "mss-demo", "constant", "gauss-markov", "none")


@dataclass(frozen=True)
class CurrentSpec:
    kind: str = _doc("'paper' (section Simulation), 'mss-demo' (MSS SIMremus100 method 4), 'constant', 'gauss-markov' or 'none'", default="paper")
    speed_m_s: float = _doc("horizontal current speed (m/s) (paper: 0.5); the mean for 'gauss-markov'", default=0.5)
    direction_deg: float = _doc("current direction (deg from north) (paper: 150)", default=150.0)
    direction_convention: str = _doc("'towards' (MSS betaVc: where the water flows to) or 'from'", default="towards")
    vertical_m_s: float = _doc("constant/gauss-markov: vertical current w_c (m/s, + down)", default=0.0)
    change_at_s: float = _doc("paper: time after which the current becomes time-varying (s); the paper: 'half of the simulation'", default=150.0)
    speed_reading: str = _doc("paper: 'added' (mean after the change = speed + speed_change, 0.65 m/s) or 'new-mean' (= speed_change)", default="added")
    speed_change_m_s: float = _doc("paper: the 'average value of 0.15 m/s' of the speed noise", default=0.15)
    speed_std_m_s: float = _doc("paper: standard deviation of the speed noise after the change (m/s)", default=0.02)
    direction_after_deg: float = _doc("paper: mean direction after the change (deg)", default=160.0)
    direction_std: float = _doc("paper: standard deviation of the direction after the change, in direction_std_unit", default=0.1)
    direction_std_unit: str = _doc("paper: 'deg' or 'rad' (the paper does not say)", default="deg")
    noise: str = _doc("paper: 'per-sample' (a draw every guidance period, held), 'per-step' (every base step) or 'gauss-markov' (MSS-like filtered)", default="per-sample")
    vertical: str = _doc("paper: 'uniform-current' (heave current U[low, high], mean 0.6: the literal reading), 'zero-mean-uniform', 'zero-mean-wave' or 'none'", default="uniform-current")
    vertical_low_m_s: float = _doc("paper: vertical disturbance lower bound (m/s)", default=0.4)
    vertical_high_m_s: float = _doc("paper: vertical disturbance upper bound (m/s)", default=0.8)
    time_constant_s: float = _doc("gauss-markov: correlation time of the speed and direction (s)", default=60.0)
    sigma_m_s: float = _doc("gauss-markov: stationary standard deviation of the speed (m/s)", default=0.05)
    sigma_direction_deg: float = _doc("gauss-markov: stationary standard deviation of the direction (deg)", default=0.0)
    mss_variant: str = _doc("mss-demo: 'head' or '2024'", default="head")

    def __post_init__(self):
        _choice("kind", self.kind, CURRENT_KINDS)
        _positive("speed_m_s", self.speed_m_s, allow_zero=True)
        _choice("direction_convention", self.direction_convention, ("towards", "from"))
        _positive("change_at_s", self.change_at_s, allow_zero=True)
        _choice("speed_reading", self.speed_reading, ("added", "new-mean"))
        _positive("speed_std_m_s", self.speed_std_m_s, allow_zero=True)
        _positive("direction_std", self.direction_std, allow_zero=True)
        _choice("direction_std_unit", self.direction_std_unit, ("deg", "rad"))
        _choice("noise", self.noise, ("per-sample", "per-step", "gauss-markov"))
        _choice("vertical", self.vertical, ("uniform-current", "zero-mean-uniform", "zero-mean-wave", "none"))
        if self.vertical_high_m_s < self.vertical_low_m_s:
            raise ConfigError("vertical_high_m_s", "must be >= vertical_low_m_s")
        _positive("time_constant_s", self.time_constant_s)
        _positive("sigma_m_s", self.sigma_m_s, allow_zero=True)
        _positive("sigma_direction_deg", self.sigma_direction_deg, allow_zero=True)
        _choice("mss_variant", self.mss_variant, ("head", "2024"))


@dataclass(frozen=True)
class SimSpec:
    h_s: float = _doc("base integration step h (s) (MSS: 0.05)", default=0.05)
    integrator: str = _doc("'rk4' or 'euler'", default="rk4")
    guidance_rate_hz: float = _doc("guidance rate (Hz) (paper: 10 in simulation)", default=10.0)
    t_max_s: float = _doc("hard stop (s); a run that has not completed by then has status 'timeout'", default=600.0)
    run_on_s: float = _doc("time simulated after the path is completed (s)", default=0.0)
    record_every: int = _doc("record every n-th base step", default=2)

    def __post_init__(self):
        _positive("h_s", self.h_s)
        _choice("integrator", self.integrator, ("rk4", "euler"))
        _positive("guidance_rate_hz", self.guidance_rate_hz)
        _positive("t_max_s", self.t_max_s)
        _positive("run_on_s", self.run_on_s, allow_zero=True)
        if self.record_every < 1:
            raise ConfigError("record_every", f"must be >= 1, got {self.record_every}")
        ticks = 1.0 / (self.h_s * self.guidance_rate_hz)
        if abs(ticks - round(ticks)) > 1e-9 or round(ticks) < 1:
            raise ConfigError("guidance_rate_hz", f"1/(h_s * rate) must be a whole number of steps, got {ticks:g}")


@dataclass(frozen=True)
class NavigationSpec:
    enabled: bool = _doc("fly the guidance on simulated sensors and the navigation filter instead of the true "
                         "position (docs/navigation.md); false: the true position (the paper)", default=False)
    filter: bool = _doc("use the navigation filter; false: raw dead reckoning set to each GPS fix (a frontseat "
                        "without a filter)", default=True)
    sensors: str = _doc("sensor models: 'typical' (datasheet values) or 'typical,dvl.noise_std=0.02,gps.delay_s=0.5' "
                        "(SI, angles in rad)", default="typical")
    filter_params: str = _doc("navigation filter parameters, e.g. 'sigma_gps=2.5,blend_s=20' (NavFilterParams "
                              "fields, SI; empty: the defaults)", default="")
    gps_period_s: float = _doc("time between GPS fixes at the surface (s)", default=1.0)
    seabed_depth_m: float = _doc("flat seabed depth for the DVL's bottom lock (m); 0: always in range", default=0.0)
    first_fix_jump_m: tuple[float, ...] = _doc("(north, east) offset of the first fix after each dive (m)",
                                               default=(0.0, 0.0))

    def __post_init__(self):
        self.to_config()  # validates every key (ConfigError naming it)

    def to_config(self):
        """The simulator's :class:`~auvguide.navigation.simnav.NavSimConfig` (also when not enabled)."""
        from auvguide.navigation.aiding import navigation_from_table
        from auvguide.navigation.sensors import SensorSpec
        from auvguide.navigation.simnav import NavSimConfig

        spec = SensorSpec.parse(self.sensors)
        if spec is None:
            raise ConfigError("sensors", f"must be 'typical' or 'typical,<sensor>.<field>=value,...', got {self.sensors!r}")
        table: dict[str, Any] = {}
        for item in (i.strip() for i in self.filter_params.split(",")):
            if not item:
                continue
            if "=" not in item:
                raise ConfigError("filter_params", f"{item!r} is not <field>=value")
            k, v = (x.strip() for x in item.split("=", 1))
            try:
                table[k] = float(v)
            except ValueError:
                raise ConfigError(f"filter_params.{k}", f"must be a number, got {v!r}") from None
        try:
            params = navigation_from_table(table).params
        except ConfigError as exc:
            raise ConfigError("filter_params." + exc.field.split(".", 1)[-1], str(exc).split(": ", 1)[-1]) from None
        if self.seabed_depth_m < 0:
            raise ConfigError("seabed_depth_m", f"must be >= 0 (0: always in range), got {self.seabed_depth_m}")
        try:
            return NavSimConfig(sensors=spec, filter=params if self.filter else None, gps_period_s=self.gps_period_s,
                                seabed_depth_m=self.seabed_depth_m if self.seabed_depth_m > 0 else math.inf,
                                first_fix_jump_m=self.first_fix_jump_m)
        except ConfigError as exc:
            raise ConfigError(exc.field.replace("navigation.", "", 1), str(exc).split(": ", 1)[-1]) from None


@dataclass(frozen=True)
class Scenario:
    """A complete, validated scenario. ``guidance`` maps a law name to its parameter overrides."""

    scenario: ScenarioInfo = field(default_factory=ScenarioInfo, metadata={"section": ScenarioInfo})
    path: PathSpec = field(default_factory=lambda: PathSpec(waypoints_ned_m=((0, 0, 0), (100, 0, 10))), metadata={"section": PathSpec})
    switching: SwitchingSpec = field(default_factory=SwitchingSpec, metadata={"section": SwitchingSpec})
    vehicle: VehicleSpec = field(default_factory=VehicleSpec, metadata={"section": VehicleSpec})
    autopilot: AutopilotSpec = field(default_factory=AutopilotSpec, metadata={"section": AutopilotSpec})
    current: CurrentSpec = field(default_factory=CurrentSpec, metadata={"section": CurrentSpec})
    sim: SimSpec = field(default_factory=SimSpec, metadata={"section": SimSpec})
    navigation: NavigationSpec = field(default_factory=NavigationSpec, metadata={"section": NavigationSpec})
    laws: tuple[str, ...] = _doc("laws that `reproduce` runs by default", default=("alos", "afxtlos", "tvld-afxtlos"))
    guidance: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}), metadata={"free_table": True})

    def __post_init__(self):
        from auvguide.guidance import law_names

        known = law_names()
        for name in self.laws:
            if name not in known:
                raise ConfigError("laws", f"unknown guidance law {name!r}; known: {', '.join(known)}")
        for name, table in self.guidance.items():
            if name not in known:
                raise ConfigError(f"guidance.{name}", f"unknown guidance law; known: {', '.join(known)}")
            if not isinstance(table, Mapping):
                raise ConfigError(f"guidance.{name}", "must be a table of parameter values")

        ticks = 1.0 / (self.sim.h_s * self.autopilot.rate_hz)
        if abs(ticks - round(ticks)) > 1e-9 or round(ticks) < 1:
            raise ConfigError("autopilot.rate_hz", f"1/(sim.h_s * rate_hz) must be a whole number of steps, got {ticks:g}")

    @property
    def id(self) -> str:
        return self.scenario.id


def parse_scenario(data: Mapping[str, Any]) -> Scenario:
    """Validate a parsed TOML document into a :class:`Scenario`.

    The ``[path]`` table is required: a file without it (an empty file, say) is refused rather than run on
    a default path the user never wrote."""
    scenario = from_mapping(Scenario, data, "")  # unknown keys and bad values first
    if "path" not in data:
        raise ConfigError("path", "missing: a scenario must define its [path] table (see `auvguide example-config`)")
    return scenario


def load_scenario_file(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError("scenario", f"no such scenario file or id: {str(path)!r}")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(p), f"not valid TOML: {exc}") from None
    return parse_scenario(data)


def law_params_from_table(law, table: Mapping[str, Any], path: str):
    """Build a law's frozen params from a TOML table: keys are params fields, ``<field>_deg`` in degrees.

    Unit suffixes ``_m`` and ``_s`` are accepted for fields that carry them in their docstring unit.
    """
    valid = [f.name for f in fields(law.params_type)]
    kwargs: dict[str, Any] = {}
    for key, value in table.items():
        name, scale = key, 1.0
        if key not in valid:
            for suf, sc in (("_deg", math.pi / 180.0), ("_rad", 1.0), ("_m", 1.0), ("_s", 1.0), ("_m_s", 1.0)):
                if key.endswith(suf) and key[: -len(suf)] in valid:
                    name, scale = key[: -len(suf)], sc
                    break
            else:
                raise ConfigError(f"{path}.{key}", _unit_hint(key, valid))
        if isinstance(value, bool):
            kwargs[name] = value
        elif isinstance(value, (int, float)):
            kwargs[name] = float(value) * scale
        else:
            kwargs[name] = value
    try:
        return law.params_type(**kwargs)
    except ConfigError as exc:
        raise ConfigError(f"{path}.{exc.field}", str(exc).split(": ", 1)[1]) from None
    except TypeError as exc:
        raise ConfigError(path, str(exc)) from None


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return str(v)


def example_toml(base: Scenario | None = None) -> str:
    """A complete, commented scenario file generated from the schema (every key, its unit and meaning).

    ``base`` supplies the values. By default they are the settings of ``paper/straight-v1`` (the paper's
    straight path, as ``auvguide reproduce straight`` runs it), with AFxTLOS as the first law, so that
    ``auvguide run THIS_FILE`` runs AFxTLOS and ``--set guidance.k1=2`` sets its gain k1.
    """
    import dataclasses

    if base is None:
        from auvguide.scenarios.catalogue import load_scenario

        paper = load_scenario("paper/straight-v1")
        base = dataclasses.replace(
            paper,
            scenario=ScenarioInfo(id="custom/example-v1",
                                  description="example: the settings of paper/straight-v1 (the paper's straight path)"),
            laws=("afxtlos", "alos", "tvld-afxtlos"),
        )
    lines = [
        "# auvguide scenario file (TOML). Every key carries its unit in its name; angles in degrees here only.",
        "# Run it with: auvguide run THIS_FILE --seed 0 --out out/run   (the first law below unless --guidance NAME)",
        "",
        "# laws of this scenario: `auvguide run` runs the first one unless --guidance names another",
        f"laws = {_toml_value(list(base.laws))}",
        "",
    ]

    def section(obj, name: str) -> None:
        subs = []
        lines.append(f"[{name}]")
        for f in fields(obj):
            if "section" in f.metadata:
                subs.append((getattr(obj, f.name), f"{name}.{f.name}", f.metadata.get("doc", "")))
                continue
            doc = f.metadata.get("doc", "")
            lines.append(f"{f.name} = {_toml_value(getattr(obj, f.name))}" + (f"    # {doc}" if doc else ""))
        lines.append("")
        for sub_obj, sub_name, doc in subs:
            if doc:
                lines.append(f"# {doc}")
            section(sub_obj, sub_name)

    for f in fields(base):
        if "section" in f.metadata:
            section(getattr(base, f.name), f.name)
    lines += [
        "# Guidance gains: one table per law; keys are the law's parameter names (SI units, radians),",
        "# or <name>_deg for angles in degrees. Omitted keys keep the law's defaults (the paper's Table I).",
        "# `auvguide list` shows the laws; their parameters are documented in docs/guidance.md.",
    ]
    for law in base.laws:
        table = dict(base.guidance.get(law, {}))
        lines.append(f"[guidance.{law}]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in table.items()]
        lines.append("")
    return "\n".join(lines)
