"""``run_tune``: one Optuna multi-objective study per law, its trials evaluated on sweep executors.

A trial is one gain set of one law, evaluated as a Monte-Carlo: every scenario of the spec for
seeds ``0 .. seeds-1`` (one executor call per scenario, all seeds in it), objectives averaged over
the runs. A gain set whose runs fail, diverge or do not complete the path is an
*invalid* trial (Optuna state FAIL, user attribute ``invalid`` = the reason): it counts as finished
but never enters a front.

Storage: ``DIR/trials.jsonl`` (:mod:`auvguide.tune.storage`), an append-only journal of asked and
finished trials, each line fsync-ed. The Optuna studies live in memory and are rebuilt from it on
``--resume``: the trials a killed process left running are marked FAIL (user attribute
``interrupted``) and new trials are asked until each law has ``trials`` finished ones; finished
trials are never evaluated again.

Executors are those of ``auvguide sweep`` (:mod:`auvguide.sweep.executors`, its public interface
only: ``workers``, ``submit``, ``wait``, ``result``, ``cancel``).
"""

from __future__ import annotations

import json
import math
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from auvguide.core.errors import AuvguideError, ConfigError
from auvguide.tune.spec import HELDOUT_SEED0, TuneSpec
from auvguide.tune.worker import aggregate

EVALUATE = "auvguide.tune.worker:evaluate"
MARKER = "tune.json"
STORAGE = "trials.jsonl"


def check_out_dir(out, spec: TuneSpec, resume: bool) -> Path:
    """Refuse, before any work, a DIR this command must not write into (ConfigError, exit 2)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError("out", f"{out} exists and is not a directory")
    marker = out / MARKER
    non_empty = out.is_dir() and any(out.iterdir())
    if non_empty and not marker.is_file():
        raise ConfigError("out", f"{out} is not empty and was not made by auvguide tune; choose another directory")
    if non_empty:
        try:
            info = json.loads(marker.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            raise ConfigError("out", f"{marker} is unreadable; {out} cannot be resumed") from None
        if not resume:
            raise ConfigError("out", f"{out} holds a tune study: continue it with --resume or choose another directory")
        if info.get("identity") != spec.identity():
            raise ConfigError("resume", f"the spec differs from the one {out} was tuned with (laws, scenarios, seeds, "
                                        "objectives, sampler or search space)")
    elif resume:
        raise ConfigError("resume", f"{out} holds no tune study to resume")
    return out


def _optuna():
    try:
        import optuna
    except ImportError:  # pragma: no cover - optuna is a dependency of the tune extra
        raise AuvguideError("auvguide tune needs optuna: pip install 'auvguide[tune]'") from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


def _sampler(spec: TuneSpec, law_index: int):
    optuna = _optuna()
    seed = spec.sampler_seed + 1000 * law_index
    if spec.sampler == "nsga2":
        return optuna.samplers.NSGAIISampler(population_size=spec.population, seed=seed)
    return optuna.samplers.TPESampler(multivariate=True, constant_liar=True, seed=seed,
                                      n_startup_trials=max(10, spec.population))


def _distributions(spec: TuneSpec, law: str) -> dict:
    from optuna.distributions import FloatDistribution

    return {d.name: FloatDistribution(d.low, d.high, log=d.log) for d in spec.space[law]}


def gains_of(spec: TuneSpec, law: str, values: dict[str, float]) -> dict[str, float]:
    """A trial's values (one per searched dimension) as law parameters (shared values expanded)."""
    return {p: float(values[d.name]) for d in spec.space[law] for p in d.params}


@dataclass
class _Trial:
    law: str
    number: int
    values: dict[str, float]
    handles: list = field(default_factory=list)
    trial: Any = None  # the optuna Trial being evaluated


@dataclass
class TuneSummary:
    out_dir: Path
    trials: dict[str, int]  # finished trials per law
    evaluated: dict[str, int]  # trials evaluated by this call
    interrupted: dict[str, int]  # trials left RUNNING by an earlier, killed process
    wall_time_s: float
    executor: str
    files: list[Path] = field(default_factory=list)
    verdicts: dict[str, str] = field(default_factory=dict)


def _finished(study, optuna) -> int:
    n = 0
    for t in study.get_trials(deepcopy=False):
        if t.state == optuna.trial.TrialState.COMPLETE:
            n += 1
        elif t.state == optuna.trial.TrialState.FAIL and "invalid" in t.user_attrs:
            n += 1
    return n


