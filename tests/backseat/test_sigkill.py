"""SIGKILL the backseat mid-mission: the log is complete up to the last cycle."""

from __future__ import annotations

import os
import signal
import subprocess
import time

import pytest

from auvguide.analysis.backseat_logs import load_run
from tests.backseat.conftest import PY, write_mission


@pytest.mark.slow
def test_sigkill_mid_mission_leaves_a_complete_log(tmp_path, frontseat):
    fs = frontseat("--lockstep", "--time-scale", "20")
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms", fsync=True)
    log = tmp_path / "bs"
    proc = subprocess.Popen(PY + ["backseat", "--port", fs.url, "--mission", str(mission), "--log", str(log),
                                  "--lockstep", "--time-scale", "20"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    cycles = log / "cycles.csv"
    try:
        # kill once the vehicle is on its way (150 cycles = 30 s of the mission)
        for _ in range(1200):
            if cycles.exists() and cycles.read_bytes().count(b"\n") > 150:
                break
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    data = cycles.read_bytes()
    run = load_run(log)
    assert not run.dropped_partial_line  # every row on disk is whole
    c = run.cycles
    n = len(c)
    assert n > 150
    assert list(c["tick"]) == list(range(n))  # no cycle missing up to the last one
    active = c[c["state"] == "active"]
    assert len(active) > 140 and active[["t", "x", "y", "z", "psi_d", "cmd_heading"]].notna().all(axis=None)
    assert data.endswith(b"\n")
    # the raw log holds every line written up to the last logged cycle (flushed with it)
    raw = [l.split("\t") for l in (log / "raw.log").read_text().splitlines() if l.count("\t") >= 3]
    out_ticks = sorted({int(r[1]) for r in raw if r[2] == ">"})
    last = int(c["tick"].iloc[-1])
    assert out_ticks[-1] in (last, last + 1)
    assert set(range(0, last + 1)) <= set(out_ticks)  # an $OSD every tick up to the last cycle
    assert not [e for e in run.events if e["event"] == "end"]  # it really died mid-mission
