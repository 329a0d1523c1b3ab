"""(1) The guidance node against a test publisher driving a kinematic vehicle (real rclpy, two processes).

The mission has no ``[navigation]`` table: the odometry position goes to the law as it comes.

The vehicle follows each published command exactly (the paper's kinematic amplitude-phase model
with constant crab angles) along a straight path, starting 15 m to the side and 4 m above it. Every
published heading, pitch, depth and speed must equal the library's own law (a GuidanceRunner built
from the same mission, fed the same positions) to 1e-9 after the frame conversion, and the errors
must converge.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from tests.ros.conftest import mission_text

pytestmark = pytest.mark.ros

ALPHA, BETA = math.radians(2.0), math.radians(4.0)  # constant crab angles of the kinematic vehicle
U = 1.5


def _body_velocity(theta: float) -> tuple[float, float, float]:
    """FRD body velocities with crab angles (ALPHA, BETA) at phi = 0 (inverse of the paper's definitions)."""
    # alpha = atan2(w, u), U_v = sqrt(u^2 + w^2), beta = atan2(v, U_v cos(theta - alpha))
    U_v = U
    u, w = U_v * math.cos(ALPHA), U_v * math.sin(ALPHA)
    v = U_v * math.cos(theta - ALPHA) * math.tan(BETA)
    return u, v, w


@pytest.mark.parametrize("law", ["afxtlos", "fxtlos"])
def test_commands_equal_the_library_law_and_errors_converge(tmp_path, nodes, test_node, law):
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry
    from std_msgs.msg import Float64

    from auvguide.backseat.mission import load_mission
    from auvguide.core.angles import wrap_scalar
    from auvguide.guidance.runner import GuidanceRunner
    from auvguide.ros import frames
    from auvguide.ros.common import SETPOINT_TOPICS, TOPIC_DIAGNOSTICS, odometry_msg
    from auvguide.ros.guidance_node import diag_values
    from auvguide.vehicles.crab import crab_angles

    path = tmp_path / "m.toml"
    path.write_text(mission_text([(0.0, 0.0, 5.0), (600.0, 0.0, 5.0)], law=law))
    g = nodes("guidance", "guidance", "--mission", str(path))
    g.wait_for("ros guidance: ready")
    topics = [*SETPOINT_TOPICS, TOPIC_DIAGNOSTICS]
    for t in SETPOINT_TOPICS:
        test_node.subscribe(t, Float64)
    test_node.subscribe(TOPIC_DIAGNOSTICS, DiagnosticArray)
    pub = test_node.publisher("odometry", Odometry)
    test_node.wait_matched(pub)
    for t in topics:  # the node's publishers matched our subscriptions
        while test_node.node.count_publishers(t) < 1:
            test_node.wait(lambda: False, timeout=0.05)

    mission = load_mission(path)
    ref_law, ref_params = mission.make_law(law)
    ref = GuidanceRunner(ref_law, mission.waypoints_ned(), mission.make_policy(), params=ref_params)
    dt = mission.driver.period
    x, y, z, psi, theta = 0.0, 15.0, 1.0, 0.3, 0.0
    n_steps = 900  # 180 s at 5 Hz
    ye, ze, worst = [], [], 0.0
    sat, n_sat = (False, False), 0  # the backseat's saturation rule: the previous pitch command at max_pitch
    for k in range(n_steps):
        u, v, w = _body_velocity(theta)
        stamp = 1_000_000 + k
        n0 = {t: len(test_node.received[t]) for t in topics}
        pub.publish(odometry_msg(stamp, x, y, z, 0.0, theta, psi, u, v, w))
        def answer():
            # the step's diagnostics (the node's timer also publishes "waiting" diagnostics without a stamp)
            if not all(len(test_node.received[t]) > n0[t] for t in SETPOINT_TOPICS):
                return None
            for _, m in test_node.received[TOPIC_DIAGNOSTICS][n0[TOPIC_DIAGNOSTICS]:]:
                dv = diag_values(m)
                if dv.get("odom_stamp_ns") == stamp:
                    return dv
            return None

        ok = test_node.wait(lambda: answer() is not None, timeout=10.0)
        assert ok, f"no complete answer to odometry {k}"
        got = {t: test_node.received[t][n0[t]][1] for t in SETPOINT_TOPICS}
        d = answer()
        assert all(len(test_node.received[t]) == n0[t] + 1 for t in SETPOINT_TOPICS)  # one command per odometry
        assert d["odom_stamp_ns"] == stamp and d["watchdog"] == "ok", d
        # the library's law on the same inputs
        crab = crab_angles(u, v, w, 0.0, theta) if ref_law.needs_crab else None
        out = ref.update((x, y, z), dt, crab=crab, saturated=sat)
        assert (d["sat_h"], d["sat_v"]) == (int(sat[0]), int(sat[1])) and d["nav_filter"] == "off", d
        n_sat += sat[1]
        sat = (False, abs(out.command.theta_d) >= mission.driver.max_pitch)
        heading = got["guidance/heading"].data
        pitch = got["guidance/pitch"].data
        err = [abs(wrap_scalar(heading - frames.yaw_enu_from_ned(out.command.psi_d))),
               abs(pitch - (-out.command.theta_d)),
               abs(got["guidance/depth"].data - min(max(z - 10.0 * math.tan(out.command.theta_d), 0.0), 10.0)),
               abs(got["guidance/speed"].data - mission.speed),
               abs(d["y_e"] - out.diagnostics.y_e), abs(d["z_e"] - out.diagnostics.z_e),
               abs(d["alpha_hat"] - out.diagnostics.alpha_hat), abs(d["beta_hat"] - out.diagnostics.beta_hat)]
        worst = max(worst, *err)
        assert max(err) < 1e-9, (k, err)
        assert d["k_active"] == out.k_active
        ye.append(out.diagnostics.y_e)
        ze.append(out.diagnostics.z_e)
        # the vehicle takes the published attitude (back through the frames) for one step
        psi = frames.psi_ned_from_enu(heading)
        theta = frames.theta_frd_from_flu(pitch)
        U_h = U * math.cos(theta - ALPHA) * math.sqrt(1 + math.tan(BETA) ** 2)
        x += dt * U_h * math.cos(psi + BETA)
        y += dt * U_h * math.sin(psi + BETA)
        z += -dt * U * math.sin(theta - ALPHA)
    # the first steps (4 m above the path) command more than max_pitch: freeze_saturated held the
    # vertical estimate there, in the node and in the reference alike
    assert n_sat >= 1 if law == "afxtlos" else True
    ye, ze = np.abs(ye), np.abs(ze)
    assert ye[0] > 14.0 and ze[0] > 3.5
    # converged: the last 30 s within 0.3 m laterally and 0.2 m vertically, errors shrinking
    assert ye[-150:].max() < 0.3, ye[-150:].max()
    assert ze[-150:].max() < 0.2, ze[-150:].max()
    assert ye[300:450].max() < ye[:150].max()
    print(f"{law}: {n_steps} commands, worst |difference| to the library {worst:.2e}")


@pytest.mark.parametrize(("ros_args", "key"), [
    (["-p", "gains.Delta_h:=-1.0"], "gains.Delta_h"),
    (["-p", "gains.k1:=fast"], "gains.k1"),
])
def test_bad_parameters_are_refused_with_one_line(tmp_path, ros_args, key):
    import subprocess

    from tests.ros.conftest import PY, child_env

    path = tmp_path / "m.toml"
    path.write_text(mission_text([(0.0, 0.0, 5.0), (600.0, 0.0, 5.0)]))
    r = subprocess.run(PY + ["ros", "guidance", "--mission", str(path), "--ros-args", *ros_args],
                       capture_output=True, text=True, timeout=120, env=child_env(tmp_path))
    assert r.returncode == 2, r.stdout + r.stderr
    lines = [l for l in r.stderr.splitlines() if l.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"auvguide: error: {key}"), r.stderr
    assert "ready" not in r.stdout


def test_gains_set_at_run_time_are_validated(tmp_path, nodes, test_node):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    path = tmp_path / "m.toml"
    path.write_text(mission_text([(0.0, 0.0, 5.0), (600.0, 0.0, 5.0)]))
    g = nodes("guidance", "guidance", "--mission", str(path))
    g.wait_for("ros guidance: ready")
    cli = test_node.node.create_client(SetParameters, "/auvguide_guidance/set_parameters")
    assert cli.wait_for_service(timeout_sec=30)

    def set_double(name, value):
        req = SetParameters.Request(parameters=[Parameter(
            name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))])
        fut = cli.call_async(req)
        t_end = time.monotonic() + 20
        while not fut.done():
            assert time.monotonic() < t_end, "no answer from set_parameters"
            time.sleep(0.01)
        return fut.result().results[0]

    bad = set_double("gains.Delta_h", -5.0)
    assert not bad.successful and "Delta_h" in bad.reason
    ro = set_double("rate_hz", 10.0)
    assert not ro.successful and "read-only" in ro.reason
    good = set_double("gains.Delta_h", 40.0)
    assert good.successful, good.reason