def _log(msg: str, quiet: bool) -> None:
    if not quiet:
        print(msg, file=sys.stderr, flush=True)


def rebuild_study(spec: TuneSpec, law: str, law_index: int, records: list[dict]):
    """The in-memory Optuna study of ``law`` with every trial of the journal, in trial order, and the
    number of interrupted trials (asked, never told)."""
    from auvguide.tune.storage import trial_state

    optuna = _optuna()
    study = optuna.create_study(study_name=law, directions=["minimize"] * len(spec.objectives),
                                sampler=_sampler(spec, law_index))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        study.set_metric_names(list(spec.objectives))
    dist = _distributions(spec, law)
    told, interrupted, nxt = trial_state(records, law)
    by_number = {int(r["trial"]): ("tell", r) for r in told}
    by_number.update({int(r["trial"]): ("ask", r) for r in interrupted})
    if sorted(by_number) != list(range(nxt)):
        raise AuvguideError(f"the trial journal of {law} has gaps (trials {sorted(set(range(nxt)) - set(by_number))})")
    FAIL, COMPLETE = optuna.trial.TrialState.FAIL, optuna.trial.TrialState.COMPLETE
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for n in range(nxt):
            kind, r = by_number[n]
            params = {k: float(v) for k, v in r["params"].items()}
            if kind == "ask":
                ft = optuna.trial.create_trial(state=FAIL, params=params, distributions=dist,
                                               user_attrs={"interrupted": "left running by a process that stopped"})
            elif r["state"] == "complete":
                ft = optuna.trial.create_trial(state=COMPLETE, values=[float(v) for v in r["values"]], params=params,
                                               distributions=dist, system_attrs=r.get("system_attrs") or {},
                                               user_attrs={"cpu_s": r.get("cpu_s", math.nan)})
            else:
                ua = {"invalid": r.get("reason", "invalid"), "cpu_s": r.get("cpu_s", math.nan)}
                if r.get("values_if_valid"):
                    ua["values_if_valid"] = [float(v) for v in r["values_if_valid"]]
                ft = optuna.trial.create_trial(state=FAIL, params=params, distributions=dist,
                                               system_attrs=r.get("system_attrs") or {}, user_attrs=ua)
            study.add_trial(ft)
    return study, len(interrupted)


def run_tune(spec: TuneSpec, out_dir, executor, *, resume: bool = False, trials: int | None = None,
             quiet: bool = False, figures: bool = True) -> TuneSummary:
    """Run (or continue) the studies of ``spec`` in ``out_dir`` on ``executor``; write the outputs."""
    from auvguide.tune.storage import TrialLog

    optuna = _optuna()
    out = check_out_dir(out_dir, spec, resume)
    n_target = spec.trials if trials is None else int(trials)
    if n_target < 1:
        raise ConfigError("trials", f"must be >= 1, got {trials!r}")
    out.mkdir(parents=True, exist_ok=True)
    marker = out / MARKER
    if not marker.is_file():
        tmp = out / f".{MARKER}.tmp"
        tmp.write_text(json.dumps({"identity": spec.identity(), "spec": spec.to_doc()}, indent=2) + "\n")
        tmp.replace(marker)
    journal = TrialLog(out / STORAGE)
    try:
        records = journal.load()
    except ValueError as exc:
        raise AuvguideError(str(exc)) from None
    t0 = time.perf_counter()
    summary = TuneSummary(out_dir=out, trials={}, evaluated={}, interrupted={}, wall_time_s=0.0,
                          executor=getattr(executor, "description", type(executor).__name__))
    studies = {}
    if hasattr(executor, "start"):
        executor.start()  # a local pool forks now, before any thread of this process exists
    for i, law in enumerate(spec.laws):
        study, n_int = rebuild_study(spec, law, i, records)
        summary.interrupted[law] = n_int
        studies[law] = study
        summary.evaluated[law] = _drive(spec, law, study, executor, n_target, optuna, quiet, journal)
        summary.trials[law] = _finished(study, optuna)
    from auvguide.tune.report import write_outputs

    summary.files, summary.verdicts = write_outputs(spec, out, studies, executor, figures=figures, quiet=quiet)
    summary.wall_time_s = time.perf_counter() - t0
    return summary


def _in_flight(spec: TuneSpec, executor) -> int:
    if spec.in_flight:
        return spec.in_flight
    calls = len(spec.scenarios)
    return max(2, math.ceil(3 * max(1, int(getattr(executor, "workers", 1))) / calls) + 1)


