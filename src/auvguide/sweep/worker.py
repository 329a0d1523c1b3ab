"""What runs inside a worker (a pool process or a Dask worker): a chunk of runs through the task.

Everything here is importable by module path and takes only picklable values, so the same function
runs in a ``ProcessPoolExecutor`` child and on a Dask worker. A run never raises out of
:func:`run_chunk`: an exception, a non-number or a NaN metric becomes a record with
``status = "failed"`` and the error text.
"""

from __future__ import annotations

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


def run_chunk(task_path: str, scenario: Any, items: list[Item], nan_ok: tuple[str, ...] = ()) -> list[dict[str, Any]]:
    """Run the items one after the other; one record per item, in order."""
    return [run_one(task_path, scenario, item, nan_ok) for item in items]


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
