"""The sweep engine: runs a spec's runs on an executor and appends the results as they finish.

Guarantees:

1. Every run of the spec that is not already in ``DIR`` (``resume=True``) is executed once and written
   once, ``ok`` or ``failed``. A failing run (exception, NaN metric, dead worker process) never
   stops the sweep.
2. Results reach disk in atomically renamed Parquet parts at least every ``flush_interval_s``
   seconds while runs finish, and on normal exit, error or KeyboardInterrupt; a ``SIGKILL`` loses
   at most the runs finished since the last flush and those in flight.
3. Runs are grouped into chunks (consecutive runs) to amortise the per-call cost of the executor.
   A chunk whose call fails as a whole (its worker process died) is re-run one run at a time, in
   isolation, so the run that kills its worker is recorded as failed and the others complete. If no
   call has succeeded yet and three runs in a row lost their worker alone, the executor itself is
   broken (the workers cannot import the task, ...) and the engine raises ``AuvguideError``.
4. The metrics depend only on (scenario, law, parameters, seed): the executor, the chunking and the
   order of completion change nothing but ``wall_time_s`` and ``worker``.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from auvguide.core.errors import AuvguideError, ConfigError
from auvguide.sweep.executors import Executor, LocalExecutor
from auvguide.sweep.spec import SweepSpec
from auvguide.sweep.store import ResultStore, manifest_for
from auvguide.sweep.worker import Item, make_record, run_chunk


class Progress(Protocol):
    """What the engine reports while it runs (the CLI draws a tqdm bar from it)."""

    def start(self, todo: int, skipped: int, executor: str) -> None: ...

    def advance(self, done: int, failed: int) -> None: ...

    def close(self) -> None: ...


class _NoProgress:
    def start(self, todo, skipped, executor):
        pass

    def advance(self, done, failed):
        pass

    def close(self):
        pass


@dataclass(frozen=True)
class SweepSummary:
    """What one call of :func:`run_sweep` did (counts are runs)."""

    out_dir: Path
    total: int
    skipped: int
    ok: int
    failed: int
    wall_time_s: float
    executor: str
    chunksize: int
    parts_written: int

    @property
    def executed(self) -> int:
        return self.ok + self.failed


def auto_chunksize(n_todo: int, workers: int) -> int:
    """About eight chunks per worker, between 1 and 32 runs each."""
    return max(1, min(32, math.ceil(n_todo / (8 * max(1, workers)))))


def _prepare(store: ResultStore, spec: SweepSpec, resume: bool) -> set[str]:
    manifest = store.read_manifest()
    if not resume:
        if store.has_results():
            raise ConfigError("out", f"{store.root} already holds sweep results; pass --resume to continue "
                                     "that sweep or choose an empty directory")
        return set()
    if manifest is not None:
        old = manifest.get("spec", {})
        for key, new in (("task", spec.task), ("scenario_digest", spec.scenario_digest())):
            if old.get(key) != new:
                raise ConfigError("resume", f"{store.root} was written with a different {key} "
                                            f"({old.get(key)!r}, now {new!r}); use another directory")
    store.remove_temporaries()
    return store.finished_ids()


def run_sweep(
    spec: SweepSpec,
    out_dir: str | Path,
    *,
    executor: Executor | None = None,
    resume: bool = False,
    chunksize: int | None = None,
    flush_interval_s: float = 1.0,
    flush_rows: int = 2000,
    progress: Progress | None = None,
) -> SweepSummary:
    """Run ``spec`` into ``out_dir`` (see the module guarantees).

    ``executor`` defaults to a :class:`LocalExecutor` on every core (created and closed here; an
    executor passed in is left open). ``chunksize`` defaults to :func:`auto_chunksize`.
    """
    if chunksize is not None and (isinstance(chunksize, bool) or not isinstance(chunksize, int) or chunksize < 1):
        raise ConfigError("chunksize", f"must be an integer >= 1, got {chunksize!r}")
    if not flush_interval_s > 0:
        raise ConfigError("flush_interval_s", f"must be > 0, got {flush_interval_s!r}")
    progress = progress or _NoProgress()
    t0 = time.perf_counter()
    store = ResultStore(out_dir)
    store.lock()
    own_executor = executor is None
    executor = executor or LocalExecutor()  # cheap: its pool starts at the first submit
    completed = False
    try:
        finished = _prepare(store, spec, resume)
        runs = spec.runs()
        store.write_manifest(manifest_for(spec.to_manifest(), len(runs)))
        todo: list[Item] = [(r.run_id, r.law, dict(r.params), r.seed) for r in runs if r.run_id not in finished]
        size = chunksize or auto_chunksize(len(todo), executor.workers)
        progress.start(len(todo), len(runs) - len(todo), executor.description)
        counts = {"ok": 0, "failed": 0, "parts": 0}
        if todo:
            _drive(spec, executor, store, todo, size, flush_interval_s, flush_rows, progress, counts)
        completed = True
        return SweepSummary(
            out_dir=store.root, total=len(runs), skipped=len(runs) - len(todo), ok=counts["ok"],
            failed=counts["failed"], wall_time_s=time.perf_counter() - t0, executor=executor.description,
            chunksize=size, parts_written=counts["parts"],
        )
    finally:
        progress.close()
        if own_executor:
            executor.close(cancel=not completed)
        store.unlock()


def _drive(spec, executor, store, todo, size, flush_interval_s, flush_rows, progress, counts) -> None:
    queue = deque(todo[i:i + size] for i in range(0, len(todo), size))
    suspects: deque[list[Item]] = deque()  # runs of failed chunk calls, re-run one at a time
    window = 2 * executor.workers
    in_flight: dict = {}
    buffer: list[dict] = []
    last_flush = time.monotonic()
    args = (spec.task, spec.scenario)
    nan_ok = tuple(spec.nan_ok)
    calls_ok = lost_alone = 0  # to tell a broken executor (nothing ever works) from crashing runs

    def flush() -> None:
        nonlocal last_flush
        if buffer:
            store.write(buffer)
            counts["parts"] += 1
            buffer.clear()
        last_flush = time.monotonic()

    try:
        while queue or suspects or in_flight:
            if suspects:
                if not in_flight:  # isolation: a suspect runs alone
                    chunk = suspects.popleft()
                    in_flight[executor.submit(run_chunk, *args, chunk, nan_ok)] = (chunk, True)
            else:
                while queue and len(in_flight) < window:
                    chunk = queue.popleft()
                    in_flight[executor.submit(run_chunk, *args, chunk, nan_ok)] = (chunk, False)
            done, _ = executor.wait(in_flight, timeout=flush_interval_s)
            for handle in done:
                chunk, isolated = in_flight.pop(handle)
                try:
                    records = executor.result(handle)
                except Exception as exc:  # noqa: BLE001 - a lost call; decide per run below
                    if not isolated:
                        suspects.extend([item] for item in chunk)
                        continue
                    lost_alone += 1
                    if calls_ok == 0 and lost_alone >= 3:
                        raise AuvguideError(f"no call on {executor.description} has succeeded and {lost_alone} "
                                            f"runs lost their worker ({type(exc).__name__}: {exc}); the workers "
                                            "cannot run the task") from exc
                    records = [make_record(chunk[0], {}, f"worker lost while running this run: "
                                                         f"{type(exc).__name__}: {exc}", math.nan, worker="")]
                else:
                    calls_ok += 1
                n_failed = sum(r["status"] == "failed" for r in records)
                counts["ok"] += len(records) - n_failed
                counts["failed"] += n_failed
                buffer.extend(records)
                progress.advance(len(records), n_failed)
            if len(buffer) >= flush_rows or (buffer and time.monotonic() - last_flush >= flush_interval_s):
                flush()
    finally:
        flush()
