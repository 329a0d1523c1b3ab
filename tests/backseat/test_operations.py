"""Operations: the status line during a run and the pre-dive link check, against the simulated
frontseat in its own process over a real socket."""

from __future__ import annotations

import re
import subprocess

import pytest

from tests.backseat.conftest import PY, run_backseat, write_mission

STATUS = re.compile(r"^backseat: t +(\d+\.\d) s +(\w+) +leg (\S+) +y_e (\S+) m +z_e (\S+) m +nav age (\S+) s +"
                    r"rate (\S+) Hz +link (up|DOWN)")


@pytest.mark.slow
def test_status_line_every_few_seconds_and_quiet(tmp_path, frontseat):
    fs = frontseat("--time-scale", "10")
    mission = write_mission(tmp_path / "m.toml", max_duration_s="60.0", clock_window_s="1000.0", loop_timeout_s="10.0", rate_alarm_s="60.0", startup_timeout_s="300.0")
    res = run_backseat(fs.url, mission, tmp_path / "bs", "--time-scale", "10", "--status-every", "1", timeout=120)
    assert res.returncode == 1 and "mission time limit 60.0 s" in res.stderr  # 60 s at 10x: 6 s of wall time
    st = [STATUS.match(l) for l in res.stderr.splitlines() if l.startswith("backseat: t")]
    assert all(st) and 4 <= len(st) <= 8, res.stderr
    ts = [float(m.group(1)) for m in st]
    assert all(8.0 <= b - a <= 12.5 for a, b in zip(ts, ts[1:])), ts  # every 1 s of wall = 10 s of mission
    late = [m for m in st if m.group(2) == "active"]
    assert late and all(m.group(3) == "0" and m.group(8) == "up" for m in late)
    assert all(abs(float(m.group(4))) < 5.0 and 4.0 < float(m.group(7)) < 6.0 for m in late)
    fs2 = frontseat("--time-scale", "10")
    res = run_backseat(fs2.url, mission, tmp_path / "bs2", "--time-scale", "10", "--quiet", timeout=120)
    assert res.returncode == 1
    assert res.stderr.strip().splitlines() == ["auvguide backseat: timeout: mission time limit 60.0 s"]


def _check(url, *extra):
    return subprocess.run(PY + ["backseat", "check", "--port", url, *extra], capture_output=True, text=True,
                          timeout=60)


@pytest.mark.slow
def test_link_check_lists_sentences_rates_and_failures(tmp_path, frontseat):
    # lockstep: the simulator advances one 0.2 s period per $OSD the check sends (5 Hz), so the
    # rates do not depend on how loaded the machine is
    fs = frontseat("--lockstep", "--faults", "corrupt=0.2,seed=2")
    r = _check(fs.url, "--seconds", "4")
    assert r.returncode == 0, r.stdout + r.stderr
    rates = {m.group(1): float(m.group(3)) for m in re.finditer(r"^  (\$\w+) +(\d+) +([\d.]+)$", r.stdout, re.M)}
    assert {"$OSI", "$C", "$DVL", "$GPRMC"} <= set(rates)
    assert 3.0 <= rates["$OSI"] <= 5.5 and 0.3 <= rates["$GPRMC"] <= 1.3
    rejected = re.search(r"rejected (\d+): (.*)$", r.stdout, re.M)
    assert rejected and int(rejected.group(1)) > 5 and "checksum" in rejected.group(2)
    assert "navigation: OK" in r.stdout
    fs.stop()
    # navigation at 2 Hz where 5 Hz is expected: the check fails
    slow = frontseat("--lockstep", "--rate-hz", "2")
    r = _check(slow.url, "--seconds", "3")
    assert r.returncode == 1 and "navigation: FAIL" in r.stdout and "< 0.8 x 5 Hz" in r.stdout
