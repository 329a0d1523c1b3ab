"""The tune spec: a TOML file with a ``[tune]`` table, validated before any work starts.

Every error is a :class:`~auvguide.core.errors.ConfigError` naming the key (``tune.seeds``,
``tune.space.afxtlos.k1``), which the CLI prints as one line with exit code 2.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from auvguide.core.errors import ConfigError

#: Objectives a spec can name; each is the mean over a trial's runs of the per-run value below
#: (all minimised; docs/tuning.md).
OBJECTIVES = {
    "track_rmse_m": "sqrt(rmse_cross_track_m^2 + rmse_vertical_track_m^2): 3-D tracking RMSE",
    "cross_track_rmse_m": "rmse_cross_track_m",
    "vertical_track_rmse_m": "rmse_vertical_track_m",
    "fin_activity_rad": "fin_activity_delta_r_rad + fin_activity_delta_s_rad: integral of |d delta/dt| of both fins",
    "command_rate_rms_rad_s": "sqrt(rms_rate_psi_d_rad_s^2 + rms_rate_theta_d_rad_s^2): RMS commanded heading and pitch rate",
    "t_saturated_s": "t_saturated_delta_r_s + t_saturated_delta_s_s: time at the fin limit",
    "energy_shaft_J": "energy_shaft_J: propeller shaft energy",
    "energy_propulsive_J": "energy_propulsive_J: thrust times speed through the water",
}
TRACKING_OBJECTIVES = ("track_rmse_m", "cross_track_rmse_m", "vertical_track_rmse_m")
SAMPLERS = ("nsga2", "motpe")

#: Search spaces used when a spec has no ``[tune.space.<law>]`` table. A key may name several
#: parameters separated by commas: they take the same value (the paper uses equal horizontal and
#: vertical gains). Bounds keep each law inside its validated ranges.
DEFAULT_SPACES: dict[str, dict[str, dict[str, Any]]] = {
    "los": {"Delta_h,Delta_v": {"low": 5.0, "high": 60.0}},
    "ilos": {"Delta_h,Delta_v": {"low": 5.0, "high": 60.0}, "kappa_h,kappa_v": {"low": 0.01, "high": 2.0, "log": True}},
    "alos": {"Delta_h,Delta_v": {"low": 5.0, "high": 60.0},
             "gamma_h,gamma_v": {"low": 1e-4, "high": 0.05, "log": True}},
    "afxtlos": {"Delta_h,Delta_v": {"low": 5.0, "high": 60.0},
                "gamma_h,gamma_v": {"low": 1e-4, "high": 0.05, "log": True},
                "k1": {"low": 0.05, "high": 5.0, "log": True}, "k2": {"low": 0.05, "high": 5.0, "log": True},
                "mu": {"low": 1.1, "high": 4.0}},
    "tvld-afxtlos": {"Delta_h_min,Delta_v_min": {"low": 5.0, "high": 20.0},
                     "Delta_h_max,Delta_v_max": {"low": 20.0, "high": 60.0},
                     "k_Delta_y,k_Delta_z": {"low": 0.05, "high": 5.0, "log": True},
                     "gamma_h,gamma_v": {"low": 1e-4, "high": 0.05, "log": True},
                     "k1": {"low": 0.05, "high": 5.0, "log": True}, "k2": {"low": 0.05, "high": 5.0, "log": True},
                     "mu": {"low": 1.1, "high": 4.0}},
}

#: First held-out seed: trials use seeds 0 .. seeds-1, the re-evaluation seeds from here on.
HELDOUT_SEED0 = 1_000_000

_KEYS = ("name", "laws", "scenarios", "seeds", "trials", "sampler", "sampler_seed", "population", "objectives",
         "heldout_seeds", "space", "in_flight")


@dataclass(frozen=True)
class Dim:
    """One searched gain: ``name`` (comma-joined parameters sharing the value), bounds, log scale."""

    name: str
    params: tuple[str, ...]
    low: float
    high: float
    log: bool = False


@dataclass(frozen=True)
class TuneSpec:
    """A validated tune spec (see :data:`EXAMPLE_SPEC`)."""

    name: str
    laws: tuple[str, ...]
    scenarios: tuple[Any, ...]  # catalogue ids, resolved file paths
    seeds: int
    trials: int
    sampler: str = "nsga2"
    sampler_seed: int = 0
    population: int = 24
    objectives: tuple[str, ...] = ("track_rmse_m", "fin_activity_rad", "energy_shaft_J")
    heldout_seeds: int = 5
    in_flight: int = 0  # trials evaluated at the same time (0: auto from the executor's workers)
    space: Mapping[str, tuple[Dim, ...]] = field(default_factory=dict)

    @property
    def runs_per_trial(self) -> int:
        return self.seeds * len(self.scenarios)

    def identity(self) -> str:
        """Digest of everything that makes trials comparable (not ``trials``: --trials may extend a study)."""
        doc = {"laws": self.laws, "scenarios": [str(s) for s in self.scenarios], "seeds": self.seeds,
               "objectives": self.objectives, "sampler": self.sampler, "sampler_seed": self.sampler_seed,
               "population": self.population,
               "space": {law: [[d.name, d.low, d.high, d.log] for d in dims] for law, dims in self.space.items()}}
        return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]

    def to_doc(self) -> dict:
        return {"name": self.name, "laws": list(self.laws), "scenarios": [str(s) for s in self.scenarios],
                "seeds": self.seeds, "trials": self.trials, "sampler": self.sampler, "sampler_seed": self.sampler_seed,
                "population": self.population, "objectives": list(self.objectives),
                "heldout_seeds": self.heldout_seeds,
                "space": {law: {d.name: {"low": d.low, "high": d.high, "log": d.log} for d in dims}
                          for law, dims in self.space.items()}}


def _int(key: str, v, lo: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        raise ConfigError(key, f"must be an integer >= {lo}, got {v!r}")
    return v


def _dims(law: str, table: Mapping[str, Any]) -> tuple[Dim, ...]:
    from dataclasses import fields

    from auvguide.guidance import get_law

    gl = get_law(law)
    known = {f.name for f in fields(gl.params_type)}
    dims = []
    seen: set[str] = set()
    if not isinstance(table, Mapping) or not table:
        raise ConfigError(f"tune.space.{law}", "must be a non-empty table of gains")
    for name, b in table.items():
        key = f"tune.space.{law}.{name}"
        params = tuple(p.strip() for p in str(name).split(","))
        for p in params:
            if p not in known:
                raise ConfigError(key, f"{law} has no parameter {p!r}; its parameters: {', '.join(sorted(known))}")
            if p in seen:
                raise ConfigError(key, f"parameter {p!r} is searched twice")
            seen.add(p)
        if not isinstance(b, Mapping) or set(b) - {"low", "high", "log"} or not {"low", "high"} <= set(b):
            raise ConfigError(key, "must be {low = ..., high = ..., log = false}")
        try:
            lo, hi = float(b["low"]), float(b["high"])
        except (TypeError, ValueError):
            raise ConfigError(key, f"low and high must be numbers, got {b!r}") from None
        log = b.get("log", False)
        if not isinstance(log, bool):
            raise ConfigError(f"{key}.log", f"must be true or false, got {log!r}")
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi) or (log and lo <= 0):
            raise ConfigError(key, f"needs finite low < high (low > 0 on a log scale), got {lo!r}, {hi!r}")
        dims.append(Dim(name=",".join(params), params=params, low=lo, high=hi, log=log))
    # both ends of the space must be valid gain sets of the law (validated by its params class)
    for corner in ("low", "high"):
        values = {p: getattr(d, corner) for d in dims for p in d.params}
        try:
            gl.params_type(**{**{f.name: getattr(gl.default_params(), f.name) for f in fields(gl.params_type)},
                              **values})
        except (ConfigError, ValueError, TypeError) as exc:
            raise ConfigError(f"tune.space.{law}", f"the {corner} corner is not a valid {law} gain set: {exc}") from None
    return tuple(dims)


def parse_spec(doc: Mapping[str, Any], base_dir: Path | None = None) -> TuneSpec:
    """Validate a ``[tune]`` document (a TOML dict)."""
    from auvguide.guidance import law_names

    t = doc.get("tune") if isinstance(doc, Mapping) else None
    if not isinstance(t, Mapping):
        raise ConfigError("tune", "missing [tune] table (see auvguide tune --example)")
    for k in t:
        if k not in _KEYS:
            raise ConfigError(f"tune.{k}", f"unknown key; known: {', '.join(_KEYS)}")
    name = t.get("name", "tune")
    if not isinstance(name, str) or not name:
        raise ConfigError("tune.name", f"must be a non-empty string, got {name!r}")
    laws = t.get("laws")
    if not isinstance(laws, list) or not laws or not all(isinstance(x, str) for x in laws):
        raise ConfigError("tune.laws", f"must be a non-empty list of law names, got {laws!r}")
    for law in laws:
        if law not in law_names():
            raise ConfigError("tune.laws", f"unknown law {law!r}; known: {', '.join(law_names())}")
    if len(set(laws)) != len(laws):
        raise ConfigError("tune.laws", "lists a law twice")
    scen = t.get("scenarios")
    if not isinstance(scen, list) or not scen or not all(isinstance(x, str) for x in scen):
        raise ConfigError("tune.scenarios", f"must be a non-empty list of catalogue ids or .toml paths, got {scen!r}")
    from auvguide.scenarios.catalogue import scenario_ids

    ids = set(scenario_ids())
    scenarios: list[str] = []
    for s in scen:
        if s in ids:
            scenarios.append(s)
            continue
        p = Path(s)
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        if not p.is_file():
            raise ConfigError("tune.scenarios", f"{s!r} is neither a catalogue id ({', '.join(sorted(ids))}) nor a file")
        scenarios.append(str(p.resolve()))
    seeds = _int("tune.seeds", t.get("seeds", 5), 1)
    trials = _int("tune.trials", t.get("trials", 100), 1)
    sampler = t.get("sampler", "nsga2")
    if sampler not in SAMPLERS:
        raise ConfigError("tune.sampler", f"must be one of {', '.join(SAMPLERS)}, got {sampler!r}")
    sampler_seed = _int("tune.sampler_seed", t.get("sampler_seed", 0), 0)
    population = _int("tune.population", t.get("population", 24), 2)
    objectives = t.get("objectives", ["track_rmse_m", "fin_activity_rad", "energy_shaft_J"])
    if not isinstance(objectives, list) or len(objectives) < 2 or len(set(objectives)) != len(objectives):
        raise ConfigError("tune.objectives", f"must list at least two different objectives, got {objectives!r}")
    for o in objectives:
        if o not in OBJECTIVES:
            raise ConfigError("tune.objectives", f"unknown objective {o!r}; known: {', '.join(OBJECTIVES)}")
    if objectives[0] not in TRACKING_OBJECTIVES:
        raise ConfigError("tune.objectives", f"the first objective must be a tracking error ({', '.join(TRACKING_OBJECTIVES)})")
    if any(o in TRACKING_OBJECTIVES for o in objectives[1:]):
        raise ConfigError("tune.objectives", "after the first, objectives must be effort or energy metrics")
    heldout = _int("tune.heldout_seeds", t.get("heldout_seeds", 5), 0)
    in_flight = _int("tune.in_flight", t.get("in_flight", 0), 0)
    space_t = t.get("space", {})
    if not isinstance(space_t, Mapping):
        raise ConfigError("tune.space", "must be a table of [tune.space.<law>] tables")
    for law in space_t:
        if law not in laws:
            raise ConfigError(f"tune.space.{law}", "is not one of tune.laws")
    space = {law: _dims(law, space_t.get(law, DEFAULT_SPACES.get(law, {}))) for law in laws}
    return TuneSpec(name=name, laws=tuple(laws), scenarios=tuple(scenarios), seeds=seeds, trials=trials,
                    sampler=sampler, sampler_seed=sampler_seed, population=population, objectives=tuple(objectives),
                    heldout_seeds=heldout, in_flight=in_flight, space=space)


def load_spec(path) -> TuneSpec:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError("spec", f"cannot read {p}: {exc.strerror}") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("spec", f"{p} is not valid TOML: {exc}") from None
    return parse_spec(doc, p.parent)


EXAMPLE_SPEC = """\
# auvguide tune spec: multi-objective tuning of guidance gains (docs/tuning.md).
# Run it:  auvguide tune this.toml --out DIR        (add --scheduler tcp://HOST:PORT for a Dask cluster)
[tune]
name = "afxtlos-energy"
laws = ["afxtlos"]                  # any of: los, ilos, alos, fxtlos, afxtlos, tvld-afxtlos (each gets its own study)
scenarios = [                       # every trial runs each scenario for each seed
  "paper/straight-v1",              # the paper's straight path (catalogue ids, or paths to scenario .toml files)
  "paper/curved-v1",                # the paper's 3-D Dubins path
  "tune/lawnmower-v1",              # a survey pattern with 90 deg turns and a wandering cross current
  "paper/straight-v1",              # (a scenario may be listed twice: its seeds are then counted twice)
]
seeds = 5                           # Monte-Carlo seeds 0..4 per scenario: 4 x 5 = 20 runs per trial
trials = 200                        # finished trials per law (--trials overrides; --resume continues a study)
sampler = "nsga2"                   # "nsga2" (default) or "motpe" (Optuna's multi-objective TPE)
population = 24                     # NSGA-II population per generation
sampler_seed = 0
objectives = [                      # all minimised, each the mean over the trial's runs
  "track_rmse_m",                   # first: a tracking error (track_rmse_m, cross_track_rmse_m, vertical_track_rmse_m)
  "fin_activity_rad",               # integral |d delta/dt| of rudder + stern plane
  "energy_shaft_J",                 # propeller shaft energy (REMUS 100 propeller model)
]                                   # others: command_rate_rms_rad_s, t_saturated_s, energy_propulsive_J
heldout_seeds = 5                   # re-evaluate the Pareto front on 5 seeds no trial used (0: skip)
# in_flight = 0                     # trials evaluated at once (0: enough to keep every worker busy)

# Searched gains of each law (default: the ranges in docs/tuning.md). A key naming several parameters,
# comma-separated, gives them one value. log = true samples on a log scale.
[tune.space.afxtlos]
"Delta_h,Delta_v" = { low = 5.0, high = 60.0 }
"gamma_h,gamma_v" = { low = 0.0001, high = 0.05, log = true }
k1 = { low = 0.05, high = 5.0, log = true }
k2 = { low = 0.05, high = 5.0, log = true }
mu = { low = 1.1, high = 4.0 }
"""
