"""Serial transport through pyserial URLs: a real device (``/dev/ttyUSB0``, 19200 8N1 by default),
``socket://host:port`` (a TCP client, e.g. to ``auvguide frontseat-sim``) and ``loop://``.

:class:`Link` never raises out of ``read_lines`` / ``write``: a lost link (a ``SerialException`` or
``OSError``: the peer closed the socket, the USB adapter vanished) closes the port, is counted, and
``poll`` re-opens it every ``reconnect_interval_s`` (wall time). Bytes are split into lines by
:class:`~auvguide.backseat.nmea.LineSplitter`; a partial line is kept across reads and dropped on
reconnection (its start was lost).

* A serial device is opened with pyserial's ``exclusive=True`` (an ``flock`` on POSIX): a second
  process on the same device fails to open it (``DeviceBusy`` from :func:`open_first`).
* Only the first open (and an explicit :meth:`Link.open`) runs in the caller's thread. Every later
  open from ``poll`` runs in a daemon thread, one at a time, so a ``socket://`` host that does not
  answer (pyserial's 5 s connect timeout) never blocks the loop: while it is pending ``read_lines``
  returns nothing and ``write`` returns False, as while the link is down. A successful open installs
  the new port under the link's lock (a ``link_open`` event) and the next call uses it; ``close``
  waits for a pending open and discards its port.
* Every failed open is reported as a ``link_open_failed`` event with the OS/pyserial reason.
* Closing a ``socket://`` port does not sleep (pyserial's ``close`` waits 0.3 s "for quick
  reconnects"; here the socket is shut down and closed directly), so a lost link never stalls the
  loop.
* :func:`check_url` rejects a URL that cannot be valid before anything is opened.
"""

from __future__ import annotations

import os
import re
import select
import threading
import time
from dataclasses import dataclass, field

import serial

from auvguide.backseat.nmea import Garbage, LineSplitter


URL_SCHEMES = ("socket", "loop", "rfc2217", "spy", "alt", "hwgrep")
"""pyserial URL handlers the backseat accepts (``scheme://...``); anything else is a usage error."""

_HOSTPORT = re.compile(r"^(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})([/?].*)?$")


def check_url(url: str) -> str | None:
    """Why ``url`` cannot be a valid ``--port`` (None when it may be): an unknown scheme, a
    ``socket://``/``rfc2217://`` without ``host:port`` or with a port outside 1..65535, an empty or
    relative device path. Nothing is opened."""
    if not isinstance(url, str) or not url.strip():
        return "is empty"
    if any(not (0x20 < ord(c) < 0x7F) for c in url):
        return f"{url!r} contains a space or a non-printable/non-ASCII character"
    if "://" in url:
        scheme, rest = url.split("://", 1)
        if scheme not in URL_SCHEMES:
            return f"{url!r}: unknown URL scheme {scheme!r} (known: {', '.join(s + '://' for s in URL_SCHEMES)})"
        if scheme in ("socket", "rfc2217"):
            m = _HOSTPORT.match(rest)
            if not m:
                return f"{url!r} must be {scheme}://HOST:PORT"
            if not (1 <= int(m.group(2)) <= 65535):
                return f"{url!r}: port {m.group(2)} outside 1..65535"
        if scheme in ("spy", "alt") and not rest:
            return f"{url!r} needs a device after {scheme}://"
        return None
    if os.name == "posix" and not url.startswith("/"):
        return f"{url!r} is neither an absolute device path (/dev/ttyUSB0) nor a URL (socket://HOST:PORT)"
    return None


class DeviceBusy(OSError):
    """The serial device is held (exclusively) by another process."""


@dataclass
class LinkStats:
    opens: int = 0
    open_failures: int = 0
    disconnects: int = 0
    bytes_in: int = 0
    bytes_out: int = 0
    write_failures: int = 0
    last_error: str = ""
    events: list = field(default_factory=list)


