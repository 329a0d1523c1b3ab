"""(2) comms + guidance nodes against ``auvguide frontseat-sim`` completing the field mission shape;
(3) a cut link and a stopped guidance node each ending in the safe action at the frontseat.

Three real processes (simulated frontseat on a TCP port of 127.0.0.1, guidance node, communication
node), in lockstep with the simulated frontseat as the backseat tests, inside the loopback namespace.
"""

from __future__ import annotations

import json
import signal
import time

import numpy as np
import pytest

from auvguide.analysis.backseat_logs import leg_errors, load_run
from tests.backseat.conftest import Frontseat, write_mission

pytestmark = pytest.mark.ros


@pytest.fixture
def frontseat(tmp_path):
    started = []

    def start(*extra):
        d = tmp_path / f"fs{len(started)}"
        d.mkdir()
        fs = Frontseat(d, *extra)
        started.append(fs)
        return fs

    yield start
    for fs in started:
        fs.stop()


def _fs_events(fs) -> list[dict]:
    return [json.loads(l) for l in (fs.log / "frontseat_events.jsonl").read_text().splitlines() if l.strip()]


def _start_pair(nodes, tmp_path, fs, mission, *comms_ros_args, ts: str = "20"):
    g = nodes("guidance", "guidance", "--mission", str(mission))
    g.wait_for("ros guidance: ready")
    c = nodes("comms", "comms", "--port", fs.url, "--mission", str(mission), "--log", str(tmp_path / "bs"),
              "--lockstep", "--time-scale", ts, "--reconnect-s", "0.1", "--ros-args", *comms_ros_args)
    return g, c


def test_field_mission_completes_through_ros(tmp_path, nodes, frontseat):
    """The field mission file (``[navigation] filter = true``) against a frontseat with typical sensors
    (noisy, biased DVL and compass, GPS at the surface only): the guidance node's filter takes the
    fixes the communication node forwards on ``gps/fix``, and the mission completes."""
    # lockstep runs as fast as the three processes answer; time scale 1 only governs the simulated
    # frontseat's free-running after 0.5 s (wall) without an $OSD, so a stall of the loaded machine
    # cannot let a command expire
    fs = frontseat("--lockstep", "--current", "0.1", "--sensors", "typical")
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms")
    g, c = _start_pair(nodes, tmp_path, fs, mission, "-p", "reply_timeout_s:=2.0", ts="1")
    rc = c.proc.wait(timeout=150)
    out = c.text()
    assert rc == 0, out
    assert "ros comms: completed" in out and "missed 0" in out, out
    run = load_run(tmp_path / "bs")
    assert run.meta["setpoint_source"] == "ros"
    a = run.active
    assert set(a["k_active"].astype(int)) == {0, 1, 2}
    assert a["watchdog"].max() == 0
    assert a["z"].max() > 1.8 and run.cycles["z"].iloc[-1] < 1.0
    wp = np.array(run.meta["waypoints_ned"])
    end = run.cycles.iloc[-1]
    assert np.hypot(end["x"] - wp[-1, 0], end["y"] - wp[-1, 1]) < 10.0
    le = leg_errors(run)
    assert le.loc["all", "rmse_y_e"] < 10.0 and le.loc["all", "rmse_z_e"] < 1.0
    # one $OMS per active tick, from the guidance node's setpoints
    sent = [l.split("\t")[3] for l in (tmp_path / "bs" / "raw.log").read_text().splitlines()
            if l.split("\t")[2] == ">"]
    assert sum(s.startswith("$OMS") for s in sent) >= len(a) - 2
    ev = _fs_events(fs)
    assert [e for e in ev if e["event"] == "servo_mode"][0]["source"] == "oms"
    t_done = run.events_of("completed")[0]["t"]
    assert not [e for e in ev if e["event"] == "command_expired" and e["t"] < t_done]
    # navigation: the filter ran in the guidance node; the log shows what the guidance used
    from auvguide.backseat.mission import load_mission

    m = load_mission(mission)
    assert m.navigation.filter and run.meta["nav_filter"] == "guidance_node"
    assert a["nav_reliable"].notna().all() and set(a["nav_reason"].dropna()) <= {"ok", "blending", "rejected_fix",
                                                                                  "uncertain"}
    fixes = a["gps_fix"].dropna()
    assert (fixes == "accepted").sum() >= 5 and "--sensors" in " ".join(fs.proc.args), fixes.value_counts()
    # every $GPRMC (1 Hz) went out on gps/fix; the submerged ones (status V, STATUS_NO_FIX) were not used
    import re

    n_fix = int(re.search(r"gps fixes (\d+)", out).group(1))
    assert n_fix >= 0.8 * len(run.cycles) / 5 and n_fix > len(fixes) + 10, (n_fix, len(fixes))
    # the frontseat's lat/lon -> NED with the mission's own frame (exact LTP), as the backseat does
    assert m.geodesy == "ltp"
    ne = np.array([m.frame.to_ne(la, lo) for la, lo in zip(a["lat"], a["lon"])])
    assert np.abs(ne - a[["x_raw", "y_raw"]].to_numpy(float)).max() < 1e-9
    # the surfacing at the end: the frontseat's own position steps by metres (its dead reckoning
    # reset to GPS); the position the guidance used never steps (the correction is blended in over
    # blend_s, the position flagged unreliable meanwhile, so freeze_unreliable holds the estimates)
    raw_step = np.hypot(np.diff(a["x_raw"]), np.diff(a["y_raw"]))
    step = np.hypot(np.diff(a["x"]), np.diff(a["y"]))
    dt = m.driver.period
    assert raw_step.max() > 3.0, raw_step.max()
    assert step.max() < 1.5 * m.speed * dt + 0.2, step.max()
    assert (a["nav_reason"] == "blending").sum() > 10
    # ... and freeze_unreliable (the field gains) held AFxTLOS's estimates: a step on an unreliable
    # position leaves alpha_hat, beta_hat of the next step unchanged, exactly
    tk, rel = a["tick"].to_numpy(), a["nav_reliable"].to_numpy()
    bh, ah = a["beta_hat"].to_numpy(), a["alpha_hat"].to_numpy()
    held = [i for i in range(len(a) - 1) if rel[i] == 0 and tk[i + 1] == tk[i] + 1]
    assert len(held) >= 10 and all(bh[i + 1] == bh[i] and ah[i + 1] == ah[i] for i in held), held
    gap = np.hypot(a["x"] - a["x_raw"], a["y"] - a["y_raw"])
    print(f"field mission through ROS, typical sensors: {len(a)} active cycles, gps/fix {n_fix}, used "
          f"{dict(fixes.value_counts())}, unreliable {int((a['nav_reliable'] == 0).sum())} cycles, "
          f"|filtered - frontseat| max {gap.max():.2f} m, step max {step.max():.2f} m (frontseat {raw_step.max():.2f} m), RMS y_e {le.loc['all', 'rmse_y_e']:.2f} m")
    assert g.proc.poll() is None  # the guidance node keeps running until stopped
    assert g.stop() == 0


