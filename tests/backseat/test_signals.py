"""SIGTERM and SIGINT end the backseat cleanly: safe action, ``end`` event, logs flushed, 128 + N."""

from __future__ import annotations

import signal
import subprocess
import time

import pytest

from auvguide.analysis.backseat_logs import load_run
from tests.backseat.conftest import PY, raw_lines, write_mission


def _start_backseat(url, mission, log, *extra):
    return subprocess.Popen(PY + ["backseat", "--port", url, "--mission", str(mission), "--log", str(log), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for(pred, what, proc, timeout_s=60.0):
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if pred():
            return
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"process ended before {what}: {proc.communicate()}")
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def _rows(log):
    p = log / "cycles.csv"
    return p.read_bytes().count(b"\n") - 1 if p.exists() else 0


@pytest.mark.slow
@pytest.mark.parametrize(("sig", "action"), [(signal.SIGTERM, "stop"), (signal.SIGINT, "handback")])
def test_signal_mid_mission_takes_the_safe_action_and_ends_the_log(tmp_path, frontseat, sig, action):
    fs = frontseat("--lockstep", "--time-scale", "20")
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms", action=f'"{action}"')
    log = tmp_path / "bs"
    proc = _start_backseat(fs.url, mission, log, "--lockstep", "--time-scale", "20")
    try:
        _wait_for(lambda: _rows(log) > 100, "100 cycles", proc)  # 20 s into the mission, on the first leg
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 128 + sig, out + err
    assert f"interrupted ({sig.name})" in out
    run = load_run(log)
    assert not run.dropped_partial_line
    c = run.cycles
    n = len(c)
    assert list(c["tick"]) == list(range(n)) and n > 100
    # the run went on normally until the signal, then one last row records the stop
    assert (c["state"].iloc[:-1] != "stopped").all() and c["state"].iloc[-1] == "stopped"
    assert (c.iloc[-25:-1]["state"] == "active").all()
    last = int(c["tick"].iloc[-1])
    end = run.events_of("end")
    assert len(end) == 1 and run.events[-1] is end[0]
    assert (end[0]["status"], end[0]["reason"], end[0]["action"], end[0]["tick"]) == (
        "interrupted", sig.name, action, last)
    assert c["watchdog"].max() == 0
    # on the last tick: no guidance command, only the safe action (stop: $OMSTOP; handback: nothing)
    assert c["cmd_heading"].iloc[-1] != c["cmd_heading"].iloc[-1]  # NaN: no command formed
    raw = raw_lines(log)
    sent_last = [r[3].split("*")[0] for r in raw if r[2] == ">" and int(r[1]) == last]
    assert sent_last == (["$OMSTOP,0"] if action == "stop" else [])
    # commanding until the signal: an $OMS sent on one of the two ticks before the last (a command
    # computed after the signal arrived mid-cycle is logged 'd', not sent)
    recent = [r for r in raw if last - 2 <= int(r[1]) < last and r[3].startswith("$OMS,")]
    assert any(r[2] == ">" for r in recent)
    assert all(r[2] == ">" or r[4].startswith("not sent") for r in recent)
    if action == "stop":
        _wait_for(lambda: any(e["event"] == "omstop" for e in fs.events()), "the frontseat's omstop", None, 20)
    else:
        # handed back: the frontseat resumes its own mission when the last command's 5 s timeout ends
        _wait_for(lambda: any(e["event"] == "command_expired" for e in fs.events()), "command expiry", None, 20)


def test_sigterm_while_waiting_for_navigation_still_writes_the_end_event(tmp_path):
    # loop:// echoes the backseat's own $OSD: no navigation ever arrives
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms")
    log = tmp_path / "bs"
    proc = _start_backseat("loop://", mission, log)
    try:
        _wait_for(lambda: _rows(log) > 3, "a few cycles", proc)
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 143, out + err
    run = load_run(log)
    end = run.events_of("end")
    assert len(end) == 1 and (end[0]["status"], end[0]["reason"]) == ("interrupted", "SIGTERM")
    assert run.cycles["state"].iloc[-1] == "stopped"
    assert set(run.cycles["state"].iloc[:-1]) == {"wait_nav"}
