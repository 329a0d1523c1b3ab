"""A small real sweep with the default task, auvguide.scenarios.runner:run_case (REMUS 100, paper/straight-v1)."""

from __future__ import annotations

import pandas as pd
import pytest

from auvguide.cli.main import main
from auvguide.core.errors import ConfigError
from auvguide.scenarios.runner import run_case
from auvguide.sweep import DEFAULT_TASK, load_results, load_spec

pytestmark = pytest.mark.slow


def test_straight_scenario_sweep_on_the_local_pool(tmp_path, capsys):
    spec_path = tmp_path / "spec.toml"
    # ALOS has no k1: a bad spec, refused before any run (exit 2, one line naming the parameter).
    spec_path.write_text(
        '[sweep]\nscenario = "paper/straight-v1"\nlaws = ["afxtlos", "alos"]\nseeds = 2\n'
        '[sweep.grid]\n"guidance.k1" = [0.5, 1]\n'
    )
    for extra in (["--dry-run"], ["--out", str(tmp_path / "out"), "--workers", "2", "--no-progress"]):
        assert main(["sweep", str(spec_path), *extra]) == 2
        (line,) = capsys.readouterr().err.splitlines()
        assert line.startswith('auvguide: error: sweep.grid["guidance.k1"]: not a parameter of law alos'), line
        assert "guidance.alos.k1: unknown key" in line
        assert not (tmp_path / "out").exists()
    spec_path.write_text(
        '[sweep]\nscenario = "paper/straight-v1"\nlaws = ["afxtlos"]\nseeds = 2\n'
        '[sweep.grid]\n"guidance.k1" = [0.5, 1]\n'
    )
    spec = load_spec(spec_path)
    assert spec.task == DEFAULT_TASK and spec.scenario == "paper/straight-v1"
    assert main(["sweep", str(spec_path), "--out", str(tmp_path / "out"), "--workers", "2", "--no-progress"]) == 0
    assert capsys.readouterr().out.startswith("4 runs: 4 ok, 0 failed")
    df = load_results(tmp_path / "out")
    fx = df[df["law"] == "afxtlos"]
    assert (fx["status"] == "ok").all() and len(fx) == 4
    assert (fx["metric.completed"] == 1.0).all()
    # The pool's metrics are the task's metrics, bit for bit.
    row = fx[(fx["param.guidance.k1"] == 0.5) & (fx["seed"] == 1)].iloc[0]
    direct = run_case("paper/straight-v1", "afxtlos", {"guidance.k1": 0.5}, 1)
    for key, value in direct.items():
        got = row[f"metric.{key}"]
        assert got == value or (got != got and value != value), key
    # k1 changes the run.
    other = fx[(fx["param.guidance.k1"] == 1.0) & (fx["seed"] == 1)].iloc[0]
    assert other["metric.rmse_cross_track_m"] != row["metric.rmse_cross_track_m"]

    assert main(["sweep-report", str(tmp_path / "out")]) == 0
    report = tmp_path / "out" / "report"
    assert (report / "best.csv").stat().st_size > 0
    # Figures for the metrics that matter, not for run_case's bookkeeping keys; every key in the tables.
    boxes = {p.name[len("box_"):-len(".png")] for p in report.glob("box_*.png")}
    assert {"rmse_cross_track_m", "max_vertical_track_m", "rmse_beta_deg", "settling_time_cross_track_s",
            "n_missed_waypoints", "tv_psi_d_rad", "rms_delta_s_rad"} <= boxes
    assert not boxes & {"span_start_s", "span_end_s", "n_samples", "t_end_s", "diverged", "t_complete_s",
                        "accepted_all", "n_crab_samples"}
    tables = set(pd.read_csv(report / "summary_by_law.csv")["metric"])
    assert set(direct) - {"completed"} == tables
    report_md = (report / "report.md").read_text()
    assert all(f"![{m}: box plot per law](box_{m}.png)" in report_md for m in boxes)


def test_default_task_checks_law_names(tmp_path, capsys):
    spec_path = tmp_path / "spec.toml"
    spec_path.write_text('[sweep]\nscenario = "paper/straight-v1"\nlaws = ["afxtlos", "afxtlos2"]\n')
    with pytest.raises(ConfigError) as info:
        load_spec(spec_path)
    assert info.value.field == "sweep.laws[1]" and "unknown guidance law 'afxtlos2'" in str(info.value)


def test_the_example_spec_is_valid(tmp_path, capsys):
    assert main(["sweep", "--example"]) == 0
    path = tmp_path / "example.toml"
    path.write_text(capsys.readouterr().out)
    assert main(["sweep", str(path), "--dry-run"]) == 0
    assert capsys.readouterr().out.strip() == "90 runs = 1 laws x 9 parameter sets x 10 seeds"
