"""The same sweep on a real Dask cluster (a `dask scheduler` and two `dask worker` processes on
127.0.0.1) and on the local pool gives the same rows; run timeouts on the cluster. The cluster is
started once for the module."""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time

import pandas as pd
import pytest

from auvguide.cli.main import main
from auvguide.core.errors import AuvguideError
from auvguide.sweep import load_results
from tests.sweep.conftest import write_scenario, write_spec

distributed = pytest.importorskip("distributed")

def _dask_cmd(kind: str) -> list[str]:
    exe = shutil.which("dask")
    if exe:
        return [exe, kind]
    module = {"scheduler": "distributed.cli.dask_scheduler", "worker": "distributed.cli.dask_worker"}[kind]
    return [sys.executable, "-m", module]


def _stop(procs: list[subprocess.Popen]) -> None:
    for p in reversed(procs):  # workers first, then the scheduler
        if p.poll() is None:
            p.terminate()
    for p in reversed(procs):
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory):
    """Address of a scheduler + 2 single-threaded workers (task modules imported), stopped afterwards."""
    tmp_path = tmp_path_factory.mktemp("dask")
    sched_file = tmp_path / "scheduler.json"
    logs = tmp_path / "dask-logs"
    logs.mkdir()
    env = {**os.environ, "MPLBACKEND": "Agg", "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    procs: list[subprocess.Popen] = []
    try:
        procs.append(subprocess.Popen(
            [*_dask_cmd("scheduler"), "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(sched_file)],
            stdout=open(logs / "scheduler.out", "w"), stderr=subprocess.STDOUT, env=env, cwd=tmp_path))
        deadline = time.monotonic() + 60
        while not sched_file.exists() or not sched_file.read_text().strip():
            assert procs[0].poll() is None, (logs / "scheduler.out").read_text()
            assert time.monotonic() < deadline, "scheduler did not start"
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for i in range(2):
            procs.append(subprocess.Popen(
                [*_dask_cmd("worker"), address, "--host", "127.0.0.1", "--nworkers", "1", "--nthreads", "1",
                 "--no-dashboard", "--local-directory", str(tmp_path / f"w{i}")],
                stdout=open(logs / f"worker{i}.out", "w"), stderr=subprocess.STDOUT, env=env, cwd=tmp_path))
        with distributed.Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
            assert len(client.scheduler_info()["workers"]) == 2
            # Import the task in every worker now, so that no test's timing includes it.
            import importlib

            client.run(importlib.import_module, "auvguide.sweep.testing")
        yield address
    finally:
        _stop(procs)


def test_dask_cluster_rows_equal_local_rows(tmp_path, dask_cluster, capsys):
    write_scenario(tmp_path / "scenario.toml", synthetic='fail_above = { "guidance.k1" = 3 }\n'
                                                         'nan_above = { "guidance.mu" = 2.9 }\n')
    spec = write_spec(tmp_path / "spec.toml", """
        laws = ["alos", "afxtlos"]
        seeds = 3
        [sweep.grid]
        "guidance.k1" = [0.5, 1, 4]
        [sweep.random]
        "guidance.mu" = {low = 1.5, high = 3, n = 3}
        """)
    # Some runs fail (on purpose): both sweeps exit 1 with the same count and first error.
    assert main(["sweep", str(spec), "--out", str(tmp_path / "dask"), "--scheduler", dask_cluster,
                 "--no-progress"]) == 1
    captured = capsys.readouterr()
    assert "on dask cluster tcp://127.0.0.1:" in captured.out
    dask_error = captured.err.splitlines()[-1]
    assert main(["sweep", str(spec), "--out", str(tmp_path / "local"), "--workers", "2", "--no-progress"]) == 1
    assert capsys.readouterr().err.splitlines()[-1].split("; see ")[0] == dask_error.split("; see ")[0]

    on_dask = load_results(tmp_path / "dask")
    local = load_results(tmp_path / "local")
    assert len(on_dask) == len(local) == 2 * 3 * 3 * 3
    assert on_dask["run_id"].is_unique
    assert (on_dask["status"] == "failed").sum() > 0 and (on_dask["status"] == "ok").sum() > 0
    assert on_dask["worker"].nunique() == 2, "both Dask workers ran runs"
    drop = ["wall_time_s", "worker"]
    a = on_dask.drop(columns=drop).sort_values("run_id").reset_index(drop=True)
    b = local.drop(columns=drop).sort_values("run_id").reset_index(drop=True)
    pd.testing.assert_frame_equal(a, b, check_exact=True)  # bit for bit, NaN where NaN


def test_unreachable_scheduler_is_a_runtime_error():
    import socket

    with socket.socket() as s:  # a free port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    from auvguide.sweep import DaskExecutor

    with pytest.raises(AuvguideError, match="cannot connect to the Dask scheduler"):
        DaskExecutor(f"tcp://127.0.0.1:{port}", connect_timeout_s=2)


def _dask_workers(address: str) -> set[str]:
    """host:pid of each worker process of the cluster."""
    with distributed.Client(address, timeout=30) as client:
        return {f"{host}:{pid}" for host, pid in client.run(lambda: (socket.gethostname(), os.getpid())).values()}


def test_dask_run_timeout_records_the_hung_runs(tmp_path, dask_cluster, capsys):
    # A watchdog thread in the worker gives a hung run up; the thread stays (sleeping) in that worker.
    write_scenario(tmp_path / "scenario.toml", synthetic='hang_above = { "guidance.k1" = 3 }\n')
    spec = write_spec(tmp_path / "spec.toml", """
        laws = ["alos"]
        seeds = 3
        [sweep.grid]
        "guidance.k1" = [1, 2, 4]
        """)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--scheduler", dask_cluster,
                 "--run-timeout", "1", "--chunksize", "2", "--no-progress"]) == 1
    captured = capsys.readouterr()
    assert captured.out.startswith("9 runs: 6 ok, 3 failed, 0 skipped (already done), 3 timed out;")
    assert "abandoned threads" in captured.err
    df = load_results(tmp_path / "out", all_rows=True)
    assert len(df) == 9 and df["run_id"].is_unique
    hung = df[df["param.guidance.k1"] == 4.0]
    assert (hung["status"] == "failed").all() and (hung["error"] == "timeout after 1 s").all()
    assert (hung["wall_time_s"] >= 0.99).all()
    assert set(hung["worker"]) <= _dask_workers(dask_cluster)  # recorded by the worker that ran it
    ok = df[df["param.guidance.k1"] < 4.0]
    assert (ok["status"] == "ok").all() and ok["metric.rmse_cross_track_m"].notna().all()
    local = tmp_path / "local"  # the same rows as the local pool, where the hung process is killed
    assert main(["sweep", str(spec), "--out", str(local), "--workers", "2", "--run-timeout", "1",
                 "--no-progress"]) == 1
    drop = ["wall_time_s", "worker"]
    a = df.drop(columns=drop).sort_values("run_id").reset_index(drop=True)
    b = load_results(local).drop(columns=drop).sort_values("run_id").reset_index(drop=True)
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_dask_call_that_never_returns_is_given_up(tmp_path, dask_cluster):
    # A run stuck in C with the GIL held (5 s) freezes its whole worker process, watchdog included:
    # only the engine's backstop (call_grace_s + S x runs in flight) can give the call up. The sweep
    # returns without waiting for it. (Other calls queued on that worker would be given up too.)
    from auvguide.sweep import DaskExecutor, load_spec, run_sweep

    write_scenario(tmp_path / "scenario.toml", synthetic='gil_hang_above = { "guidance.k1" = 3 }\nhang_s = 5\n')
    spec = load_spec(write_spec(tmp_path / "spec.toml", """
        laws = ["alos"]
        seeds = [0]
        run_timeout_s = 0.5
        [sweep.grid]
        "guidance.k1" = [4]
        """))
    with DaskExecutor(dask_cluster, call_grace_s=1.0) as ex:
        summary = run_sweep(spec, tmp_path / "out", executor=ex)
    assert (summary.ok, summary.failed, summary.timed_out) == (0, 1, 1)
    (row,) = load_results(tmp_path / "out").itertuples()
    assert row.status == "failed" and row.error.startswith("timeout: no result within ")
    assert "did not return; worker tcp://127.0.0.1:" in row.error  # the stuck worker's address
    assert 1.5 <= row.wall_time_s < 5.0  # given up after grace + S, before the run's 5 s hang ended


