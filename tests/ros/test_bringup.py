"""(4) The bag written by ``auvguide ros bringup`` read back by ``auvguide analyze``: the same per-leg
tables as the backseat log of the same run; a ROS 1 copy of the bag gives the same tables."""

from __future__ import annotations

import signal
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from auvguide.analysis.backseat_logs import crab_comparison, leg_errors, load_run
from tests.backseat.conftest import Frontseat, write_mission
from tests.ros.conftest import PY, child_env

pytestmark = pytest.mark.ros


def _to_ros1(src, dst):
    """Re-write every message of a ROS 2 bag as a ROS 1 bag (the paper's field system was ROS 1)."""
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    ros1 = get_typestore(Stores.ROS1_NOETIC)
    with AnyReader([src]) as r, Writer(dst) as w:
        conns = {}
        for c in r.connections:
            conns[c.id] = w.add_connection(c.topic, c.msgtype, typestore=ros1)
        for c, t, raw in r.messages():
            msg = r.deserialize(raw, c.msgtype)
            w.write(conns[c.id], t, ros1.serialize_ros1(_convert(msg, ros1, c.msgtype), c.msgtype))


def _convert(msg, store, msgtype):
    """A ROS 2 message object as the ROS 1 type of the same name (headers gain ``seq``)."""
    import dataclasses

    cls = store.types[msgtype]
    kw = {}
    for f in dataclasses.fields(cls):
        if f.name == "seq":
            kw[f.name] = 0
            continue
        v = getattr(msg, f.name)
        if dataclasses.is_dataclass(v):
            kw[f.name] = _convert(v, store, v.__msgtype__)
        elif isinstance(v, list) and v and dataclasses.is_dataclass(v[0]):
            kw[f.name] = [_convert(e, store, e.__msgtype__) for e in v]
        else:
            kw[f.name] = v
    return cls(**kw)


def test_bringup_bag_read_back_by_analyze(tmp_path):
    fs = Frontseat(tmp_path, "--lockstep", "--current", "0.1")
    try:
        mission = write_mission(tmp_path / "m.toml", law="afxtlos", mode="oms")
        bag, log = tmp_path / "run.bag2", tmp_path / "bslog"
        r = subprocess.run(PY + ["ros", "bringup", "--mission", str(mission), "--port", fs.url, "--bag", str(bag),
                                 "--log", str(log), "--lockstep"], capture_output=True, text=True, timeout=170,
                           env=child_env(tmp_path))
    finally:
        fs.stop()
    assert r.returncode == 0, r.stdout + r.stderr
    assert (bag / "metadata.yaml").exists() and list(bag.glob("*.mcap"))
    assert not (tmp_path / "run.bag2.partial").exists()
    # the CLI reads the bag and prints the per-leg tables, and writes them as CSV
    out = subprocess.run(PY + ["analyze", str(bag), str(log), "--csv", str(tmp_path / "legs.csv")],
                         capture_output=True, text=True, timeout=120, env=child_env(tmp_path))
    assert out.returncode == 0, out.stdout + out.stderr
    assert "errors against the plan" in out.stdout and "crab angles vs measured" in out.stdout
    legs = pd.read_csv(tmp_path / "legs.csv", dtype={"leg": str, "run": str})
    from_bag = legs[legs["run"] == bag.name].set_index("leg")  # runs are named by their path's last part
    from_log = legs[legs["run"] == log.name].set_index("leg")
    assert list(from_bag.index) == ["0", "1", "2", "all"] and list(from_log.index) == list(from_bag.index)
    cols = ["n", "duration_s", "mean_h_m", "rms_h_m", "mean_v_m", "rms_v_m"]
    # the bag and the backseat log of the same run give the same tables
    assert np.allclose(from_bag[cols].to_numpy(float), from_log[cols].to_numpy(float), rtol=1e-9, atol=1e-12)
    # ... and a ROS 1 bag with the same messages too
    from auvguide.analysis.rosbag import is_bag, load_bag

    # the mission's filter ran in the guidance node on the fixes forwarded on gps/fix; bag rows carry
    # the position the driver logged (filtered), as cycles.csv does
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as rd:
        n_fix = sum(c.msgcount for c in rd.connections if c.topic == "/gps/fix")
    assert n_fix >= 10, n_fix
    rb, rl = load_bag(bag).active, load_run(log).active
    assert len(rb) == len(rl) and (rl["gps_fix"] == "accepted").sum() >= 5
    assert np.allclose(rb[["x", "y", "x_raw", "y_raw"]].to_numpy(float), rl[["x", "y", "x_raw", "y_raw"]].to_numpy(float),
                       rtol=0, atol=1e-12, equal_nan=True)  # NaN x_raw: a cycle with held setpoints
    assert (np.hypot(rl["x"] - rl["x_raw"], rl["y"] - rl["y_raw"]) > 0).any()
    ros1 = tmp_path / "run.bag"
    _to_ros1(bag, ros1)
    assert is_bag(ros1) and is_bag(bag) and not is_bag(log)
    run1 = load_bag(ros1)
    le1, le_log = leg_errors(run1), leg_errors(load_run(log))
    assert np.allclose(le1.to_numpy(float), le_log.to_numpy(float), rtol=1e-9, equal_nan=True)
    cc1, cc_log = crab_comparison(run1), crab_comparison(load_run(log))
    assert np.allclose(cc1.to_numpy(float), cc_log.to_numpy(float), rtol=1e-9, atol=1e-12, equal_nan=True)
    assert [e["event"] for e in run1.events] == ["completed", "end"] and run1.meta["law"] == "afxtlos"


