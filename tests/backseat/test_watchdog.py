"""The watchdog's guidance-failed and loop-stalled paths, tripped for real between two processes.

* ``guidance_failed``: a law with a bug (``faulty_law_backseat.py``: the real LOS kernel, failing once
  the frontseat reports a depth beyond 1 m) on the field mission; lockstep over TCP.
* ``loop_stalled``: the simulated frontseat on a pseudo-terminal stops reading its input
  (``stall_at``, as a hung UVC serial task or a line held by flow control). The backseat's
  sentences back up in the tty buffer until its write blocks (for the link's 1 s write timeout):
  the monitor thread must trip while the loop is stuck in that write.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from auvguide.analysis.backseat_logs import load_run
from auvguide.backseat.iver import OMS, parse
from tests.backseat.conftest import raw_lines, run_backseat, write_mission

FAULTY = [sys.executable, str(Path(__file__).with_name("faulty_law_backseat.py"))]


def _motion(rows, pred):
    return [r for r in rows if pred(r) and r[3].startswith(("$OMS", "$OMP", "$OMSTOP"))]


@pytest.mark.slow
@pytest.mark.parametrize(("law", "action", "detail"), [
    ("faulty-raise", "stop", "ZeroDivisionError: float division by zero at depth"),
    ("faulty-nan", "surface", "non-finite command"),
])
def test_failing_guidance_trips_at_once_and_takes_the_safe_action(tmp_path, frontseat, law, action, detail):
    fs = frontseat("--lockstep", "--time-scale", "20")
    mission = write_mission(tmp_path / "m.toml", law="los", mode="oms", action=f'"{action}"', exit_after_s="3.0")
    log = tmp_path / "bs"
    res = run_backseat(fs.url, mission, log, "--lockstep", "--time-scale", "20", "--guidance", law, prog=FAULTY)
    assert res.returncode == 1, res.stdout + res.stderr
    assert "watchdog (guidance_failed)" in res.stdout
    run = load_run(log)
    trips = run.events_of("watchdog")
    assert len(trips) == 1
    trip = trips[0]
    assert trip["reason"] == "guidance_failed" and trip["action"] == action
    assert trip["detail"].startswith(detail)
    c = run.cycles
    # it tripped on the very tick the frontseat's depth first passed 1 m (the law's bug), not later
    first_deep = int(c.loc[c["z"] > 1.0, "tick"].min())
    assert trip["tick"] == first_deep
    assert c.loc[c["tick"] < first_deep, "watchdog"].max() == 0
    assert (c.loc[c["tick"] >= first_deep, "watchdog"] == 1).all()
    assert (c.loc[c["tick"] > first_deep, "state"] == "tripped").all()
    # no guidance command was formed on or after the trip tick
    assert c.loc[c["tick"] >= first_deep, "cmd_heading"].isna().all()
    assert c.loc[c["tick"] < first_deep].tail(10)["cmd_heading"].notna().all()
    # exited after exit_after_s = 3 s = 15 ticks, saying why
    end = run.events_of("end")[-1]
    assert (end["status"], end["reason"]) == ("watchdog", "guidance_failed")
    assert int(c["tick"].iloc[-1]) == first_deep + 15
    raw = raw_lines(log)
    sent = [r for r in raw if r[2] == ">"]
    before = _motion(sent, lambda r: int(r[1]) < first_deep)
    after = _motion(sent, lambda r: int(r[1]) >= first_deep)
    assert before and before[-1][3].startswith("$OMS")
    # the safe action on the trip tick and re-sent on every tick after it, the last included, and
    # nothing else; each send is logged as a safe_action event, written
    assert [int(r[1]) for r in after] == list(range(first_deep, first_deep + 16))
    safe = run.events_of("safe_action")
    assert [e["tick"] for e in safe] == list(range(first_deep, first_deep + 16))
    assert all(e["written"] for e in safe) and safe[0]["why"] == "trip"
    if action == "stop":
        assert all(r[3].split("*")[0] == "$OMSTOP,0" for r in after)
        ev = fs.events()
        assert [e for e in ev if e["event"] == "omstop"]
        assert (c.loc[c["tick"] > first_deep + 2, "fs_mode"] == "S").all()
    else:
        # $OMS to the surface at zero speed
        for r in after:
            msg = parse(r[3].encode())
            assert isinstance(msg, OMS) and msg.depth == 0.0 and msg.speed_kn == 0.0


@pytest.mark.slow
def test_stalled_loop_trips_from_the_monitor_while_the_write_is_blocked(tmp_path, frontseat):
    # The simulator runs lockstep on the backseat's $OSD (its clock follows the backseat, so the stall
    # starts at a known point of the mission); the backseat is paced by the wall clock at 20x, so its
    # monitor thread runs. loop_timeout_s = 4 s (0.2 s of wall time), below the 1 s write timeout.
    # Once stalled the simulator no longer sees $OSD and, after 0.5 s of wall time (10 s here), runs
    # on its own clock: nav_timeout_s = 20 s keeps that gap in the navigation from tripping first.
    fs = frontseat("--lockstep", "--time-scale", "20", "--faults", "stall_at=10", pty=True)
    # (the lockstep simulator's clock follows the $OSD, not the backseat's wall clock: the clock
    # check is given a window longer than the run; 600 s of start-up at 20x = 30 s of wall time for
    # a loaded machine to start the simulator; a 100 Hz loop on a loaded machine may run below 80 %
    # of its rate for a moment: the rate alarm, tested on its own, is widened too)
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms", loop_timeout_s="4.0",
                            nav_timeout_s="20.0", exit_after_s="2.0", clock_window_s="1000.0",
                            startup_timeout_s="600.0", rate_alarm_s="600.0")
    log = tmp_path / "bs"
    res = run_backseat(fs.url, mission, log, "--time-scale", "20", "--reconnect-s", "0.2", timeout=120)
    assert res.returncode == 1, res.stdout + res.stderr
    assert "watchdog (loop_stalled)" in res.stdout
    run = load_run(log)
    trips = run.events_of("watchdog")
    assert len(trips) == 1
    trip = trips[0]
    assert trip["reason"] == "loop_stalled" and trip["action"] == "handback"
    # it waited for the configured limit (no early trip)...
    assert trip["stalled_s"] >= 4.0
    c = run.cycles
    T = trip["tick"]
    prev = c.loc[c["tick"] == T - 1].iloc[0]
    assert trip["t_wall"] - prev["t_wall"] >= 4.0 / 20
    # ... and acted while the loop was still stuck in tick T's write: the trip is on disk before
    # that write gave up (its sentences are logged 'x' with a write timeout afterwards)
    raw = raw_lines(log)
    failed = [r for r in raw if r[2] == "x" and int(r[1]) == T]
    assert failed and all(r[4] == "write failed" for r in failed)
    assert trip["t_wall"] < float(failed[0][0])
    lost = run.events_of("link_lost")
    assert lost and lost[0]["detail"] == "Write timeout" and lost[0]["t_wall"] > trip["t_wall"]
    # the frontseat had stopped reading well before: the stall is what filled the line
    fs_ev = fs.events()
    assert [e["transport"] for e in fs_ev if e["event"] == "listen"] == ["pty"]
    assert [e for e in fs_ev if e["event"] == "input_stall"]
    # every tick before T completed and was logged; nothing was commanded after the trip
    assert list(c["tick"]) == list(range(len(c)))
    assert c.loc[c["tick"] < T, "watchdog"].max() == 0
    assert (c.loc[c["tick"] > T, "state"] == "tripped").all()
    assert c.loc[c["tick"] > T, "cmd_heading"].isna().all()
    assert not _motion(raw, lambda r: int(r[1]) > T and r[2] == ">")
    assert np.isfinite(c.loc[c["tick"] < T, "cmd_heading"].tail(5)).all()
    end = run.events_of("end")[-1]
    assert (end["status"], end["reason"]) == ("watchdog", "loop_stalled")


@pytest.mark.slow
@pytest.mark.parametrize("action", ["stop", "surface"])
def test_a_loop_hung_in_the_law_takes_the_safe_action_at_once_from_the_monitor(tmp_path, frontseat, action):
    # The law blocks for 2 s of wall time (faulty-hang); both processes run free at 5x, so
    # loop_timeout_s = 1 s is 0.2 s of wall time: the monitor thread must trip and send the safe action
    # while the loop is still inside the law, and the frontseat must receive it then.
    fs = frontseat("--time-scale", "5")
    mission = write_mission(tmp_path / "m.toml", law="los", mode="oms", action=f'"{action}"', loop_timeout_s="1.0",
                            nav_timeout_s="20.0", exit_after_s="3.0", clock_window_s="1000.0",
                            startup_timeout_s="600.0", rate_alarm_s="600.0")
    log = tmp_path / "bs"
    res = run_backseat(fs.url, mission, log, "--time-scale", "5", "--guidance", "faulty-hang", prog=FAULTY,
                       timeout=240)
    assert res.returncode == 1, res.stdout + res.stderr
    assert "watchdog (loop_stalled)" in res.stdout
    run = load_run(log)
    trip = run.events_of("watchdog")[0]
    assert trip["reason"] == "loop_stalled" and trip["action"] == action
    c = run.cycles
    T = trip["tick"]
    # cycle T (its row stamped when it started) hung in the law about 2 s of wall time before cycle
    # T + 1 could start; the trip and the safe action came well before that
    t_prev = float(c.loc[c["tick"] == T, "t_mono"].iloc[0])
    t_next = float(c.loc[c["tick"] == T + 1, "t_mono"].iloc[0])
    assert t_next - t_prev >= 1.5, (t_prev, t_next)
    safe = run.events_of("safe_action")
    assert safe and safe[0]["written"] and safe[0]["t_mono"] < t_next
    raw = raw_lines(log)
    first = [r for r in raw if r[2] == ">" and r[3].startswith(("$OMSTOP", "$OMS"))
             and int(r[1]) >= T]
    assert first
    if action == "stop":
        assert first[0][3].split("*")[0] == "$OMSTOP,0"
        got = [e for e in fs.events() if e["event"] == "omstop"]
        assert got and got[0]["t_mono"] < t_next, (got[:1], t_next)
    else:
        msg = parse(first[0][3].encode())
        assert isinstance(msg, OMS) and msg.depth == 0.0 and msg.speed_kn == 0.0
