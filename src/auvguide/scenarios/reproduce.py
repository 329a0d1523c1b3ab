"""``auvguide reproduce straight|curved``: the paper's simulation study, over N disturbance seeds.

Writes into the output directory (checked before any run starts, staged in a temporary sibling directory
and committed whole at the end, see :mod:`auvguide.scenarios.output`; an error leaves no half-written output):

* ``results.json``  strict JSON (a missing number is ``null``): ``{"scenario", "seeds", "laws": {label:
  {metric: {"mean", "std", "min", "max", "n"}}}, "runs": {label: [{"seed", "status", metric...}]}, ...}``;
  ``std`` is ``null`` when fewer than two runs give a finite value (the spread of one sample is unknown)
* ``results.md``    our numbers beside the paper's, with the paper's relative reductions and orderings
* ``<experiment>_<panel>.png``  the six panels of the paper's figure (seed 0, all laws overlaid), unless
  ``figures=False``
* ``traces/<label>_seed<k>.parquet``  every run's full trace (``auvguide plot DIR`` remakes the figures),
  unless ``traces=False``
* ``auvguide-manifest.json``  the command and every file written
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from auvguide.core import jsonio
from auvguide.core.errors import ConfigError
from auvguide.scenarios.output import OutputDir, check_output_dir
from auvguide.scenarios.paper import PAPER_REDUCTIONS, PAPER_RESULTS

EXPERIMENTS = {"straight": "paper/straight-v1", "curved": "paper/curved-v1"}

#: Metrics shown in results.md (the paper's four first).
TABLE_METRICS = (
    ("rmse_cross_track_m", "RMSE y_e (m)"),
    ("rmse_vertical_track_m", "RMSE z_e (m)"),
    ("rmse_beta_deg", "RMSE beta (deg)"),
    ("rmse_alpha_deg", "RMSE alpha (deg)"),
    ("max_cross_track_m", r"max \|y_e\| (m)"),
    ("max_vertical_track_m", r"max \|z_e\| (m)"),
    ("t_complete_s", "t complete (s)"),
)


@dataclass(frozen=True)
class RunSpec:
    """One line of the study: a label, the law, and overrides of the scenario (dotted keys)."""

    label: str
    law: str
    overrides: tuple[tuple[str, float | str], ...] = ()


def study_runs(experiment: str, laws: Sequence[str]) -> list[RunSpec]:
    """The runs of an experiment: each law as configured; on the curve also ALOS at R = 8 m (as the paper did)."""
    runs = [RunSpec(label=law, law=law) for law in laws]
    if experiment == "curved" and "alos" in laws:
        runs.insert(laws.index("alos") + 1, RunSpec(label="alos-R8", law="alos", overrides=(("switching.radius_m", 8.0),)))
    return runs


def _stats(values: list[float]) -> dict[str, float]:
    """Mean, sample standard deviation, min, max and n over the finite values (std NaN when n < 2)."""
    arr = np.asarray(values, dtype=float)
    finite = arr[np.isfinite(arr)]
    if finite.size == 0:
        return {"mean": math.nan, "std": math.nan, "min": math.nan, "max": math.nan, "n": 0}
    return {
        "mean": float(finite.mean()),
        "std": float(finite.std(ddof=1)) if finite.size > 1 else math.nan,
        "min": float(finite.min()),
        "max": float(finite.max()),
        "n": int(finite.size),
    }


def summarise(per_run: dict[str, list[dict[str, float]]]) -> dict[str, dict[str, dict[str, float]]]:
    """Mean/std/min/max over seeds of every metric, per label."""
    out = {}
    for label, rows in per_run.items():
        keys = sorted({k for r in rows for k in r})
        out[label] = {k: _stats([r.get(k, math.nan) for r in rows]) for k in keys}
    return out


def _fmt(v: float, nd: int = 2) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{v:.{nd}f}"


def _fmt_stat(s: dict, seeds: int, nd: int = 2) -> str:
    """``mean ± std`` of a metric; its n when it differs from the number of seeds; never ``± 0`` for n = 1."""
    n = int(s.get("n", 0) or 0)
    if n == 0:
        return "n/a"
    text = _fmt(s.get("mean"), nd)
    if n >= 2:
        text += f" ± {_fmt(s.get('std'), nd)}"
    if n != seeds or n == 1:
        text += f" (n = {n})"
    return text


def orderings(experiment: str, summary: dict) -> list[tuple[str, bool | None, str]]:
    """The paper's qualitative claims, checked on our numbers: (claim, holds?, evidence)."""
    m = lambda label, key: summary.get(label, {}).get(key, {}).get("mean", math.nan)  # noqa: E731
    base = "alos-R8" if experiment == "curved" and "alos-R8" in summary else "alos"
    fx = [l for l in ("afxtlos", "tvld-afxtlos") if l in summary]
    res = []
    if base in summary and fx:
        for key, name in (
            ("rmse_cross_track_m", "cross-track RMSE"),
            ("rmse_vertical_track_m", "vertical-track RMSE"),
            ("rmse_beta_deg", "beta-estimate RMSE"),
            ("rmse_alpha_deg", "alpha-estimate RMSE"),
        ):
            vals = {l: m(l, key) for l in fx}
            ok = all(v < m(base, key) for v in vals.values())
            ev = ", ".join(f"{l} {_fmt(v)}" for l, v in vals.items()) + f" vs {base} {_fmt(m(base, key))}"
            res.append((f"fixed-time laws below ALOS in {name}", ok, ev))
    if experiment == "curved" and "tvld-afxtlos" in summary:
        others = [l for l in summary if l not in ("tvld-afxtlos", "alos")]
        for key in ("rmse_cross_track_m", "rmse_vertical_track_m"):
            ok = all(m("tvld-afxtlos", key) <= m(l, key) for l in others)
            res.append((f"TVLD-AFxTLOS best on the curve in {key}", ok, ", ".join(f"{l} {_fmt(m(l, key))}" for l in ["tvld-afxtlos", *others])))
    if experiment == "curved" and "alos" in summary:
        acc = m("alos", "accepted_all")
        res.append((
            "ALOS fails to follow the curve at R = 4 m (misses waypoints)",
            acc < 1.0,
            f"ALOS (R = 4 m) missed {_fmt(m('alos', 'n_missed_waypoints'), 1)} waypoints on average; "
            f"accepted every waypoint in {_fmt(100 * acc, 0)} % of seeds",
        ))
    for label in summary:
        if experiment == "curved" and label == "alos":
            continue
        acc = m(label, "accepted_all")
        if math.isfinite(acc) and acc < 1.0:
            res.append((
                f"{label} follows the path (every waypoint accepted within R)",
                False,
                f"missed {_fmt(m(label, 'n_missed_waypoints'), 1)} waypoints on average (first at "
                f"{_fmt(m(label, 't_first_miss_s'), 1)} s); completed {_fmt(100 * m(label, 'completed'), 0)} % of seeds",
            ))
    return res


