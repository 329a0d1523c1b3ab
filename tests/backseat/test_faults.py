"""The fault table of docs/safety.md, row by row, end to end between separate processes: the
simulated frontseat (``auvguide frontseat-sim``) and ``auvguide backseat`` over a real socket or a
pseudo-terminal. Each test asserts the detection time against its bound, measured on the
monotonic clock (``t_mono`` of both processes' events: CLOCK_MONOTONIC is shared by every process
of the machine), and that the safe action *arrived at the frontseat* (its own event log).

Rows tested elsewhere: ``guidance_failed`` and ``loop_stalled`` (test_watchdog.py), a SIGTERM or
SIGINT (test_signals.py), ``guidance_stale`` from a setpoint source (test_setpoints.py), an
impossible ``--port`` or an unreachable link (test_inputs.py).
"""

from __future__ import annotations

import csv
import json
import resource
import signal
import subprocess
import time

import numpy as np
import pytest

from auvguide.analysis.backseat_logs import load_run
from auvguide.backseat.logs import CYCLE_COLUMNS
from tests.backseat.conftest import PY, raw_lines, run_backseat, write_mission

DT = 0.2  # the mission's 5 Hz cycle (s)


def _popen_backseat(url, mission, log, *extra, preexec=None):
    return subprocess.Popen(PY + ["backseat", "--port", url, "--mission", str(mission), "--log", str(log), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=preexec)


def _rows(log):
    p = log / "cycles.csv"
    return p.read_bytes().count(b"\n") - 1 if p.exists() else 0


def _wait_for(pred, what, proc, timeout_s=90.0):
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if pred():
            return
        if proc.poll() is not None:
            raise AssertionError(f"backseat ended before {what}: {proc.communicate()}")
        time.sleep(0.02)
    raise AssertionError(f"timed out waiting for {what}")


def _one(events, kind):
    found = [e for e in events if e["event"] == kind]
    assert found, f"no {kind!r} event in {[e['event'] for e in events]}"
    return found[0]


@pytest.mark.slow
def test_stop_decided_while_the_link_is_down_reaches_the_frontseat_when_it_returns(tmp_path, frontseat):
    # Free-running on the monotonic clock at 5x on both sides (no lockstep). The other limits are
    # widened so that only the navigation (or attitude) age can trip (they have their own tests). The link is cut at
    # t = 60 s for 6 s: the position ages, the watchdog trips nav_timeout while the link is down,
    # decides 'stop', and must keep sending it so that it reaches the frontseat once the link is back.
    scale = 5.0
    fs = frontseat("--time-scale", str(scale), "--faults", "cut_at=60,cut_for=6")
    # (the clock check is the subject of its own test; a simulator that lags under load and then
    # catches up must not trip it here: its window is made longer than the run)
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms", action='"stop"', nav_timeout_s="2.0",
                            exit_after_s="12.0", clock_window_s="1000.0", loop_timeout_s="10.0", rate_alarm_s="60.0", startup_timeout_s="300.0")
    log = tmp_path / "bs"
    res = run_backseat(fs.url, mission, log, "--time-scale", str(scale), "--reconnect-s", "0.1", "--quiet",
                       timeout=180)
    assert res.returncode == 1, res.stdout + res.stderr
    run = load_run(log)
    trip = _one(run.events, "watchdog")
    # The cut ages the position ($OSI) and the attitude ($C) together, under the same limit. The frontseat
    # sends both in each step, $C first; free-running, a read can split the pair across two cycles, and
    # then the attitude is the older one and trips first (seen in CI under load). Either names the fault.
    assert trip["action"] == "stop"
    assert trip["reason"] in ("nav_timeout", "attitude_timeout"), trip
    age = "nav_age" if trip["reason"] == "nav_timeout" else "att_age"
    # detected within the limit plus one cycle, plus how late the loop woke for that cycle
    row = run.cycles.loc[run.cycles["tick"] == trip["tick"]].iloc[0]
    late = 0.0 if not np.isfinite(row["wake_late"]) else row["wake_late"] * scale
    assert 2.0 < trip["age_s"] <= 2.0 + DT + late + 1e-6, (trip["age_s"], late)
    assert row[age] == pytest.approx(trip["age_s"], abs=DT + late)  # the row's age is measured in time
    # the other age is the same cut's: within one cycle (plus the wake delay) of the one that tripped
    other = row["att_age" if age == "nav_age" else "nav_age"]
    assert abs(other - trip["age_s"]) <= DT + late + 1e-6, (other, trip["age_s"])
    sends = run.events_of("safe_action")
    assert sends[0]["why"] == "trip" and not sends[0]["written"]  # the link was down when it was decided
    written = [e for e in sends if e["written"]]
    assert written and any(e["why"] == "reconnect" for e in written)
    # once decided, the stop is the only thing sent: re-sent on every cycle from the trip to the exit
    raw = raw_lines(log)
    after = [r for r in raw if int(r[1]) >= trip["tick"] and r[2] in (">", "x") and not r[3].startswith("$OSD")]
    assert after and all(r[3].split("*")[0] == "$OMSTOP,0" for r in after)
    assert sorted({int(r[1]) for r in after}) == list(range(trip["tick"], int(run.cycles["tick"].iloc[-1]) + 1))
    # it arrived: the frontseat obeyed it within one reconnection interval and one cycle of the link's return
    ev = fs.events()
    restored = _one(ev, "link_restored")
    stop = _one(ev, "omstop")
    assert stop["t_mono"] > restored["t_mono"]
    assert stop["t_mono"] - restored["t_mono"] <= 0.1 + DT / scale + 0.3
    fs_out = fs.stop()
    assert "expired 0" in fs_out or not [e for e in ev if e["event"] == "command_expired" and e["t"] > stop["t"]]
    rows = list(csv.DictReader(open(fs.log / "frontseat.csv")))
    assert rows[-1]["mode"] == "S"  # still stopped: it did not resume its own mission