class Link:
    """One serial link. ``url`` is anything ``serial.serial_for_url`` opens."""

    def __init__(self, url: str, *, baudrate: int = 19200, reconnect_interval_s: float = 1.0,
                 write_timeout_s: float = 1.0, clock=time.monotonic):
        self.url = url
        self.baudrate = int(baudrate)
        self.reconnect_interval_s = float(reconnect_interval_s)
        self.write_timeout_s = float(write_timeout_s)
        self._clock = clock
        self._ser: serial.SerialBase | None = None
        self._next_try = -1e300
        self._lock = threading.RLock()
        self._opener: threading.Thread | None = None
        self._attempted = False  # the first open runs in the caller's thread, every later one in a thread
        self._generation = 0  # bumped by close(): a background open started before it is discarded
        self.splitter = LineSplitter()
        self.stats = LinkStats()

    # -- state ---------------------------------------------------------------------------------

    @property
    def connected(self) -> bool:
        return self._ser is not None

    @property
    def opening(self) -> bool:
        """True while a background open is pending."""
        return self._opener is not None

    def _event(self, kind: str, detail: str) -> None:
        with self._lock:
            self.stats.events.append((kind, detail, time.monotonic()))

    def pop_events(self) -> list:
        """``(kind, detail, t_mono)`` of each link event since the last call (``t_mono``: when it happened)."""
        with self._lock:
            ev, self.stats.events = self.stats.events, []
        return ev

    def _connect(self):
        """Open a new port; ``(port, None)`` or ``(None, reason)``. Touches no link state."""
        try:
            ser = serial.serial_for_url(
                self.url, baudrate=self.baudrate, bytesize=serial.EIGHTBITS, parity=serial.PARITY_NONE,
                stopbits=serial.STOPBITS_ONE, timeout=0, write_timeout=self.write_timeout_s, exclusive=True,
            )
        except (serial.SerialException, OSError, ValueError) as exc:
            return None, str(exc) or type(exc).__name__
        sock = getattr(ser, "_socket", None)  # socket://: no Nagle delay on small sentences
        if sock is not None:
            try:
                import socket

                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            except OSError:
                pass
        return ser, None

    def _install(self, ser, err: str | None) -> bool:
        """Record the result of an open (under the lock); True when connected."""
        with self._lock:
            if ser is None:
                self.stats.open_failures += 1
                self.stats.last_error = err
                self._next_try = self._clock() + self.reconnect_interval_s
                self._event("link_open_failed", err)
                return False
            self.splitter.reset()
            self._ser = ser
            self.stats.opens += 1
            self._event("link_open", self.url)
            return True

    def open(self) -> bool:
        """Try to open now, in the caller's thread; True when connected. False at once while a
        background open (from :meth:`poll`) is pending."""
        with self._lock:
            if self._ser is not None:
                return True
            if self._opener is not None:
                return False
            self._attempted = True
        ser, err = self._connect()
        return self._install(ser, err)

    def _open_in_background(self, generation: int) -> None:
        ser, err = self._connect()
        with self._lock:
            if generation == self._generation and self._ser is None:
                self._install(ser, err)
                ser = None
            self._opener = None
        if ser is not None:  # closed meanwhile: the port is not wanted
            self._discard(ser)

    def poll(self) -> bool:
        """Re-open a lost link when its retry time has come; True when connected. The first open runs
        here; every later one in a daemon thread (the call returns at once, False until it succeeded)."""
        with self._lock:
            if self._ser is not None:
                return True
            if self._opener is not None or self._clock() < self._next_try:
                return False
            first = not self._attempted
            if not first:
                self._opener = threading.Thread(target=self._open_in_background, args=(self._generation,),
                                                name=f"link-open {self.url}", daemon=True)
                self._opener.start()
                return False
        return self.open()

    def _lost(self, exc: BaseException) -> None:
        self.stats.disconnects += 1
        self.stats.last_error = str(exc) or type(exc).__name__
        self._event("link_lost", self.stats.last_error)
        self._close_port()
        self.splitter.reset()
        self._next_try = self._clock() + self.reconnect_interval_s

    def _close_port(self) -> None:
        """Close the port without pyserial's 0.3 s sleep of ``socket://``; never raises."""
        with self._lock:
            ser, self._ser = self._ser, None
        if ser is not None:
            self._discard(ser)

    @staticmethod
    def _discard(ser) -> None:
        sock = getattr(ser, "_socket", None)
        try:
            if sock is not None:
                import socket

                try:
                    sock.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass
                sock.close()
                ser._socket = None
                ser.is_open = False
            else:
                ser.close()
        except Exception:  # noqa: BLE001 - closing a dead port may fail in any way
            pass

    def close(self) -> None:
        """Close the port; a pending background open is waited for (at most pyserial's connect
        timeout) and its port discarded, so no thread outlives this call."""
        with self._lock:
            self._generation += 1
            opener = self._opener
        if opener is not None and opener is not threading.current_thread():
            opener.join()
        self._close_port()

    # -- I/O -----------------------------------------------------------------------------------

    def wait_readable(self, timeout_s: float) -> bool:
        """Block up to ``timeout_s`` (wall) until bytes may be read. Uses ``select`` on ports with a
        file descriptor (sockets, ttys); sleeps briefly otherwise (``loop://``)."""
        ser = self._ser
        if ser is None:
            time.sleep(max(0.0, min(timeout_s, 0.01)))
            return False
        try:
            fd = ser.fileno()
        except Exception:  # noqa: BLE001 - loop:// and others have no descriptor
            fd = None
        if fd is None:
            try:
                if ser.in_waiting:
                    return True
            except Exception:  # noqa: BLE001
                return False
            time.sleep(max(0.0, min(timeout_s, 0.002)))
            return False
        try:
            r, _, _ = select.select([fd], [], [], max(0.0, timeout_s))
        except (OSError, ValueError):
            return False
        return bool(r)

    def read_lines(self) -> list[bytes | Garbage]:
        """All complete lines available now (non-blocking)."""
        ser = self._ser
        if ser is None:
            return []
        out: list[bytes | Garbage] = []
        try:
            for _ in range(64):
                data = ser.read(4096)
                if not data:
                    break
                self.stats.bytes_in += len(data)
                out.extend(self.splitter.feed(data))
                if len(data) < 4096:
                    break
        except (serial.SerialException, OSError) as exc:
            self._lost(exc)
        return out

    def write(self, data: bytes) -> bool:
        """Write all of ``data``; False (and the link marked lost) on failure."""
        ser = self._ser
        if ser is None:
            self.stats.write_failures += 1
            return False
        try:
            n = ser.write(data)
        except (serial.SerialException, OSError) as exc:
            self.stats.write_failures += 1
            self._lost(exc)
            return False
        self.stats.bytes_out += len(data) if n is None else int(n)
        return True
