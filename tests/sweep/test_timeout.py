"""Per-run timeouts: a run that hangs for ever is recorded as failed and the sweep finishes.

Local pool: the process running the overdue run is killed (a real SIGKILL) and replaced; the runs the
pool lost with it are run again. Inline: a watchdog thread gives the run up. (Dask: test_dask.py.)
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import pytest

from auvguide.cli.main import main
from auvguide.core.errors import ConfigError
from auvguide.sweep import InlineExecutor, LocalExecutor, load_results, load_spec, run_sweep
from auvguide.sweep.testing import synthetic_case
from tests.sweep.conftest import write_scenario, write_spec

SPEC = """
    laws = ["alos"]
    seeds = 3
    {timeout}
    [sweep.grid]
    "guidance.k1" = [1, 2, 4]
    """


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _check_rows(spec, df, timeout_s: float) -> None:
    """Every run once; k1 = 4 (the hung runs) failed by the timeout; the others equal to the task."""
    assert len(df) == 9 and df["run_id"].is_unique
    assert set(df["run_id"]) == {r.run_id for r in spec.runs()}
    hung = df[df["param.guidance.k1"] == 4.0]
    assert (hung["status"] == "failed").all()
    assert (hung["error"] == f"timeout after {timeout_s:g} s").all()
    assert (hung["wall_time_s"] >= 0.99 * timeout_s).all()  # given up only after S seconds
    assert hung[[c for c in df.columns if c.startswith("metric.")]].isna().all().all()
    ok = df[df["param.guidance.k1"] < 4.0]
    assert len(ok) == 6 and (ok["status"] == "ok").all()
    for _, row in ok.iterrows():
        expected = synthetic_case(spec.scenario, "alos", {"guidance.k1": row["param.guidance.k1"]}, row["seed"])
        assert all(row[f"metric.{k}"] == v or (math.isnan(v) and math.isnan(row[f"metric.{k}"]))
                   for k, v in expected.items())


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
@pytest.mark.parametrize("hang", ["hang_above", "gil_hang_above"])
def test_local_pool_kills_the_hung_process_and_records_a_timeout(tmp_path, hang):
    # gil_hang_above: stuck in C with the GIL held, which no thread of that process can interrupt.
    write_scenario(tmp_path / "scenario.toml", synthetic=f'{hang} = {{ "guidance.k1" = 3 }}\n')
    spec = load_spec(write_spec(tmp_path / "spec.toml", SPEC.format(timeout="run_timeout_s = 1")))
    assert spec.run_timeout_s == 1.0
    with LocalExecutor(2) as ex:  # chunks of two: a hung run shares its call with a good one
        summary = run_sweep(spec, tmp_path / "out", executor=ex, chunksize=2, flush_interval_s=0.2)
    assert (summary.ok, summary.failed, summary.timed_out) == (6, 3, 3)
    df = load_results(tmp_path / "out", all_rows=True)  # every row written: none twice
    _check_rows(spec, df, 1.0)
    hung = df[df["param.guidance.k1"] == 4.0]
    pids = {int(w.rsplit(":", 1)[1]) for w in hung["worker"]}
    assert pids and not pids & {os.getpid()}
    assert not any(_alive(p) for p in pids), "the hung processes were killed"
    manifest = (tmp_path / "out" / "sweep.json").read_text()
    assert '"run_timeout_s": 1.0' in manifest


def test_cli_run_timeout_overrides_the_spec(tmp_path, capsys):
    write_scenario(tmp_path / "scenario.toml", synthetic='hang_above = { "guidance.k1" = 3 }\n')
    path = write_spec(tmp_path / "spec.toml", SPEC.format(timeout="run_timeout_s = 600"))
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "2", "--run-timeout", "0.5",
                 "--no-progress"]) == 1  # 3 runs timed out: the sweep says so and exits 1
    assert capsys.readouterr().out.startswith("9 runs: 6 ok, 3 failed, 0 skipped (already done), 3 timed out;")
    _check_rows(load_spec(path), load_results(tmp_path / "out"), 0.5)
    for bad in ("0", "-1", "nan", "inf"):
        assert main(["sweep", str(path), "--out", str(tmp_path / "o2"), "--run-timeout", bad]) == 2
        assert "run-timeout: must be" in capsys.readouterr().err
    assert not (tmp_path / "o2").exists()


def test_inline_watchdog_gives_up_a_hung_run(tmp_path):
    # The abandoned thread sleeps hang_s = 2 s and ends; the sweep does not wait for it.
    write_scenario(tmp_path / "scenario.toml", synthetic='hang_above = { "guidance.k1" = 3 }\nhang_s = 2\n')
    spec = load_spec(write_spec(tmp_path / "spec.toml", SPEC.format(timeout="")))
    summary = run_sweep(spec, tmp_path / "out", executor=InlineExecutor(), run_timeout_s=0.3)
    assert summary.timed_out == 3
    _check_rows(spec, load_results(tmp_path / "out"), 0.3)
    with pytest.raises(ConfigError) as info:
        run_sweep(spec, tmp_path / "o2", executor=InlineExecutor(), run_timeout_s=0)
    assert info.value.field == "run_timeout_s"
