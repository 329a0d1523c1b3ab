"""Backseat logs: one directory per run, flushed every cycle.

Files (all text, appended, flushed -- and ``fsync``-ed when asked -- at the end of every cycle, so a
power cut or a SIGKILL loses at most the cycle in progress):

* ``cycles.csv``: one row per guidance cycle, columns :data:`CYCLE_COLUMNS`. Names follow the
  ``SimulationResult`` channels of ``docs/architecture.md`` where they apply (``t x y z phi theta psi
  U u v w psi_d theta_d x_e y_e z_e alpha_hat beta_hat Delta_h Delta_v aux k_active alpha beta``);
  backseat-only columns are documented in ``docs/backseat.md``. Empty cell = not available (NaN).
* ``raw.log``: every raw line in and out: ``t_wall<TAB>tick<TAB>dir<TAB>line`` with ``dir`` one of
  ``<`` (read), ``>`` (written), ``!`` (rejected: the reason follows the line after a TAB). Lines are
  written with ``backslashreplace`` so non-ASCII garbage stays one line.
* ``events.jsonl``: one JSON object per event (start, link lost/open, watchdog trip, completion).
* ``meta.json``: the mission, law, params, origin and auvguide version, written once at start.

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
    "tick", "t", "t_wall", "wake_late", "cycle_latency", "state",
    "nav_age", "att_age", "lat", "lon", "x", "y", "z", "phi", "theta", "psi", "U", "u", "v", "w",
    "alpha", "beta", "k_active", "psi_d", "theta_d", "x_e", "y_e", "z_e",
    "alpha_hat", "beta_hat", "Delta_h", "Delta_v", "aux",
    "cmd_mode", "cmd_heading", "cmd_depth", "cmd_max_pitch", "cmd_speed", "cmd_timeout",
    "delta_r", "delta_s", "fins", "watchdog", "watchdog_reason",
    "lines_in", "lines_out", "garbage", "fs_mode", "link_up",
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


class RunLog:
    """Writer of one run's log directory (see the module docstring)."""

    def __init__(self, directory: str | Path, *, fsync: bool = True, meta: Mapping[str, Any] | None = None):
        self.dir = Path(directory)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.fsync = bool(fsync)
        self._cycles = open(self.dir / "cycles.csv", "a", encoding="ascii", newline="")
        if self._cycles.tell() == 0:
            self._cycles.write(",".join(CYCLE_COLUMNS) + "\n")
        self._raw = open(self.dir / "raw.log", "a", encoding="ascii", errors="backslashreplace", newline="")
        self._events = open(self.dir / "events.jsonl", "a", encoding="utf-8", newline="")
        if meta is not None:
            tmp = self.dir / "meta.json.tmp"
            tmp.write_text(json.dumps(meta, indent=2, default=str) + "\n", encoding="utf-8")
            os.replace(tmp, self.dir / "meta.json")
        self.rows = 0
        self._lock = threading.Lock()
        self._closed = False

    def raw(self, tick: int, direction: str, line: bytes, note: str = "") -> None:
        text = line.rstrip(b"\r\n").decode("ascii", "backslashreplace")
        tail = f"\t{note}" if note else ""
        rec = f"{time.time():.6f}\t{tick}\t{direction}\t{text}{tail}\n"
        with self._lock:
            if not self._closed:
                self._raw.write(rec)

    def event(self, tick: int, t: float, kind: str, **data: Any) -> None:
        rec = {"tick": tick, "t": t, "t_wall": time.time(), "event": kind}
        rec.update(data)
        line = json.dumps(rec, default=str) + "\n"
        with self._lock:
            if not self._closed:
                self._events.write(line)

    def cycle(self, row: Mapping[str, Any]) -> None:
        """Append one cycle row and flush every file (the end of a cycle)."""
        line = ",".join(_cell(row.get(c)) for c in CYCLE_COLUMNS) + "\n"
        with self._lock:
            if self._closed:
                return
            self._cycles.write(line)
            self.rows += 1
            self._flush_locked()

    def flush(self) -> None:
        with self._lock:
            if not self._closed:
                self._flush_locked()

    def _flush_locked(self) -> None:
        for f in (self._raw, self._events, self._cycles):
            f.flush()
            if self.fsync:
                os.fsync(f.fileno())

    def close(self) -> None:
        with self._lock:
            if self._closed:
                return
            self._closed = True
            for f in (self._raw, self._events, self._cycles):
                try:
                    f.flush()
                    if self.fsync:
                        os.fsync(f.fileno())
                finally:
                    f.close()
