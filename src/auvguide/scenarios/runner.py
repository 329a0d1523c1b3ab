"""From a validated scenario to simulator objects, and one run to its metrics.

The only place where file units become SI/radians: ``_deg`` keys are converted here, once.

* :func:`prepare_case` validates a scenario + law + overrides into a :class:`PreparedCase` (no run).
* :func:`simulate_prepared` runs it for one seed (``numpy.random.default_rng(seed)`` owns all
  randomness of the run).
* :func:`run_case` is the sweep task: ``(scenario, law, overrides, seed) -> metrics dict``.
* :func:`run_to_directory` is ``auvguide run``.

Overrides are dotted keys of the scenario file (``switching.radius_m``, ``autopilot.heading.kp``,
``current.speed_m_s``); ``guidance.<param>`` means the run's law (``guidance.k1``), and
``guidance.<law>.<param>`` a named law.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import os
from collections import OrderedDict
from pathlib import Path
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from auvguide.core.errors import ConfigError
from auvguide.scenarios.output import OutputDir, check_output_dir
from auvguide.scenarios.schema import Scenario, law_params_from_table, parse_scenario

_DEG = math.pi / 180.0


@dataclass(frozen=True)
class PreparedCase:
    """Everything one run needs, validated: build once, run for many seeds."""

    scenario_id: str
    law_name: str
    waypoints: np.ndarray
    law: Any
    law_params: Any
    config: Any
    autopilot: Any
    switching: Any
    current: Any
    vehicle: Any
    overrides: Mapping[str, Any]
    #: the validated closed loop (:class:`auvguide.sim.loop.LoopPlan`), built once per case
    plan: Any = None


def scenario_to_doc(scenario: Scenario) -> dict:
    """The scenario as a plain TOML-shaped dict (round-trips through :func:`parse_scenario`)."""
    from dataclasses import fields, is_dataclass

    def plain(v):
        if is_dataclass(v):
            return {f.name: plain(getattr(v, f.name)) for f in fields(v)}
        if isinstance(v, (MappingProxyType, dict)):
            return {k: plain(x) for k, x in v.items()}
        if isinstance(v, (tuple, list)):
            return [plain(x) for x in v]
        return v

    return plain(scenario)


def apply_overrides(doc: dict, law: str, overrides: Mapping[str, Any]) -> dict:
    """A copy of ``doc`` with dotted-key ``overrides`` applied (``guidance.<p>`` = the run's law)."""
    out = copy.deepcopy(doc)
    for key, value in overrides.items():
        parts = str(key).split(".")
        if not all(parts):
            raise ConfigError(str(key), "is not a dotted scenario key")
        if parts[0] == "guidance":
            if len(parts) == 2:
                parts = ["guidance", law, parts[1]]
            elif len(parts) != 3:
                raise ConfigError(str(key), "use guidance.<param> or guidance.<law>.<param>")
        node = out
        for p in parts[:-1]:
            nxt = node.get(p)
            if nxt is None:
                nxt = node[p] = {}
            if not isinstance(nxt, dict):
                raise ConfigError(str(key), f"{p!r} is not a table")
            node = nxt
        if isinstance(value, (np.floating, np.integer)):
            value = value.item()
        if isinstance(value, float) and value.is_integer() and parts[-1] in ("record_every",):
            value = int(value)
        node[parts[-1]] = value
    return out


def _waypoints(s: Scenario) -> np.ndarray:
    p = s.path
    if p.kind == "waypoints":
        return np.asarray(p.waypoints_ned_m, dtype=float)
    from auvguide.paths.dubins import dubins_waypoints

    return dubins_waypoints(
        (*p.start_ned_m, p.start_heading_deg * _DEG),
        (*p.goal_ned_m, p.goal_heading_deg * _DEG),
        p.turn_radius_m,
        spacing=p.spacing_m,
        acceptance_radius=s.switching.radius_m,
        gamma_max=p.max_flight_path_angle_deg * _DEG,
        word=None if p.word == "shortest" else p.word,
        helix_on=p.helix,
    )


def _switching(s: Scenario):
    from auvguide.paths.switching import make_policy

    return make_policy(s.switching.policy, R=s.switching.radius_m)


def _autopilot(s: Scenario):
    from auvguide.control.autopilot import AutopilotConfig
    from auvguide.control.heading import HeadingPIDParams, IntegralSMCParams
    from auvguide.control.observer import LOSObserverParams
    from auvguide.control.pitch import PitchPIDParams
    from auvguide.control.propeller import RpmRampParams, SpeedPIParams

    a = s.autopilot
    dmax = a.fin_limit_deg * _DEG
    if a.heading.kind == "smc":
        heading = IntegralSMCParams.mss_method4(delta_max=dmax)
    else:
        heading = HeadingPIDParams(Kp=a.heading.kp, Kd=a.heading.kd, Ki=a.heading.ki, delta_max=dmax, derivative="paper")
    pitch = PitchPIDParams(Kp=a.pitch.kp, Kd=a.pitch.kd, Ki=a.pitch.ki, delta_max=dmax, derivative="paper")
    if a.speed.kind == "speed-pi":
        prop = SpeedPIParams(U_d=a.speed.u_d_m_s)
    else:
        prop = RpmRampParams(n0_rpm=min(1000.0, a.speed.n_rpm), n_d_rpm=a.speed.n_rpm)
    obs = {}
    if a.los_observer:
        obs = dict(
            psi_observer=LOSObserverParams(K_f=a.los_observer_K_f, rate_max=math.radians(5.0)),
            theta_observer=LOSObserverParams(K_f=a.los_observer_K_f),
            desired_rate="observer",
        )
    return AutopilotConfig(heading=heading, pitch=pitch, propeller=prop, **obs)


def _current(s: Scenario, guidance_period: float):
    from auvguide.environment import currents as C

    c = s.current
    if c.kind == "none":
        return C.NoCurrent()
    if c.kind == "constant":
        return C.ConstantCurrent(Vc=c.speed_m_s, betaVc=c.direction_deg * _DEG, w_c=c.vertical_m_s, convention=c.direction_convention)
    if c.kind == "gauss-markov":
        return C.GaussMarkovCurrent(
            Vc_mean=c.speed_m_s, Vc_sigma=c.sigma_m_s, T_Vc=c.time_constant_s,
            betaVc_mean=c.direction_deg * _DEG, betaVc_sigma=c.sigma_direction_deg * _DEG, T_beta=c.time_constant_s,
            w_c=c.vertical_m_s, convention=c.direction_convention,
        )
    if c.kind == "mss-demo":
        return C.MSSDemoCurrent(variant=c.mss_variant)
    return C.PaperCurrent(
        Vc0=c.speed_m_s,
        betaVc0=c.direction_deg * _DEG,
        t_change=c.change_at_s,
        speed_reading=c.speed_reading,
        speed_offset=c.speed_change_m_s,
        speed_std=c.speed_std_m_s,
        betaVc_after=c.direction_after_deg * _DEG,
        direction_std=c.direction_std,
        direction_std_unit=c.direction_std_unit,
        noise=c.noise,
        sample_period=guidance_period,
        vertical=c.vertical,
        vertical_low=c.vertical_low_m_s,
        vertical_high=c.vertical_high_m_s,
        convention=c.direction_convention,
    )


def _vehicle(s: Scenario):
    from auvguide.vehicles.remus100 import Remus100Params

    if s.vehicle.mss_quirks:
        return Remus100Params()
    return Remus100Params(fix_surge_damping_speed=True, uniform_density=True, propeller_relative_speed=True)


def _sim_config(s: Scenario):
    from auvguide.sim.loop import SimConfig

    m = s.sim
    ih = "path" if s.vehicle.initial_heading == "first-segment" else s.vehicle.initial_heading_deg * _DEG
    return SimConfig(
        h=m.h_s,
        t_max=m.t_max_s,
        integrator=m.integrator,
        guidance_period=1.0 / m.guidance_rate_hz,
        autopilot_period=1.0 / s.autopilot.rate_hz,
        record_every=m.record_every,
        run_on=m.run_on_s,
        initial_heading=ih,
        initial_speed=s.vehicle.initial_speed_m_s,
    )


def _as_scenario(scenario) -> Scenario:
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, Mapping):
        return parse_scenario(scenario)
    from auvguide.scenarios.catalogue import load_scenario

    return load_scenario(scenario)


