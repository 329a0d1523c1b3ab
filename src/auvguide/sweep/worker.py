"""What runs inside a worker (a pool process or a Dask worker): a chunk of runs through the task.

Everything here is importable by module path and takes only picklable values, so the same function
runs in a ``ProcessPoolExecutor`` child and on a Dask worker. A run never raises out of
:func:`run_chunk`: an exception, a non-number or a NaN metric becomes a record with
``status = "failed"`` and the error text.

Per-run timeouts have two mechanisms (the engine picks one per executor):

* **Progress slots** (local pool): each pool process owns one slot of a :class:`ProgressSlots`
  block of shared memory and writes into it the run it is running and since when. The sweep process
  reads the slots and kills the process whose run is overdue (:meth:`LocalExecutor.kill_overdue`),
  which stops any hang, even one inside compiled code that holds the GIL.
* **Watchdog thread** (Dask workers, inline): with ``run_timeout_s``, :func:`run_chunk` runs each run
  in a helper thread and waits at most ``run_timeout_s`` for it. A run still going then is recorded
  as failed (``timeout after S s``) and abandoned: its thread is left running (a thread cannot be
  killed) and the chunk goes on with its next run.
"""

from __future__ import annotations

import hashlib
import math
import os
import socket
import threading
import time
import traceback
from typing import Any, Iterable, Mapping

from auvguide.sweep.spec import resolve_task

#: One item of a chunk: (run_id, law, params, seed).
Item = tuple[str, str, Mapping[str, float], int]

_TASKS: dict[str, Any] = {}
_HOST = socket.gethostname()


def _task(path: str):
    fn = _TASKS.get(path)
    if fn is None:
        fn = _TASKS[path] = resolve_task(path)
    return fn


def _check_metrics(raw: Any, nan_ok: Iterable[str]) -> tuple[dict[str, float], str | None]:
    """Metrics as floats, and the reason the run counts as failed (None if it does not)."""
    if not isinstance(raw, Mapping):
        return {}, f"task returned {type(raw).__name__}, not a dict of metrics"
    metrics: dict[str, float] = {}
    bad: list[str] = []
    for key, value in raw.items():
        if not isinstance(key, str) or not key:
            return {}, f"metric name {key!r} is not a non-empty string"
        try:
            metrics[key] = float(value)
        except (TypeError, ValueError):
            return {}, f"metric {key!r} is not a number: {value!r}"
        if not math.isfinite(metrics[key]) and key not in nan_ok:
            bad.append(key)
    if bad:
        return metrics, f"non-finite metrics: {', '.join(sorted(bad))}"
    return metrics, None


def run_one(task_path: str, scenario: Any, item: Item, nan_ok: Iterable[str] = ()) -> dict[str, Any]:
    """Run one item through the task and return its record (never raises for a failing run)."""
    _, law, params, seed = item
    t0 = time.perf_counter()
    try:
        raw = _task(task_path)(scenario, law, dict(params), int(seed))
        metrics, error = _check_metrics(raw, tuple(nan_ok))
    except Exception as exc:  # noqa: BLE001 - every failure of a run is data, not a crash of the sweep
        metrics, error = {}, _format_exc(exc)
    return make_record(item, metrics, error, time.perf_counter() - t0)


def make_record(item: Item, metrics: Mapping[str, float], error: str | None, wall_time_s: float,
                worker: str | None = None) -> dict[str, Any]:
    """The record of one run, as the store writes it (see :mod:`auvguide.sweep.store`)."""
    rid, law, params, seed = item
    return {
        "run_id": rid,
        "law": law,
        "seed": int(seed),
        "params": dict(params),
        "metrics": dict(metrics),
        "status": "failed" if error else "ok",
        "error": error,
        "wall_time_s": float(wall_time_s),
        "worker": worker if worker is not None else f"{_HOST}:{os.getpid()}",
    }


def _format_exc(exc: BaseException) -> str:
    last = traceback.extract_tb(exc.__traceback__)[-1:] if exc.__traceback__ else []
    where = f" (at {os.path.basename(last[0].filename)}:{last[0].lineno})" if last else ""
    return f"{type(exc).__name__}: {exc}{where}"


def timeout_error(run_timeout_s: float) -> str:
    """The error text of a run stopped by its timeout."""
    return f"timeout after {run_timeout_s:g} s"


#: How the error text of a run given up with its whole call (the engine's backstop) begins.
BACKSTOP_ERROR = "timeout: no result within"


def is_timeout(error: str | None, run_timeout_s: float | None) -> bool:
    """Whether a record's error is one of the run timeout's."""
    if not error or run_timeout_s is None:
        return False
    return error == timeout_error(run_timeout_s) or error.startswith(BACKSTOP_ERROR)


