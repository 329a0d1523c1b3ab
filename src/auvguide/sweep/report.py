"""Tables and plots of a sweep directory (``auvguide sweep-report DIR``).

Written to ``DIR/report`` (or another directory):

* ``runs_by_law.csv|md`` - per law: runs, ok, failed, incomplete (ok but ``completed = 0``) and the
  completion rate of the ok runs;
* ``summary_by_law.csv|md`` - per law and metric: n, mean, std, min, p5, p25, p50, p75, p95, max
  over the *counted* runs: status ``ok`` and, when the task reports ``completed``, a completed path
  (docs/metrics.md: a run that did not complete is never averaged with completed ones without
  saying so; ``include_incomplete=True`` counts them too);
* ``summary_by_param.csv|md`` - the same statistics per law, varied parameter and parameter value
  (parameters with more than 12 distinct values, e.g. random draws, are binned into 5 quantile bins);
* ``best.csv|md`` - per law and metric, the parameter set with the best mean over its counted seeds
  (lowest, except for metrics named ``completed*`` or ``accepted*``: highest). Parameter sets with a failed or
  not-counted run are ranked only when no parameter set of that law has all its runs counted;
* ``failures.csv`` - every failed run with its error (only when there are some);
* ``box_<metric>.png`` - a box per law;
* ``heatmap_<metric>.png`` - when exactly two parameters vary on a grid: the mean metric per cell,
  one panel per law;
* ``report.md`` - all the tables, then the list of figures and the figures themselves (Markdown
  images, shown by any Markdown viewer opened on the report directory).

The tables hold every metric. The figures are drawn only for the metrics chosen with ``metrics``
(names or globs, in that order, ``"all"`` or ``"none"``); by default those of
:data:`DEFAULT_FIGURE_METRICS` (tracking errors, crab-angle RMSE, settling times, missed waypoints,
control effort), not the bookkeeping keys (``span_start_s``, ``n_samples``, ``t_end_s``,
``diverged``, ...).

Matplotlib is imported here lazily (``matplotlib.figure.Figure``, no pyplot, no backend switch).
"""

from __future__ import annotations

import fnmatch
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from auvguide.core.errors import ConfigError
from auvguide.sweep.store import METRIC_PREFIX, PARAM_PREFIX, load_results

PERCENTILES = (5, 25, 50, 75, 95)
MAX_DISTINCT = 12  # more distinct values than this: a continuous (random) parameter, binned
N_BINS = 5
COMPLETED = METRIC_PREFIX + "completed"

#: Metrics plotted by default (globs over metric names, in figure order): what a reader compares
#: between laws. The other metrics of ``run_case`` are bookkeeping or times of events (completion,
#: span, sample counts, divergence) and appear in the tables only.
DEFAULT_FIGURE_METRICS = (
    "rmse_*_track_m", "mae_*_track_m", "max_*_track_m",   # tracking errors
    "rmse_beta_deg", "rmse_alpha_deg",                      # crab-angle estimation
    "settling_time_*",                                      # settling of the track errors
    "n_missed_waypoints",
    "tv_*", "rms_*",                                        # control effort
    "fin_activity_*", "t_saturated_*", "energy_*",          # effort and energy (docs/metrics.md)
)


@dataclass(frozen=True)
class SweepReport:
    """What :func:`sweep_report` wrote, and its main tables."""

    out_dir: Path
    files: list[Path]
    n_runs: int
    n_failed: int
    n_counted: int
    runs_by_law: pd.DataFrame
    summary_by_law: pd.DataFrame
    summary_by_param: pd.DataFrame
    best: pd.DataFrame
    heatmap_params: tuple[str, ...] = field(default=())
    figure_metrics: tuple[str, ...] = field(default=())  # metric names with figures, in order


def higher_is_better(metric: str) -> bool:
    """Whether a larger value of ``metric`` is better (``completed*``, ``accepted*``); else lower."""
    return metric.startswith(("completed", "accepted"))