@pytest.mark.slow
def test_a_starved_loop_trips_the_cycle_rate_alarm_in_real_time(tmp_path, frontseat):
    # Real time (1x) on both sides. The backseat process is stopped 0.5 s out of every 0.6 s
    # (SIGSTOP/SIGCONT, as a CPU starved by another task): its loop runs at ~2 Hz, no cycle takes
    # as long as loop_timeout_s, the navigation never ages past its limit; only the rate alarm sees it.
    fs = frontseat()
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms", action='"stop"', nav_timeout_s="5.0",
                            rate_alarm_s="1.0", loop_timeout_s="1.0", exit_after_s="2.0")
    log = tmp_path / "bs"
    proc = _popen_backseat(fs.url, mission, log, "--quiet")
    try:
        _wait_for(lambda: _rows(log) > 25, "25 cycles", proc)
        t0 = time.monotonic()
        while proc.poll() is None and time.monotonic() - t0 < 15.0:
            proc.send_signal(signal.SIGSTOP)
            time.sleep(0.5)
            proc.send_signal(signal.SIGCONT)
            time.sleep(0.1)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGCONT)
            proc.kill()
            proc.wait()
    assert proc.returncode == 1, out + err
    run = load_run(log)
    trip = _one(run.events, "watchdog")
    assert trip["reason"] == "cycle_rate" and trip["rate_hz"] < 0.8 * 5.0
    # not before the configured time, and within it plus the rate window (2 s), one cycle and one stop
    assert trip["slow_for_s"] >= 1.0
    assert 1.0 <= trip["t_mono"] - t0 <= 1.0 + 2.0 + DT + 0.5 + 0.3, trip["t_mono"] - t0
    before = run.cycles.loc[(run.cycles["t_mono"] < t0) & (run.cycles["t_mono"] > t0 - 1.0), "cycle_rate"]
    assert (before > 4.5).all()  # the rate measured before the starvation
    stop = _one(fs.events(), "omstop")
    assert 0.0 < stop["t_mono"] - trip["t_mono"] <= 0.5 + DT + 0.3


