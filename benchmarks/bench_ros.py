"""ROS 2 guidance node timing: end-to-end latency odometry -> published command, and the 5 Hz loop's jitter.

A real guidance node process (``auvguide ros guidance``, the paper's field gains, AFxTLOS) and this
script's rclpy node, inside a loopback-only network namespace (the script re-executes itself under
``unshare -rn`` when needed; UDP transport, discovery range LOCALHOST). The script's node publishes
``odometry`` of a vehicle on the path at 5 Hz from a wall timer and subscribes every
``guidance/*`` topic.

* ``trigger = odometry`` (default, what bringup uses): latency = receive time here of the step's
  ``guidance/diagnostics`` (published right after its four setpoints; it names the odometry stamp
  it answers) minus that odometry's publish time
  (both ``time.monotonic_ns`` of this process: serialisation, two DDS hops, the node's conversion
  and guidance step); median / p99 / worst. Jitter of the command intervals.
* ``trigger = timer``: the node steps on its own 5 Hz wall timer with the newest odometry. The
  loop's period jitter: intervals between successive commands received here (standard deviation,
  worst deviation from 200 ms); latency from an odometry to the first command that used it (up to
  one period of phase by construction).

    python benchmarks/bench_ros.py [--seconds 30] [--law afxtlos]
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _reexec_in_namespace(argv) -> int:
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    logdir = tempfile.mkdtemp(prefix="bench_ros_log")
    env.update(AUVGUIDE_ROS_NETNS="1", ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", FASTDDS_BUILTIN_TRANSPORTS="UDPv4",
               ROS_LOG_DIR=logdir)
    if not (shutil.which("unshare") and shutil.which("ip")):
        print("bench_ros: needs unshare(1) and ip(8) for a loopback network namespace", file=sys.stderr)
        return 2
    cmd = " ".join(["ip link set lo up && exec", sys.executable, str(Path(__file__).resolve()), *argv])
    return subprocess.call(["unshare", "-rn", "sh", "-c", cmd], env=env)


def _pct(xs, q):
    xs = sorted(xs)
    if not xs:
        return math.nan
    return xs[min(len(xs) - 1, int(math.ceil(q * len(xs))) - 1)]


def run_mode(trigger: str, seconds: float, law: str, tmp: Path) -> dict:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import Float64

    from auvguide.backseat.mission import example_config
    from auvguide.ros.common import QOS, odometry_msg
    from auvguide.ros.guidance_node import diag_values

    mission = tmp / "m.toml"
    mission.write_text(example_config(law).replace("fsync = true", "fsync = false"))
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    out = open(tmp / f"guidance-{trigger}.out", "w")
    g = subprocess.Popen([sys.executable, "-m", "auvguide", "ros", "guidance", "--mission", str(mission),
                          "--ros-args", "-p", f"trigger:={trigger}"], stdout=out, stderr=subprocess.STDOUT, env=env)
    try:
        t_end = time.monotonic() + 120
        while "ready" not in (tmp / f"guidance-{trigger}.out").read_text():
            if g.poll() is not None or time.monotonic() > t_end:
                raise RuntimeError((tmp / f"guidance-{trigger}.out").read_text())
            time.sleep(0.05)
        ctx = rclpy.context.Context()
        rclpy.init(context=ctx)
        node = rclpy.create_node(f"bench_{trigger}", context=ctx)
        sent: dict[int, int] = {}  # odometry stamp -> publish time (monotonic ns)
        heading_t: list[int] = []
        answers: dict[int, int] = {}  # odometry stamp -> receive time of the step's diagnostics
        lock = threading.Lock()

        def on_heading(m):
            with lock:
                heading_t.append(time.monotonic_ns())

        def on_diag(m):
            now = time.monotonic_ns()
            d = diag_values(m)
            if "psi_d" in d:
                with lock:
                    answers.setdefault(int(d["odom_stamp_ns"]), now)

        node.create_subscription(Float64, "guidance/heading", on_heading, QOS)
        node.create_subscription(DiagnosticArray, "guidance/diagnostics", on_diag, QOS)
        pub = node.create_publisher(Odometry, "odometry", QOS)
        k = [0]

        def tick():
            k[0] += 1
            x = 1.5 * 0.2 * k[0]
            stamp = time.time_ns()
            msg = odometry_msg(stamp, x, 3.0, 1.0, 0.0, 0.0, 0.0, 1.5, 0.05, 0.0)
            with lock:
                sent[stamp] = time.monotonic_ns()
            pub.publish(msg)

        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        t_match = time.monotonic() + 30
        while pub.get_subscription_count() == 0 or node.count_publishers("guidance/heading") == 0:
            ex.spin_once(timeout_sec=0.05)
            if time.monotonic() > t_match:
                raise RuntimeError("the guidance node did not match")
        node.create_timer(0.2, tick)
        t_stop = time.monotonic() + seconds
        while time.monotonic() < t_stop:
            ex.spin_once(timeout_sec=0.05)
        t_drain = time.monotonic() + 0.5
        while time.monotonic() < t_drain:
            ex.spin_once(timeout_sec=0.02)
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    finally:
        g.terminate()
        g.wait(timeout=20)
        out.close()
    lat = [(answers[s] - sent[s]) * 1e-6 for s in sent if s in answers]
    iv = [(b - a) * 1e-6 for a, b in zip(heading_t[:-1], heading_t[1:])][1:]
    mean = sum(iv) / len(iv) if iv else math.nan
    sd = math.sqrt(sum((v - mean) ** 2 for v in iv) / len(iv)) if iv else math.nan
    return {"trigger": trigger, "sent": len(sent), "answered": len(lat), "lat_med": _pct(lat, 0.5),
            "lat_p99": _pct(lat, 0.99), "lat_max": max(lat) if lat else math.nan, "iv_n": len(iv), "iv_mean": mean,
            "iv_sd": sd, "iv_worst": max(abs(v - 200.0) for v in iv) if iv else math.nan}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=30.0, help="wall seconds per trigger mode (default 30)")
    ap.add_argument("--law", default="afxtlos")
    args = ap.parse_args(argv)
    if os.environ.get("AUVGUIDE_ROS_NETNS") != "1":
        return _reexec_in_namespace(sys.argv[1:])
    with tempfile.TemporaryDirectory(prefix="bench_ros") as d:
        rows = [run_mode(t, args.seconds, args.law, Path(d)) for t in ("odometry", "timer")]
    print(f"bench_ros: guidance node ({args.law}) at 5 Hz, {args.seconds:g} s per mode, loopback namespace, "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    for r in rows:
        print(f"  trigger={r['trigger']:<8} odometry sent {r['sent']}, answered {r['answered']}: latency odometry -> "
              f"command median {r['lat_med']:.2f} ms, p99 {r['lat_p99']:.2f} ms, worst {r['lat_max']:.2f} ms")
        print(f"  {'':<17}command intervals ({r['iv_n']}): mean {r['iv_mean']:.2f} ms, sd {r['iv_sd']:.2f} ms, "
              f"worst deviation from 200 ms {r['iv_worst']:.2f} ms ({r['iv_worst'] / 200.0:.1%} of the period)")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "src"))
    raise SystemExit(main())
