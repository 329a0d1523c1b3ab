"""Sweep specs (TOML) and the list of runs they expand to.

A spec is one ``[sweep]`` table::

    [sweep]
    name = "k1-mu"                       # optional, free text
    scenario = "paper/straight-v1"       # a catalogue id, or a path to a scenario TOML (relative to the spec)
    laws = ["alos", "afxtlos"]           # optional when the scenario file lists ``laws``
    seeds = 10                           # n -> seeds 0..n-1, or an explicit list [3, 7, 11]
    draw_seed = 0                        # seed of the Generator that draws [sweep.random] values
    task = "auvguide.scenarios.runner:run_case"   # optional: "module:function" called once per run
    nan_ok = ["t_complete_s"]            # metrics allowed to be NaN in an ok run (default: DEFAULT_NAN_OK)
    run_timeout_s = 600                  # optional: a run still going after this is recorded as failed

    [sweep.grid]                         # cartesian product of the listed values
    "guidance.k1" = [0.5, 1, 2]

    [sweep.random]                       # n joint draws (every entry must have the same n)
    "guidance.mu" = {low = 1.5, high = 3, n = 20}            # uniform on [low, high)
    "guidance.gamma_h" = {low = 1e-4, high = 1e-2, n = 20, log = true}   # log-uniform

    [sweep.fixed]                        # the same override in every run
    "guidance.Delta_h" = 30

Parameter sets are the cartesian product of the grid points with the random draws (grid x draws);
each run is one (law, parameter set, seed). A run's id is a hash of exactly those three, so the same
run keeps its id when the spec grows (``--resume`` then runs only the new ones).

Validation is strict: unknown keys, wrong types and bad values raise
:class:`~auvguide.core.errors.ConfigError` naming the field (``sweep.grid["guidance.k1"][2]``).
"""

from __future__ import annotations

import hashlib
import importlib
import itertools
import json
import math
import re
from auvguide._compat import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Callable, Mapping

import numpy as np

from auvguide.core.errors import ConfigError

DEFAULT_TASK = "auvguide.scenarios.runner:run_case"
#: Metrics of ``run_case`` whose NaN means "never happened", not a broken run (docs/metrics.md): the
#: completion time of a run that did not complete, the first missed waypoint of a run that missed
#: none, the settling time of an error that never settled.
DEFAULT_NAN_OK = ("t_complete_s", "t_first_miss_s", "settling_time_cross_track_s", "settling_time_vertical_track_s")

_PARAM_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_\-]*(\.[A-Za-z_][A-Za-z0-9_\-]*)*$")
_TASK_RE = re.compile(r"^[A-Za-z_][\w]*(\.[A-Za-z_][\w]*)*:[A-Za-z_][\w]*$")
_SWEEP_KEYS = ("name", "scenario", "laws", "seeds", "draw_seed", "task", "nan_ok", "run_timeout_s", "grid", "random",
               "fixed")
_RANDOM_KEYS = ("low", "high", "n", "log")


def _pfield(table: str, name: str) -> str:
    return f'sweep.{table}["{name}"]'