@pytest.mark.slow
def test_a_backseat_at_another_time_scale_trips_clock_mismatch(tmp_path, frontseat):
    # The frontseat runs at 1x, the backseat at --time-scale 10: the frontseat's navigation clock
    # ($GPRMC UTC) advances 0.1 s per backseat second.
    fs = frontseat()
    # (a 10x loop runs at 50 Hz of wall time: the loop and rate limits are widened so that a loaded
    # machine does not trip them first; they have their own tests)
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms", action='"stop"', nav_timeout_s="5.0",
                            exit_after_s="2.0", loop_timeout_s="10.0", rate_alarm_s="60.0", startup_timeout_s="300.0")
    log = tmp_path / "bs"
    res = run_backseat(fs.url, mission, log, "--time-scale", "10", "--quiet", timeout=120)
    assert res.returncode == 1, res.stdout + res.stderr
    assert "clock_mismatch" in res.stderr and "--time-scale" in res.stderr
    run = load_run(log)
    trip = _one(run.events, "watchdog")
    assert trip["reason"] == "clock_mismatch" and 0.05 < trip["ratio"] < 0.15
    gps = [r for r in raw_lines(log) if r[2] == "<" and r[3].startswith("$GPRMC")]
    # two verdicts, each at the first GPS sample at least one 10 s window after the previous one
    # (samples every 1 s of frontseat time = 1 / ratio backseat s), and a cycle (+ 1 s of backseat
    # time = 0.1 s of wall time for the processes' scheduling)
    waited = (trip["t_wall"] - float(gps[0][0])) * 10.0
    assert 2 * 10.0 <= waited <= 2 * (10.0 + 1.0 / trip["ratio"]) + DT + 1.0, waited
    stop = _one(fs.events(), "omstop")
    assert 0.0 < stop["t_mono"] - trip["t_mono"] <= 0.3


@pytest.mark.slow
def test_a_failing_log_write_ends_the_mission_through_the_safe_action(tmp_path, frontseat):
    # A real write failure: the backseat process runs with a 64 kB file size limit (RLIMIT_FSIZE:
    # write(2) fails with EFBIG, as it fails with ENOSPC on a full disk). Lockstep at 20x.
    limit = 64 * 1024

    def small_files():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    fs = frontseat("--lockstep", "--time-scale", "20")
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms", action='"stop"', exit_after_s="2.0")
    log = tmp_path / "bs"
    proc = _popen_backseat(fs.url, mission, log, "--lockstep", "--time-scale", "20", "--quiet", preexec=small_files)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, out + err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert "log_failed" in lines[0] and "File too large" in lines[0]
    # nothing torn: every file ends with a complete record, every row has every column
    for name in ("cycles.csv", "raw.log", "events.jsonl"):
        data = (log / name).read_bytes()
        assert data.endswith(b"\n") and len(data) <= limit
    rows = list(csv.reader(open(log / "cycles.csv")))
    assert rows[0] == list(CYCLE_COLUMNS) and all(len(r) == len(CYCLE_COLUMNS) for r in rows)
    ticks = [int(r[0]) for r in rows[1:]]
    assert ticks == list(range(len(ticks)))
    for line in (log / "events.jsonl").read_text().splitlines():
        json.loads(line)
    assert all(len(r) >= 4 for r in raw_lines(log))
    # the stop arrived at the frontseat within two cycles of the last row written (lockstep: the
    # simulated time of tick k is k * 0.2 s)
    stop = _one(fs.events(), "omstop")
    assert stop["t"] <= (ticks[-1] + 2) * DT + 1e-6, (stop["t"], ticks[-1])


@pytest.mark.slow
def test_impossible_fixes_are_rejected_counted_and_logged(tmp_path, frontseat):
    # One $OSI (valid checksum) 150 m ahead at t = 30 s and one at lat = lon = 0 at t = 40 s.
    fs = frontseat("--lockstep", "--time-scale", "20", "--faults", "bad_fix_at=30,zero_fix_at=40")
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms")
    log = tmp_path / "bs"
    res = run_backseat(fs.url, mission, log, "--lockstep", "--time-scale", "20", "--quiet")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "fixes rejected 2" in res.stdout
    run = load_run(log)
    rej = run.events_of("nav_rejected")
    assert [e["reason"] for e in rej] == ["implied_speed", "no_fix"]
    assert run.events_of("end")[-1]["nav_rejected"] == {"implied_speed": 1, "no_fix": 1}
    assert int(run.cycles["nav_rejected"].iloc[-1]) == 2
    noted = [r for r in raw_lines(log) if len(r) > 4 and r[4].startswith("rejected: ")]
    assert len(noted) == 2
    # the mission was not changed by it: leg 1 was flown to its end, the crab estimate stayed small
    a = run.active
    wp = np.array(run.meta["waypoints_ned"])
    leg1 = a[a["k_active"] == 0]
    assert leg1["x"].max() > wp[1, 0] - 10.0
    assert np.degrees(np.abs(leg1["beta_hat"]).max()) < 1.0  # the crab estimate on the leg of the bad fixes
    assert np.hypot(np.diff(a["x"]), np.diff(a["y"])).max() < 3.0  # no jump in the accepted positions


