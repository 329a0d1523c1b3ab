"""The guidance node's navigation filter (mission ``[navigation] filter = true``), real rclpy, two processes.

A test publisher sends odometry (a kinematic vehicle at 1.5 m/s taking each published heading and
pitch, starting 5 m east of the path and 1 m below it, its DVL velocities exact) and ``gps/fix`` fixes (``sensor_msgs/NavSatFix``, WGS-84):
one a second for the first 10 s (the surface), none for 50 s, then a fix 8 m east of the dead
reckoning (the surfacing jump), later an impossible fix 5 km away and a fix with ``STATUS_NO_FIX``
(and one surface fix stamped ahead of its odometry, which the node uses one step later).
Every step is compared with the library's own objects fed the same inputs: the backseat's
:class:`~auvguide.navigation.aiding.NavAiding` for the position, the ``GuidanceRunner`` with
``nav_reliable`` and the backseat's saturation rule for the command (both to 1e-9). Then:
(a) the jump's correction is blended in (the published position never steps by it) and the
impossible fix is rejected (the diagnostics say so), the fix converted with the mission's exact
local tangent plane; (b) with ``freeze_unreliable`` the published ``alpha_hat``/``beta_hat`` hold
exactly while the position is unreliable, and adapt otherwise.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from tests.ros.conftest import mission_text

pytestmark = pytest.mark.ros

NAV = """
filter = true
sigma_gps_m = 2.5
gate_chi2 = 13.82
blend_s = 20.0
blend_hold_m = 1.5
reject_hold_s = 10.0
max_sigma_m = 20.0
"""
U = 1.5
Y_OFF, Z0 = 5.0, 6.0  # starts 5 m east of the path (north along y = 0, depth 5 m), 1 m below it
SURFACE_FIXES = range(0, 51, 5)  # steps (5 Hz): one fix a second for the first 10 s
K_JUMP, JUMP_E = 300, 8.0  # t = 60 s: a fix 8 m east of the dead reckoning
K_BAD, BAD_NE = 450, (3000.0, 4000.0)  # t = 90 s: a fix 5 km away
K_NOFIX = 470  # a fix with STATUS_NO_FIX (ignored)
K_AHEAD = 25  # a surface fix stamped 1 s after its odometry (a clock ahead): used one step later
N_STEPS = 530


def test_gps_jump_blended_impossible_fix_rejected_estimates_held(tmp_path, nodes, test_node):
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import NavSatFix
    from std_msgs.msg import Float64

    from auvguide.backseat.geodesy import LocalFrame
    from auvguide.backseat.mission import load_mission
    from auvguide.core.angles import wrap_scalar
    from auvguide.guidance.runner import GuidanceRunner
    from auvguide.navigation.aiding import NavAiding
    from auvguide.ros import frames
    from auvguide.ros.common import SETPOINT_TOPICS, TOPIC_DIAGNOSTICS, TOPIC_GPS_FIX, navsatfix_msg, odometry_msg
    from auvguide.ros.guidance_node import diag_values

    path = tmp_path / "m.toml"
    path.write_text(mission_text([(0.0, 0.0, 5.0), (1000.0, 0.0, 5.0)], law="afxtlos", navigation=NAV))
    mission = load_mission(path)
    assert mission.navigation.filter and mission.geodesy == "ltp"
    frame = mission.frame
    g = nodes("guidance", "guidance", "--mission", str(path))
    g.wait_for("ros guidance: ready")
    for t in SETPOINT_TOPICS:
        test_node.subscribe(t, Float64)
    test_node.subscribe(TOPIC_DIAGNOSTICS, DiagnosticArray)
    pub = test_node.publisher("odometry", Odometry)
    pub_fix = test_node.publisher(TOPIC_GPS_FIX, NavSatFix)
    test_node.wait_matched(pub)
    test_node.wait_matched(pub_fix)
    for t in (*SETPOINT_TOPICS, TOPIC_DIAGNOSTICS):
        while test_node.node.count_publishers(t) < 1:
            test_node.wait(lambda: False, timeout=0.05)

    def last_counts():
        with test_node.cond:
            ds = [diag_values(m) for _, m in test_node.received[TOPIC_DIAGNOSTICS]]
        return ds[-1] if ds else {}

    # the node's fix subscription matched both ways: NO_FIX probes until its diagnostics count one
    # (a reliable message sent before the subscriber has matched the writer can be lost)
    t_end = time.monotonic() + 30
    while last_counts().get("fixes_received", 0) < 1:
        assert time.monotonic() < t_end, "the guidance node never received a gps/fix"
        pub_fix.publish(navsatfix_msg(1, 0.0, 0.0, valid=False))
        time.sleep(0.1)
    time.sleep(0.3)  # probes still in flight arrive
    probes = last_counts()["fixes_received"]
    assert last_counts()["fixes_ignored"] == probes and "odom_stamp_ns" not in last_counts()

    law, params = mission.make_law("afxtlos")
    assert params.freeze_unreliable
    ref = GuidanceRunner(law, mission.waypoints_ned(), mission.make_policy(), params=params)
    aid = NavAiding(mission.navigation.params, mission.driver.period)
    dt = mission.driver.period
    sent: dict[int, tuple[float, float]] = {}  # fix stamp -> (lat, lon)
    sat = (False, False)
    rows = []
    x, y, z = 0.0, Y_OFF, Z0
    psi = theta = 0.0
    for k in range(N_STEPS):
        stamp = 5_000_000 + k
        fix = None
        if k in SURFACE_FIXES:
            fix = frame.to_geodetic(x, y)
        elif k == K_JUMP:
            fix = frame.to_geodetic(x, y + JUMP_E)
        elif k == K_BAD:
            fix = frame.to_geodetic(*BAD_NE)
        if fix is not None or k == K_NOFIX:
            lat, lon = fix if fix is not None else frame.to_geodetic(x, y)
            fstamp = stamp + (1_000_000_000 if k == K_AHEAD else 0)
            pub_fix.publish(navsatfix_msg(fstamp, lat, lon, valid=fix is not None))
            sent[fstamp] = (lat, lon)
            time.sleep(0.05)  # the fix goes first (a late one is used by the next step, named in its diagnostics)
        n0 = {t: len(test_node.received[t]) for t in (*SETPOINT_TOPICS, TOPIC_DIAGNOSTICS)}
        pub.publish(odometry_msg(stamp, x, y, z, 0.0, theta, psi, U, 0.0, 0.0))

        def answer():
            if not all(len(test_node.received[t]) > n0[t] for t in SETPOINT_TOPICS):
                return None
            for _, m in test_node.received[TOPIC_DIAGNOSTICS][n0[TOPIC_DIAGNOSTICS]:]:
                dv = diag_values(m)
                if dv.get("odom_stamp_ns") == stamp:
                    return dv
            return None

        assert test_node.wait(lambda: answer() is not None, timeout=10.0), f"no answer to odometry {k}"
        d = answer()
        got = {t: test_node.received[t][n0[t]][1].data for t in SETPOINT_TOPICS}
        assert d["watchdog"] == "ok" and d["nav_filter"] == "on", d
        # the library's objects on the same inputs: the fix the node used at this step (if any)
        gps = None
        if "gps_stamp_ns" in d:
            gps = frame.to_ne(*sent[int(d["gps_stamp_ns"])])
            assert (d["gps_north"], d["gps_east"]) == gps  # the mission's LocalFrame, exactly
        a = aid.step((x, y), (U, 0.0, 0.0), (0.0, theta, psi), gps)
        assert abs(d["x"] - a.x) < 1e-9 and abs(d["y"] - a.y) < 1e-9, (k, d["x"], a.x, d["y"], a.y)
        assert (d["x_raw"], d["y_raw"]) == (x, y)
        assert d["nav_reliable"] == int(a.quality.reliable) and d["nav_reason"] == a.quality.reason, (k, d)
        assert abs(d["nav_offset"] - a.quality.offset_m) < 1e-9 and abs(d["nav_sigma"] - a.quality.sigma_m) < 1e-9
        assert d.get("gps_fix") == (("start" if gps is not None else None) if a.fix is None else
                                    "accepted" if a.fix.accepted else "rejected"), (k, d)
        out = ref.update((a.x, a.y, z), dt, crab=None, nav_reliable=a.quality.reliable, saturated=sat)
        assert (d["sat_h"], d["sat_v"]) == (int(sat[0]), int(sat[1]))
        sat = (False, abs(out.command.theta_d) >= mission.driver.max_pitch)
        err = [abs(wrap_scalar(got["guidance/heading"] - frames.yaw_enu_from_ned(out.command.psi_d))),
               abs(got["guidance/pitch"] + out.command.theta_d),
               abs(d["y_e"] - out.diagnostics.y_e), abs(d["z_e"] - out.diagnostics.z_e),
               abs(d["alpha_hat"] - out.diagnostics.alpha_hat), abs(d["beta_hat"] - out.diagnostics.beta_hat)]
        assert max(err) < 1e-9, (k, err)
        assert d["_level"] == (0 if a.quality.reliable else 1), d  # OK, or WARN while unreliable
        rows.append(d)
        # the vehicle takes the published attitude for one step (through the water, no current: the
        # frontseat's position is its dead reckoning)
        psi = frames.psi_ned_from_enu(got["guidance/heading"])
        theta = frames.theta_frd_from_flu(got["guidance/pitch"])
        x += dt * U * math.cos(theta) * math.cos(psi)
        y += dt * U * math.cos(theta) * math.sin(psi)
        z -= dt * U * math.sin(theta)

    pos = np.array([[r["x"], r["y"]] for r in rows])
    raw = np.array([[r["x_raw"], r["y_raw"]] for r in rows])
    rel = np.array([r["nav_reliable"] for r in rows])
    reason = [r["nav_reason"] for r in rows]
    fixes = {k: r for k, r in enumerate(rows) if "gps_fix" in r}
    # the first fix starts the filter (or, had it come after the first odometry, is the first fix of step 1)
    assert rows[0].get("gps_fix") == "start" or (1 in fixes and fixes[1]["gps_fix"] == "accepted"), sorted(fixes)
    # the fix stamped ahead: passed by the step that first saw it, used by the next
    ahead = [k for k, r in fixes.items() if r["gps_stamp_ns"] == 5_000_000 + K_AHEAD + 1_000_000_000]
    assert len(ahead) == 1 and ahead[0] in (K_AHEAD + 1, K_AHEAD + 2) and K_AHEAD not in fixes, sorted(fixes)
    assert len(fixes) == len(SURFACE_FIXES) + 2, sorted(fixes)  # the NO_FIX one was not used
    assert rows[-1]["fixes_ignored"] == probes + 1 and rows[-1]["fixes_received"] == probes + len(SURFACE_FIXES) + 3
    # (a) the jump: accepted, its correction (metres) taken out of the output and let in over blend_s
    kj = max(k for k in fixes if k < K_BAD)
    assert K_JUMP <= kj <= K_JUMP + 1 and fixes[kj]["gps_fix"] == "accepted"
    dp = rows[kj]["nav_offset"]
    assert dp > 2.0, dp
    step = np.abs(np.diff(pos, axis=0) - np.diff(raw, axis=0)).max(axis=1)  # output motion beyond the DR's
    # never a step: at most dp dt / blend_s (4.5 cm) plus the velocity correction's c dt per step
    assert step.max() < 0.1 < dp / 20, (step.max(), dp)
    assert step[kj - 1] <= dp * dt / 20.0 + 0.02
    assert all(reason[k] == "blending" for k in range(kj, kj + 95))  # unreliable while it is blended in
    assert rel[kj - 1] == 1 and rel[kj + 101: K_BAD].all()  # reliable again when blend_s has passed
    assert rows[kj + 101]["nav_offset"] == 0.0
    east = pos[kj + 101, 1] - raw[kj + 101, 1]
    assert east > 0.8 * dp, (east, dp)  # the correction is in: the output moved east towards the fix
    # (a) the impossible fix: rejected, the diagnostics say so, the position does not move
    kb = max(fixes)
    assert K_BAD <= kb <= K_BAD + 1 and fixes[kb]["gps_fix"] == "rejected" and fixes[kb]["gps_nis"] > 13.82
    assert all(reason[k] == "rejected_fix" for k in range(kb, kb + 49)) and not rel[kb: kb + 49].any()
    assert step[kb - 1] < 0.02
    # geodesy: the exact local tangent plane of the backseat (flat earth would be off by metres at 5 km)
    lat, lon = sent[int(fixes[kb]["gps_stamp_ns"])]
    ltp = LocalFrame(frame.lat0_deg, frame.lon0_deg, projection="ltp").to_ne(lat, lon)
    flat = LocalFrame(frame.lat0_deg, frame.lon0_deg, projection="flat-earth").to_ne(lat, lon)
    assert (fixes[kb]["gps_north"], fixes[kb]["gps_east"]) == ltp
    assert abs(ltp[0] - BAD_NE[0]) < 1e-6 and abs(ltp[1] - BAD_NE[1]) < 1e-6
    assert math.hypot(flat[0] - ltp[0], flat[1] - ltp[1]) > 0.5
    # (b) freeze_unreliable: a step on an unreliable position does not update the estimates (the
    # diagnostics report the estimates a step used, so step k + 1 shows what step k left), exactly;
    # a step on a reliable one adapts them
    ah = np.array([r["alpha_hat"] for r in rows])
    bh = np.array([r["beta_hat"] for r in rows])
    held = np.flatnonzero(rel[:-1] == 0)
    assert len(held) >= 140, len(held)
    bad = [(int(k), reason[k], bh[k + 1] - bh[k], ah[k + 1] - ah[k]) for k in held
           if bh[k + 1] != bh[k] or ah[k + 1] != ah[k]]
    assert not bad, bad[:10]
    moving = np.flatnonzero(rel[:-1] == 1)
    frac = (bh[moving + 1] != bh[moving]).mean(), (ah[moving + 1] != ah[moving]).mean()
    assert min(frac) > 0.9, frac
    print(f"jump correction {dp:.2f} m, worst output step beyond the dead reckoning {step.max() * 100:.2f} cm; "
          f"{len(held)} steps held")


def test_saturation_inputs_follow_the_backseat_rule(tmp_path):
    """``saturated`` for the next step: the commanded pitch at ``max_pitch``; in an ``omp`` run a fin
    at ``fin_max`` in the newest ``frontseat/status`` (a real node in this process, fed real messages)."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    from auvguide.ros.guidance_node import GuidanceNode

    def status(**kv):
        st = DiagnosticStatus(name="auvguide/frontseat", values=[
            KeyValue(key=k, value=repr(v) if isinstance(v, float) else str(v)) for k, v in kv.items()])
        return DiagnosticArray(status=[st])

    path = tmp_path / "m.toml"
    path.write_text(mission_text([(0.0, 0.0, 5.0), (600.0, 0.0, 5.0)], mode="omp", navigation=NAV))
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    node = None
    try:
        node = GuidanceNode(str(path), context=ctx)
        mp, fm = node.mission.driver.max_pitch, node.mission.omp.fin_max
        assert node._saturation(0.99 * mp) == (False, False)
        assert node._saturation(-mp) == (False, True) and node._saturation(mp) == (False, True)
        node._on_status(status(cmd_mode="omp", delta_r=fm, delta_s=0.1 * fm))
        assert node._saturation(0.0) == (True, False)
        node._on_status(status(cmd_mode="omp", delta_r=-0.5 * fm, delta_s=-fm))
        assert node._saturation(0.0) == (False, True)
        node._on_status(status(cmd_mode="omp", delta_r=-fm, delta_s=fm))
        assert node._saturation(0.0) == (True, True)
        node._on_status(status(cmd_mode="oms", delta_r=fm, delta_s=fm))  # fins not commanded by the backseat
        assert node._saturation(0.0) == (False, False)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.shutdown(context=ctx)