def results_markdown(experiment: str, scenario_id: str, seeds: int, summary: dict, wall_s: float, command: str) -> str:
    """The side-by-side table: our mean +- std over seeds beside the paper's single-run numbers."""
    paper = PAPER_RESULTS.get(experiment, {})
    spread = ("mean ± sample standard deviation over the n = {n} seeds" if seeds > 1 else
              "the value of the single seed (n = 1: one run says nothing about the spread over seeds)").format(n=seeds)
    lines = [
        f"# Reproduction of the paper's {experiment}-path experiment",
        "",
        f"Scenario `{scenario_id}`, {seeds} disturbance seed{'s' if seeds != 1 else ''} (0 to {seeds - 1}), "
        f"made by `{command}` in {wall_s:.1f} s (runs, traces and figures).",
        f"Ours: {spread}; a cell shows its own n where fewer runs give a value "
        "(metrics over the span t = 0 to path completion; see docs/metrics.md).",
        "Paper: the single runs reported in its text. `n/a`: the paper reports no number.",
        "`missed wpts`: waypoints passed without entering the acceptance sphere (the fallback switched; mean over seeds).",
        "",
        "| law | completed | missed wpts | " + " | ".join(f"{name} ours | paper" for _, name in TABLE_METRICS[:4]) + " | " + " | ".join(name for _, name in TABLE_METRICS[4:]) + " |",
        "|---|---|---|" + "---|---|" * 4 + "---|" * len(TABLE_METRICS[4:]),
    ]
    for label, stats in summary.items():
        comp = stats.get("completed", {}).get("mean", math.nan)
        row = [f"`{label}`", f"{_fmt(100 * comp, 0)} %", _fmt(stats.get("n_missed_waypoints", {}).get("mean", math.nan), 1)]
        for key, _ in TABLE_METRICS[:4]:
            s = stats.get(key, {})
            row.append(_fmt_stat(s, seeds))
            row.append(_fmt(paper.get(label, {}).get(key)))
        for key, _ in TABLE_METRICS[4:]:
            row.append(_fmt(stats.get(key, {}).get("mean"), 1 if key.endswith("_s") else 2))
        lines.append("| " + " | ".join(row) + " |")
    lines += ["", "## Relative reductions", "", "| law vs baseline | metric | ours (%) | paper (%) |", "|---|---|---|---|"]
    base = "alos-R8" if experiment == "curved" and "alos-R8" in summary else "alos"
    for label in summary:
        if label.startswith("alos"):
            continue
        for key, name in TABLE_METRICS[:4]:
            b = summary.get(base, {}).get(key, {}).get("mean", math.nan)
            v = summary[label].get(key, {}).get("mean", math.nan)
            ours = 100.0 * (1.0 - v / b) if b and math.isfinite(b) and math.isfinite(v) else math.nan
            p_red = PAPER_REDUCTIONS.get((experiment, label, base, key))
            if p_red is None and label in paper and base in paper:
                pb, pv = paper[base].get(key), paper[label].get(key)
                p_red = 100.0 * (1.0 - pv / pb) if pb and pv is not None else None
            lines.append(f"| {label} vs {base} | {name} | {_fmt(ours, 1)} | {_fmt(p_red, 2) if p_red is not None else 'n/a'} |")
    lines += ["", "## The paper's orderings, checked on our numbers", ""]
    for claim, ok, ev in orderings(experiment, summary):
        mark = "holds" if ok else ("does not hold" if ok is not None else "not checked")
        lines.append(f"- **{claim}**: {mark} ({ev})")
    lines.append("")
    return "\n".join(lines)