def test_bringup_refuses_an_existing_bag_before_starting(tmp_path):
    bag = tmp_path / "exists"
    bag.mkdir()
    mission = write_mission(tmp_path / "m.toml")
    r = subprocess.run(PY + ["ros", "bringup", "--mission", str(mission), "--port", "socket://127.0.0.1:9",
                             "--bag", str(bag)], capture_output=True, text=True, timeout=120, env=child_env(tmp_path))
    assert r.returncode == 2, r.stdout + r.stderr
    assert r.stderr.strip().splitlines() == [f"auvguide: error: --bag: {bag} already exists (a bag is never written over)"]
    assert list(bag.iterdir()) == []


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_bringup_stops_both_nodes_on_a_signal_and_keeps_a_whole_bag(tmp_path, sig):
    import os
    import re
    import time

    from auvguide.analysis.rosbag import load_bag

    fs = Frontseat(tmp_path, "--lockstep")
    bag, log = tmp_path / "b", tmp_path / "bslog"
    out = open(tmp_path / "bringup.out", "w")
    try:
        mission = write_mission(tmp_path / "m.toml", law="alos", mode="oms", action='"surface"')
        p = subprocess.Popen(PY + ["ros", "bringup", "--mission", str(mission), "--port", fs.url, "--bag", str(bag),
                                   "--log", str(log), "--lockstep"], stdout=out, stderr=subprocess.STDOUT,
                             env=child_env(tmp_path))
        t_end = time.monotonic() + 120
        while time.monotonic() < t_end:
            if (log / "cycles.csv").exists() and (log / "cycles.csv").read_text().count(",active,") > 20:
                break
            assert p.poll() is None, (tmp_path / "bringup.out").read_text()
            time.sleep(0.1)
        p.send_signal(sig)
        rc = p.wait(timeout=60)
    finally:
        out.close()
        fs.stop()
    text = (tmp_path / "bringup.out").read_text()
    assert rc == 128 + sig, text
    pids = [int(v) for v in re.search(r"guidance pid (\d+), comms pid (\d+)", text).groups()]
    for pid in pids:  # both children ended (and were reaped)
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    assert f"ros guidance: stopped by signal {int(signal.SIGTERM)}" in text
    run = load_run(log)
    end = run.events_of("end")[-1]
    assert end["status"] == "interrupted" and end["reason"] == signal.Signals(sig).name
    b = load_bag(bag)
    assert b.cycles["state"].iloc[-1] == "stopped" and b.events[-1]["status"] == "interrupted"
    # every recorded cycle is in the backseat log (the bag was closed after the last one)
    assert len(b.cycles) == len(run.cycles)