def prepare_case(scenario, law: str | None = None, overrides: Mapping[str, Any] | None = None) -> PreparedCase:
    """Validate ``scenario`` (Scenario, TOML dict, catalogue id or file) for ``law`` with ``overrides``."""
    from auvguide.guidance import get_law

    s = _base_scenario(scenario)
    law_name = law or (s.laws[0] if s.laws else None)
    if not law_name:
        raise ConfigError("guidance", "no law given and the scenario lists none")
    gl = get_law(law_name)
    overrides = dict(overrides or {})
    if overrides and all(str(k).split(".", 1)[0] == "guidance" for k in overrides):
        # only law tables change (a tune trial's gains): the other sections stay as validated; the
        # guidance tables are free tables that Scenario itself checks (known law, a table)
        g = apply_overrides({"guidance": {n: dict(t) for n, t in s.guidance.items()}}, law_name, overrides)["guidance"]
        s = dataclasses.replace(s, guidance=MappingProxyType(
            {n: MappingProxyType(t) if isinstance(t, dict) else t for n, t in g.items()}))
    elif overrides:
        s = parse_scenario(apply_overrides(scenario_to_doc(s), law_name, overrides))
    params = law_params_from_table(gl, s.guidance.get(law_name, {}), f"guidance.{law_name}")
    from auvguide.sim.loop import prepare_loop

    config = _sim_config(s)
    waypoints = _waypoints(s)
    autopilot = _autopilot(s)
    switching = _switching(s)
    current = _current(s, 1.0 / s.sim.guidance_rate_hz)
    vehicle = _vehicle(s)
    navigation = s.navigation.to_config() if s.navigation.enabled else None
    plan = prepare_loop(waypoints, gl, params, config=config, autopilot=autopilot, switching=switching,
                        current=current, vehicle=vehicle, navigation=navigation)
    return PreparedCase(
        scenario_id=s.id,
        law_name=law_name,
        waypoints=waypoints,
        law=gl,
        law_params=params,
        config=config,
        autopilot=autopilot,
        switching=switching,
        current=current,
        vehicle=vehicle,
        overrides=MappingProxyType(overrides),
        plan=plan,
    )


