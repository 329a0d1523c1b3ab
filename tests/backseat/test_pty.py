"""``auvguide frontseat-sim --pty``: the backseat opens a pseudo-terminal as the vehicle's serial port."""

from __future__ import annotations

import os
import subprocess

import numpy as np
import pytest

from auvguide.analysis.backseat_logs import load_run
from auvguide.backseat.frontseat import FaultSpec
from auvguide.core.errors import ConfigError
from tests.backseat.conftest import PY, raw_lines, run_backseat, write_mission


@pytest.mark.slow
def test_field_mission_over_a_pseudo_terminal(tmp_path, frontseat):
    link = tmp_path / "ttyIVER"
    fs = frontseat("--lockstep", "--time-scale", "20", "--current", "0.1", "--pty-link", str(link), pty=True)
    assert fs.device.startswith("/dev/") and os.path.realpath(link) == fs.device
    assert fs.out_path.read_text().startswith(f"frontseat-sim: serial device {fs.device}")
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms")
    # the backseat opens the link as it would /dev/ttyUSB0 (pyserial's serial port, 19200 8N1)
    res = run_backseat(str(link), mission, tmp_path / "bs", "--lockstep", "--time-scale", "20")
    assert res.returncode == 0, res.stdout + res.stderr
    run = load_run(tmp_path / "bs")
    assert run.events_of("start")[0]["url"] == str(link)
    assert run.events_of("link_open") and not run.events_of("link_lost")
    c = run.cycles
    assert (np.diff(c["tick"]) == 1).all()
    a = run.active
    assert set(a["k_active"].astype(int)) == {0, 1, 2} and a["watchdog"].max() == 0
    assert a["z"].max() > 1.8
    end = run.events_of("end")[-1]
    assert end["garbage"] == {} and end["lockstep_timeouts"] == 0
    # every sentence crossed the tty intact, both ways
    raw = raw_lines(tmp_path / "bs")
    assert not [r for r in raw if r[2] in ("!", "x")]
    fs_out = fs.stop()
    n_in = int(fs_out.split("lines_in ")[1].split(",")[0])
    assert n_in == end["lines_out"]
    assert int(fs_out.split("garbage_in ")[1].split(",")[0]) == 0
    ev = fs.events()
    assert [e["transport"] for e in ev if e["event"] == "listen"] == ["pty"]
    assert [e["event"] for e in ev if e["event"] in ("client", "client_lost")] == ["client", "client_lost"]
    assert not link.exists() and not link.is_symlink()  # removed at exit


def test_pty_options_are_checked(tmp_path):
    r = subprocess.run(PY + ["frontseat-sim", "--listen", "127.0.0.1:0", "--pty-link", str(tmp_path / "l")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--pty-link" in r.stderr
    r = subprocess.run(PY + ["frontseat-sim", "--listen", "127.0.0.1:0", "--pty"], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2 and "not allowed with argument" in r.stderr
    r = subprocess.run(PY + ["frontseat-sim", "--pty", "--faults", "stall_for=-1"], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2 and "faults.stall_for" in r.stderr


def test_stall_fault_spec():
    f = FaultSpec.parse("stall_at=30")
    assert (f.stall_at, f.stall_for) == (30.0, float("inf"))
    assert FaultSpec.parse("stall_at=30,stall_for=12.5").stall_for == 12.5
    with pytest.raises(ConfigError) as e:
        FaultSpec.parse("stall_at=inf")
    assert e.value.field == "faults.stall_at"
