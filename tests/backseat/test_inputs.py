"""Bad input is one line and exit 2 before anything opens; codec and log edge cases (issue items
6, 8, 9, 10, 11, 13). Every command runs as a user runs it, in its own process."""

from __future__ import annotations

import socket
import subprocess
import sys

import pytest

from auvguide.backseat.iver import OSI, Garbage, format_message, parse
from auvguide.backseat.logs import RunLog
from auvguide.backseat.mission import example_config
from tests.backseat.conftest import raw_lines

PY = [sys.executable, "-m", "auvguide"]


def _cli(*args, timeout=60):
    return subprocess.run(PY + list(args), capture_output=True, text=True, timeout=timeout)


def _one_line_error(r, code, *needles):
    assert r.returncode == code, (r.returncode, r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    for n in needles:
        assert n in lines[0], lines[0]


@pytest.fixture
def mission(tmp_path):
    p = tmp_path / "m.toml"
    p.write_text(example_config())
    return p


# -- --port ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("url, needle", [
    ("foo://bar", "unknown URL scheme 'foo'"),
    ("socket://127.0.0.1:notaport", "must be socket://HOST:PORT"),
    ("socket://127.0.0.1:70000", "outside 1..65535"),
    ("ttyUSB0", "absolute device path"),
])
def test_impossible_port_is_a_usage_error_before_anything_opens(tmp_path, mission, url, needle):
    log = tmp_path / "log"
    r = _cli("backseat", "--port", url, "--mission", str(mission), "--log", str(log))
    _one_line_error(r, 2, "--port", needle)
    assert not log.exists()  # nothing was created


def test_open_failure_is_reported_at_once_and_retried_every_second(tmp_path, mission):
    # a refused socket (nothing listens on the port) and a device that does not exist
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    text = mission.read_text().replace("startup_timeout_s = 30.0", "startup_timeout_s = 2.5")
    mission.write_text(text)
    for url, reason in ((f"socket://127.0.0.1:{port}", "Connection refused"), ("/dev/ttyNOPE", "No such file")):
        log = tmp_path / f"log{port if 'socket' in url else 'dev'}"
        r = _cli("backseat", "--port", url, "--mission", str(mission), "--log", str(log), "--quiet")
        assert r.returncode == 1, r.stderr
        err = r.stderr.strip().splitlines()
        assert reason in err[0] and "retrying every 1 s" in err[0]  # the first line, at once
        assert "no navigation within 2.5 s" in err[-1] and reason in err[-1]
        from auvguide.analysis.backseat_logs import load_run

        ev = load_run(log).events_of("link_open_failed")
        assert ev and all(reason in e["detail"] for e in ev)
        # one attempt per second of the 2.5 s (plus the first): 3 or 4
        assert 3 <= len(ev) <= 4
        gaps = [b["t_event"] - a["t_event"] for a, b in zip(ev, ev[1:])]
        assert all(g >= 0.95 for g in gaps) and all(g <= 1.5 for g in gaps[1:]), gaps


# -- mission files ----------------------------------------------------------------------------------

@pytest.mark.parametrize("old, new, needle", [
    ("fsync = true ", 'fsync = "false" ', "log.fsync: must be true or false"),
    ("require_checksum = true", 'require_checksum = "no"', "iver.require_checksum: must be true or false"),
    ('osd_requests = ["G", "C", "S", "P", "D"]', "osd_requests = 5", "driver.osd_requests"),
    ("nav_timeout_s = 2.0 ", "nav_timeout_s = 0.01 ", "watchdog.nav_timeout_s: must be at least one cycle"),
    ("max_pitch_deg = 20.0 ", "max_pitch_deg = 95.0 ", "driver.max_pitch_deg: must be finite and > 0 and <= 90 deg"),
    ("lon_deg = -86.9200216, depth_m = 2.0", "lon_deg = 86.9200216, depth_m = 2.0",
     "mission.waypoints[2]: leg 2 from waypoint 1 is"),
])
def test_mission_file_errors_are_one_line_in_the_keys_units(tmp_path, mission, old, new, needle):
    text = mission.read_text()
    assert old in text, old
    mission.write_text(text.replace(old, new, 1))
    r = _cli("backseat", "--port", "loop://", "--mission", str(mission), "--log", str(tmp_path / "l"))
    _one_line_error(r, 2, needle)
    assert "rad" not in r.stderr and "1.5707" not in r.stderr


def test_mission_file_not_utf8_or_unreadable_is_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"[mission]\nname = \"caf\xe9\"\n")
    r = _cli("backseat", "--port", "loop://", "--mission", str(bad), "--log", str(tmp_path / "l"))
    _one_line_error(r, 2, "--mission", "not UTF-8")
    r = _cli("backseat", "--port", "loop://", "--mission", str(tmp_path), "--log", str(tmp_path / "l"))
    _one_line_error(r, 2, "--mission", "cannot read")


# -- --log ----------------------------------------------------------------------------------------