# Prepared cases of this process, most recently used last (a sweep worker runs many seeds of few cases).
_CASES: "OrderedDict[tuple, PreparedCase]" = OrderedDict()
CASE_CACHE_SIZE = 64


# Parsed scenarios of this process before overrides (a tune worker prepares a new case for every
# trial's gains, on the same few scenarios): loading a catalogue id reads and parses every catalogue
# file, most of a case's preparation.
_SCENARIOS: "OrderedDict[tuple, Scenario]" = OrderedDict()
SCENARIO_CACHE_SIZE = 32


def _base_scenario(scenario) -> Scenario:
    """:func:`_as_scenario`, kept per process under :func:`_scenario_key` (errors are not cached)."""
    if isinstance(scenario, Scenario):
        return scenario
    key = _scenario_key(scenario)
    if key is None:
        return _as_scenario(scenario)
    s = _SCENARIOS.get(key)
    if s is None:
        s = _SCENARIOS[key] = _as_scenario(scenario)
        while len(_SCENARIOS) > SCENARIO_CACHE_SIZE:
            _SCENARIOS.popitem(last=False)
    else:
        _SCENARIOS.move_to_end(key)
    return s


_IDS: list = []


def _catalogue_ids() -> frozenset:
    """The catalogue's ids, read once per process (the package's own files)."""
    if not _IDS:
        from auvguide.scenarios.catalogue import scenario_ids

        _IDS.append(frozenset(scenario_ids()))
    return _IDS[0]


