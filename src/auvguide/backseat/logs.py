"""Backseat logs: one directory per run, written whole at the end of every cycle.

Files (all text; the records of a cycle are kept in memory and written -- and ``fsync``-ed when
asked -- at the end of the cycle, so a power cut or a SIGKILL loses at most the cycle in progress):

* ``cycles.csv``: one row per guidance cycle, columns :data:`CYCLE_COLUMNS`. Names follow the
  ``SimulationResult`` channels of ``docs/architecture.md`` where they apply (``t x y z phi theta psi
  U u v w psi_d theta_d x_e y_e z_e alpha_hat beta_hat Delta_h Delta_v aux k_active alpha beta``);
  backseat-only columns are documented in ``docs/backseat.md``. Empty cell = not available (NaN).
* ``raw.log``: every raw line in and out: ``t_wall<TAB>tick<TAB>dir<TAB>line[<TAB>note]`` with
  ``dir`` one of ``<`` (read), ``>`` (written), ``x`` (write failed), ``d`` (not sent), ``!``
  (rejected: the reason follows). Every byte of the line and the note that is not printable ASCII
  (and the backslash itself) is escaped as ``\\xNN`` (``\\\\``), so one record is one line and no
  control byte reaches a terminal.
* ``events.jsonl``: one JSON object per event (start, link lost/open, watchdog trip, safe action,
  completion), with ``t_mono`` (``time.monotonic()``, s) and ``t_wall``.
* ``meta.json``: the mission, law, params, origin and auvguide version, written once at start.
* ``backseat.lock``: held (``flock``) while the run writes; a second writer is refused.

Never torn, never appended to: the data files are created exclusively (an existing file is an
error, not appended to); each flush writes one file's records with ``os.write`` and, if the write
fails or is short (disk full, I/O error, file size limit), cuts the file back to its last complete
record and raises :class:`LogWriteError`. From then on the log is *failed*: every later record is
dropped (the driver ends the mission through its safe action).

Thread safety: the driver's watchdog thread writes events and raw lines while the loop writes its
cycle; every write, flush and close holds one lock, so each record is written whole, and the
newline-terminated lines of different threads never interleave. Writes after :meth:`RunLog.close`
are dropped (a late watchdog record during shutdown), never raised.
"""

from __future__ import annotations

import json
import math
import os
import threading
import time
from pathlib import Path
from typing import Any, Mapping

CYCLE_COLUMNS = (
    "tick", "t", "t_wall", "t_mono", "wake_late", "cycle_latency", "state",
    "nav_age", "att_age", "lat", "lon", "x", "y", "z", "phi", "theta", "psi", "U", "u", "v", "w",
    "alpha", "beta", "k_active", "psi_d", "theta_d", "x_e", "y_e", "z_e",
    "alpha_hat", "beta_hat", "Delta_h", "Delta_v", "aux",
    "cmd_mode", "cmd_heading", "cmd_depth", "cmd_max_pitch", "cmd_speed", "cmd_timeout",
    "delta_r", "delta_s", "fins", "watchdog", "watchdog_reason",
    "lines_in", "lines_out", "garbage", "fs_mode", "link_up", "cycle_rate", "nav_rejected",
    "x_raw", "y_raw", "nav_reliable", "nav_reason", "nav_sigma", "nav_offset", "gps_fix", "gps_nis",
    "sat_h", "sat_v",
)
"""Columns of ``cycles.csv`` (SI units, radians)."""


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        if not math.isfinite(v):
            return ""
        return repr(v)
    if isinstance(v, int):
        return str(v)
    s = str(v)
    if any(c in s for c in ',"\n\r'):
        s = '"' + s.replace('"', '""').replace("\n", " ").replace("\r", " ") + '"'
    return s


class LogWriteError(OSError):
    """A log file could not be written (the file has been cut back to its last complete record)."""


class LogBusyError(OSError):
    """Another process holds the log directory's lock."""


_SAFE = bytes(range(0x20, 0x7F))


def escape_bytes(data: bytes) -> str:
    """``data`` as printable ASCII: bytes outside 0x20..0x7E and ``\\`` become ``\\xNN``."""
    out = []
    for b in data:
        if b == 0x5C:
            out.append("\\\\")
        elif 0x20 <= b < 0x7F:
            out.append(chr(b))
        else:
            out.append(f"\\x{b:02x}")
    return "".join(out)


def escape_text(text: str) -> str:
    """``text`` as printable ASCII (UTF-8 bytes escaped as in :func:`escape_bytes`)."""
    if text.isascii() and text.isprintable() and "\\" not in text:
        return text
    return escape_bytes(text.encode("utf-8", "backslashreplace"))