def _stats(values: pd.Series) -> dict[str, float]:
    v = values.dropna().to_numpy(dtype=float)
    out = {"n": float(v.size)}
    if v.size == 0:
        out.update({k: math.nan for k in ("mean", "std", "min", *(f"p{p}" for p in PERCENTILES), "max")})
        return out
    out["mean"] = float(v.mean())
    out["std"] = float(v.std(ddof=1)) if v.size > 1 else math.nan
    out["min"] = float(v.min())
    for p, q in zip(PERCENTILES, np.percentile(v, PERCENTILES)):
        out[f"p{p}"] = float(q)
    out["max"] = float(v.max())
    return out


def _short(column: str) -> str:
    for prefix in (METRIC_PREFIX, PARAM_PREFIX):
        if column.startswith(prefix):
            return column[len(prefix):]
    return column


def _fmt(value) -> str:
    if isinstance(value, (float, np.floating)):
        if math.isnan(value):
            return ""
        return f"{value:.4g}"
    return str(value)


def _cell(text: str) -> str:
    """A table cell's text: one line, pipes escaped (so every row keeps its columns)."""
    return " ".join(str(text).split()).replace("|", "\\|")


def markdown_table(df: pd.DataFrame) -> str:
    """A GitHub-flavoured Markdown table (numbers to 4 significant digits)."""
    cols = [_cell(c) for c in df.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for row in df.itertuples(index=False):
        lines.append("| " + " | ".join(_cell(_fmt(v)) for v in row) + " |")
    return "\n".join(lines) + "\n"


def _value_groups(series: pd.Series) -> pd.Series:
    """Grid values as they are; a continuous parameter as quantile-bin labels."""
    if series.nunique() <= MAX_DISTINCT:
        return series
    bins = pd.qcut(series, q=N_BINS, duplicates="drop")
    return bins.astype(str)


def _best(counted: pd.DataFrame, df: pd.DataFrame, params: list[str], metrics: list[str]) -> pd.DataFrame:
    """Per law and metric: the parameter set with the best mean (see the module docstring)."""
    rows = []
    not_counted = df.drop(index=counted.index)
    for law, sub in counted.groupby("law", sort=True):
        others = not_counted[not_counted["law"] == law]
        if params:
            bad = others.groupby(params).size()
        for m in metrics:
            goal_max = higher_is_better(_short(m))
            if params:
                g = sub.groupby(params)[m].agg(["mean", "std", "count"])
            else:
                vals = sub[m]
                g = pd.DataFrame({"mean": [vals.mean()], "std": [vals.std()], "count": [vals.count()]})
            g = g.dropna(subset=["mean"])
            if g.empty:
                continue
            g["n_not_counted"] = bad.reindex(g.index, fill_value=0).to_numpy() if params else len(others)
            clean = g[g["n_not_counted"] == 0]
            pool = clean if not clean.empty else g
            idx = pool["mean"].idxmax() if goal_max else pool["mean"].idxmin()
            best = pool.loc[idx]
            row = {"law": law, "metric": _short(m), "goal": "max" if goal_max else "min",
                   "mean": float(best["mean"]), "std": float(best["std"]), "n": int(best["count"]),
                   "n_not_counted": int(best["n_not_counted"])}
            if params:
                values = idx if isinstance(idx, tuple) else (idx,)
                row.update({_short(p): float(v) for p, v in zip(params, values)})
            rows.append(row)
    return pd.DataFrame(rows)


def _heatmap_params(df: pd.DataFrame, varied: list[str]) -> tuple[str, ...]:
    if len(varied) != 2 or any(df[p].nunique() > MAX_DISTINCT for p in varied):
        return ()
    return tuple(varied)


def figure_metrics(available: Sequence[str], metrics: str | Sequence[str] | None = None) -> list[str]:
    """The metric names (of ``available``) to plot, in order (see the module docstring).

    ``metrics`` is None (the defaults), ``"all"``, ``"none"``, or names / globs given as a list or
    one comma-separated string. A name or glob that matches no available metric raises
    :class:`ConfigError` naming ``metrics``.
    """
    names = list(available)
    if metrics is None:
        patterns, strict = list(DEFAULT_FIGURE_METRICS), False
    else:
        if isinstance(metrics, str):
            patterns = [m.strip() for m in metrics.split(",")]
        else:
            patterns = [str(m).strip() for m in metrics]
        if not patterns or any(not m for m in patterns):
            raise ConfigError("metrics", f"must be metric names or globs separated by commas, 'all' or 'none', "
                                         f"got {metrics!r}")
        if patterns == ["none"]:
            return []
        if patterns == ["all"]:
            patterns = ["*"]
        strict = True
    chosen: list[str] = []
    for pattern in patterns:
        hits = [n for n in names if fnmatch.fnmatchcase(n, pattern)]
        if not hits and strict:
            raise ConfigError("metrics", f"{pattern!r} matches no metric of this sweep; available: {', '.join(names)}")
        chosen.extend(h for h in sorted(hits) if h not in chosen)
    return chosen


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def _box_plot(runs: pd.DataFrame, metric: str, laws: list[str], path: Path):
    from matplotlib.figure import Figure

    data = [runs.loc[runs["law"] == law, metric].dropna().to_numpy() for law in laws]
    keep = [(law, d) for law, d in zip(laws, data) if d.size]
    # wide enough for the title at any law count (it was cut at one or two laws); the run count on its own line
    fig = Figure(figsize=(max(4.8, 1.6 + 1.3 * max(1, len(keep))), 3.8), layout="constrained")
    ax = fig.add_subplot()
    if keep:
        ax.boxplot([d for _, d in keep], tick_labels=[law for law, _ in keep])
    ax.set_ylabel(_short(metric))
    ax.set_title(f"{_short(metric)} per law\n(n = {sum(d.size for _, d in keep)} runs)", fontsize=10)
    ax.grid(True, axis="y", alpha=0.3)
    fig.savefig(path, dpi=100)
    return fig


def _heatmap(runs: pd.DataFrame, metric: str, laws: list[str], pair: tuple[str, str], all_df: pd.DataFrame,
             path: Path):
    from matplotlib.figure import Figure

    px, py = pair
    xs = np.sort(all_df[px].dropna().unique())
    ys = np.sort(all_df[py].dropna().unique())
    fig = Figure(figsize=(0.6 + 4.2 * len(laws), 3.8), layout="constrained")
    axes = fig.subplots(1, len(laws), squeeze=False)[0]
    for ax, law in zip(axes, laws):
        sub = runs[runs["law"] == law]
        table = sub.groupby([py, px])[metric].mean().unstack(px).reindex(index=ys, columns=xs)
        grid = table.to_numpy(dtype=float)
        im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis_r" if not higher_is_better(_short(metric)) else "viridis")
        ax.set_xticks(range(len(xs)), [_fmt(float(v)) for v in xs])
        ax.set_yticks(range(len(ys)), [_fmt(float(v)) for v in ys])
        ax.set_xlabel(_short(px))
        ax.set_ylabel(_short(py))
        ax.set_title(law)
        for (i, j), v in np.ndenumerate(grid):
            ax.text(j, i, _fmt(float(v)) if np.isfinite(v) else "n/a", ha="center", va="center", fontsize=7,
                    color=_label_colour(im, v))
        fig.colorbar(im, ax=ax, shrink=0.85)
    fig.suptitle(f"mean {_short(metric)} over seeds")
    fig.savefig(path, dpi=100)
    return fig


def _label_colour(im, v: float) -> str:
    """Black on bright cells, white on dark ones (relative luminance of the cell's colour, WCAG 2)."""
    if not np.isfinite(v):
        return "black"  # NaN cells are drawn blank (white background)
    r, g, b, _ = im.cmap(im.norm(v))
    lin = [c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in (r, g, b)]
    return "black" if 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2] > 0.179 else "white"


