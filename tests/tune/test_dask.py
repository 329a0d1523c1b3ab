"""``auvguide tune --scheduler`` on a real Dask scheduler and two workers on 127.0.0.1."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import time

import pytest

from tests.sweep.test_dask import _dask_cmd, _stop
from tests.tune.conftest import cli, write_spec

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("dask-tune")
    sched_file = tmp / "scheduler.json"
    env = {**os.environ, "MPLBACKEND": "Agg", "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    procs: list[subprocess.Popen] = []
    try:
        procs.append(subprocess.Popen([*_dask_cmd("scheduler"), "--host", "127.0.0.1", "--port", "0",
                                       "--no-dashboard", "--scheduler-file", str(sched_file)],
                                      stdout=open(tmp / "scheduler.out", "w"), stderr=subprocess.STDOUT, env=env,
                                      cwd=tmp))
        deadline = time.monotonic() + 60
        while not sched_file.exists() or not sched_file.read_text().strip():
            assert procs[0].poll() is None and time.monotonic() < deadline, (tmp / "scheduler.out").read_text()
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for i in range(2):
            procs.append(subprocess.Popen([*_dask_cmd("worker"), address, "--host", "127.0.0.1", "--nworkers", "1",
                                           "--nthreads", "1", "--no-dashboard", "--local-directory", str(tmp / f"w{i}")],
                                          stdout=open(tmp / f"worker{i}.out", "w"), stderr=subprocess.STDOUT, env=env,
                                          cwd=tmp))
        with distributed.Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        _stop(procs)


def test_tune_on_a_dask_cluster_matches_the_local_pool(tmp_path, cluster):
    spec = write_spec(tmp_path / "s.toml", laws=("alos", "afxtlos"), trials=4, population=4, heldout=1)
    r = cli("tune", str(spec), "--out", str(tmp_path / "dask"), "--scheduler", cluster, "--quiet", "--no-figures")
    assert r.returncode == 0, r.stderr
    assert "on dask cluster tcp://127.0.0.1:" in r.stdout
    r = cli("tune", str(spec), "--out", str(tmp_path / "local"), "--workers", "2", "--quiet", "--no-figures")
    assert r.returncode == 0, r.stderr
    for name in ("paper.csv",):  # deterministic evaluations: identical on both executors
        a = list(csv.DictReader((tmp_path / "dask" / name).open()))
        b = list(csv.DictReader((tmp_path / "local" / name).open()))
        assert a == b and len(a) == 2
    for d in ("dask", "local"):
        rows = list(csv.DictReader((tmp_path / d / "trials.csv").open()))
        assert sorted({x["law"] for x in rows}) == ["afxtlos", "alos"] and len(rows) == 8
        assert list(csv.DictReader((tmp_path / d / "pareto.csv").open()))
