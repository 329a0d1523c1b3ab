"""Without the ``ros`` extra: the core package imports and works, ``auvguide ros ...`` says what to install.

``rclpy`` is made unimportable for real in a child interpreter (``sys.modules['rclpy'] = None``, so
``import rclpy`` raises ImportError as on a machine without the wheels)."""

from __future__ import annotations

import subprocess
import sys

import pytest

BLOCK = "import sys; sys.modules['rclpy'] = None; from auvguide.cli.main import main; sys.exit(main(sys.argv[1:]))"


def _run(*argv):
    return subprocess.run([sys.executable, "-c", BLOCK, *argv], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("node", ["guidance", "comms", "bringup"])
def test_ros_commands_name_the_extra_in_one_line(tmp_path, node):
    from auvguide.backseat.mission import example_config

    m = tmp_path / "m.toml"
    m.write_text(example_config())
    extra = {"guidance": [], "comms": ["--port", "loop://", "--log", str(tmp_path / "l")],
             "bringup": ["--port", "loop://", "--bag", str(tmp_path / "b")]}[node]
    r = _run("ros", node, "--mission", str(m), *extra)
    assert r.returncode == 2, r.stdout + r.stderr
    assert r.stderr.splitlines() == ['auvguide: error: ros: the ROS 2 nodes need the ros extra: pip install "auvguide[ros]"']
    assert not (tmp_path / "l").exists() and not (tmp_path / "b").exists()


def test_core_works_without_rclpy(tmp_path):
    r = _run("backseat", "--interface")
    assert r.returncode == 0 and "$OMS" in r.stdout, r.stderr
    code = ("import sys; sys.modules['rclpy'] = None; import auvguide.ros.frames as F, auvguide.analysis.rosbag as B; "
            "import auvguide.cli.cmd_ros; print(F.yaw_enu_from_ned(0.0), 'rclpy' in sys.modules and sys.modules['rclpy'])")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == [repr(1.5707963267948966), "None"]
