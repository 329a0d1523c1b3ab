"""The engine on real executors: rows written, failures recorded, resume, crashed workers, guards."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from auvguide.cli.main import main
from auvguide.core.errors import AuvguideError, ConfigError
from auvguide.sweep import InlineExecutor, LocalExecutor, ResultStore, load_results, load_spec, run_sweep
from auvguide.sweep.testing import synthetic_case
from tests.sweep.conftest import write_scenario, write_spec

GRID = """
    laws = ["alos", "afxtlos"]
    seeds = 3
    [sweep.grid]
    "guidance.k1" = [0.5, 1, 2, 4]
    """


def test_synthetic_task_is_a_pure_function_of_its_inputs():
    sc = {"synthetic": {"steps": 50}}
    a = synthetic_case(sc, "afxtlos", {"guidance.k1": 1.0}, 3)
    assert a == synthetic_case(sc, "afxtlos", {"guidance.k1": 1.0}, 3)
    assert a != synthetic_case(sc, "afxtlos", {"guidance.k1": 1.0}, 4)
    assert a != synthetic_case(sc, "alos", {"guidance.k1": 1.0}, 3)
    assert a != synthetic_case(sc, "afxtlos", {"guidance.k1": 2.0}, 3)
    assert set(a) == {"rmse_cross_track_m", "rmse_vertical_track_m", "rmse_beta_deg", "rmse_alpha_deg",
                      "completed", "t_complete_s"}
    assert all(math.isfinite(a[k]) for k in a if k != "t_complete_s")
    with pytest.raises(RuntimeError, match="synthetic failure"):
        synthetic_case({"synthetic": {"fail_above": {"guidance.k1": 1}}}, "alos", {"guidance.k1": 2.0}, 0)
    with pytest.raises(ConfigError):
        synthetic_case({"synthetic": {"stepz": 5}}, "alos", {}, 0)


def test_inline_sweep_writes_one_row_per_run_with_the_task_metrics(sweep_files, tmp_path):
    _, spec_file = sweep_files
    spec = load_spec(spec_file(GRID))
    summary = run_sweep(spec, tmp_path / "out", executor=InlineExecutor(), chunksize=5)
    assert (summary.total, summary.ok, summary.failed, summary.skipped) == (24, 24, 0, 0)
    df = load_results(tmp_path / "out")
    assert len(df) == 24 and df["run_id"].is_unique
    assert set(df["run_id"]) == {r.run_id for r in spec.runs()}
    assert list(df.columns[:4]) == ["run_id", "law", "seed", "param.guidance.k1"]
    metric_cols = [c for c in df.columns if c.startswith("metric.")]
    for _, row in df.iterrows():
        expected = synthetic_case(spec.scenario, row["law"], {"guidance.k1": row["param.guidance.k1"]}, row["seed"])
        got = {c[len("metric."):]: row[c] for c in metric_cols}
        assert got.keys() == expected.keys()
        assert all(got[k] == expected[k] or (math.isnan(got[k]) and math.isnan(expected[k])) for k in got)
    assert (df["status"] == "ok").all() and df["error"].isna().all()
    assert (df["wall_time_s"] > 0).all()
    manifest = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert manifest["n_runs"] == 24 and manifest["spec"]["task"] == spec.task
    assert manifest["spec"]["grid"] == {"guidance.k1": [0.5, 1.0, 2.0, 4.0]}


def test_failures_are_recorded_not_fatal(tmp_path):
    write_scenario(tmp_path / "scenario.toml", synthetic='fail_above = { "guidance.k1" = 1.5 }\n'
                                                         'nan_above = { "guidance.mu" = 2.5 }\n')
    spec = load_spec(write_spec(tmp_path / "spec.toml", """
        laws = ["afxtlos"]
        seeds = 2
        [sweep.grid]
        "guidance.k1" = [1, 2]
        "guidance.mu" = [2, 3]
        """))
    summary = run_sweep(spec, tmp_path / "out", executor=LocalExecutor(2), chunksize=1)
    assert (summary.ok, summary.failed) == (2, 6)
    df = load_results(tmp_path / "out").set_index(["param.guidance.k1", "param.guidance.mu", "seed"]).sort_index()
    raised = df.loc[2.0]
    assert (raised["status"] == "failed").all()
    assert raised["error"].str.startswith("RuntimeError: synthetic failure: guidance.k1 = 2.0 > 1.5").all()
    assert raised["metric.rmse_cross_track_m"].isna().all()
    nan = df.loc[(1.0, 3.0)]
    assert (nan["status"] == "failed").all()
    assert (nan["error"] == "non-finite metrics: rmse_cross_track_m").all()
    assert nan["metric.rmse_vertical_track_m"].notna().all()  # the finite metrics are kept
    good = df.loc[(1.0, 2.0)]
    assert (good["status"] == "ok").all() and good["error"].isna().all()


def test_nan_ok_metric_is_not_a_failure(tmp_path):
    # steps = 1: no run settles, so t_complete_s is NaN (allowed by default) and completed = 0.
    (tmp_path / "scenario.toml").write_text('[synthetic]\nsteps = 1\n')
    body = 'laws = ["alos"]\nseeds = 4\n'
    spec = load_spec(write_spec(tmp_path / "spec.toml", body))
    run_sweep(spec, tmp_path / "a", executor=InlineExecutor())
    df = load_results(tmp_path / "a")
    assert (df["status"] == "ok").all() and df["metric.t_complete_s"].isna().all()
    assert (df["metric.completed"] == 0).all()
    strict = load_spec(write_spec(tmp_path / "strict.toml", body + "nan_ok = []\n"))
    run_sweep(strict, tmp_path / "b", executor=InlineExecutor())
    df = load_results(tmp_path / "b")
    assert (df["status"] == "failed").all() and (df["error"] == "non-finite metrics: t_complete_s").all()


def test_a_run_that_kills_its_worker_is_recorded_and_the_rest_complete(tmp_path):
    write_scenario(tmp_path / "scenario.toml", synthetic='crash_above = { "guidance.k1" = 3 }\n')
    spec = load_spec(write_spec(tmp_path / "spec.toml", """
        laws = ["alos"]
        seeds = 3
        [sweep.grid]
        "guidance.k1" = [1, 2, 4, 5]
        """))
    with LocalExecutor(2) as ex:
        summary = run_sweep(spec, tmp_path / "out", executor=ex, chunksize=4)
    df = load_results(tmp_path / "out")
    assert len(df) == 12 and df["run_id"].is_unique
    dead = df[df["param.guidance.k1"] > 3]
    assert len(dead) == 6 and (dead["status"] == "failed").all()
    assert dead["error"].str.startswith("worker lost while running this run: BrokenProcessPool").all()
    alive = df[df["param.guidance.k1"] < 3]
    assert (alive["status"] == "ok").all()
    assert (summary.ok, summary.failed) == (6, 6)


def test_resume_runs_only_new_runs_when_the_spec_grows(sweep_files, tmp_path):
    _, spec_file = sweep_files
    small = load_spec(spec_file('laws = ["alos"]\nseeds = 2\n[sweep.grid]\n"guidance.k1" = [1, 2]\n'))
    run_sweep(small, tmp_path / "out", executor=InlineExecutor())
    first = load_results(tmp_path / "out")
    big = load_spec(spec_file('laws = ["alos"]\nseeds = 3\n[sweep.grid]\n"guidance.k1" = [1, 2, 3]\n', name="big.toml"))
    summary = run_sweep(big, tmp_path / "out", executor=InlineExecutor(), resume=True)
    assert (summary.total, summary.skipped, summary.ok) == (9, 4, 5)
    df = load_results(tmp_path / "out")
    assert len(df) == 9 and df["run_id"].is_unique
    kept = df.set_index("run_id").loc[first["run_id"], "metric.rmse_cross_track_m"].to_numpy()
    assert np.array_equal(kept, first["metric.rmse_cross_track_m"].to_numpy())
    again = run_sweep(big, tmp_path / "out", executor=InlineExecutor(), resume=True)
    assert (again.skipped, again.executed, again.parts_written) == (9, 0, 0)


def test_guards_on_the_results_directory(sweep_files, tmp_path):
    scenario, spec_file = sweep_files
    spec = load_spec(spec_file('laws = ["alos"]\nseeds = 2\n'))
    run_sweep(spec, tmp_path / "out", executor=InlineExecutor())
    with pytest.raises(ConfigError) as info:
        run_sweep(spec, tmp_path / "out", executor=InlineExecutor())
    assert info.value.field == "out" and "--resume" in str(info.value)
    scenario.write_text('[synthetic]\nsteps = 61\n')  # a different scenario: refuse to mix results
    changed = load_spec(spec_file('laws = ["alos"]\nseeds = 2\n', name="changed.toml"))
    with pytest.raises(ConfigError) as info:
        run_sweep(changed, tmp_path / "out", executor=InlineExecutor(), resume=True)
    assert info.value.field == "resume" and "scenario_digest" in str(info.value)
    holder = ResultStore(tmp_path / "out")
    holder.lock()
    try:
        with pytest.raises(AuvguideError, match="another sweep is writing"):
            run_sweep(spec, tmp_path / "out", executor=InlineExecutor(), resume=True)
    finally:
        holder.unlock()
    (tmp_path / "out" / "runs" / ".part-x-000001.parquet.tmp").write_bytes(b"half a part")
    run_sweep(spec, tmp_path / "out", executor=InlineExecutor(), resume=True)
    assert not list((tmp_path / "out" / "runs").glob(".*.tmp"))


def test_parts_have_fixed_column_types(sweep_files, tmp_path):
    _, spec_file = sweep_files
    run_sweep(load_spec(spec_file('laws = ["alos"]\nseeds = 2\n')), tmp_path / "out", executor=InlineExecutor())
    (part,) = ResultStore(tmp_path / "out").parts()
    schema = pq.read_schema(part)
    assert str(schema.field("error").type) == "string"  # all null here, still typed
    assert str(schema.field("seed").type) == "int64"
    assert str(schema.field("metric.rmse_cross_track_m").type) == "double"
    assert len(pd.read_parquet(tmp_path / "out" / "runs")) == 2


def test_cli_sweep_runs_and_prints_a_summary(sweep_files, tmp_path, capsys):
    _, spec_file = sweep_files
    path = spec_file(GRID)
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "2", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("24 runs: 24 ok, 0 failed, 0 skipped")
    assert len(load_results(tmp_path / "out")) == 24
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--resume", "--workers", "0"]) == 0
    assert "24 skipped" in capsys.readouterr().out
    assert main(["sweep", str(path), "--out", str(tmp_path / "o2"), "--workers", "-1"]) == 2
    assert main(["sweep", str(path), "--out", str(tmp_path / "o3"), "--chunksize", "0", "--workers", "0"]) == 2
