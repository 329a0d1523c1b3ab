"""Transport over real pyserial URLs: a pseudo-terminal (a real tty device), loop://, socket:// with
reconnection after the peer drops the link, partial lines across reads."""

from __future__ import annotations

import os
import socket
import time

from auvguide.backseat.iver import OSD, format_message, parse
from auvguide.backseat.transport import Link


def _read_until(link, n, tries=200):
    out = []
    for _ in range(tries):
        out += link.read_lines()
        if len(out) >= n:
            return out
        link.wait_readable(0.05)
    return out


def test_pseudo_terminal_device_partial_lines():
    master, slave = os.openpty()
    link = Link(os.ttyname(slave), baudrate=19200)
    try:
        assert link.poll()
        os.write(master, b"$C82.8P-3.89R-2.63T20.3D3.2*78\r\n$OSD,C,G")
        lines = _read_until(link, 1)
        assert lines == [b"$C82.8P-3.89R-2.63T20.3D3.2*78"]
        os.write(master, b",Y,S,D*3E\r\n")
        assert parse(_read_until(link, 1)[0]) == OSD(("C", "G", "Y", "S", "D"))
        assert link.write(format_message(OSD(("G",))))
        got = b""
        for _ in range(100):
            got += os.read(master, 100)
            if got.endswith(b"\r\n"):
                break
        assert got == format_message(OSD(("G",)))
    finally:
        link.close()
        os.close(master)
        os.close(slave)


def test_loop_url_round_trip():
    link = Link("loop://")
    assert link.poll()
    assert link.write(b"$OJW,3*")
    assert link.read_lines() == []
    assert link.write(b"4B\r\n")
    assert link.read_lines() == [b"$OJW,3*4B"]


def test_socket_reconnects_after_the_peer_drops():
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)
    port = srv.getsockname()[1]
    link = Link(f"socket://127.0.0.1:{port}", reconnect_interval_s=0.05)
    try:
        assert link.poll()
        conn, _ = srv.accept()
        conn.sendall(b"$OSD,G*00\r\n$OSD,")  # a partial line, then the link dies
        assert _read_until(link, 1) == [b"$OSD,G*00"]
        conn.close()
        for _ in range(100):
            link.read_lines()
            if not link.connected:
                break
            time.sleep(0.02)
        assert not link.connected and link.stats.disconnects == 1
        assert not link.write(b"$OSD,G*00\r\n")  # writes fail cleanly while down
        for _ in range(100):
            if link.poll():
                break
            time.sleep(0.02)
        assert link.connected and link.stats.opens == 2
        conn, _ = srv.accept()
        conn.sendall(b"S*00\r\n$OJW,1*00\r\n")  # the old partial line is gone with the old link
        assert _read_until(link, 2) == [b"S*00", b"$OJW,1*00"]
        kinds = [k for k, _, _ in link.pop_events()]
        assert kinds == ["link_open", "link_lost", "link_open"]
        conn.close()
    finally:
        link.close()
        srv.close()


def test_unreachable_port_is_counted_not_raised():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    link = Link(f"socket://127.0.0.1:{port}", reconnect_interval_s=10.0)
    assert not link.poll() and link.stats.open_failures == 1
    assert not link.poll() and link.stats.open_failures == 1  # next attempt only after the interval
    assert link.read_lines() == []


def test_a_lost_socket_link_closes_without_stalling_the_loop():
    # pyserial's socket:// close sleeps 0.3 s (more than a 5 Hz cycle); the link's own close must not
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)
    link = Link(f"socket://127.0.0.1:{srv.getsockname()[1]}", reconnect_interval_s=0.05)
    try:
        worst = 0.0
        for _ in range(3):
            assert link.connected or link.open()
            conn, _ = srv.accept()
            conn.close()
            while link.connected:
                t0 = time.monotonic()
                link.read_lines()
                worst = max(worst, time.monotonic() - t0)
                time.sleep(0.01)
            t0 = time.monotonic()
            link.close()
            worst = max(worst, time.monotonic() - t0)
        assert link.stats.disconnects == 3
        assert worst < 0.1, worst
    finally:
        link.close()
        srv.close()


