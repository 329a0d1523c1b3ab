"""``auvguide backseat --dry-run``: guidance computed and logged every cycle, no motion sentence sent.

Two real processes (frontseat-sim in lockstep and the backseat over a socket). The frontseat's own log
must show that it never left its own mission: no servo mode taken from the backseat.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from auvguide.analysis.backseat_logs import load_run
from tests.backseat.conftest import raw_lines, run_backseat, write_mission

MOTION = ("$OMS", "$OMP", "$OMSTOP", "$OMSTART")


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["oms", "omp"])
def test_dry_run_computes_and_logs_commands_but_sends_none(tmp_path, frontseat, mode):
    fs = frontseat("--lockstep", "--time-scale", "20")
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode=mode, max_duration_s="30.0")
    log = tmp_path / "bs"
    res = run_backseat(fs.url, mission, log, "--lockstep", "--time-scale", "20", "--dry-run")
    # the mission cannot complete without commanding the vehicle: it ends at the time limit, exit 1
    assert res.returncode == 1, res.stdout + res.stderr
    assert "mission time limit" in res.stdout + res.stderr
    rows = raw_lines(log)
    sent = [r[3] for r in rows if r[2] == ">"]
    held = [r[3] for r in rows if r[2] == "d"]
    assert not [s for s in sent if s.startswith(MOTION)], "a motion sentence went out in a dry run"
    assert sum(s.startswith("$OSD") for s in sent) >= 100  # the data requests do go out
    want = "$OMS" if mode == "oms" else "$OMP"
    run = load_run(log)
    active = run.active
    assert len(active) >= 100
    # one computed, unsent command per active cycle, and the guidance columns filled in
    assert sum(h.startswith(want) for h in held) >= len(active) - 2
    assert all(r[4] == "dry-run: not sent" for r in rows if r[2] == "d")
    assert np.isfinite(active["psi_d"]).all() and np.isfinite(active["theta_d"]).all()
    assert run.meta.get("dry_run") is True or '"dry_run": true' in (log / "events.jsonl").read_text()
    # the frontseat never took a command from the backseat: no servo mode, no backseat command expired
    fs_events = [json.loads(line) for line in (fs.log / "frontseat_events.jsonl").read_text().splitlines()]
    assert not [e for e in fs_events if e["event"] == "servo_mode"]
    assert not [e for e in fs_events if e["event"] == "command_expired"]