def test_timer_trigger_steps_at_the_mission_rate_with_the_newest_odometry(tmp_path, nodes, test_node):
    """``trigger = timer``: the node steps on its own 5 Hz timer; each step used the newest odometry
    (named in its diagnostics) and equals the library's law fed that sequence."""
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry
    from std_msgs.msg import Float64

    from auvguide.backseat.mission import load_mission
    from auvguide.core.angles import wrap_scalar
    from auvguide.guidance.runner import GuidanceRunner
    from auvguide.ros import frames
    from auvguide.ros.common import odometry_msg
    from auvguide.ros.guidance_node import diag_values

    path = tmp_path / "m.toml"
    path.write_text(mission_text([(0.0, 0.0, 5.0), (600.0, 0.0, 5.0)], law="alos"))
    g = nodes("guidance", "guidance", "--mission", str(path), "--ros-args", "-p", "trigger:=timer")
    g.wait_for("ros guidance: ready")
    test_node.subscribe("guidance/heading", Float64)
    test_node.subscribe("guidance/diagnostics", DiagnosticArray)
    pub = test_node.publisher("odometry", Odometry)
    test_node.wait_matched(pub)
    poses = {}
    t_end = time.monotonic() + 4.0
    k = 0
    while time.monotonic() < t_end:  # odometry at ~20 Hz: faster than the node's 5 Hz loop
        k += 1
        stamp = 10_000 + k
        poses[stamp] = (0.3 * k * 0.05, 8.0 - 0.01 * k, 1.0)
        pub.publish(odometry_msg(stamp, *poses[stamp], 0.0, 0.0, 0.0, 1.5, 0.0, 0.0))
        time.sleep(0.05)
    time.sleep(0.5)
    with test_node.cond:
        diags = [(t, diag_values(m)) for t, m in test_node.received["guidance/diagnostics"]]
        headings = [m.data for _, m in test_node.received["guidance/heading"]]
    steps = [d for _, d in diags if "psi_d" in d]
    t_steps = [t for t, d in diags if "psi_d" in d]
    # 4 s of odometry: about 20 steps of the 5 Hz timer; their mean interval is the period (wide
    # bounds for a loaded machine, which delays timer callbacks)
    assert len(steps) >= 10, len(steps)
    mean_interval = (t_steps[-1] - t_steps[0]) * 1e-9 / (len(steps) - 1)
    assert 0.18 <= mean_interval <= 0.40, mean_interval
    assert len(headings) == len(steps)
    assert [d["step"] for d in steps] == list(range(1, len(steps) + 1))
    used = [int(d["odom_stamp_ns"]) for d in steps]
    # 20 Hz in, 5 Hz out: a newer odometry each step while it comes (the last one is reused after it stops)
    assert used == sorted(used) and len(set(used)) >= len(used) - 3
    mission = load_mission(path)
    law, params = mission.make_law("alos")
    ref = GuidanceRunner(law, mission.waypoints_ned(), mission.make_policy(), params=params)
    for d, h in zip(steps, headings):
        out = ref.update(poses[int(d["odom_stamp_ns"])], 0.2)
        assert abs(wrap_scalar(h - frames.yaw_enu_from_ned(out.command.psi_d))) < 1e-9
        assert abs(d["y_e"] - out.diagnostics.y_e) < 1e-9 and abs(d["beta_hat"] - out.diagnostics.beta_hat) < 1e-12