REPORT = "report.md"


def _check_report_dir(out: Path) -> None:
    """The report directory must be new, empty, or an earlier report's (it holds report.md)."""
    if out.exists() and not out.is_dir():
        raise ConfigError("out", f"{out} exists and is not a directory")
    if out.is_dir() and not (out / REPORT).exists() and any(out.iterdir()):
        raise ConfigError("out", f"{out} is not empty and holds no sweep report; choose a new or empty directory")


def sweep_report(sweep_dir: str | Path, out_dir: str | Path | None = None, *,
                 include_incomplete: bool = False, metrics: str | Sequence[str] | None = None) -> SweepReport:
    """Write the report of ``sweep_dir`` (see the module docstring) and return what was written.

    ``metrics`` chooses the metrics with figures (:func:`figure_metrics`); the tables hold them all.
    The report directory must be new, empty or an earlier report's (ConfigError naming ``out``).
    Every file is written into a hidden staging directory beside it first and moved into place
    only when the whole report is done, so an error leaves the directory as it was.
    """
    import os
    import shutil
    import tempfile
    from dataclasses import replace

    df = load_results(sweep_dir)
    names = [_short(c) for c in df.columns if c.startswith(METRIC_PREFIX) and c != COMPLETED]
    figure_metrics(names, metrics)  # a bad --metrics is an error before anything is written
    out = Path(out_dir) if out_dir is not None else Path(sweep_dir) / "report"
    _check_report_dir(out)
    made = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    except OSError as exc:
        raise ConfigError("out", f"cannot create or write {out}: {exc.strerror or exc}") from None
    files: list[Path] = []
    try:
        report = _report_into(df, sweep_dir, stage, include_incomplete=include_incomplete, metrics=metrics)
        for path in report.files:
            os.replace(path, out / path.name)
            files.append(out / path.name)
    except BaseException:
        if made and not files:
            shutil.rmtree(out, ignore_errors=True)  # the empty directory this call made
        raise
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return replace(report, out_dir=out, files=files)