def test_stopped_guidance_node_trips_guidance_stale_and_stops_the_vehicle(tmp_path, nodes, frontseat):
    fs = frontseat("--lockstep", "--current", "0.2")
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms", action='"stop"', exit_after_s="2.0")
    g, c = _start_pair(nodes, tmp_path, fs, mission, "-p", "reply_timeout_s:=0.3", "-p", "guidance_timeout_s:=1.0",
                       ts="1")
    c.wait_for(r"ros comms: ready")
    log = tmp_path / "bs"
    t_end = time.monotonic() + 60
    while time.monotonic() < t_end:  # let it command for a while (> 40 active cycles)
        if (log / "cycles.csv").exists() and (log / "cycles.csv").read_text().count(",active,") > 40:
            break
        time.sleep(0.1)
    g.stop(signal.SIGKILL)
    rc = c.proc.wait(timeout=60)
    out = c.text()
    assert rc == 1, out
    run = load_run(log)
    trips = run.events_of("watchdog")
    assert len(trips) == 1 and trips[0]["reason"] == "guidance_stale" and trips[0]["action"] == "stop", trips
    cyc = run.cycles
    cmd = cyc.loc[cyc["cmd_heading"].notna()]
    assert trips[0]["tick"] - int(cmd["tick"].max()) == 1
    # the last answer (tick f) was held for guidance_timeout_s = 1.0 s (ticks f+1 .. f+5, same command),
    # and the first tick with older setpoints (f+6) tripped
    for col in ("cmd_heading", "y_e", "alpha_hat"):
        h = cmd[col].to_numpy()
        assert (h[-6:] == h[-1]).all() and h[-7] != h[-1], (col, h[-10:])
    assert (cyc.loc[cyc["tick"] >= trips[0]["tick"], "state"] == "tripped").all()
    raw = [l.split("\t") for l in (log / "raw.log").read_text().splitlines()]
    assert any(r[2] == ">" and r[3].startswith("$OMSTOP") for r in raw)
    time.sleep(0.5)
    ev = _fs_events(fs)
    assert [e for e in ev if e["event"] == "omstop"], ev[-5:]


def test_cut_link_trips_nav_timeout_and_the_frontseat_takes_over(tmp_path, nodes, frontseat):
    fs = frontseat("--lockstep", "--time-scale", "20", "--faults", "cut_at=60,cut_for=30")
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms", nav_timeout_s="2.0",
                            exit_after_s="6.0")
    g, c = _start_pair(nodes, tmp_path, fs, mission, "-p", "reply_timeout_s:=2.0")
    rc = c.proc.wait(timeout=120)
    out = c.text()
    assert rc == 1, out
    run = load_run(tmp_path / "bs")
    trip = run.events_of("watchdog")[0]
    assert trip["reason"] == "nav_timeout" and trip["action"] == "handback"
    cyc = run.cycles
    last_nav_tick = int(cyc.loc[cyc["nav_age"] == 0.0, "tick"].max())
    # the watchdog acted within one 0.2 s tick of the 2.0 s limit (whether the last $OSI of the cut
    # link was ingested on its tick or the next one depends on where the cut fell in the lockstep)
    assert 2.0 - 1e-9 <= (trip["tick"] - last_nav_tick) * 0.2 <= 2.2 + 1e-9
    raw = [l.split("\t") for l in (tmp_path / "bs" / "raw.log").read_text().splitlines()]
    assert not [r for r in raw if int(r[1]) >= trip["tick"] and r[2] == ">" and r[3].startswith(("$OMS", "$OMP"))]
    # the simulated frontseat runs on (time scale 20, possibly lagging on a loaded machine) until its
    # last command has expired
    t_end = time.monotonic() + 60
    while not [e for e in _fs_events(fs) if e["event"] == "command_expired"] and time.monotonic() < t_end:
        time.sleep(0.1)
    fs.stop()
    ev = _fs_events(fs)
    cut = [e for e in ev if e["event"] == "link_cut"][0]
    expired = [e for e in ev if e["event"] == "command_expired"][0]
    # handback: the frontseat resumed its own mission when the last command's 5 s timeout ran out
    assert 0.0 < expired["t"] - cut["t"] <= 5.0 + 0.2