def test_closing_with_calls_pending_lets_the_process_exit(dask_cluster):
    # Closing the client cancels the calls still queued, which runs their done callbacks in Dask's
    # callback thread; the interpreter joins that thread at exit. A callback that waited there for
    # the call's value (a sync on the client's stopped event loop) hung the process for ever after
    # the sweep had ended (seen as `auvguide sweep` printing its error and never exiting). A race:
    # this caught the old code in about one run of three.
    child = f"""
import operator, time
from auvguide.sweep import DaskExecutor

for _ in range(5):  # each round has a chance to close while a callback waits on the loop
    ex = DaskExecutor({dask_cluster!r})
    first = ex.submit(operator.add, 1, 2)
    handles = [ex.submit(operator.add, i, 1) for i in range(100)] + [ex.submit(time.sleep, 0.2) for _ in range(20)]
    ex.wait([first], timeout=30)
    assert ex.result(first) == 3
    ex.close(cancel=True)
print("closed", flush=True)
"""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    t0 = time.monotonic()
    try:
        r = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=60, env=env)
    except subprocess.TimeoutExpired as exc:
        pytest.fail(f"the process did not exit after closing the executor: {exc.stdout!r}")
    assert r.returncode == 0 and r.stdout == "closed\n", r.stderr
    assert time.monotonic() - t0 < 40