def test_log_refuses_a_file_an_uncreatable_path_and_a_non_empty_dir(tmp_path, mission):
    f = tmp_path / "afile"
    f.write_text("x")
    r = _cli("backseat", "--port", "loop://", "--mission", str(mission), "--log", str(f))
    _one_line_error(r, 2, "--log", "not a directory")
    r = _cli("backseat", "--port", "loop://", "--mission", str(mission), "--log", str(f / "sub"))
    _one_line_error(r, 2, "--log", "cannot create")
    used = tmp_path / "used"
    used.mkdir()
    (used / "cycles.csv").write_text("tick\n1\n")
    r = _cli("backseat", "--port", "loop://", "--mission", str(mission), "--log", str(used))
    _one_line_error(r, 2, "--log", "not empty", "--new-run")
    assert (used / "cycles.csv").read_text() == "tick\n1\n"  # untouched


def test_new_run_makes_a_fresh_subdirectory(tmp_path, mission):
    mission.write_text(mission.read_text().replace("startup_timeout_s = 30.0", "startup_timeout_s = 0.4"))
    base = tmp_path / "logs"
    base.mkdir()
    (base / "older").mkdir()
    for _ in range(2):
        r = _cli("backseat", "--port", "loop://", "--mission", str(mission), "--log", str(base), "--new-run",
                 "--quiet")
        assert r.returncode == 1 and "no navigation" in r.stderr
    runs = sorted(p for p in base.iterdir() if p.name.startswith("run-"))
    assert len(runs) == 2 and runs[0] != runs[1]
    for run in runs:
        assert (run / "cycles.csv").read_text().count("\n") >= 2


def test_log_directory_held_by_another_writer_is_refused(tmp_path, mission):
    held = RunLog(tmp_path / "held", fsync=False)
    try:
        # the directory is non-empty; even emptied of data files, the lock is what refuses it
        for name in ("cycles.csv", "raw.log", "events.jsonl"):
            (tmp_path / "held" / name).unlink()
        r = _cli("backseat", "--port", "loop://", "--mission", str(mission), "--log", str(tmp_path / "held"))
        _one_line_error(r, 2, "--log")
        import fcntl
        import os

        fd = os.open(tmp_path / "held" / "backseat.lock", os.O_RDWR)
        with pytest.raises(OSError):
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        os.close(fd)
    finally:
        held.close()


# -- codec ----------------------------------------------------------------------------------------

def test_merged_sentences_are_rejected_without_checksums():
    a = format_message(OSI(mode="N", lat_deg=40.0, lon_deg=-86.0)).decode().split("*")[0]
    merged = a + a  # the CR LF and the checksum of the first were lost
    g = parse(merged.encode(), require_checksum=False)
    assert isinstance(g, Garbage) and g.reason == "truncated" and "second sentence" in g.detail
    assert isinstance(parse(a.encode(), require_checksum=False), OSI)


def test_huge_integers_and_numbers_are_absurd_not_a_codec_failure():
    from auvguide.backseat.nmea import frame

    for body in ("OMS,1.0,2.0,20.0,1.0," + "9" * 5000, "OSI,8080808080,N," + "1" * 5000 + ",40.0,-86.0,,,,,,,,,,"):
        g = parse(frame(body).encode())
        assert isinstance(g, Garbage) and g.reason == "absurd", g


def test_str_with_characters_beyond_latin1_is_non_ascii():
    good = format_message(OSI(mode="N", lat_deg=40.0, lon_deg=-86.0)).decode()
    assert isinstance(parse(good), OSI)
    for ch in ("\u20ac", "\u00e9", "\U0001f600"):
        bad = good.replace("N", ch, 1)
        g = parse(bad)
        assert isinstance(g, Garbage) and g.reason == "non_ascii", (ch, g)


# -- raw.log --------------------------------------------------------------------------------------

def test_raw_log_escapes_every_non_printable_byte(tmp_path):
    log = RunLog(tmp_path / "r", fsync=False)
    nasty = b"$OSI,\r\t\x1b[2J\x00\x7f\xff\\x41 end"
    log.raw(3, "!", nasty, "non_ascii: byte \x1b outside")
    log.raw(4, "<", b"$C1P2R3T4D5*00\r\n")
    log.flush()
    log.close()
    data = (tmp_path / "r" / "raw.log").read_bytes()
    assert all(0x20 <= b < 0x7F or b in (0x09, 0x0A) for b in data)
    rows = raw_lines(tmp_path / "r")
    assert len(rows) == 2 and data.count(b"\n") == 2
    assert rows[0][3] == "$OSI,\\x0d\\x09\\x1b[2J\\x00\\x7f\\xff\\\\x41 end"
    assert rows[0][4] == "non_ascii: byte \\x1b outside"
    assert rows[1][3] == "$C1P2R3T4D5*00"


# -- frontseat-sim --listen -----------------------------------------------------------------------

def test_frontseat_sim_listen_errors_are_one_line(tmp_path):
    r = _cli("frontseat-sim", "--listen", "127.0.0.1:99999")
    _one_line_error(r, 2, "--listen", "outside 0..65535")
    r = _cli("frontseat-sim", "--listen", "127.0.0.1:abc")
    _one_line_error(r, 2, "--listen")
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen(1)
    try:
        r = _cli("frontseat-sim", "--listen", f"127.0.0.1:{s.getsockname()[1]}", "--log", str(tmp_path / "fs"))
        _one_line_error(r, 1, "cannot listen", "in use")
        assert not (tmp_path / "fs").exists()
    finally:
        s.close()
