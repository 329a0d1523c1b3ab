"""--resume --retry-failed: the runs stored as failed run again; the newest row of a run is its result."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from auvguide.cli.main import main
from auvguide.core.errors import ConfigError
from auvguide.sweep import InlineExecutor, ResultStore, load_results, load_spec, run_sweep
from auvguide.sweep.testing import synthetic_case
from tests.sweep.conftest import write_scenario, write_spec

# k1 = 1: ok at once. k1 = 2: takes 0.3 s, so a 0.1 s timeout fails it, a 5 s one does not.
# k1 = 4: raises every time.
SCENARIO = 'hang_above = { "guidance.k1" = 1.5 }\nhang_s = 0.3\nfail_above = { "guidance.k1" = 3 }\n'
SPEC = """
    laws = ["alos"]
    seeds = 2
    [sweep.grid]
    "guidance.k1" = [1, 2, 4]
    """


def test_retry_failed_reruns_only_the_failed_runs_and_the_newest_row_wins(tmp_path, capsys):
    write_scenario(tmp_path / "scenario.toml", synthetic=SCENARIO)
    path = write_spec(tmp_path / "spec.toml", SPEC)
    spec = load_spec(path)
    out = tmp_path / "out"
    first = run_sweep(spec, out, executor=InlineExecutor(), run_timeout_s=0.1)
    assert (first.ok, first.failed, first.timed_out) == (2, 4, 2)
    before = load_results(out).set_index("run_id")
    # A part written "later" than now (a clock that was ahead): the retry's rows must still sort after it.
    (part,) = ResultStore(out).parts()
    ahead = part.with_name("part-29991231T235959999999-1-abcdef01-000001.parquet")
    part.rename(ahead)

    # --retry-failed needs --resume.
    assert main(["sweep", str(path), "--out", str(out), "--retry-failed", "--workers", "0"]) == 2
    assert "retry-failed: needs --resume" in capsys.readouterr().err
    with pytest.raises(ConfigError) as info:
        run_sweep(spec, out, executor=InlineExecutor(), retry_failed=True)
    assert info.value.field == "retry_failed"

    # Some runs still fail: exit 1, one line with the count and the first error (in run order).
    assert main(["sweep", str(path), "--out", str(out), "--resume", "--retry-failed", "--run-timeout", "5",
                 "--workers", "0", "--no-progress"]) == 1
    captured = capsys.readouterr()
    assert captured.out.startswith("6 runs: 2 ok, 2 failed, 2 skipped (already done), 4 failed runs re-run;")
    assert captured.err.splitlines()[-1].startswith(
        "auvguide: error: 2 of 6 runs failed (first: RuntimeError: synthetic failure: guidance.k1 = 4.0 > 3")
    parts = ResultStore(out).parts()
    assert len(parts) == 2 and parts[0] == ahead  # name order = write order
    every = load_results(out, all_rows=True)
    assert len(every) == 10 and every["run_id"].value_counts().max() == 2
    df = load_results(out)
    assert len(df) == 6 and df["run_id"].is_unique and set(df["run_id"]) == set(before.index)
    df = df.set_index("run_id")
    k1 = df["param.guidance.k1"]
    # The ok runs were not run again: their rows are the first session's, unchanged.
    pd.testing.assert_frame_equal(df[k1 == 1.0], before[before["param.guidance.k1"] == 1.0], check_exact=True)
    # The timed-out runs now succeeded; their newest row is the result.
    assert (before.loc[k1[k1 == 2.0].index, "error"] == "timeout after 0.1 s").all()
    for rid, row in df[k1 == 2.0].iterrows():
        assert row["status"] == "ok" and pd.isna(row["error"])
        expected = synthetic_case(spec.scenario, "alos", {"guidance.k1": 2.0}, row["seed"])
        assert all(row[f"metric.{k}"] == v or (math.isnan(v) and math.isnan(row[f"metric.{k}"]))
                   for k, v in expected.items())
    # The runs that raise failed again: a second failed row each, the newest.
    failing = df[k1 == 4.0]
    assert (failing["status"] == "failed").all() and failing["error"].str.startswith("RuntimeError").all()
    assert (every.groupby("run_id").size().loc[failing.index] == 2).all()

    # Plain --resume skips every run, failed or not; --retry-failed again re-runs only k1 = 4.
    again = run_sweep(spec, out, executor=InlineExecutor(), resume=True)
    assert (again.skipped, again.executed, again.skipped_failed, again.failed_total) == (6, 0, 2, 2)
    assert again.first_error.startswith("RuntimeError: synthetic failure: guidance.k1 = 4.0 > 3")
    retry = run_sweep(spec, out, executor=InlineExecutor(), resume=True, retry_failed=True)
    assert (retry.skipped, retry.retried, retry.ok, retry.failed) == (4, 2, 0, 2)
    assert len(load_results(out, all_rows=True)) == 12 and len(load_results(out)) == 6