def _submit_trial(spec: TuneSpec, executor, tr: _Trial, params: dict[str, float], seeds: list[int]) -> None:
    from auvguide.sweep.spec import resolve_task

    fn = resolve_task(EVALUATE)
    tr.handles = [executor.submit(fn, sc, tr.law, params, seeds) for sc in spec.scenarios]


def _collect(executor, tr: _Trial) -> list:
    runs = []
    for h in tr.handles:
        try:
            runs.extend(executor.result(h))
        except Exception as exc:  # noqa: BLE001 - a lost call is a failed evaluation of this trial
            runs.append({"error": f"{type(exc).__name__}: {exc}"})
    return runs


def _drive(spec: TuneSpec, law: str, study, executor, n_target: int, optuna, quiet: bool, journal) -> int:
    """Ask, evaluate and tell trials until ``n_target`` are finished; returns how many it evaluated."""
    dist = _distributions(spec, law)
    seeds = list(range(spec.seeds))
    todo = n_target - _finished(study, optuna)
    if todo <= 0:
        return 0
    width = _in_flight(spec, executor)
    flying: dict[Any, _Trial] = {}
    asked = done = 0
    step = max(1, todo // 10)
    _log(f"tune: {law}: {todo} trials to evaluate ({n_target - todo} already finished), "
         f"{spec.runs_per_trial} runs each, {width} at a time", quiet)
    try:
        while done < todo:
            while asked < todo and len({id(t) for t in flying.values()}) < width:
                trial = study.ask(dist)
                tr = _Trial(law=law, number=trial.number, values=dict(trial.params), trial=trial)
                journal.append({"event": "ask", "law": law, "trial": trial.number, "params": tr.values})
                _submit_trial(spec, executor, tr, gains_of(spec, law, tr.values), seeds)
                for h in tr.handles:
                    flying[h] = tr
                asked += 1
            ready, _ = executor.wait(list(flying), timeout=1.0)
            for h in ready:
                tr = flying.pop(h, None)
                if tr is None or any(x in flying for x in tr.handles):
                    continue
                runs = _collect(executor, tr)
                means, reason = aggregate(runs, spec.objectives)
                cpu = math.fsum(float(r.get("cpu_s", 0.0)) for r in runs)
                tr.trial.set_user_attr("cpu_s", cpu)
                system_attrs = dict(study._storage.get_trial(tr.trial._trial_id).system_attrs)
                if reason is None:
                    study.tell(tr.trial, means)
                else:
                    tr.trial.set_user_attr("invalid", reason)
                    if means is not None:
                        tr.trial.set_user_attr("values_if_valid", [float(m) for m in means])
                    study.tell(tr.trial, state=optuna.trial.TrialState.FAIL)
                journal.append({"event": "tell", "law": law, "trial": tr.number, "params": tr.values,
                                "state": "complete" if reason is None else "invalid",
                                "values": means if reason is None else None, "reason": reason,
                                "values_if_valid": means if reason is not None else None,
                                "system_attrs": system_attrs, "cpu_s": cpu})
                done += 1
                if done % step == 0 or done == todo:
                    _log(f"tune: {law}: {done}/{todo} trials", quiet)
    except BaseException:
        # the trials in flight stay "asked" in the journal: a resumed tune marks them interrupted
        for tr in {id(t): t for t in flying.values()}.values():
            for h in tr.handles:
                executor.cancel(h)
        raise
    return done


def evaluate_many(spec: TuneSpec, executor, jobs: list[tuple[str, dict[str, float], list[int]]]) -> list[list]:
    """Evaluate several ``(law, params, seeds)`` on every scenario; the runs of each job."""
    from auvguide.sweep.spec import resolve_task

    fn = resolve_task(EVALUATE)
    handles = [[executor.submit(fn, sc, law, params, seeds) for sc in spec.scenarios] for law, params, seeds in jobs]
    out = []
    for hs in handles:
        runs = []
        for h in hs:
            try:
                runs.extend(executor.result(h))
            except Exception as exc:  # noqa: BLE001
                runs.append({"error": f"{type(exc).__name__}: {exc}"})
        out.append(runs)
    return out


def heldout_seeds(spec: TuneSpec) -> list[int]:
    return list(range(HELDOUT_SEED0, HELDOUT_SEED0 + spec.heldout_seeds))