@pytest.mark.slow
def test_a_second_backseat_on_the_same_device_is_refused(tmp_path, frontseat):
    fs = frontseat("--time-scale", "5", pty=True)
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms", clock_window_s="1000.0", loop_timeout_s="10.0", rate_alarm_s="60.0", startup_timeout_s="300.0")
    first = _popen_backseat(fs.url, mission, tmp_path / "bs1", "--time-scale", "5", "--quiet")
    try:
        _wait_for(lambda: _rows(tmp_path / "bs1") > 10, "10 cycles", first)
        n0 = _rows(tmp_path / "bs1")
        res = run_backseat(fs.url, mission, tmp_path / "bs2", "--time-scale", "5", "--quiet", timeout=60)
        assert res.returncode == 2, res.stdout + res.stderr
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and "--port" in lines[0] and "in use" in lines[0]
        assert not (tmp_path / "bs2").exists()
        time.sleep(1.0)
        assert first.poll() is None and _rows(tmp_path / "bs1") > n0  # the first carries on
        run = load_run(tmp_path / "bs1")
        assert run.events_of("link_lost") == [] and run.cycles["link_up"].iloc[-1] == 1
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=30)


@pytest.mark.slow
def test_a_silent_compass_trips_attitude_timeout_and_the_stop_arrives(tmp_path, frontseat):
    # $C stops at t = 30 s; $OSI keeps coming. Lockstep at 20x (ages on the simulated clock).
    fs = frontseat("--lockstep", "--time-scale", "20", "--faults", "compass_off_at=30")
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms", action='"stop"', exit_after_s="2.0")
    log = tmp_path / "bs"
    res = run_backseat(fs.url, mission, log, "--lockstep", "--time-scale", "20", "--quiet")
    assert res.returncode == 1, res.stdout + res.stderr
    run = load_run(log)
    trip = _one(run.events, "watchdog")
    assert trip["reason"] == "attitude_timeout"
    last_c = max(int(r[1]) for r in raw_lines(log) if r[2] == "<" and r[3].startswith("$C"))
    # the first tick whose attitude is older than the 2.0 s limit: 2.2 s after the last $C at 5 Hz
    assert (trip["tick"] - last_c) * DT == pytest.approx(2.2)
    assert 2.0 < trip["age_s"] <= 2.0 + DT + 1e-9
    c = run.cycles
    assert c.loc[c["tick"] == trip["tick"] - 1, "nav_age"].iloc[0] <= DT  # the position was fresh
    stop = _one(fs.events(), "omstop")
    assert stop["t"] <= (trip["tick"] + 1) * DT + 1e-6


@pytest.mark.slow
def test_a_first_fix_far_from_the_first_waypoint_refuses_the_start(tmp_path, frontseat):
    # the vehicle is launched 1.1 km north of the mission (a wrong mission file, a wrong origin)
    fs = frontseat("--lockstep", "--time-scale", "20", "--origin", "40.4337,-86.9212")
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms")
    log = tmp_path / "bs"
    res = run_backseat(fs.url, mission, log, "--lockstep", "--time-scale", "20", "--quiet")
    assert res.returncode == 1, res.stdout + res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "start_refused" in lines[0] and "max_start_distance_m = 500 m" in lines[0]
    assert "first fix is 11" in lines[0]  # 1110 m
    run = load_run(log)
    assert run.events_of("start_refused") and not run.events_of("navigation")
    sent = [r for r in raw_lines(log) if r[2] == ">" and not r[3].startswith("$OSD")]
    assert sent == []  # nothing was ever commanded
    assert not [e for e in fs.events() if e["event"] == "servo_mode"]
