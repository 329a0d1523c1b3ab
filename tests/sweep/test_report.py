"""sweep-report: the tables hold the right numbers, the figures exist and are real PNGs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from auvguide.cli.main import main
from auvguide.core.errors import ConfigError
from auvguide.sweep import InlineExecutor, load_results, load_spec, run_sweep, sweep_report
from auvguide.metrics import METRIC_KEYS
from auvguide.sweep.report import figure_metrics, higher_is_better, markdown_table
from tests.sweep.conftest import write_scenario, write_spec

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def grid_sweep(tmp_path):
    write_scenario(tmp_path / "scenario.toml", synthetic='fail_above = { "guidance.k1" = 3 }\n')
    (tmp_path / "scenario.toml").write_text(
        (tmp_path / "scenario.toml").read_text().replace("steps = 60", "steps = 150"))
    spec = load_spec(write_spec(tmp_path / "spec.toml", """
        laws = ["alos", "afxtlos"]
        seeds = 4
        [sweep.grid]
        "guidance.k1" = [0.5, 1, 2, 4]
        "guidance.Delta_h" = [10, 20, 40]
        """))
    run_sweep(spec, tmp_path / "out", executor=InlineExecutor())
    return tmp_path / "out"


def test_report_tables_and_figures(grid_sweep):
    rep = sweep_report(grid_sweep)
    assert rep.out_dir == grid_sweep / "report"
    assert rep.n_runs == 2 * 4 * 3 * 4 and rep.n_failed == 2 * 3 * 4  # k1 = 4 raises
    for path in rep.files:
        assert path.exists() and path.stat().st_size > 0, path
    names = {p.name for p in rep.files}
    for table in ("summary_by_law", "summary_by_param", "best"):
        assert {f"{table}.csv", f"{table}.md"} <= names
    assert {"failures.csv", "report.md", "runs_by_law.csv", "box_rmse_cross_track_m.png",
            "heatmap_rmse_cross_track_m.png"} <= names
    assert rep.heatmap_params == ("param.guidance.Delta_h", "param.guidance.k1")
    for png in (p for p in rep.files if p.suffix == ".png"):
        assert png.read_bytes()[:8] == PNG

    df = load_results(grid_sweep)
    ok = df[(df["status"] == "ok") & (df["metric.completed"] == 1.0)]  # the counted runs
    assert 0 < len(ok) < len(df[df["status"] == "ok"])  # some ok runs did not complete: not counted
    assert rep.n_counted == len(ok)
    counts = rep.runs_by_law.set_index("law")
    for law in ("alos", "afxtlos"):
        sub = df[df["law"] == law]
        assert counts.loc[law, "runs"] == 48 and counts.loc[law, "failed"] == 12
        assert counts.loc[law, "counted"] == (ok["law"] == law).sum()
        assert counts.loc[law, "incomplete"] == ((sub["status"] == "ok") & (sub["metric.completed"] == 0)).sum()
        assert counts.loc[law, "completion_rate"] == pytest.approx(
            sub.loc[sub["status"] == "ok", "metric.completed"].mean(), rel=1e-12)
    assert "completed" not in set(rep.summary_by_law["metric"])  # it is the completion rate above
    # summary_by_law = pandas statistics of the counted runs
    row = rep.summary_by_law.set_index(["law", "metric"]).loc[("afxtlos", "rmse_cross_track_m")]
    v = ok.loc[ok["law"] == "afxtlos", "metric.rmse_cross_track_m"]
    assert row["n"] == len(v)
    assert row["mean"] == pytest.approx(v.mean(), rel=1e-12)
    assert row["std"] == pytest.approx(v.std(ddof=1), rel=1e-12)
    assert row["p95"] == pytest.approx(np.percentile(v, 95), rel=1e-12)
    # best = argmin of the per-set mean over seeds
    per_set = ok[ok["law"] == "alos"].groupby(["param.guidance.k1", "param.guidance.Delta_h"])[
        "metric.rmse_vertical_track_m"].agg(["mean", "count"])
    means = per_set.loc[per_set["count"] == 4, "mean"]  # sets with every seed counted rank first
    assert len(means) > 0
    k1, dh = means.idxmin()
    best = rep.best.set_index(["law", "metric"]).loc[("alos", "rmse_vertical_track_m")]
    assert (best["guidance.k1"], best["guidance.Delta_h"]) == (k1, dh)
    assert best["mean"] == pytest.approx(means.min(), rel=1e-12) and best["goal"] == "min"
    assert best["n"] == 4 and best["n_not_counted"] == 0
    # per parameter value
    by_param = rep.summary_by_param
    sel = by_param[(by_param["law"] == "alos") & (by_param["param"] == "guidance.k1")
                   & (by_param["metric"] == "rmse_cross_track_m")]
    expected_values = sorted(ok.loc[ok["law"] == "alos", "param.guidance.k1"].unique())
    assert sorted(sel["value"]) == expected_values and 4.0 not in expected_values  # k1 = 4: no ok run
    m = ok[(ok["law"] == "alos") & (ok["param.guidance.k1"] == 1.0)]["metric.rmse_cross_track_m"].mean()
    assert sel.set_index("value").loc[1.0, "mean"] == pytest.approx(m, rel=1e-12)
    # CSV and Markdown hold the same table
    csv = pd.read_csv(rep.out_dir / "best.csv")
    assert len(csv) == len(rep.best) == 2 * 5  # two laws x the metrics but `completed`
    md = (rep.out_dir / "best.md").read_text().splitlines()
    assert md[0].startswith("| law | metric | goal | mean |") and len(md) == 2 + len(csv)
    failures = pd.read_csv(rep.out_dir / "failures.csv")
    assert len(failures) == rep.n_failed and failures["error"].str.contains("synthetic failure").all()
    # Figures: the default metrics only (t_complete_s is a time of an event: tables only), embedded.
    assert rep.figure_metrics == ("rmse_cross_track_m", "rmse_vertical_track_m", "rmse_beta_deg", "rmse_alpha_deg")
    pngs = sorted(p.name for p in rep.files if p.suffix == ".png")
    assert pngs == sorted(f"{kind}_{m}.png" for m in rep.figure_metrics for kind in ("box", "heatmap"))
    assert "t_complete_s" in set(rep.summary_by_law["metric"])  # still in the tables
    report_md = (rep.out_dir / "report.md").read_text()
    figures = report_md.split("## Figures", 1)[1]
    for m in rep.figure_metrics:
        assert f"![{m}: box plot per law](box_{m}.png)" in figures
        assert f"![{m}: mean per grid cell, one panel per law](heatmap_{m}.png)" in figures
        assert f"| `{m}` | [box_{m}.png](box_{m}.png) | [heatmap_{m}.png](heatmap_{m}.png) |" in figures
    assert figures.count("![") == 8
    assert "In the tables only: `t_complete_s`." in figures


def test_random_parameters_are_binned_and_get_no_heatmap(tmp_path):
    write_scenario(tmp_path / "scenario.toml")
    spec = load_spec(write_spec(tmp_path / "spec.toml", """
        laws = ["afxtlos"]
        seeds = 2
        [sweep.random]
        "guidance.mu" = {low = 1.5, high = 3, n = 30}
        "guidance.k1" = {low = 0.5, high = 2, n = 30}
        """))
    run_sweep(spec, tmp_path / "out", executor=InlineExecutor())
    rep = sweep_report(tmp_path / "out", tmp_path / "elsewhere", include_incomplete=True)
    assert rep.out_dir == tmp_path / "elsewhere" and rep.heatmap_params == ()
    assert rep.n_counted == 60 and (rep.runs_by_law["incomplete"] > 0).all()  # counted anyway
    assert not any(p.name.startswith("heatmap_") for p in rep.files)
    sel = rep.summary_by_param[(rep.summary_by_param["param"] == "guidance.mu")
                               & (rep.summary_by_param["metric"] == "rmse_cross_track_m")]
    assert len(sel) == 5 and sel["n"].sum() == 60  # five quantile bins hold every run
    assert "failures.csv" not in {p.name for p in rep.files}


def test_default_figures_leave_out_the_bookkeeping_keys():
    available = [*METRIC_KEYS, "diverged"]  # run_case's keys
    chosen = figure_metrics([m for m in available if m != "completed"])
    assert chosen == [
        "rmse_cross_track_m", "rmse_vertical_track_m", "mae_cross_track_m", "mae_vertical_track_m",
        "max_cross_track_m", "max_vertical_track_m", "rmse_beta_deg", "rmse_alpha_deg",
        "settling_time_cross_track_s", "settling_time_vertical_track_s", "n_missed_waypoints",
        "tv_delta_r_rad", "tv_delta_s_rad", "tv_psi_d_rad", "tv_theta_d_rad",
        "rms_delta_r_rad", "rms_delta_s_rad", "rms_rate_psi_d_rad_s", "rms_rate_theta_d_rad_s", "rms_theta_d_rad",
        "fin_activity_delta_r_rad", "fin_activity_delta_s_rad", "t_saturated_delta_r_s", "t_saturated_delta_s_s",
        "energy_propulsive_J", "energy_shaft_J",
    ]
    left_out = set(available) - set(chosen)
    assert left_out == {"completed", "t_complete_s", "t_end_s", "t_first_miss_s", "accepted_all", "span_start_s",
                        "span_end_s", "n_samples", "n_crab_samples", "diverged", "propulsive_efficiency"}
    assert figure_metrics(["b_x", "a_y"]) == []  # another task's metrics: choose with metrics=...


def test_metrics_choice_names_and_globs():
    available = ["rmse_cross_track_m", "rmse_vertical_track_m", "rmse_beta_deg", "t_complete_s", "tv_psi_d_rad"]
    assert figure_metrics(available, "tv_psi_d_rad, rmse_*_track_m,t_complete_s") == [
        "tv_psi_d_rad", "rmse_cross_track_m", "rmse_vertical_track_m", "t_complete_s"]  # in the order given
    assert figure_metrics(available, ["rmse_*", "rmse_beta_deg"]) == [
        "rmse_beta_deg", "rmse_cross_track_m", "rmse_vertical_track_m"]  # each once
    assert figure_metrics(available, "all") == sorted(available) and figure_metrics(available, "none") == []
    for bad in ("rmse_nope", "rmse_*,", "", "completed", []):
        with pytest.raises(ConfigError) as info:
            figure_metrics(available, bad)
        assert info.value.field == "metrics"


def test_metrics_option_chooses_the_figures(grid_sweep, capsys):
    assert main(["sweep-report", str(grid_sweep), "--out", str(grid_sweep / "cli"), "--metrics",
                 "rmse_beta_deg,t_complete_s"]) == 0
    out = grid_sweep / "cli"
    assert sorted(p.name for p in out.glob("*.png")) == [
        "box_rmse_beta_deg.png", "box_t_complete_s.png", "heatmap_rmse_beta_deg.png", "heatmap_t_complete_s.png"]
    report_md = (out / "report.md").read_text()
    assert "4 figures of 2 metrics (chosen with `--metrics`)" in report_md
    assert "In the tables only: `rmse_alpha_deg`, `rmse_cross_track_m`, `rmse_vertical_track_m`." in report_md
    assert report_md.index("### rmse_beta_deg") < report_md.index("### t_complete_s")
    none = sweep_report(grid_sweep, grid_sweep / "plain", metrics="none")
    assert none.figure_metrics == () and not list((grid_sweep / "plain").glob("*.png"))
    assert "(no figures)" in (grid_sweep / "plain" / "report.md").read_text()
    assert len(none.summary_by_law) == 2 * 5  # the tables keep every metric
    with pytest.raises(ConfigError) as info:
        sweep_report(grid_sweep, grid_sweep / "bad", metrics="rmse_nope")
    assert info.value.field == "metrics" and not (grid_sweep / "bad").exists()
    assert main(["sweep-report", str(grid_sweep), "--out", str(grid_sweep / "cli2"), "--metrics", "tv_*"]) == 2
    assert "metrics: 'tv_*' matches no metric of this sweep; available: " in capsys.readouterr().err


def test_metric_direction_and_markdown():
    assert higher_is_better("completed") and not higher_is_better("rmse_cross_track_m")
    md = markdown_table(pd.DataFrame({"a": [1.23456789, float("nan")], "b": ["x|y", "z"]}))
    assert md.splitlines() == ["| a | b |", "|---|---|", "| 1.235 | x\\|y |", "|  | z |"]


def test_cli_report(grid_sweep, capsys):
    assert main(["sweep-report", str(grid_sweep)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("report of 96 runs (24 failed, ")
    assert main(["sweep-report", str(grid_sweep / "nope")]) == 2
    with pytest.raises(ConfigError):
        sweep_report(grid_sweep / "nope")


def test_every_markdown_table_of_the_report_renders(grid_sweep):
    # Parsed with a CommonMark + GFM-tables parser: each table of each .md file is a real table, and
    # every body row has as many cells as its header (a stray pipe or newline would break a row).
    from markdown_it import MarkdownIt

    from auvguide.sweep.report import markdown_table

    rep = sweep_report(grid_sweep)
    md = MarkdownIt("commonmark").enable("table")
    expected = {"runs_by_law.md": 1, "summary_by_law.md": 1, "summary_by_param.md": 1, "best.md": 1}
    for path in rep.files:
        if path.suffix != ".md":
            continue
        tokens = md.parse(path.read_text(encoding="utf-8"))
        tables = [i for i, t in enumerate(tokens) if t.type == "table_open"]
        assert len(tables) >= expected.get(path.name, 1), path.name
        _assert_rectangular(tokens)
    # Cells with pipes and line breaks stay one cell.
    tricky = pd.DataFrame({"a|b": ["x|y", "two\nlines"], "n": [1.5, float("nan")]})
    tokens = md.parse(markdown_table(tricky))
    _assert_rectangular(tokens)
    cells = [t.content for t in tokens if t.type == "inline"]
    assert cells == ["a|b", "n", "x|y", "1.5", "two lines", ""]


def _assert_rectangular(tokens) -> None:
    width = None
    for t in tokens:
        if t.type == "table_open":
            width, row = None, 0
        elif t.type == "tr_open":
            row = 0
        elif t.type in ("th_open", "td_open"):
            row += 1
        elif t.type == "tr_close":
            width = row if width is None else width
            assert row == width, "a row with a different number of cells"


def test_report_directory_must_be_new_empty_or_a_reports(grid_sweep, tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "keep.txt").write_text("a user's file")
    assert main(["sweep-report", str(grid_sweep), "--out", str(mine)]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("auvguide: error: out: ") and "holds no sweep report" in line
    assert [p.name for p in mine.iterdir()] == ["keep.txt"]
    # A bad --metrics is refused before anything is made.
    new = tmp_path / "new"
    assert main(["sweep-report", str(grid_sweep), "--out", str(new), "--metrics", "nosuch*"]) == 2
    assert not new.exists()
    # An earlier report's directory is rewritten, file by file, and nothing is left staged.
    assert main(["sweep-report", str(grid_sweep), "--out", str(new), "--metrics", "rmse_cross_track_m"]) == 0
    first = (new / "report.md").read_text()
    assert main(["sweep-report", str(grid_sweep), "--out", str(new), "--metrics", "rmse_cross_track_m"]) == 0
    assert (new / "report.md").read_text() == first
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