def _scenario_key(scenario) -> tuple | None:
    """The id (or a file's path, size and mtime), or the content of a TOML dict; None if not
    cacheable."""
    if isinstance(scenario, (str, Path)):
        sc = str(scenario)
        if isinstance(scenario, str) and sc in _catalogue_ids():
            return ("id", sc)  # load_scenario resolves a catalogue id before any file of that name
        try:
            st = os.stat(sc)
            head: tuple = ("file", os.path.abspath(sc), st.st_size, st.st_mtime_ns)
        except OSError:
            head = ("id", sc)
    elif isinstance(scenario, Mapping):
        try:
            head = ("doc", json.dumps(scenario, sort_keys=True, default=repr))
        except (TypeError, ValueError):
            return None
    else:
        return None
    return head


def _case_key(scenario, law, overrides) -> tuple | None:
    """A key that changes whenever the case could: the id (or a file's path, size and mtime), or the
    content of a TOML dict; the law; the overrides. None: not cacheable (a parsed Scenario object)."""
    head = _scenario_key(scenario)
    if head is None:
        return None
    if not overrides:
        ov = "{}"  # what json.dumps gives for no overrides
    else:
        try:
            ov = json.dumps(dict(overrides), sort_keys=True, default=repr)
        except (TypeError, ValueError):
            return None
    return (*head, law, ov)


def cached_case(scenario, law: str | None = None, overrides: Mapping[str, Any] | None = None) -> PreparedCase:
    """:func:`prepare_case`, parsed and validated once per process for each scenario/law/overrides
    (catalogue ids, TOML files keyed by path, size and mtime, TOML dicts by content). Errors are
    not cached: a bad case raises every time."""
    key = _case_key(scenario, law, overrides)
    if key is None:
        return prepare_case(scenario, law, overrides)
    case = _CASES.get(key)
    if case is None:
        case = prepare_case(scenario, law, overrides)
        _CASES[key] = case
        while len(_CASES) > CASE_CACHE_SIZE:
            _CASES.popitem(last=False)
    else:
        _CASES.move_to_end(key)
    return case


# Sampled currents of this process by (current model, grid, seed): a run's current depends on nothing
# else (``numpy.random.default_rng(seed)`` feeds only it), and a tune trial runs the same seeds on the
# same scenarios as every other trial, with new gains. Sweeps over many seeds just cycle the cache.
_CURRENTS: "OrderedDict[tuple, tuple]" = OrderedDict()
CURRENT_CACHE_SIZE = 32
CURRENT_CACHE_MAX_TICKS = 100_000


# an int per (current model, grid) seen in this process, so that a run's cache key is two ints
# (hashing the model's dataclass on every run was part of the per-run cost); by plan identity
_GRID_TOKENS: dict[tuple, int] = {}
GRID_TOKENS_MAX = 4096
_PLAN_TOKENS: "OrderedDict[int, tuple]" = OrderedDict()


def _grid_token(plan) -> int | None:
    hit = _PLAN_TOKENS.get(id(plan))
    if hit is not None and hit[0] is plan:
        return hit[1]
    key = (plan.current, plan.n_ticks, plan.h)
    if len(_GRID_TOKENS) >= GRID_TOKENS_MAX:  # start again: no cached series may keep an old token
        _GRID_TOKENS.clear()
        _PLAN_TOKENS.clear()
        _CURRENTS.clear()
    try:
        tok = _GRID_TOKENS.setdefault(key, len(_GRID_TOKENS))
    except TypeError:  # an unhashable model: not cached
        tok = None
    _PLAN_TOKENS[id(plan)] = (plan, tok)
    while len(_PLAN_TOKENS) > CASE_CACHE_SIZE:
        _PLAN_TOKENS.popitem(last=False)
    return tok


