"""Command-line checks of the navigation options: bad input exits 2 with one line, before any work."""

from __future__ import annotations

import subprocess
import sys


def _run(*args, cwd):
    return subprocess.run([sys.executable, "-m", "auvguide", *args], capture_output=True, text=True, timeout=300, cwd=cwd)


def test_bad_sensor_spec_and_misplaced_nav_filter_exit_2(tmp_path):
    r = _run("frontseat-sim", "--listen", "127.0.0.1:0", "--sensors", "dvl.nope=1", cwd=tmp_path)
    assert r.returncode == 2 and "--sensors" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    r = _run("reproduce", "straight", "--nav-filter", "on", "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2 and "--nav-filter" in r.stderr and not (tmp_path / "o").exists()
    r = _run("reproduce", "field", "--nav-filter", "maybe", "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2 and not (tmp_path / "o").exists()


def test_bad_navigation_table_is_named(tmp_path):
    from auvguide.backseat.mission import example_config

    m = tmp_path / "m.toml"
    m.write_text(example_config().replace("blend_s = 20.0", "blend_s = -1.0"))
    r = _run("backseat", "--port", "socket://127.0.0.1:9", "--mission", str(m), "--log", str(tmp_path / "log"), cwd=tmp_path)
    assert r.returncode == 2 and "navigation.blend_s" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "log").exists()
