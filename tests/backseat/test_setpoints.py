"""The setpoint-source seam: a source other than the in-process guidance drives the real driver
against the simulated frontseat (its own process, real socket); a ``SetpointFault`` trips the watchdog
with the source's reason and the safe action reaches the frontseat."""

from __future__ import annotations

import math

import pytest

from auvguide.analysis.backseat_logs import load_run
from auvguide.backseat.driver import BackseatDriver, SetpointFault, Setpoints
from auvguide.backseat.iver import OMS, parse
from auvguide.backseat.logs import RunLog
from auvguide.backseat.mission import load_mission
from auvguide.backseat.transport import Link
from tests.backseat.conftest import raw_lines, write_mission


class ScriptedSource:
    """Fixed setpoints (east, 1.5 m, 1 m/s) for ``n_ok`` ticks, then the source goes stale."""

    name = "scripted"
    needs_crab = False

    def __init__(self, n_ok: int):
        self.n_ok = n_ok
        self.calls = 0

    def setpoints(self, sol, tick, dt):
        self.calls += 1
        if self.calls > self.n_ok:
            raise SetpointFault("guidance_stale", "no setpoint for 1.0 s")
        return Setpoints(psi_d=math.pi / 2, theta_d=0.0, speed=1.0, depth_d=1.5, k_active=0,
                         diagnostics={"y_e": 0.25, "z_e": -0.5})


@pytest.mark.slow
def test_external_source_commands_and_its_fault_trips_the_safe_action(tmp_path, frontseat):
    fs = frontseat("--lockstep", "--time-scale", "20")
    mission = load_mission(write_mission(tmp_path / "m.toml", law="los", mode="oms", action='"stop"',
                                         exit_after_s="1.0"))
    log_dir = tmp_path / "bs"
    log = RunLog(log_dir, fsync=False)
    link = Link(fs.url, reconnect_interval_s=0.1)
    src = ScriptedSource(25)
    try:
        drv = BackseatDriver(mission, link, log, setpoint_source=src, time_scale=20, lockstep=True)
        out = drv.run()
    finally:
        link.close()
        log.close()
    assert (out.status, out.reason) == ("watchdog", "guidance_stale")
    run = load_run(log_dir)
    assert run.events_of("start")[0]["law"] == "scripted"
    trip = run.events_of("watchdog")[0]
    assert trip["reason"] == "guidance_stale" and trip["detail"] == "no setpoint for 1.0 s"
    c = run.cycles
    active = c[c["state"] == "active"]
    assert len(active) == 25
    assert (active["y_e"] == 0.25).all() and (active["cmd_depth"] == 1.5).all()
    sent = [r for r in raw_lines(log_dir) if r[2] == ">" and r[3].split(",")[0] == "$OMS"]
    assert len(sent) == 25
    for r in sent:
        m = parse(r[3].encode())
        assert isinstance(m, OMS) and (m.heading_deg, m.depth) == (90.0, 1.5)
        assert m.speed_kn == pytest.approx(1.0 / (1852 / 3600), abs=0.006)
    # the stop reached the frontseat
    assert [e for e in fs.events() if e["event"] == "omstop"]
