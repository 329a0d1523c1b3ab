"""The same sweep on a real Dask cluster (a `dask scheduler` and two `dask worker` processes on
127.0.0.1) and on the local pool gives the same rows."""

from __future__ import annotations

import json
import os
import shutil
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


@pytest.fixture
def dask_cluster(tmp_path):
    """(address, worker count) of a scheduler + 2 single-threaded workers, stopped afterwards."""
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
    assert main(["sweep", str(spec), "--out", str(tmp_path / "dask"), "--scheduler", dask_cluster,
                 "--no-progress"]) == 0
    assert "on dask cluster tcp://127.0.0.1:" in capsys.readouterr().out
    assert main(["sweep", str(spec), "--out", str(tmp_path / "local"), "--workers", "2", "--no-progress"]) == 0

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