def _report_into(df: pd.DataFrame, sweep_dir: str | Path, out: Path, *, include_incomplete: bool,
                 metrics: str | Sequence[str] | None) -> SweepReport:
    params = [c for c in df.columns if c.startswith(PARAM_PREFIX)]
    has_completed = COMPLETED in df.columns
    metric_cols = [c for c in df.columns if c.startswith(METRIC_PREFIX) and c != COMPLETED]
    plotted = [METRIC_PREFIX + m for m in figure_metrics([_short(m) for m in metric_cols], metrics)]
    varied = [p for p in params if df[p].nunique(dropna=True) > 1]
    laws = sorted(df["law"].unique())
    ok = df["status"] == "ok"
    incomplete = ok & (df[COMPLETED] != 1.0) if has_completed else pd.Series(False, index=df.index)
    counted = df[ok & (include_incomplete | ~incomplete)]
    files: list[Path] = []

    def write(name: str, table: pd.DataFrame) -> str:
        table.to_csv(out / f"{name}.csv", index=False)
        md = markdown_table(table)
        (out / f"{name}.md").write_text(md, encoding="utf-8")
        files.extend([out / f"{name}.csv", out / f"{name}.md"])
        return md

    counts = pd.DataFrame([{
        "law": law,
        "runs": int((df["law"] == law).sum()),
        "ok": int((ok & (df["law"] == law)).sum()),
        "failed": int((~ok & (df["law"] == law)).sum()),
        "incomplete": int((incomplete & (df["law"] == law)).sum()),
        "counted": int((counted["law"] == law).sum()),
    } for law in laws])
    if has_completed:
        counts["completion_rate"] = [df.loc[ok & (df["law"] == law), COMPLETED].mean() for law in laws]
    md_counts = write("runs_by_law", counts)

    by_law = pd.DataFrame([{"law": law, "metric": _short(m), **_stats(counted.loc[counted["law"] == law, m])}
                           for law in laws for m in metric_cols])
    md_law = write("summary_by_law", by_law)

    rows = []
    for law in laws:
        sub = counted[counted["law"] == law]
        for p in varied:
            groups = _value_groups(df[p]).loc[sub.index]
            for value, idx in sub.groupby(groups, sort=True).groups.items():
                for m in metric_cols:
                    stats = _stats(sub.loc[idx, m])
                    rows.append({"law": law, "param": _short(p), "value": value, "metric": _short(m),
                                 **{k: stats[k] for k in ("n", "mean", "std", "p5", "p50", "p95")}})
    by_param = pd.DataFrame(rows, columns=["law", "param", "value", "metric", "n", "mean", "std", "p5", "p50", "p95"])
    md_param = write("summary_by_param", by_param)

    best = _best(counted, df, varied, metric_cols)
    md_best = write("best", best)

    failed = df[~ok]
    if not failed.empty:
        failed[["run_id", "law", "seed", *varied, "error"]].rename(columns=_short).to_csv(
            out / "failures.csv", index=False)
        files.append(out / "failures.csv")

    pair = _heatmap_params(df, varied)
    figures: dict[str, list[Path]] = {}
    for m in plotted:
        paths = figures[m] = [out / f"box_{_safe(_short(m))}.png"]
        _box_plot(counted, m, laws, paths[0])
        if pair:
            paths.append(out / f"heatmap_{_safe(_short(m))}.png")
            _heatmap(counted, m, laws, pair, df, paths[1])
        files.extend(paths)

    what = "ok runs" if include_incomplete or not has_completed else "ok runs that completed the path"
    lines = [f"# Sweep report: {Path(sweep_dir).resolve().name}", "",
             f"{len(df)} runs: {int(ok.sum())} ok ({int(incomplete.sum())} of them incomplete), {len(failed)} failed. "
             f"Statistics over the {len(counted)} {what}.", "",
             "## Runs per law", "", md_counts,
             "## Metrics per law", "", md_law,
             "## Best parameter set per metric", "", md_best if not best.empty else "(no counted runs)\n"]
    if varied:
        lines += ["## Metrics per parameter value", "", md_param]
    lines += _figure_section(figures, [m for m in metric_cols if m not in figures], pair, laws, what,
                             default=metrics is None)
    (out / REPORT).write_text("\n".join(lines), encoding="utf-8")
    files.append(out / REPORT)
    return SweepReport(out_dir=out, files=files, n_runs=len(df), n_failed=len(failed), n_counted=len(counted),
                       runs_by_law=counts, summary_by_law=by_law, summary_by_param=by_param, best=best,
                       heatmap_params=pair, figure_metrics=tuple(_short(m) for m in figures))


