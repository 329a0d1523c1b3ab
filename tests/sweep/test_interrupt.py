"""Kill a running `auvguide sweep` (a real process), resume it, and check every run is there exactly once."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from auvguide.sweep import load_spec
from tests.sweep.conftest import cli, write_scenario, write_spec

pytestmark = pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs Linux /proc")

N_RUNS = 40


def _descendants(pid: int) -> set[int]:
    out: set[int] = set()
    stack = [pid]
    while stack:
        p = stack.pop()
        for task in Path(f"/proc/{p}/task").glob("*"):
            try:
                kids = (task / "children").read_text().split()
            except OSError:
                continue
            for k in map(int, kids):
                if k not in out:
                    out.add(k)
                    stack.append(k)
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _wait_for(predicate, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def _row_counts(out: Path) -> Counter:
    counts: Counter = Counter()
    for part in sorted((out / "runs").glob("part-*.parquet")):
        counts.update(pq.read_table(part, columns=["run_id"]).column("run_id").to_pylist())
    return counts


def _start(tmp_path: Path) -> tuple[subprocess.Popen, Path, Path]:
    write_scenario(tmp_path / "scenario.toml", synthetic="sleep_s = 0.06\n")
    spec = write_spec(tmp_path / "spec.toml", f'laws = ["afxtlos"]\nseeds = {N_RUNS}\n')
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "auvguide", "sweep", str(spec), "--out", str(out), "--workers", "2",
         "--chunksize", "1", "--flush-interval", "0.2", "--no-progress"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env={**os.environ, "MPLBACKEND": "Agg"},
    )
    return proc, spec, out


def _interrupt_when_some_runs_are_on_disk(proc: subprocess.Popen, out: Path, sig: int) -> set[int]:
    try:
        _wait_for(lambda: len(_row_counts(out)) >= 4 or proc.poll() is not None, 60, "the first parts")
        assert proc.poll() is None, f"the sweep ended before it could be interrupted: {proc.communicate()}"
        workers = _descendants(proc.pid)
        os.kill(proc.pid, sig)
        proc.wait(timeout=60)
        return workers
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def _resume_and_check(spec: Path, out: Path, before: Counter) -> None:
    assert 0 < len(before) < N_RUNS, "the kill should land partway"
    assert max(before.values()) == 1
    res = cli("sweep", str(spec), "--out", str(out), "--resume", "--workers", "2", "--no-progress")
    assert res.returncode == 0, res.stderr
    assert f"{len(before)} skipped" in res.stdout
    after = _row_counts(out)
    expected = {r.run_id for r in load_spec(spec).runs()}
    assert set(after) == expected
    assert set(after.values()) == {1}, "every run exactly once"


def test_sigkill_then_resume_gives_every_run_exactly_once(tmp_path):
    proc, spec, out = _start(tmp_path)
    workers = _interrupt_when_some_runs_are_on_disk(proc, out, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
    assert workers, "the pool had worker processes"
    # The orphaned pool processes notice and exit by themselves.
    _wait_for(lambda: not any(_alive(p) for p in workers), 30, "orphaned workers to exit")
    _resume_and_check(spec, out, _row_counts(out))


def test_sigterm_flushes_and_exits_130_then_resume(tmp_path):
    proc, spec, out = _start(tmp_path)
    _interrupt_when_some_runs_are_on_disk(proc, out, signal.SIGTERM)
    stderr = proc.stderr.read()
    assert proc.returncode == 130, stderr
    assert "continue with --resume" in stderr
    _resume_and_check(spec, out, _row_counts(out))