def _current_series(plan, seed: int) -> tuple:
    """The run's current for ``seed``: ``sample_current(plan, numpy.random.default_rng(seed))``, the
    generator built by :func:`auvguide.core.rng.seeded_generator` (the same draws, cheaper), kept
    for repeated seeds."""
    from auvguide.core.rng import seeded_generator
    from auvguide.sim.loop import sample_current

    tok = _grid_token(plan)
    if tok is None or plan.n_ticks > CURRENT_CACHE_MAX_TICKS:
        return sample_current(plan, seeded_generator(seed))
    key = (tok, seed)
    cur = _CURRENTS.get(key)
    if cur is None:
        cur = _CURRENTS[key] = sample_current(plan, seeded_generator(seed))
        while len(_CURRENTS) > CURRENT_CACHE_SIZE:
            _CURRENTS.popitem(last=False)
    else:
        _CURRENTS.move_to_end(key)
    return cur


def simulate_prepared(case: PreparedCase, seed: int):
    """Run ``case`` with disturbance seed ``seed``; a :class:`~auvguide.sim.result.SimulationResult`."""
    from auvguide.sim.loop import simulate

    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError("seed", f"must be an integer >= 0, got {seed!r}")
    meta = {"scenario": case.scenario_id, "seed": int(seed), "overrides": dict(case.overrides)}
    if case.plan is not None:
        from auvguide.sim.loop import run_plan

        nav_seed = int(seed) if case.plan.navigation is not None else None  # sensors: SensorSuite(spec, seed)
        return run_plan(case.plan, None, meta, current=_current_series(case.plan, int(seed)), nav_seed=nav_seed)
    return simulate(
        case.waypoints,
        case.law,
        case.law_params,
        config=case.config,
        autopilot=case.autopilot,
        switching=case.switching,
        current=case.current,
        rng=np.random.default_rng(int(seed)),
        vehicle=case.vehicle,
        meta={"scenario": case.scenario_id, "seed": int(seed), "overrides": dict(case.overrides)},
    )


def case_metrics(case: PreparedCase, result) -> dict[str, float]:
    """The metrics of one run of ``case`` (docs/metrics.md). With ``[navigation]`` the tracking errors are
    the *true* ones (``*_e_true``; the guidance's own, from its estimate, give ``nav_*`` below)."""
    from auvguide.metrics import compute_metrics

    nav = "y_e_true" in result
    if nav:
        from auvguide.sim.result import SimulationResult

        ch = {name: result[name] for name in result.channels}
        for c in ("x_e", "y_e", "z_e"):
            ch[c] = result[c + "_true"]
        seen = result
        result = SimulationResult(ch, meta=result.meta, status=result.status, t_complete=result.t_complete)
    m = compute_metrics(
        result, n_waypoints=len(case.waypoints), waypoints=case.waypoints, acceptance_radius=case.switching.R,
        fin_limit=min(case.autopilot.heading.delta_max, case.autopilot.pitch.delta_max), vehicle=case.vehicle,
    )
    if nav:
        d = np.hypot(seen["x_nav"] - seen["x"], seen["y_nav"] - seen["y"])
        m["nav_horizontal_error_mean_m"] = float(d.mean()) if d.size else math.nan
        m["nav_horizontal_error_max_m"] = float(d.max()) if d.size else math.nan
        m["nav_unreliable_fraction"] = float(1.0 - seen["nav_reliable"].mean()) if d.size else math.nan
        m["nav_fixes_accepted"] = float(seen.meta["navigation"]["fixes_accepted"])
        m["nav_fixes_rejected"] = float(seen.meta["navigation"]["fixes_rejected"])
    return m


# per prepared case (by identity): the metrics pass prepared for its record blocks, or False when
# run_case takes the general path (navigation mode, interpreted mode)
_BLOCK_METRICS: "OrderedDict[int, tuple]" = OrderedDict()


