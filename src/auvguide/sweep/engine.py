"""The sweep engine: runs a spec's runs on an executor and appends the results as they finish.

Guarantees:

1. Every run of the spec that is not already in ``DIR`` (``resume=True``) is executed once and written
   once, ``ok`` or ``failed``. A failing run (exception, NaN metric, dead worker process, timeout)
   never stops the sweep. With ``retry_failed=True`` the runs whose newest row in ``DIR`` is
   ``failed`` are executed again and get a new row (:func:`~auvguide.sweep.store.load_results`
   keeps the newest row of each run id).
2. Results reach disk in atomically renamed Parquet parts at least every ``flush_interval_s``
   seconds while runs finish, and on normal exit, error or KeyboardInterrupt; a ``SIGKILL`` loses
   at most the runs finished since the last flush and those in flight.
3. Runs are grouped into chunks (consecutive runs) to amortise the per-call cost of the executor.
   A chunk whose call fails as a whole (its worker process died) is re-run one run at a time, in
   isolation, so the run that kills its worker is recorded as failed and the others complete. If no
   call has succeeded yet and three runs in a row lost their worker alone, the executor itself is
   broken (the workers cannot import the task, ...) and the engine raises ``AuvguideError``.
   If the executor itself is lost (the Dask scheduler died: ``ExecutorLost``), the sweep stops at
   once with that error; the runs finished so far are flushed and ``resume=True`` continues.
4. The metrics depend only on (scenario, law, parameters, seed): the executor, the chunking and the
   order of completion change nothing but ``wall_time_s`` and ``worker``.
5. With a run timeout ``S`` (``spec.run_timeout_s`` or ``run_timeout_s=``), a run still going after
   ``S`` seconds is recorded as failed with the error ``timeout after S s`` and the sweep goes on:
   * on an executor that can kill (the local pool), the engine kills the process running it. The
     other calls the pool loses with it are run again (the lost runs of the overdue run's own call
     too); a run is never recorded twice;
   * on other executors (Dask, inline) a watchdog thread in the call gives the run up and leaves
     it running in that thread (see :mod:`auvguide.sweep.worker`). As a backstop, a call that has
     not returned ``call_grace_s`` plus ``S`` times the runs in flight when it was submitted
     (all of which it may wait for) is given up: its runs are recorded as failed (``timeout: no
     result ...``) and the call is cancelled.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from auvguide.core.errors import AuvguideError, ConfigError
from auvguide.sweep.executors import Executor, ExecutorLost, LocalExecutor
from auvguide.sweep.spec import SweepSpec, check_timeout
from auvguide.sweep.store import ResultStore, manifest_for
from auvguide.sweep.worker import BACKSTOP_ERROR, Item, is_timeout, make_record, run_chunk, run_token, timeout_error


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
    retried: int = 0  # runs executed again because their stored row was failed (retry_failed)
    timed_out: int = 0  # runs recorded as failed by the run timeout (included in failed)
    skipped_failed: int = 0  # skipped runs (resume) whose stored row is failed
    first_error: str | None = None  # the error of the first failed run of the spec (this call's or stored)

    @property
    def failed_total(self) -> int:
        """Runs of the spec whose newest row in the directory is failed (this call's and skipped)."""
        return self.failed + self.skipped_failed

    @property
    def executed(self) -> int:
        return self.ok + self.failed


def auto_chunksize(n_todo: int, workers: int) -> int:
    """About eight chunks per worker, between 1 and 32 runs each."""
    return max(1, min(32, math.ceil(n_todo / (8 * max(1, workers)))))


def _prepare(store: ResultStore, spec: SweepSpec, resume: bool, retry_failed: bool) -> tuple[set[str], set[str]]:
    """(run ids to skip, run ids stored as failed that are run again)."""
    manifest = store.read_manifest()
    if not resume:
        if store.has_results():
            raise ConfigError("out", f"{store.root} already holds sweep results; pass --resume to continue "
                                     "that sweep or choose an empty directory")
        return set(), set()
    if manifest is not None:
        old = manifest.get("spec", {})
        for key, new in (("task", spec.task), ("scenario_digest", spec.scenario_digest())):
            if old.get(key) != new:
                raise ConfigError("resume", f"{store.root} was written with a different {key} "
                                            f"({old.get(key)!r}, now {new!r}); use another directory")
    store.remove_temporaries()
    latest = store.latest_status()
    if not retry_failed:
        return set(latest), set()
    failed = {rid for rid, status in latest.items() if status != "ok"}
    return set(latest) - failed, failed


def run_sweep(
    spec: SweepSpec,
    out_dir: str | Path,
    *,
    executor: Executor | None = None,
    resume: bool = False,
    retry_failed: bool = False,
    run_timeout_s: float | None = None,
    chunksize: int | None = None,
    flush_interval_s: float = 1.0,
    flush_rows: int = 2000,
    progress: Progress | None = None,
) -> SweepSummary:
    """Run ``spec`` into ``out_dir`` (see the module guarantees).

    ``executor`` defaults to a :class:`LocalExecutor` on every core (created and closed here; an
    executor passed in is left open). ``chunksize`` defaults to :func:`auto_chunksize`.
    ``resume`` skips the runs already in ``out_dir``; with ``retry_failed`` too, the runs stored as
    failed are run again. ``run_timeout_s`` (seconds) overrides ``spec.run_timeout_s``.
    """
    if retry_failed and not resume:
        raise ConfigError("retry_failed", "needs resume (re-running failed runs continues an existing sweep)")
    timeout = check_timeout("run_timeout_s", run_timeout_s) if run_timeout_s is not None else spec.run_timeout_s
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
        finished, retry = _prepare(store, spec, resume, retry_failed)
        runs = spec.runs()
        manifest = spec.to_manifest()
        manifest["run_timeout_s"] = timeout
        store.write_manifest(manifest_for(manifest, len(runs)))
        todo: list[Item] = [(r.run_id, r.law, dict(r.params), r.seed) for r in runs if r.run_id not in finished]
        size = chunksize or auto_chunksize(len(todo), executor.workers)
        if todo:
            executor.start()  # before the progress bar's thread (a local pool is then forked)
        progress.start(len(todo), len(runs) - len(todo), executor.description)
        counts = {"ok": 0, "failed": 0, "parts": 0, "timed_out": 0, "errors": {}}
        if todo:
            try:
                _drive(spec, executor, store, todo, size, flush_interval_s, flush_rows, progress, counts, timeout)
            except ExecutorLost as exc:
                kept = len(runs) - len(todo) + counts["ok"] + counts["failed"]
                raise ExecutorLost(f"{exc}; the sweep stopped: {kept} of {len(runs)} runs are in "
                                   f"{store.runs_dir}, continue with --resume") from None
        completed = True
        # The first failure in the spec's run order: this call's, or one stored and skipped.
        ids = {r.run_id for r in runs}
        stored = {rid: e for rid, e in (store.latest_errors() if resume else {}).items()
                  if rid in finished and rid in ids}
        errors = {**stored, **counts["errors"]}
        first = next((errors[r.run_id] for r in runs if r.run_id in errors), None)
        return SweepSummary(
            out_dir=store.root, total=len(runs), skipped=len(runs) - len(todo), ok=counts["ok"],
            failed=counts["failed"], wall_time_s=time.perf_counter() - t0, executor=executor.description,
            chunksize=size, parts_written=counts["parts"], retried=sum(item[0] in retry for item in todo),
            timed_out=counts["timed_out"], skipped_failed=len(stored), first_error=first,
        )
    finally:
        progress.close()
        if own_executor:
            executor.close(cancel=not completed)
        store.unlock()


@dataclass
class _Call:
    """A call in flight: its runs, whether it is an isolated suspect, when it is given up."""

    chunk: list[Item]
    isolated: bool
    submitted: float
    deadline: float = math.inf


def _drive(spec, executor, store, todo, size, flush_interval_s, flush_rows, progress, counts, run_timeout_s) -> None:
    queue = deque(todo[i:i + size] for i in range(0, len(todo), size))
    suspects: deque[list[Item]] = deque()  # runs of failed chunk calls, re-run one at a time
    window = 2 * executor.workers
    in_flight: dict = {}
    buffer: list[dict] = []
    last_flush = time.monotonic()
    args = (spec.task, spec.scenario)
    nan_ok = tuple(spec.nan_ok)
    calls_ok = lost_alone = 0  # to tell a broken executor (nothing ever works) from crashing runs
    # Run timeouts: kill the overdue run's process (local pool), or a watchdog in the call (others).
    kill = run_timeout_s is not None and executor.can_kill
    watchdog_s = run_timeout_s if run_timeout_s is not None and not kill else None
    poll_s = flush_interval_s if run_timeout_s is None else min(flush_interval_s, max(0.05, run_timeout_s / 10))
    by_token = {run_token(item[0]): item for item in todo}
    killed: dict[str, dict] = {}  # run id -> its timeout record, until its lost call comes back

    def flush() -> None:
        nonlocal last_flush
        if buffer:
            store.write(buffer)
            counts["parts"] += 1
            buffer.clear()
        last_flush = time.monotonic()

    def submit(chunk: list[Item], isolated: bool) -> None:
        now = time.monotonic()
        call = _Call(chunk, isolated, now)
        if watchdog_s is not None:  # the longest the call can take if every run ends or is given up
            ahead = sum(len(c.chunk) for c in in_flight.values()) + len(chunk)
            call.deadline = now + executor.call_grace_s + watchdog_s * ahead
        in_flight[executor.submit(run_chunk, *args, chunk, nan_ok, watchdog_s)] = call

    def record(records: list[dict]) -> None:
        n_failed = sum(r["status"] == "failed" for r in records)
        counts["ok"] += len(records) - n_failed
        counts["failed"] += n_failed
        counts["timed_out"] += sum(is_timeout(r["error"], run_timeout_s) for r in records)
        counts["errors"].update((r["run_id"], r["error"] or "failed") for r in records if r["status"] == "failed")
        buffer.extend(records)
        progress.advance(len(records), n_failed)

    try:
        while queue or suspects or in_flight:
            if suspects:
                if not in_flight:  # isolation: a suspect runs alone
                    submit(suspects.popleft(), True)
            else:
                while queue and len(in_flight) < window:
                    submit(queue.popleft(), False)
            done, _ = executor.wait(in_flight, timeout=poll_s)
            if kill:
                for token, worker, ran_s in executor.kill_overdue(run_timeout_s):
                    item = by_token.get(token)
                    if item is not None:
                        killed[item[0]] = make_record(item, {}, timeout_error(run_timeout_s), ran_s, worker=worker)
            for handle in done:
                call = in_flight.pop(handle)
                chunk = call.chunk
                try:
                    records = executor.result(handle)
                except ExecutorLost:  # the cluster is gone: no run is to blame (run_sweep says so)
                    raise
                except Exception as exc:  # noqa: BLE001 - a lost call; decide per run below
                    if kill and executor.killed(handle):
                        # Lost to a timeout kill: record the overdue run, run the others again.
                        rest = [item for item in chunk if item[0] not in killed]
                        record([killed.pop(item[0]) for item in chunk if item[0] in killed])
                        if rest:
                            (suspects if call.isolated else queue).appendleft(rest)
                        continue
                    if not call.isolated:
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
                    for item in chunk:  # it ended before the kill took effect: the real record wins
                        killed.pop(item[0], None)
                record(records)
            if watchdog_s is not None:
                now = time.monotonic()
                for handle, call in list(in_flight.items()):
                    if now > call.deadline:
                        del in_flight[handle]
                        where = executor.locate(handle)
                        executor.cancel(handle)
                        n = len(call.chunk)
                        error = (f"{BACKSTOP_ERROR} {now - call.submitted:.0f} s (its call of {n} "
                                 f"run{'s' if n != 1 else ''} on {executor.description} did not return; "
                                 f"{f'worker {where}' if where else 'its worker'} may be stuck, for example in "
                                 "code that holds the GIL, or the call was queued behind one that is)")
                        record([make_record(item, {}, error, now - call.submitted, worker="") for item in call.chunk])
            if len(buffer) >= flush_rows or (buffer and time.monotonic() - last_flush >= flush_interval_s):
                flush()
            executor.check()  # ExecutorLost: the scheduler or every worker is gone (no call may ever finish)
    finally:
        flush()
