"""The outputs of ``auvguide tune``, written whole or not at all (staged, then moved into DIR).

* ``pareto.csv``: one row per Pareto-optimal trial: ``law``, ``trial``, one column per gain
  (law parameter), one per objective.
* ``trials.csv``: every trial (state, reason when invalid, gains, objectives).
* ``paper.csv``: the paper's gain set of each law (the scenario files' ``[guidance.<law>]``
  tables, the laws' defaults where a scenario has none), evaluated on the trials' seeds.
* ``compromise.csv``: the chosen compromise point of each law's front: the front point closest to
  the utopia point after scaling every objective to [0, 1] over all laws' fronts together.
* ``heldout.csv``: every front point re-evaluated on seeds no trial used, with the relative change
  of each objective and whether it is still valid and non-dominated among the re-evaluated front.
  A law's front *holds* when at least 80 % of its points are; otherwise the report says it does not.
* ``front_<effort objective>.png``: tracking objective against each effort objective, all laws on
  one figure, the 2-D non-dominated points joined, the paper's gains (star) and the compromise
  (ringed) marked.
* ``report.md``: the tables above in Markdown and the verdicts.

Matplotlib is imported lazily here (``matplotlib.figure.Figure``, no pyplot), as in the sweep report.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from auvguide.tune.spec import TuneSpec
from auvguide.tune.worker import aggregate

HOLD_FRACTION = 0.8


def dominates(a, b) -> bool:
    """``a`` Pareto-dominates ``b`` (minimisation): no worse in every objective, better in one."""
    return all(x <= y for x, y in zip(a, b)) and any(x < y for x, y in zip(a, b))


def non_dominated(points: list) -> list[int]:
    """Indices of the points no other point dominates."""
    return [i for i, p in enumerate(points) if not any(dominates(q, p) for j, q in enumerate(points) if j != i)]


def _law_params(spec: TuneSpec, law: str) -> list[str]:
    return [p for d in spec.space[law] for p in d.params]


def _paper_gains(spec: TuneSpec, law: str) -> dict[str, float]:
    from auvguide.scenarios.runner import cached_case

    params = cached_case(spec.scenarios[0], law, {}).law_params
    return {p: float(getattr(params, p)) for p in _law_params(spec, law)}


def write_outputs(spec: TuneSpec, out: Path, studies: dict, executor, *, figures: bool = True,
                  quiet: bool = False) -> tuple[list[Path], dict[str, str]]:
    import optuna

    from auvguide.scenarios.output import staged_output
    from auvguide.tune.engine import _log, evaluate_many, gains_of, heldout_seeds

    objs = list(spec.objectives)
    front: dict[str, list] = {}
    rows_trials = []
    for law, study in studies.items():
        front[law] = sorted(study.best_trials, key=lambda t: t.number)
        for t in study.get_trials(deepcopy=False):
            if t.state not in (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.FAIL):
                continue
            vals = t.values if t.state == optuna.trial.TrialState.COMPLETE else t.user_attrs.get("values_if_valid")
            rows_trials.append({"law": law, "trial": t.number, "state": t.state.name.lower(),
                                "reason": t.user_attrs.get("invalid", t.user_attrs.get("interrupted", "")),
                                "cpu_s": t.user_attrs.get("cpu_s", math.nan),
                                **(gains_of(spec, law, t.params) if t.params else {}),
                                **{o: (vals[i] if vals else math.nan) for i, o in enumerate(objs)}})

    # the paper's gains and the held-out re-evaluation, in one batch on the executor
    jobs = [(law, {}, list(range(spec.seeds))) for law in spec.laws]
    hold = heldout_seeds(spec)
    if hold:
        jobs += [(law, gains_of(spec, law, t.params), hold) for law in spec.laws for t in front[law]]
    _log(f"tune: evaluating the paper's gains ({len(spec.laws)}) and the fronts on held-out seeds "
         f"({len(jobs) - len(spec.laws)} gain sets x {len(hold) * len(spec.scenarios)} runs)", quiet)
    results = evaluate_many(spec, executor, jobs)
    paper_rows = []
    for law, runs in zip(spec.laws, results[: len(spec.laws)]):
        means, reason = aggregate(runs, spec.objectives)
        paper_rows.append({"law": law, **_paper_gains(spec, law),
                           **{o: (means[i] if means else math.nan) for i, o in enumerate(objs)},
                           "valid": reason is None, "reason": reason or ""})

    pareto_rows = []
    for law in spec.laws:
        for t in front[law]:
            pareto_rows.append({"law": law, "trial": t.number, **gains_of(spec, law, t.params),
                                **{o: t.values[i] for i, o in enumerate(objs)}})

    # compromise: closest to the utopia point, objectives scaled over every law's front together
    lo = [min((r[o] for r in pareto_rows), default=0.0) for o in objs]
    hi = [max((r[o] for r in pareto_rows), default=1.0) for o in objs]

    def scaled(r):
        return [((r[o] - lo[i]) / (hi[i] - lo[i]) if hi[i] > lo[i] else 0.0) for i, o in enumerate(objs)]

    compromise_rows = []
    for law in spec.laws:
        rows = [r for r in pareto_rows if r["law"] == law]
        if rows:
            best = min(rows, key=lambda r: math.hypot(*scaled(r)))
            compromise_rows.append({**best, "distance_to_utopia": math.hypot(*scaled(best))})

    heldout_rows = []
    verdicts: dict[str, str] = {}
    if hold:
        it = iter(results[len(spec.laws):])
        for law in spec.laws:
            pts = []
            for t in front[law]:
                means, reason = aggregate(next(it), spec.objectives)
                pts.append((t, means, reason))
            re_vals = [m for _, m, r in pts if m is not None and r is None]
            n_ok = 0
            for t, means, reason in pts:
                valid = means is not None and reason is None
                dom = valid and any(dominates(q, means) for q in re_vals if q is not means)
                holds = valid and not dom
                n_ok += holds
                row = {"law": law, "trial": t.number, "valid": valid, "non_dominated": valid and not dom,
                       "holds": holds, "reason": reason or ""}
                for i, o in enumerate(objs):
                    row[f"{o}"] = t.values[i]
                    row[f"heldout_{o}"] = means[i] if means else math.nan
                    row[f"change_{o}"] = (means[i] / t.values[i] - 1.0) if means and t.values[i] else math.nan
                heldout_rows.append(row)
            if pts:
                frac = n_ok / len(pts)
                verdicts[law] = (f"holds ({n_ok}/{len(pts)} front points valid and non-dominated on {len(hold)} "
                                 f"held-out seeds)" if frac >= HOLD_FRACTION else
                                 f"does NOT hold: only {n_ok}/{len(pts)} front points stay valid and non-dominated "
                                 f"on {len(hold)} held-out seeds")
            else:
                verdicts[law] = "no valid trial: no front"

    files: list[Path] = []
    with staged_output(out) as tmp:
        _csv(tmp / "pareto.csv", pareto_rows, ["law", "trial"])
        _csv(tmp / "trials.csv", rows_trials, ["law", "trial", "state", "reason"])
        _csv(tmp / "paper.csv", paper_rows, ["law"])
        _csv(tmp / "compromise.csv", compromise_rows, ["law", "trial"])
        names = ["pareto.csv", "trials.csv", "paper.csv", "compromise.csv"]
        if hold:
            _csv(tmp / "heldout.csv", heldout_rows, ["law", "trial"])
            names.append("heldout.csv")
        if figures:
            names += front_figures(spec, tmp, pareto_rows, paper_rows, compromise_rows)
        (tmp / "report.md").write_text(_report_md(spec, studies, pareto_rows, paper_rows, compromise_rows,
                                                  heldout_rows, verdicts, names))
        names.append("report.md")
    files = [out / n for n in names]
    return files, verdicts


def _csv(path: Path, rows: list[dict], first: list[str]) -> None:
    cols: list[str] = list(first)
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, restval="")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.10g}" if isinstance(v, float) else v) for k, v in r.items()})


LAW_COLORS = {"los": "tab:gray", "ilos": "tab:brown", "alos": "tab:blue", "fxtlos": "tab:olive",
              "afxtlos": "tab:red", "tvld-afxtlos": "tab:green"}


def front_figures(spec: TuneSpec, tmp: Path, pareto_rows, paper_rows, compromise_rows) -> list[str]:
    from matplotlib.figure import Figure

    track = spec.objectives[0]
    names = []
    for eff in spec.objectives[1:]:
        fig = Figure(figsize=(6.4, 4.6), layout="constrained")
        ax = fig.add_subplot()
        for law in spec.laws:
            c = LAW_COLORS.get(law, None)
            pts = [(r[eff], r[track]) for r in pareto_rows if r["law"] == law]
            if pts:
                ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=12, color=c, alpha=0.35)
                nd = sorted(pts[i] for i in non_dominated(pts))
                ax.plot([p[0] for p in nd], [p[1] for p in nd], "-o", ms=4, color=c, label=f"{law} front")
            for r in paper_rows:
                if r["law"] == law and math.isfinite(r[eff]) and math.isfinite(r[track]):
                    ax.scatter([r[eff]], [r[track]], marker="*", s=160, color=c, edgecolor="k",
                               label=f"{law} paper gains" + ("" if r["valid"] else " (invalid run)"), zorder=5)
            for r in compromise_rows:
                if r["law"] == law:
                    ax.scatter([r[eff]], [r[track]], s=120, facecolor="none", edgecolor=c, linewidth=2, zorder=6)
        ax.set_xlabel(eff)
        ax.set_ylabel(f"{track} (log scale)")
        ax.set_yscale("log")
        ax.set_title(f"{spec.name}: {track} against {eff} (ringed: compromise)", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        name = f"front_{eff}.png"
        fig.savefig(tmp / name, dpi=110)
        names.append(name)
    return names


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _table(rows: list[dict], cols: list[str]) -> str:
    if not rows:
        return "(none)\n"
    out = "| " + " | ".join(cols) + " |\n|" + "---|" * len(cols) + "\n"
    for r in rows:
        out += "| " + " | ".join(_fmt(r.get(c, "")) for c in cols) + " |\n"
    return out


def _report_md(spec, studies, pareto_rows, paper_rows, compromise_rows, heldout_rows, verdicts, names) -> str:
    import optuna

    objs = list(spec.objectives)
    s = [f"# Tune report: {spec.name}\n",
         f"Laws {', '.join(spec.laws)}; scenarios {', '.join(str(x) for x in spec.scenarios)}; {spec.seeds} seeds per "
         f"scenario ({spec.runs_per_trial} runs per trial); sampler {spec.sampler}; objectives (minimised, means "
         f"over the runs) {', '.join(objs)}.\n"]
    s.append("## Trials\n")
    rows = []
    for law, st in studies.items():
        ts = st.get_trials(deepcopy=False)
        rows.append({"law": law, "complete": sum(t.state == optuna.trial.TrialState.COMPLETE for t in ts),
                     "invalid": sum("invalid" in t.user_attrs for t in ts),
                     "interrupted": sum("interrupted" in t.user_attrs for t in ts),
                     "front": sum(r["law"] == law for r in pareto_rows)})
    s.append(_table(rows, ["law", "complete", "invalid", "interrupted", "front"]))
    s.append("\n## Compromise points\n")
    gains = sorted({k for r in compromise_rows for k in r} - set(objs) - {"law", "trial", "distance_to_utopia"})
    s.append(_table(compromise_rows, ["law", "trial", *objs, *gains]))
    s.append("\n## The paper's gains on the same runs\n")
    s.append(_table(paper_rows, ["law", *objs, "valid", "reason"]))
    if verdicts:
        s.append("\n## Held-out seeds\n")
        for law, v in verdicts.items():
            s.append(f"* {law}: {v}\n")
    s.append("\n## Files\n")
    s.extend(f"* `{n}`\n" for n in names)
    s.extend(f"\n![{n}]({n})\n" for n in names if n.endswith(".png"))
    return "".join(s)