def _case_block_metrics(case: PreparedCase):
    hit = _BLOCK_METRICS.get(id(case))
    if hit is not None and hit[0] is case:
        return hit[1]
    fn = False
    if case.plan is not None and case.plan.navigation is None:
        from auvguide.metrics.summary import block_metrics

        fn = block_metrics(n_waypoints=len(case.waypoints), waypoints=case.waypoints,
                           acceptance_radius=case.switching.R, vehicle=case.vehicle,
                           fin_limit=min(case.autopilot.heading.delta_max, case.autopilot.pitch.delta_max)) or False
    _BLOCK_METRICS[id(case)] = (case, fn)
    while len(_BLOCK_METRICS) > CASE_CACHE_SIZE:
        _BLOCK_METRICS.popitem(last=False)
    return fn


def run_case(scenario, law: str, overrides: Mapping[str, Any], seed: int) -> dict[str, float]:
    """Sweep task: one run's metrics. Raises on invalid input; a diverged run returns its metrics
    with ``completed = 0`` (the sweep records it).

    Without the navigation mode the run goes straight from the compiled loop's record block to the
    compiled metrics pass (:func:`~auvguide.sim.loop.run_plan_block`,
    :func:`~auvguide.metrics.summary.block_metrics`): the same numbers as
    ``case_metrics(case, simulate_prepared(case, seed))``, without building the result and its
    metadata, which a sweep does not keep."""
    case = cached_case(scenario, law, overrides)
    fn = _case_block_metrics(case)
    if fn:
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ConfigError("seed", f"must be an integer >= 0, got {seed!r}")
        from auvguide.sim.loop import run_plan_block

        rec, n_rec, status = run_plan_block(case.plan, _current_series(case.plan, int(seed)))
        m = fn(rec, n_rec)
        if m is not None:
            m["diverged"] = 1.0 if status == "diverged" else 0.0
            return m
    result = simulate_prepared(case, seed)
    m = case_metrics(case, result)
    m["diverged"] = 1.0 if result.status == "diverged" else 0.0
    return m


def run_to_directory(scenario, out_dir, *, law: str | None = None, seed: int = 0, overrides=None,
                     figures: bool = True, traces: bool = True, force: bool = False, command: str = "") -> dict:
    """``auvguide run``: trace (Parquet), metrics.json, waypoints.csv and the six figure panels.

    ``out_dir`` (a path or a checked :class:`~auvguide.scenarios.output.OutputDir`) is checked and the case
    validated before the run starts; the files are staged and committed whole (see
    :mod:`auvguide.scenarios.output`). The returned summary (= metrics.json) has the run's ``status``:
    a ``"diverged"`` or ``"timeout"`` run is written too (its metrics count up to its last sample) and
    the CLI exits 1 for it.
    """
    import time

    from auvguide.core import jsonio

    t0 = time.perf_counter()
    od = out_dir if isinstance(out_dir, OutputDir) else check_output_dir(
        out_dir, "run", force=force, argv=command or "auvguide run")
    case = prepare_case(scenario, law, overrides)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError("--seed", f"must be an integer >= 0, got {seed!r}")
    if figures:
        from auvguide.plotting.figures import paper_figures, save_figures
    with od.staged() as tmp:
        result = simulate_prepared(case, seed)
        metrics = case_metrics(case, result)
        if traces:
            (tmp / "traces").mkdir()
            result.save(tmp / "traces" / f"{case.law_name}_seed{seed}.parquet")
        np.savetxt(tmp / "waypoints.csv", case.waypoints, delimiter=",", header="x_m,y_m,z_m", comments="")
        if figures:
            save_figures(paper_figures({case.law_name: result}, case.waypoints, title=f"{case.scenario_id} {case.law_name}"), tmp, "run")
        t_end = float(result.t[-1]) if len(result.t) else 0.0
        summary = {
            "scenario": case.scenario_id,
            "law": case.law_name,
            "seed": int(seed),
            "status": result.status,
            "t_complete_s": result.t_complete,
            "t_end_s": t_end,
            "overrides": dict(case.overrides),
            "figures": bool(figures),
            "traces": bool(traces),
            "wall_time_s": time.perf_counter() - t0,
            "metrics": metrics,
        }
        (tmp / "metrics.json").write_text(jsonio.dumps(summary))
    summary["wall_time_s"] = time.perf_counter() - t0
    return summary