def test_a_serial_device_is_opened_exclusively():
    import os
    import pty

    master, slave = pty.openpty()
    path = os.ttyname(slave)
    a, b = Link(path), Link(path)
    try:
        assert a.open()
        assert not b.open()
        assert "exclusively lock" in b.stats.last_error
        assert [k for k, _, _ in b.pop_events()] == ["link_open_failed"]
        a.close()
        assert b.open()  # free again once the first closed it
    finally:
        a.close()
        b.close()
        os.close(slave)
        os.close(master)


def _listener(port=0, backlog=1):
    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    s.bind(("127.0.0.1", port))
    s.listen(backlog)
    return s


def test_a_reconnect_to_a_host_that_does_not_answer_does_not_stall_the_loop():
    # The link comes up, is lost, and the port is then held by a listener whose accept queue is full:
    # the kernel drops further SYNs, so pyserial's connect hangs for its 5 s timeout. That open runs in
    # a background thread; every call the loop makes per cycle must return at once meanwhile.
    import threading

    srv = _listener()
    port = srv.getsockname()[1]
    link = Link(f"socket://127.0.0.1:{port}", reconnect_interval_s=0.2)
    fill = []
    try:
        assert link.poll()
        conn, _ = srv.accept()
        srv.close()
        conn.close()
        for _ in range(100):
            link.read_lines()
            if not link.connected:
                break
            time.sleep(0.02)
        assert not link.connected
        full = _listener(port, backlog=0)
        for _ in range(3):
            c = socket.socket()
            c.setblocking(False)
            try:
                c.connect(("127.0.0.1", port))
            except BlockingIOError:
                pass
            fill.append(c)
        time.sleep(0.2)
        link.pop_events()
        worst = {}
        t_end = time.monotonic() + 1.5
        pending = 0
        while time.monotonic() < t_end:  # the driver's cycle: poll, events, read, write, wait
            for name, call in (("poll", link.poll), ("pop_events", link.pop_events),
                               ("read_lines", link.read_lines), ("write", lambda: link.write(b"$OSD,G*00\r\n")),
                               ("wait_readable", lambda: link.wait_readable(0.0))):
                t0 = time.monotonic()
                r = call()
                worst[name] = max(worst.get(name, 0.0), time.monotonic() - t0)
                if name in ("poll", "write"):
                    assert r is False
                if name == "read_lines":
                    assert r == []
            pending += link.opening
            time.sleep(0.05)
        assert not link.connected and pending > 10, pending  # the open was pending, never done
        assert max(worst.values()) < 0.05, worst
        failures_before = link.stats.write_failures
        assert failures_before > 10
        # a real listener appears on that port: the link comes back (the pending connect is refused
        # or answered; either way a later attempt, or this one, succeeds)
        for c in fill:
            c.close()
        full.close()
        srv = _listener(port)
        t0 = time.monotonic()
        while not link.poll() and time.monotonic() - t0 < 15:
            link.read_lines()
            time.sleep(0.05)
        assert link.connected, link.stats
        assert link.stats.opens == 2
        conn, _ = srv.accept()
        conn.sendall(b"$OJW,1*00\r\n")
        assert _read_until(link, 1) == [b"$OJW,1*00"]
        assert link.write(b"$OSD,G*00\r\n")
        kinds = [k for k, _, _ in link.pop_events()]
        assert kinds[-1] == "link_open" and set(kinds) <= {"link_open", "link_open_failed"}, kinds
        conn.close()
    finally:
        link.close()
        for c in fill:
            c.close()
        srv.close()
    assert not link.opening
    assert not [t for t in threading.enumerate() if t.name.startswith("link-open")]


def test_close_waits_for_a_pending_background_open_and_discards_it():
    import threading

    srv = _listener()
    port = srv.getsockname()[1]
    link = Link(f"socket://127.0.0.1:{port}", reconnect_interval_s=0.0)
    try:
        assert link.poll()
        conn, _ = srv.accept()
        conn.close()
        for _ in range(100):
            link.read_lines()
            if not link.connected:
                break
            time.sleep(0.02)
        assert not link.connected
        assert not link.poll()  # the re-open now runs in a thread
        link.close()
        assert not link.opening and not link.connected
        assert not [t for t in threading.enumerate() if t.name.startswith("link-open")]
        assert link.stats.opens in (1, 2)
    finally:
        link.close()
        srv.close()
