"""ROS 2 tests: real rclpy nodes in real processes, inside a loopback-only network namespace.

Tests marked ``ros`` never run in the ordinary pytest process: there they are skipped, and
``test_netns.py`` re-runs exactly the collected ones in a child pytest started as
``unshare -rn sh -c 'ip link set lo up; exec python3 -m pytest ...'`` with
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, ``FASTDDS_BUILTIN_TRANSPORTS=UDPv4`` (no shared
memory, which the namespace does not isolate) and a private ``ROS_LOG_DIR``; that test passes
only when the inner run passes. Without rclpy everything here is skipped with the reason.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from auvguide.backseat.geodesy import LocalFrame
from auvguide.backseat.mission import example_config

IN_NETNS = os.environ.get("AUVGUIDE_ROS_NETNS") == "1"
PY = [sys.executable, "-m", "auvguide"]
ROS_ITEMS_KEY = pytest.StashKey[list]()


def _rclpy_ok() -> bool:
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    r = subprocess.run([sys.executable, "-c", "import rclpy"], env=env, capture_output=True, timeout=120)
    return r.returncode == 0


RCLPY_OK = _rclpy_ok()
NO_RCLPY = 'rclpy is not importable: install the ROS 2 extra, pip install -e ".[ros]"'


def pytest_configure(config):
    config.addinivalue_line("markers", "ros: needs rclpy; runs inside the loopback network namespace")


def pytest_collection_modifyitems(config, items):
    ros_items = [it for it in items if it.get_closest_marker("ros")]
    config.stash[ROS_ITEMS_KEY] = [it.nodeid for it in ros_items]
    for it in ros_items:
        if not RCLPY_OK:
            it.add_marker(pytest.mark.skip(reason=NO_RCLPY))
        elif not IN_NETNS:
            it.add_marker(pytest.mark.skip(
                reason="run inside the loopback network namespace by tests/ros/test_netns.py"))


@pytest.fixture
def ros_item_ids(request):
    return request.config.stash.get(ROS_ITEMS_KEY, [])


def child_env(tmp: Path | None = None) -> dict:
    """Environment of a node process: the wheels' bootstrap marker cleared, loopback discovery,
    UDP only, logs in the test's directory, this tree first on the path."""
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    env.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", FASTDDS_BUILTIN_TRANSPORTS="UDPv4",
               PYTHONUNBUFFERED="1", MPLBACKEND="Agg")
    if tmp is not None:
        (tmp / "roslog").mkdir(exist_ok=True)
        env["ROS_LOG_DIR"] = str(tmp / "roslog")
    return env


class NodeProc:
    """One ``auvguide ros ...`` process; its stdout+stderr in ``<tmp>/<name>.out``."""

    def __init__(self, tmp: Path, name: str, *args: str):
        self.path = tmp / f"{name}.out"
        self.out = open(self.path, "w")
        self.proc = subprocess.Popen(PY + ["ros", *args], stdout=self.out, stderr=subprocess.STDOUT,
                                     env=child_env(tmp))

    def text(self) -> str:
        self.out.flush()
        return self.path.read_text()

    def wait_for(self, pattern: str, timeout: float = 90.0) -> None:
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            if re.search(pattern, self.text()):
                return
            if self.proc.poll() is not None:
                raise AssertionError(f"exited {self.proc.returncode} before {pattern!r}:\n{self.text()}")
            time.sleep(0.05)
        raise AssertionError(f"no {pattern!r} within {timeout} s:\n{self.text()}")

    def stop(self, sig=signal.SIGTERM, timeout: float = 20.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.out.close()
        return self.proc.returncode


@pytest.fixture
def nodes(tmp_path):
    started: list[NodeProc] = []

    def start(name, *args):
        n = NodeProc(tmp_path, name, *args)
        started.append(n)
        return n

    yield start
    for n in started:
        n.stop()


class TestNode:
    """An rclpy node in this (test) process, spun by a background thread. ``received[topic]`` lists
    ``(t_monotonic_ns, msg)``; ``cond`` is notified on every message."""

    def __init__(self, name: str = "auvguide_test"):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.ctx = rclpy.context.Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node(name, context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.cond = threading.Condition()
        self.received: dict[str, list] = {}
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while not self._stop.is_set() and self.ctx.ok():
            self.ex.spin_once(timeout_sec=0.02)

    def subscribe(self, topic: str, msg_type) -> None:
        from auvguide.ros.common import QOS

        self.received[topic] = []

        def cb(msg, topic=topic):
            with self.cond:
                self.received[topic].append((time.monotonic_ns(), msg))
                self.cond.notify_all()

        self.node.create_subscription(msg_type, topic, cb, QOS)

    def publisher(self, topic: str, msg_type):
        from auvguide.ros.common import QOS

        return self.node.create_publisher(msg_type, topic, QOS)

    def wait(self, pred, timeout: float = 10.0) -> bool:
        with self.cond:
            return self.cond.wait_for(pred, timeout=timeout)

    def wait_matched(self, pub, n: int = 1, timeout: float = 60.0) -> None:
        t_end = time.monotonic() + timeout
        while pub.get_subscription_count() < n:
            assert time.monotonic() < t_end, f"no subscriber on {pub.topic_name} within {timeout} s"
            time.sleep(0.02)

    def close(self):
        self._stop.set()
        self.thread.join(timeout=5)
        self.node.destroy_node()
        import rclpy

        rclpy.shutdown(context=self.ctx)


@pytest.fixture
def test_node():
    n = TestNode()
    yield n
    n.close()


def mission_text(ned_waypoints, *, law: str = "afxtlos", mode: str = "oms", origin=(40.4237, -86.9212),
                 navigation: str | None = None, **replace) -> str:
    """The example mission (field gains) with other waypoints (given in NED about ``origin``) and keys
    replaced; its ``[navigation]`` table removed (``navigation=None``) or replaced by ``navigation``
    (the table's body, TOML lines)."""
    fr = LocalFrame(*origin)
    wps = []
    for x, y, z in ned_waypoints:
        lat, lon = fr.to_geodetic(x, y)
        wps.append(f"  {{ lat_deg = {lat:.9f}, lon_deg = {lon:.9f}, depth_m = {z:.3f} }},")
    text = example_config(law, mode).replace("fsync = true", "fsync = false")
    text = re.sub(r"waypoints = \[\n.*?\n\]", "waypoints = [\n" + "\n".join(wps) + "\n]", text, flags=re.S)
    text = text.replace("# origin = {", "origin = {")
    body = "" if navigation is None else "[navigation]\n" + navigation.strip() + "\n\n"
    text, n = re.subn(r"^\[navigation\].*?(?=^\[log\])", body, text, count=1, flags=re.S | re.M)
    assert n == 1
    for key, value in replace.items():
        text, n = re.subn(rf"^{key} = .*$", f"{key} = {value}", text, count=1, flags=re.M)
        assert n == 1, key
    return text