class _File:
    """One append-only file written whole records at a time (``os.write``; cut back on failure)."""

    def __init__(self, path: Path):
        self.path = path
        self.fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_APPEND, 0o644)
        self.size = 0
        self.pending: list[bytes] = []

    def write_pending(self, fsync: bool) -> None:
        if not self.pending:
            return
        data = b"".join(self.pending)
        self.pending = []
        done = 0
        try:
            while done < len(data):
                n = os.write(self.fd, data[done:])
                if n <= 0:
                    raise OSError(28, "short write")
                done += n
            if fsync:
                os.fsync(self.fd)
        except OSError as exc:
            try:
                os.ftruncate(self.fd, self.size)
            except OSError:
                pass
            raise LogWriteError(exc.errno, f"{self.path.name}: {exc.strerror or exc}") from None
        self.size += len(data)

    def close(self) -> None:
        os.close(self.fd)


class RunLog:
    """Writer of one run's log directory (see the module docstring).

    ``directory`` is created if needed; it must not hold another run's files (they are created
    exclusively: ``FileExistsError``), and its ``backseat.lock`` must be free (:class:`LogBusyError`).
    """

    def __init__(self, directory: str | Path, *, fsync: bool = True, meta: Mapping[str, Any] | None = None):
        import fcntl

        self.dir = Path(directory)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.fsync = bool(fsync)
        self._lock_fd = os.open(self.dir / "backseat.lock", os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self._lock_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(self._lock_fd)
            raise LogBusyError(16, f"{self.dir} is in use by another backseat (backseat.lock is held)") from None
        files = []
        try:
            for name in ("cycles.csv", "raw.log", "events.jsonl"):
                files.append(_File(self.dir / name))
        except OSError:
            for f in files:
                f.close()
            os.close(self._lock_fd)
            raise
        self._cycles, self._raw, self._events = files
        self._cycles.pending.append((",".join(CYCLE_COLUMNS) + "\n").encode("ascii"))
        self.rows = 0
        self._lock = threading.Lock()
        self._closed = False
        self.failed: LogWriteError | None = None
        try:
            self._flush_locked()
            if meta is not None:
                tmp = self.dir / "meta.json.tmp"
                tmp.write_text(json.dumps(meta, indent=2, default=str) + "\n", encoding="utf-8")
                os.replace(tmp, self.dir / "meta.json")
        except OSError:
            self.close()
            raise

    def raw(self, tick: int, direction: str, line: bytes, note: str = "") -> None:
        text = escape_bytes(bytes(line).rstrip(b"\r\n"))
        tail = f"\t{escape_text(note)}" if note else ""
        rec = f"{time.time():.6f}\t{tick}\t{direction}\t{text}{tail}\n".encode("ascii")
        with self._lock:
            if not self._closed and self.failed is None:
                self._raw.pending.append(rec)

    def event(self, tick: int, t: float, kind: str, **data: Any) -> None:
        rec = {"tick": tick, "t": t, "t_mono": time.monotonic(), "t_wall": time.time(), "event": kind}
        rec.update(data)
        line = (json.dumps(rec, default=str) + "\n").encode("utf-8")
        with self._lock:
            if not self._closed and self.failed is None:
                self._events.pending.append(line)

    def cycle(self, row: Mapping[str, Any]) -> None:
        """Append one cycle row and write every file (the end of a cycle). Raises
        :class:`LogWriteError` when a write fails (then, and afterwards, nothing more is written)."""
        line = (",".join(_cell(row.get(c)) for c in CYCLE_COLUMNS) + "\n").encode("ascii", "backslashreplace")
        with self._lock:
            if self._closed or self.failed is not None:
                return
            self._cycles.pending.append(line)
            self._flush_locked()
            self.rows += 1

    def flush(self) -> None:
        """Write every pending record (raises :class:`LogWriteError` as :meth:`cycle`)."""
        with self._lock:
            if not self._closed and self.failed is None:
                self._flush_locked()

    def _flush_locked(self) -> None:
        try:
            # events and raw lines first: a cycle row is never on disk before the records it counts
            for f in (self._raw, self._events, self._cycles):
                f.write_pending(self.fsync)
        except LogWriteError as exc:
            self.failed = exc
            for f in (self._raw, self._events, self._cycles):
                f.pending = []
            raise

    def close(self) -> None:
        with self._lock:
            if self._closed:
                return
            self._closed = True
            try:
                if self.failed is None:
                    try:
                        self._flush_locked()
                    except LogWriteError:
                        pass
            finally:
                for f in (self._raw, self._events, self._cycles):
                    f.close()
                os.close(self._lock_fd)