def reproduce(
    experiment: str,
    out_dir: str | Path | OutputDir,
    *,
    seeds: int = 1,
    laws: Sequence[str] | None = None,
    progress: bool = True,
    command: str = "",
    overrides: dict | None = None,
    figures: bool = True,
    traces: bool = True,
    force: bool = False,
) -> dict:
    """Run the study and write its files into ``out_dir``; return the results.json content.

    ``out_dir`` is checked (:func:`~auvguide.scenarios.output.check_output_dir`) and every case validated
    before the first run. ``doc["wall_time_s"]`` counts everything: runs, traces, figures and files.
    """
    from auvguide.scenarios.catalogue import load_scenario
    from auvguide.scenarios.runner import case_metrics, prepare_case, simulate_prepared

    t0 = time.perf_counter()
    if experiment not in EXPERIMENTS:
        raise ConfigError("experiment", f"must be one of {', '.join(EXPERIMENTS)}, got {experiment!r}")
    if isinstance(seeds, bool) or not isinstance(seeds, (int, np.integer)) or seeds < 1:
        raise ConfigError("--seeds", f"must be an integer >= 1, got {seeds!r}")
    cmd_text = command or f"auvguide reproduce {experiment} --seeds {seeds}"
    od = out_dir if isinstance(out_dir, OutputDir) else check_output_dir(
        out_dir, f"reproduce {experiment}", force=force, argv=cmd_text)
    scenario = load_scenario(EXPERIMENTS[experiment])
    law_list = list(laws) if laws else list(scenario.laws)
    runs = study_runs(experiment, law_list)
    # Validate every case before anything is written (bad law names or gains fail here).
    common = dict(overrides or {})
    prepared = {r.label: prepare_case(scenario, r.law, {**common, **dict(r.overrides)}) for r in runs}
    if figures:
        from auvguide.plotting.figures import paper_figures, save_figures

    with od.staged() as tmp:
        if traces:
            (tmp / "traces").mkdir()
        per_run: dict[str, list[dict[str, float]]] = {r.label: [] for r in runs}
        first: dict = {}
        total = seeds * len(runs)
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=total, desc=f"reproduce {experiment}", unit="run", leave=False)
        for seed in range(seeds):
            for r in runs:
                result = simulate_prepared(prepared[r.label], seed)
                metrics = case_metrics(prepared[r.label], result)
                per_run[r.label].append({"seed": seed, "status": result.status, **metrics})
                if traces:
                    result.save(tmp / "traces" / f"{r.label}_seed{seed}.parquet")
                if seed == 0:
                    first[r.label] = result
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix_str(f"{r.label} seed {seed}")
        if bar is not None:
            bar.close()
        summary = summarise({label: [{k: v for k, v in row.items() if k not in ("seed", "status")} for row in rows]
                             for label, rows in per_run.items()})
        waypoints = prepared[runs[0].label].waypoints
        np.savetxt(tmp / "waypoints.csv", waypoints, delimiter=",", header="x_m,y_m,z_m", comments="")
        if figures:
            figs = paper_figures(first, waypoints, title=f"{experiment} path (seed 0)")
            save_figures(figs, tmp, experiment)
        wall = time.perf_counter() - t0
        doc = {
            "scenario": scenario.id,
            "experiment": experiment,
            "seeds": seeds,
            "seed_values": list(range(seeds)),
            "laws": summary,
            "runs": per_run,
            "not_completed": {label: [row["seed"] for row in rows if row["status"] != "completed"]
                              for label, rows in per_run.items()},
            "paper": PAPER_RESULTS.get(experiment, {}),
            "orderings": [{"claim": c, "holds": ok, "evidence": ev} for c, ok, ev in orderings(experiment, summary)],
            "wall_time_s": wall,
            "overrides": common,
            "figures": bool(figures),
            "traces": bool(traces),
            "command": cmd_text,
        }
        (tmp / "results.json").write_text(jsonio.dumps(doc))
        (tmp / "results.md").write_text(results_markdown(experiment, scenario.id, seeds, summary, wall, cmd_text))
    doc["wall_time_s"] = time.perf_counter() - t0
    return doc