def run_watched(task_path: str, scenario: Any, item: Item, nan_ok: Iterable[str], run_timeout_s: float) -> dict[str, Any]:
    """:func:`run_one` in a helper thread, given up after ``run_timeout_s`` (the thread is abandoned)."""
    box: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    thread = threading.Thread(target=lambda: box.append(run_one(task_path, scenario, item, nan_ok)),
                              name=f"auvguide-sweep-run-{item[0]}", daemon=True)
    thread.start()
    thread.join(run_timeout_s)
    if box:
        return box[0]
    return make_record(item, {}, timeout_error(run_timeout_s), time.perf_counter() - t0)


def run_chunk(task_path: str, scenario: Any, items: list[Item], nan_ok: tuple[str, ...] = (),
              run_timeout_s: float | None = None) -> list[dict[str, Any]]:
    """Run the items one after the other; one record per item, in order.

    With ``run_timeout_s`` each run goes through :func:`run_watched` (the watchdog thread). In a
    local pool process the progress slot is kept up to date either way.
    """
    out = []
    slot = _SLOT
    for item in items:
        if slot is not None:
            slot.begin(item[0])
        try:
            if run_timeout_s is None:
                out.append(run_one(task_path, scenario, item, nan_ok))
            else:
                out.append(run_watched(task_path, scenario, item, nan_ok, run_timeout_s))
        finally:
            if slot is not None:
                slot.end()
    return out


# -- progress slots (local pool) ---------------------------------------------------------------

def run_token(rid: str) -> int:
    """A run id as a non-zero unsigned 64-bit integer (a slot holds this; 0 means idle)."""
    try:
        token = int(rid, 16) if len(rid) <= 16 else -1
    except ValueError:
        token = -1
    if token < 0:
        token = int.from_bytes(hashlib.blake2b(rid.encode("utf-8"), digest_size=8).digest(), "big")
    return token or 1


class ProgressSlots:
    """Shared memory with one slot per pool process: (pid, token of the current run, its start time).

    Created by the sweep process from the pool's multiprocessing context and handed to every pool
    process through the pool initializer, which claims a free slot (:meth:`claim`). Start times are
    ``time.monotonic()``, a system-wide clock on Linux, macOS and Windows, so the sweep process can
    compare them with its own. A slot is written in the order start, token (and cleared by writing
    the token 0), and read token, start, token again, so a reader never pairs a run with the start
    time of another.
    """

    def __init__(self, ctx, n: int):
        self.n = n
        self.pids = ctx.Array("q", n, lock=False)
        self.tokens = ctx.Array("Q", n, lock=False)
        self.starts = ctx.Array("d", n, lock=False)
        self.lock = ctx.Lock()
        self.index: int | None = None  # the slot this process claimed

    def claim(self) -> bool:
        """Claim a free slot for this process (False if none is left: its runs are not watched)."""
        with self.lock:
            for i in range(self.n):
                if self.pids[i] == 0:
                    self.pids[i] = os.getpid()
                    self.index = i
                    return True
        return False

    def begin(self, rid: str) -> None:
        i = self.index
        self.tokens[i] = 0
        self.starts[i] = time.monotonic()
        self.tokens[i] = run_token(rid)

    def end(self) -> None:
        self.tokens[self.index] = 0

    def read(self, i: int) -> tuple[int, int, float]:
        """(pid, token, start) of slot ``i``; token 0 when idle or when it changed while being read."""
        token = self.tokens[i]
        start = self.starts[i]
        if token != self.tokens[i]:
            token = 0
        return self.pids[i], token, start

    def clear(self, i: int) -> None:
        self.tokens[i] = 0


_SLOT: ProgressSlots | None = None


def install_slot(slots: ProgressSlots | None) -> None:
    """Pool initializer: claim a progress slot for this process."""
    global _SLOT
    if slots is not None and slots.claim():
        _SLOT = slots


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - exists, owned by someone else
        return True
    try:  # a killed process stays a zombie until reaped: that is dead too
        with open(f"/proc/{pid}/stat", "rb") as fh:
            return fh.read().rsplit(b")", 1)[1].split()[0] != b"Z"
    except OSError:
        return True


def watch_parent(sweep_pid: int, poll_s: float = 0.5) -> None:
    """Pool initializer: exit this process when the sweep process ``sweep_pid`` is gone.

    A ``ProcessPoolExecutor`` child blocks on its call queue forever if the sweep process is killed
    (``SIGKILL`` runs no clean-up). With the forkserver start method the child's parent is the fork
    server, which itself waits for its children, so the watch is on the sweep process's pid.
    """

    def loop() -> None:
        while True:
            time.sleep(poll_s)
            if not _alive(sweep_pid):
                os._exit(0)

    threading.Thread(target=loop, name="auvguide-sweep-parent-watch", daemon=True).start()
