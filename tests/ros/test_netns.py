"""Runs every collected ``ros`` test in a child pytest inside a loopback-only network namespace."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pytest

from tests.ros.conftest import IN_NETNS, NO_RCLPY, RCLPY_OK


@pytest.mark.skipif(IN_NETNS, reason="already inside the namespace")
@pytest.mark.skipif(not RCLPY_OK, reason=NO_RCLPY)
def test_ros_tests_in_loopback_namespace(ros_item_ids, tmp_path, request):
    if not ros_item_ids:
        pytest.skip("no ros test selected")
    assert shutil.which("unshare") and shutil.which("ip"), "the ROS tests need unshare(1) and ip(8) (util-linux, iproute2)"
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    (tmp_path / "roslog").mkdir()
    env.update(AUVGUIDE_ROS_NETNS="1", ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", FASTDDS_BUILTIN_TRANSPORTS="UDPv4",
               ROS_LOG_DIR=str(tmp_path / "roslog"), MPLBACKEND="Agg")
    ids = " ".join(f"'{i}'" for i in ros_item_ids)
    inner = (f"ip link set lo up && exec {sys.executable} -m pytest -q -p no:cacheprovider -x "
             f"--basetemp='{tmp_path / 'inner'}' {ids}")
    r = subprocess.run(["unshare", "-rn", "sh", "-c", inner], env=env, capture_output=True, text=True, timeout=400,
                       cwd=str(request.config.rootpath))
    print(r.stdout[-20000:])
    print(r.stderr[-5000:], file=sys.stderr)
    assert r.returncode == 0, f"ROS tests failed inside the namespace (exit {r.returncode}):\n{r.stdout[-8000:]}"
    assert " passed" in r.stdout and " skipped" not in r.stdout.split("\n")[-2], r.stdout[-3000:]