def _number(fieldname: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(fieldname, f"must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ConfigError(fieldname, f"must be finite, got {value!r}")
    return v


def _integer(fieldname: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(fieldname, f"must be an integer, got {value!r}")
    if value < minimum:
        raise ConfigError(fieldname, f"must be >= {minimum}, got {value!r}")
    return value


def check_timeout(fieldname: str, value: Any) -> float | None:
    """A per-run timeout: None, or a finite number of seconds > 0 (ConfigError naming ``fieldname``)."""
    if value is None:
        return None
    v = _number(fieldname, value)
    if v <= 0:
        raise ConfigError(fieldname, f"must be > 0 seconds, got {value!r}")
    return v


def _table(fieldname: str, value: Any) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ConfigError(fieldname, f"must be a table, got {value!r}")
    return value


def _param_name(table: str, name: Any) -> str:
    if not isinstance(name, str) or not _PARAM_RE.match(name):
        raise ConfigError(_pfield(table, name), "must be a dotted parameter path such as \"guidance.k1\"")
    return name


@dataclass(frozen=True)
class RandomRange:
    """``n`` draws on ``[low, high)``, uniform or (``log``) log-uniform."""

    low: float
    high: float
    n: int
    log: bool = False

    def __post_init__(self):
        if not (math.isfinite(self.low) and math.isfinite(self.high)) or not self.low < self.high:
            raise ConfigError("high", f"must be > low ({self.low!r}), got {self.high!r}")
        if self.n < 1:
            raise ConfigError("n", f"must be >= 1, got {self.n!r}")
        if self.log and self.low <= 0:
            raise ConfigError("low", f"must be > 0 for a log range, got {self.low!r}")

    def draw(self, rng: np.random.Generator) -> np.ndarray:
        if self.log:
            return np.exp(rng.uniform(math.log(self.low), math.log(self.high), size=self.n))
        return rng.uniform(self.low, self.high, size=self.n)


@dataclass(frozen=True)
class RunTask:
    """One run: a law, the parameter overrides (dotted path -> value) and a seed."""

    run_id: str
    law: str
    params: Mapping[str, float]
    seed: int


def run_id(law: str, params: Mapping[str, float], seed: int) -> str:
    """Stable id of a run: the first 16 hex digits of SHA-256 over law, sorted parameters and seed.

    Floats enter by ``repr`` (shortest round-trip), so ``1`` and ``1.0`` give the same id.
    """
    payload = json.dumps(
        {"law": law, "params": sorted((k, float(v)) for k, v in params.items()), "seed": int(seed)},
        separators=(",", ":"),
    )
    return hashlib.sha256(payload.encode("utf-8")).hexdigest()[:16]


def resolve_task(path: str, fieldname: str = "sweep.task") -> Callable[..., Mapping[str, float]]:
    """Import ``"module:function"`` and return the callable; ConfigError naming ``fieldname`` otherwise."""
    if not isinstance(path, str) or not _TASK_RE.match(path):
        raise ConfigError(fieldname, f'must look like "package.module:function", got {path!r}')
    mod_name, fn_name = path.split(":")
    try:
        module = importlib.import_module(mod_name)
    except ImportError as exc:
        hint = " (the scenario runner is not available yet; set task = ...)" if path == DEFAULT_TASK else ""
        raise ConfigError(fieldname, f"cannot import {mod_name!r}: {exc}{hint}") from None
    fn = getattr(module, fn_name, None)
    if not callable(fn):
        raise ConfigError(fieldname, f"{mod_name!r} has no callable {fn_name!r}")
    return fn


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep. Build it with :func:`load_spec` / :func:`parse_spec` or directly.

    ``scenario`` is what the task receives: a catalogue id (str) or the parsed scenario TOML (dict).
    ``scenario_ref`` is what the spec said (the id, or the path as written). ``run_timeout_s`` (None:
    no limit) is the wall time after which a run is given up and recorded as failed.
    """

    scenario: Any
    laws: tuple[str, ...]
    seeds: tuple[int, ...]
    grid: Mapping[str, tuple[float, ...]] = field(default_factory=dict)
    random: Mapping[str, RandomRange] = field(default_factory=dict)
    fixed: Mapping[str, float] = field(default_factory=dict)
    draw_seed: int = 0
    task: str = DEFAULT_TASK
    nan_ok: tuple[str, ...] = DEFAULT_NAN_OK
    name: str = ""
    scenario_ref: str = ""
    run_timeout_s: float | None = None

    def __post_init__(self):
        if not isinstance(self.scenario, (str, Mapping)) or (isinstance(self.scenario, str) and not self.scenario):
            raise ConfigError("sweep.scenario", f"must be a scenario id or a parsed scenario table, got {self.scenario!r}")
        if not self.laws:
            raise ConfigError("sweep.laws", "must name at least one law")
        for i, law in enumerate(self.laws):
            if not isinstance(law, str) or not law:
                raise ConfigError(f"sweep.laws[{i}]", f"must be a non-empty string, got {law!r}")
        if len(set(self.laws)) != len(self.laws):
            raise ConfigError("sweep.laws", f"names a law twice: {list(self.laws)!r}")
        if not self.seeds:
            raise ConfigError("sweep.seeds", "must give at least one seed")
        for i, s in enumerate(self.seeds):
            _integer(f"sweep.seeds[{i}]", s, 0)
        if len(set(self.seeds)) != len(self.seeds):
            raise ConfigError("sweep.seeds", "lists a seed twice")
        _integer("sweep.draw_seed", self.draw_seed, 0)
        for table, mapping in (("grid", self.grid), ("random", self.random), ("fixed", self.fixed)):
            for name in mapping:
                _param_name(table, name)
        for name, values in self.grid.items():
            if not values:
                raise ConfigError(_pfield("grid", name), "must list at least one value")
            if len(set(values)) != len(values):
                raise ConfigError(_pfield("grid", name), f"lists a value twice: {list(values)!r}")
        ns = {r.n for r in self.random.values()}
        if len(ns) > 1:
            raise ConfigError("sweep.random", f"every entry must have the same n (draws are joint), got {sorted(ns)}")
        seen: dict[str, str] = {}
        for table, mapping in (("grid", self.grid), ("random", self.random), ("fixed", self.fixed)):
            for name in mapping:
                if name in seen:
                    raise ConfigError(_pfield(table, name), f"is already set in sweep.{seen[name]}")
                seen[name] = table
        if not isinstance(self.task, str) or not _TASK_RE.match(self.task):
            raise ConfigError("sweep.task", f'must look like "package.module:function", got {self.task!r}')
        object.__setattr__(self, "run_timeout_s", check_timeout("sweep.run_timeout_s", self.run_timeout_s))
        object.__setattr__(self, "grid", MappingProxyType(dict(self.grid)))
        object.__setattr__(self, "random", MappingProxyType(dict(self.random)))
        object.__setattr__(self, "fixed", MappingProxyType(dict(self.fixed)))

    @property
    def varied(self) -> tuple[str, ...]:
        """Names of the parameters that vary between runs (grid, then random)."""
        return tuple(self.grid) + tuple(self.random)

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(self.grid) + tuple(self.random) + tuple(self.fixed)

    def parameter_sets(self) -> list[dict[str, float]]:
        """Grid points x random draws (+ the fixed overrides), in a stable order.

        Random values come from ``numpy.random.default_rng(draw_seed)``, drawn parameter by parameter
        in sorted-name order, so reordering the spec's lines does not change them.
        """
        grid_names = list(self.grid)
        grid_points = [dict(zip(grid_names, combo)) for combo in itertools.product(*(self.grid[n] for n in grid_names))]
        draws: list[dict[str, float]] = [{}]
        if self.random:
            rng = np.random.default_rng(self.draw_seed)
            columns = {name: self.random[name].draw(rng) for name in sorted(self.random)}
            n = next(iter(self.random.values())).n
            draws = [{name: float(columns[name][i]) for name in self.random} for i in range(n)]
        return [{**g, **d, **self.fixed} for g in grid_points for d in draws]

    def runs(self) -> list[RunTask]:
        """Every run, ordered law, parameter set, seed."""
        out = []
        for law in self.laws:
            for params in self.parameter_sets():
                for seed in self.seeds:
                    out.append(RunTask(run_id(law, params, seed), law, MappingProxyType(params), int(seed)))
        return out

    def scenario_digest(self) -> str:
        """Hash of the scenario the task receives (the id, or the parsed table), to guard ``--resume``."""
        blob = json.dumps(self.scenario if isinstance(self.scenario, str) else dict(self.scenario),
                          sort_keys=True, default=str)
        return hashlib.sha256(blob.encode("utf-8")).hexdigest()[:16]

    def to_manifest(self) -> dict[str, Any]:
        """A JSON-able description (written to ``DIR/sweep.json``)."""
        return {
            "name": self.name,
            "scenario": self.scenario_ref or (self.scenario if isinstance(self.scenario, str) else "<table>"),
            "scenario_digest": self.scenario_digest(),
            "task": self.task,
            "laws": list(self.laws),
            "seeds": list(self.seeds),
            "draw_seed": self.draw_seed,
            "grid": {k: list(v) for k, v in self.grid.items()},
            "random": {k: {"low": r.low, "high": r.high, "n": r.n, "log": r.log} for k, r in self.random.items()},
            "fixed": dict(self.fixed),
            "nan_ok": list(self.nan_ok),
            "run_timeout_s": self.run_timeout_s,
            **({} if isinstance(self.scenario, str) else {"scenario_table": dict(self.scenario)}),
        }


def _load_scenario_ref(ref: Any, base_dir: Path) -> tuple[Any, Mapping[str, Any] | None]:
    """(what the task receives, the scenario document if one could be read)."""
    if not isinstance(ref, str) or not ref:
        raise ConfigError("sweep.scenario", f"must be a scenario id or a path to a .toml file, got {ref!r}")
    if ref.endswith(".toml"):
        path = Path(ref)
        if not path.is_absolute():
            path = base_dir / path
        try:
            with open(path, "rb") as fh:
                doc = tomllib.load(fh)
        except FileNotFoundError:
            raise ConfigError("sweep.scenario", f"no such scenario file: {path}") from None
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError("sweep.scenario", f"{path} is not valid TOML: {exc}") from None
        return doc, doc
    try:
        from auvguide.scenarios.catalogue import catalogue_document
    except ImportError:  # pragma: no cover - the catalogue ships with the package
        return ref, None
    try:
        return ref, catalogue_document(ref)
    except ConfigError as exc:
        raise ConfigError("sweep.scenario", str(exc).split(": ", 1)[1]) from None


def parse_spec(doc: Mapping[str, Any], base_dir: str | Path = ".") -> SweepSpec:
    """Validate a parsed spec document; relative scenario paths resolve against ``base_dir``."""
    for key in doc:
        if key != "sweep":
            raise ConfigError(str(key), "unknown top-level key; a sweep spec has only the [sweep] table")
    if "sweep" not in doc:
        raise ConfigError("sweep", "missing [sweep] table")
    sw = _table("sweep", doc["sweep"])
    for key in sw:
        if key not in _SWEEP_KEYS:
            raise ConfigError(f"sweep.{key}", f"unknown key; allowed: {', '.join(_SWEEP_KEYS)}")
    if "scenario" not in sw:
        raise ConfigError("sweep.scenario", "missing (a scenario id or a path to a .toml file)")
    scenario, scenario_doc = _load_scenario_ref(sw["scenario"], Path(base_dir))

    if "laws" in sw:
        laws = sw["laws"]
        if not isinstance(laws, list):
            raise ConfigError("sweep.laws", f"must be a list of law names, got {laws!r}")
    elif scenario_doc is not None and isinstance(scenario_doc.get("laws"), list):
        laws = scenario_doc["laws"]
    else:
        raise ConfigError("sweep.laws", "missing (and the scenario lists no laws)")

    seeds_raw = sw.get("seeds", 1)
    if isinstance(seeds_raw, list):
        seeds = tuple(_integer(f"sweep.seeds[{i}]", s, 0) for i, s in enumerate(seeds_raw))
    else:
        seeds = tuple(range(_integer("sweep.seeds", seeds_raw, 1)))

    grid: dict[str, tuple[float, ...]] = {}
    for name, values in _table("sweep.grid", sw.get("grid", {})).items():
        fname = _pfield("grid", _param_name("grid", name))
        if not isinstance(values, list):
            raise ConfigError(fname, f"must be a list of numbers, got {values!r}")
        grid[name] = tuple(_number(f"{fname}[{i}]", v) for i, v in enumerate(values))

    random: dict[str, RandomRange] = {}
    for name, entry in _table("sweep.random", sw.get("random", {})).items():
        fname = _pfield("random", _param_name("random", name))
        entry = _table(fname, entry)
        for key in entry:
            if key not in _RANDOM_KEYS:
                raise ConfigError(f"{fname}.{key}", f"unknown key; allowed: {', '.join(_RANDOM_KEYS)}")
        for key in ("low", "high", "n"):
            if key not in entry:
                raise ConfigError(f"{fname}.{key}", "missing")
        log = entry.get("log", False)
        if not isinstance(log, bool):
            raise ConfigError(f"{fname}.log", f"must be true or false, got {log!r}")
        try:
            random[name] = RandomRange(
                _number(f"{fname}.low", entry["low"]),
                _number(f"{fname}.high", entry["high"]),
                _integer(f"{fname}.n", entry["n"], 1),
                log,
            )
        except ConfigError as exc:
            if exc.field.startswith("sweep."):
                raise
            raise ConfigError(f"{fname}.{exc.field}", str(exc).split(": ", 1)[1]) from None

    fixed = {}
    for name, value in _table("sweep.fixed", sw.get("fixed", {})).items():
        fixed[name] = _number(_pfield("fixed", _param_name("fixed", name)), value)

    nan_ok = sw.get("nan_ok", list(DEFAULT_NAN_OK))
    if not isinstance(nan_ok, list) or not all(isinstance(m, str) for m in nan_ok):
        raise ConfigError("sweep.nan_ok", f"must be a list of metric names, got {nan_ok!r}")
    name = sw.get("name", "")
    if not isinstance(name, str):
        raise ConfigError("sweep.name", f"must be a string, got {name!r}")
    task = sw.get("task", DEFAULT_TASK)
    if not isinstance(task, str):
        raise ConfigError("sweep.task", f"must be a string, got {task!r}")

    spec = SweepSpec(
        scenario=scenario,
        laws=tuple(laws),
        seeds=seeds,
        grid=grid,
        random=random,
        fixed=fixed,
        draw_seed=sw.get("draw_seed", 0),
        task=task,
        nan_ok=tuple(nan_ok),
        name=name,
        scenario_ref=sw["scenario"],
        run_timeout_s=sw.get("run_timeout_s"),
    )
    resolve_task(spec.task)
    if spec.task == DEFAULT_TASK:
        _check_laws(spec.laws)
    return spec


def _default_check(scenario: Any, law: str, overrides: Mapping[str, float]) -> None:
    """The default task's own validation: the scenario with the overrides, for ``law`` (no run)."""
    from auvguide.scenarios.runner import prepare_case

    prepare_case(scenario, law, overrides)


def task_checker(task: str) -> Callable[[Any, str, Mapping[str, float]], None] | None:
    """How to validate overrides for ``task`` without running it: ``check(scenario, law, overrides)``
    raising :class:`ConfigError`. The default task checks against the scenario (every key must exist,
    every gain of the law must be valid); another task can offer one as the attribute
    ``check_overrides`` of its function. None if the task has none."""
    if task == DEFAULT_TASK:
        return _default_check
    check = getattr(resolve_task(task), "check_overrides", None)
    return check if callable(check) else None


def _values(spec: SweepSpec, name: str) -> list[tuple[str, float]]:
    """(spec field, value) of every value a parameter takes (a random range: both ends)."""
    if name in spec.grid:
        return [(f"{_pfield('grid', name)}[{i}]", v) for i, v in enumerate(spec.grid[name])]
    if name in spec.random:
        r = spec.random[name]
        return [(f"{_pfield('random', name)}.low", r.low), (f"{_pfield('random', name)}.high", r.high)]
    return [(_pfield("fixed", name), spec.fixed[name])]


def check_parameters(spec: SweepSpec) -> int:
    """Validate the spec's parameter names and values against its task, before any run.

    For every law of the spec, each parameter is applied alone with each of its values (grid
    values, both ends of a random range, the fixed value) through :func:`task_checker`; a
    ``guidance.<law>.<param>`` name is checked against that law. A misspelt or foreign name, or a
    value the task refuses, raises :class:`ConfigError` naming the spec field. Returns the number of
    checks made (0 when the task offers no check).
    """
    check = task_checker(spec.task)
    if check is None:
        return 0
    n = 0
    for name in spec.param_names:
        table = "grid" if name in spec.grid else "random" if name in spec.random else "fixed"
        parts = name.split(".")
        laws = spec.laws
        if len(parts) == 3 and parts[0] == "guidance":
            if spec.task == DEFAULT_TASK:
                from auvguide.guidance import get_law

                try:
                    get_law(parts[1])
                except ConfigError as exc:
                    raise ConfigError(_pfield(table, name), str(exc).split(": ", 1)[1]) from None
            laws = (parts[1],)
        for law in laws:
            for i, (fieldname, value) in enumerate(_values(spec, name)):
                try:
                    check(spec.scenario, law, {name: value})
                except ConfigError as exc:
                    if i == 0 and "unknown key" in str(exc):
                        hint = ("; guidance.<law>.<param> names the parameter of one law"
                                if spec.task == DEFAULT_TASK and len(spec.laws) > 1 and len(parts) == 2
                                and parts[0] == "guidance" else "")
                        raise ConfigError(_pfield(table, name),
                                          f"not a parameter of law {law} in this scenario ({exc}){hint}") from None
                    raise ConfigError(fieldname, f"{value!r} is refused for law {law} ({exc})") from None
                n += 1
    return n


def _check_laws(laws: tuple[str, ...]) -> None:
    from auvguide.guidance import get_law

    for i, law in enumerate(laws):
        try:
            get_law(law)
        except ConfigError as exc:
            raise ConfigError(f"sweep.laws[{i}]", str(exc).split(": ", 1)[1]) from None


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a spec file (ConfigError naming the field on any problem)."""
    p = Path(path)
    try:
        with open(p, "rb") as fh:
            doc = tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError("spec", f"no such file: {p}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("spec", f"{p} is not valid TOML: {exc}") from None
    return parse_spec(doc, base_dir=p.parent)