def _figure_section(figures: dict[str, list[Path]], not_plotted: list[str], pair: tuple[str, ...], laws: list[str],
                    what: str, default: bool) -> list[str]:
    """report.md's figure list and the figures as Markdown images (paths relative to report.md)."""
    n = sum(len(p) for p in figures.values())
    choice = ("the default choice: tracking errors, crab-angle RMSE, settling times, missed waypoints and "
              "control effort" if default else "chosen with `--metrics`")
    lines = ["## Figures", "",
             f"{n} figures of {len(figures)} metrics ({choice}). Box plots: one box per law "
             f"({', '.join(laws)}) over the {what}."
             + (f" Heat maps: the mean over seeds per grid cell of `{_short(pair[0])}` (x) and "
                f"`{_short(pair[1])}` (y), one panel per law." if pair else ""), ""]
    if not_plotted:
        lines += ["In the tables only: " + ", ".join(f"`{_short(m)}`" for m in not_plotted)
                  + ". Choose other figures with `auvguide sweep-report DIR --metrics LIST`.", ""]
    if not figures:
        return lines + ["(no figures)", ""]
    lines += ["| metric | " + ("box plot | heat map |" if pair else "box plot |"), "|---|---|" + ("---|" if pair else "")]
    for m, paths in figures.items():
        lines.append(f"| `{_short(m)}` | " + " | ".join(f"[{p.name}]({p.name})" for p in paths) + " |")
    lines.append("")
    for m, paths in figures.items():
        name = _short(m)
        lines += [f"### {name}", "", f"![{name}: box plot per law]({paths[0].name})", ""]
        if len(paths) > 1:
            lines += [f"![{name}: mean per grid cell, one panel per law]({paths[1].name})", ""]
    return lines
