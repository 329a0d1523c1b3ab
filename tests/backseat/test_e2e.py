"""End to end over a real socket between two processes (simulated frontseat and backseat driver).

The paper's field mission shape: surface start, two waypoints at 2 m depth, surface end, legs of
100 m, the gains of the paper's field table (``auvguide backseat example-config``). Lockstep pacing
(the frontseat advances one 0.2 s period per ``$OSD``) makes the runs independent of machine load.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from auvguide.analysis.backseat_logs import crab_comparison, leg_errors, load_run
from tests.backseat.conftest import run_backseat, write_mission

LAWS = ["los", "ilos", "alos", "fxtlos", "afxtlos", "tvld-afxtlos"]


def _events(path):
    return [json.loads(l) for l in path.read_text().splitlines() if l.strip()]


#: RMSE of y_e over the whole mission (m), measured on this mission (current 0.1 m/s, lockstep at 20x)
RMSE_Y_E = {
    ("los", "oms"): 5.23, ("los", "omp"): 7.22, ("ilos", "oms"): 5.34, ("ilos", "omp"): 6.81,
    ("alos", "oms"): 6.33, ("alos", "omp"): 6.29, ("fxtlos", "oms"): 4.41, ("fxtlos", "omp"): 5.78,
    ("afxtlos", "oms"): 4.48, ("afxtlos", "omp"): 4.72, ("tvld-afxtlos", "oms"): 4.56, ("tvld-afxtlos", "omp"): 4.74,
}


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["oms", "omp"])
@pytest.mark.parametrize("law", LAWS)
def test_field_mission_completes(tmp_path, frontseat, law, mode):
    fs = frontseat("--lockstep", "--time-scale", "20", "--current", "0.1")
    mission = write_mission(tmp_path / "m.toml", law=law, mode=mode)
    res = run_backseat(fs.url, mission, tmp_path / "bs", "--lockstep", "--time-scale", "20")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "completed" in res.stdout
    run = load_run(tmp_path / "bs")
    assert run.meta["law"] == law and run.meta["mode"] == mode
    c = run.cycles
    # every cycle logged once, ticks consecutive, fixed 0.2 s period
    assert (np.diff(c["tick"]) == 1).all()
    assert np.allclose(np.diff(c["t"]), 0.2)
    a = run.active
    assert set(a["k_active"].astype(int)) == {0, 1, 2}
    assert a["watchdog"].max() == 0
    # the vehicle went to 2 m and came back to the surface
    assert a["z"].max() > 1.8 and c["z"].iloc[-1] < 1.0
    end = c.iloc[-1]
    wp = np.array(run.meta["waypoints_ned"])
    assert np.hypot(end["x"] - wp[-1, 0], end["y"] - wp[-1, 1]) < 10.0
    le = leg_errors(run)
    # pinned to what the run gives (lockstep: deterministic up to a lockstep timeout on a loaded machine);
    # a wrong sign or gain in the backseat path moves these by far more than the tolerance
    y_ref, z_max = RMSE_Y_E[(law, mode)], 0.15
    assert le.loc["all", "rmse_y_e"] == pytest.approx(y_ref, rel=0.12), le.loc["all", "rmse_y_e"]
    assert le.loc["all", "rmse_z_e"] < z_max, le.loc["all", "rmse_z_e"]
    # commands were sent every tick while active, in the requested mode
    sent = [l.split("\t")[3] for l in (tmp_path / "bs" / "raw.log").read_text().splitlines() if l.split("\t")[2] == ">"]
    n_cmd = sum(s.startswith("$OMS" if mode == "oms" else "$OMP") for s in sent)
    assert n_cmd >= len(a) - 2
    # the frontseat obeyed the backseat the whole time (no command expired while active)
    fs_events = _events(fs.log / "frontseat_events.jsonl")
    assert [e for e in fs_events if e["event"] == "servo_mode"][0]["source"] == mode
    t_done = [e for e in run.events if e["event"] == "completed"][0]["t"]
    assert not [e for e in fs_events if e["event"] == "command_expired" and e["t"] < t_done]
    if law in ("alos", "afxtlos", "tvld-afxtlos"):
        cc = crab_comparison(run)
        assert np.isfinite(cc.loc["all", "rmse_beta_hat"])


@pytest.mark.slow
def test_ten_percent_corrupted_lines_still_complete_and_are_counted(tmp_path, frontseat):
    fs = frontseat("--lockstep", "--time-scale", "20", "--current", "0.1", "--faults", "corrupt=0.1,seed=3")
    mission = write_mission(tmp_path / "m.toml", law="tvld-afxtlos", mode="oms")
    res = run_backseat(fs.url, mission, tmp_path / "bs", "--lockstep", "--time-scale", "20")
    assert res.returncode == 0, res.stdout + res.stderr
    fs_out = fs.stop()
    corrupted = int(fs_out.split("corrupted ")[1].split(",")[0])
    lines_out = int(fs_out.split("lines_out ")[1].split(",")[0])
    assert 0.07 < corrupted / lines_out < 0.13
    run = load_run(tmp_path / "bs")
    end = run.events_of("end")[-1]
    rejected = sum(end["garbage"].values())
    # every corruption of the simulator is rejected by the backseat, by its reason
    # (a truncation can occasionally cut the line after its last field: still rejected, as 'truncated')
    assert rejected >= 0.95 * corrupted
    assert rejected <= corrupted
    assert {"checksum", "truncated", "non_ascii", "unknown_id", "absurd"} <= set(end["garbage"])
    raw_rejected = sum(1 for l in (tmp_path / "bs" / "raw.log").read_text().splitlines() if l.split("\t")[2] == "!")
    assert raw_rejected == rejected
    assert run.cycles["garbage"].iloc[-1] == rejected


@pytest.mark.slow
def test_cut_link_trips_watchdog_within_limit_and_frontseat_takes_over(tmp_path, frontseat):
    fs = frontseat("--lockstep", "--time-scale", "20", "--faults", "cut_at=60,cut_for=40")
    mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms", nav_timeout_s="2.0",
                            exit_after_s="8.0")
    res = run_backseat(fs.url, mission, tmp_path / "bs", "--lockstep", "--time-scale", "20", "--reconnect-s", "0.1")
    assert res.returncode == 1, res.stdout + res.stderr
    assert "watchdog" in res.stdout
    run = load_run(tmp_path / "bs")
    trip = run.events_of("watchdog")[0]
    assert trip["reason"] == "nav_timeout" and trip["action"] == "handback"
    c = run.cycles
    last_nav_tick = int(c.loc[c["nav_age"] == 0.0, "tick"].max())
    # the watchdog acted on the first tick whose navigation was older than the 2.0 s limit
    assert (trip["tick"] - last_nav_tick) * 0.2 == pytest.approx(2.2)
    assert run.events_of("link_lost")
    # after the trip the driver sent no motion command
    raw = [l.split("\t") for l in (tmp_path / "bs" / "raw.log").read_text().splitlines()]
    after = [r for r in raw if int(r[1]) >= trip["tick"] and r[2] == ">" and r[3].startswith(("$OMS", "$OMP"))]
    assert after == []
    fs_out = fs.stop()
    ev = [json.loads(l) for l in (fs.log / "frontseat_events.jsonl").read_text().splitlines()]
    cut = [e for e in ev if e["event"] == "link_cut"][0]
    expired = [e for e in ev if e["event"] == "command_expired"][0]
    # the frontseat resumed its own mission when the last command's 5 s timeout ran out
    assert 0.0 < expired["t"] - cut["t"] <= 5.0 + 0.2
    assert "expired 1" in fs_out


@pytest.mark.slow
def test_latency_drops_dead_reckoning_drift_and_gps_jump(tmp_path, frontseat):
    fs = frontseat("--lockstep", "--time-scale", "20", "--current", "0.1", "--faults",
                   "latency=0.4,drop=0.05,dr_drift=0.05,dr_dir_deg=90,gps_jump=6,seed=5")
    mission = write_mission(tmp_path / "m.toml", law="tvld-afxtlos", mode="oms")
    res = run_backseat(fs.url, mission, tmp_path / "bs", "--lockstep", "--time-scale", "20")
    assert res.returncode == 0, res.stdout + res.stderr
    fs_out = fs.stop()
    assert int(fs_out.split("dropped ")[1].split(",")[0]) > 0
    ev = [json.loads(l) for l in (fs.log / "frontseat_events.jsonl").read_text().splitlines()]
    fix = [e for e in ev if e["event"] == "gps_fix"][0]
    # drift accumulated east at 0.05 m/s while submerged, removed at the first fix on the surface
    assert fix["dr_error"][0] == pytest.approx(0.0, abs=1e-6) and fix["dr_error"][1] > 2.0
    run = load_run(tmp_path / "bs")
    c = run.cycles.dropna(subset=["y"])
    # the backseat saw the position jump (drift removed + degraded fix): far more than 0.2 s of motion;
    # the example mission's navigation filter (docs/navigation.md) spreads it, so look at the frontseat's
    # position as received (x_raw, y_raw) and check that the guidance's position did not step
    step = np.hypot(np.diff(c["x_raw"]), np.diff(c["y_raw"]))
    assert step.max() > 3.0
    assert np.hypot(np.diff(c["x"]), np.diff(c["y"])).max() < 1.0
    assert run.events_of("watchdog") == []
