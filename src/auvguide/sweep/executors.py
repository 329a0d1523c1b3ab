"""Executors behind one small interface: a local process pool (default), a Dask cluster, in-process.

Contract of an executor (the engine relies on nothing else):

1. ``workers`` is the number of runs it can execute at the same time (> 0); ``description`` names it.
2. ``submit(fn, *args)`` schedules ``fn(*args)`` (``fn`` importable by module path, args picklable)
   and returns a handle.
3. ``wait(handles, timeout)`` returns ``(done, not_done)`` as soon as one handle is done or after
   ``timeout`` seconds (then ``done`` may be empty). It never raises for a failed handle.
4. ``result(handle)`` returns the value or raises the error of the call. An executor that lost its
   workers (a pool process died) recovers by itself on the next ``submit``. It raises
   :class:`~auvguide.core.errors.AuvguideError` only when it cannot go on at all (cluster gone).
5. ``close(cancel=False)`` releases everything it started (never a cluster it only connected to);
   with ``cancel`` it drops queued work. Executors are context managers.
6. ``cancel(handle)`` gives up a call, as far as the executor can (a running call may go on);
   ``locate(handle)`` names the worker a call is on, or returns None if it cannot tell.
7. Per-run timeouts. An executor with ``can_kill = True`` knows which run each of its worker
   processes is running and since when. ``kill_overdue(timeout_s)`` kills every process whose run
   has been running for more than ``timeout_s`` and returns ``(run token, worker, seconds)`` for
   each (:func:`~auvguide.sweep.worker.run_token`). A call lost to such a kill fails like a crashed
   one, and ``killed(handle)`` is then True, so the engine can tell it from a crash. An executor
   with ``can_kill = False`` cannot stop a run: the engine passes the timeout into the call, where a
   watchdog thread gives up the overdue run (:func:`~auvguide.sweep.worker.run_watched`), and it
   gives up a call that has not returned ``call_grace_s`` seconds after the longest it could take.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
import signal
import time
from typing import Any, Callable, Iterable

from auvguide.core.errors import AuvguideError, ConfigError


def available_cores() -> int:
    """Cores this process may run on (the CPU affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


def _pool_initializer(sweep_pid: int, slots=None) -> None:
    # Ctrl-C reaches the whole process group: let only the sweep process handle it.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from auvguide.sweep.worker import install_slot, watch_parent

    watch_parent(sweep_pid)
    install_slot(slots)


#: Seconds a call may take beyond its bound on an executor that cannot kill (start-up, transfer).
DEFAULT_CALL_GRACE_S = 30.0


class Executor:
    """Base class; see the module docstring for the contract."""

    workers: int = 1
    description: str = "executor"
    can_kill: bool = False
    call_grace_s: float = DEFAULT_CALL_GRACE_S

    def submit(self, fn: Callable, *args: Any):  # pragma: no cover - interface
        raise NotImplementedError

    # Every executor here hands out concurrent.futures.Future handles, so waiting is shared.
    def wait(self, handles: Iterable, timeout: float | None):
        done, not_done = cf.wait(list(handles), timeout=timeout, return_when=cf.FIRST_COMPLETED)
        return set(done), set(not_done)

    def result(self, handle):
        return handle.result()

    def cancel(self, handle) -> None:
        handle.cancel()

    def locate(self, handle) -> str | None:
        return None

    def kill_overdue(self, timeout_s: float) -> list[tuple[int, str, float]]:
        return []

    def killed(self, handle) -> bool:
        return False

    def close(self, cancel: bool = False) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close(cancel=exc_type is not None)


class LocalExecutor(Executor):
    """A ``ProcessPoolExecutor`` of ``workers`` processes (default: every core).

    Children start with the ``forkserver`` method where available (``spawn`` elsewhere), so they
    inherit no threads or locks of the sweep process; they ignore SIGINT and exit when the sweep
    process dies. ``preload`` names modules (the task's) to import once in the fork server instead of
    in every worker. A child that dies (segfault, ``os._exit``) breaks the pool: every call in flight
    then raises ``BrokenProcessPool`` and the next ``submit`` starts a fresh pool.

    Each child writes the run it is running into a shared progress slot
    (:class:`~auvguide.sweep.worker.ProgressSlots`), so :meth:`kill_overdue` can ``SIGKILL`` the
    child of an overdue run. That breaks the pool like a crash: the other children are terminated
    too and every call in flight fails (``killed(handle)`` is True for them); a fresh pool starts
    at the next ``submit``.
    """

    can_kill = True

    def __init__(self, workers: int | None = None, start_method: str | None = None, preload: Iterable[str] = ()):
        n = available_cores() if workers is None else workers
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ConfigError("workers", f"must be an integer >= 1, got {workers!r}")
        self.workers = n
        if start_method is None:
            start_method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
        self._ctx = mp.get_context(start_method)
        if start_method == "forkserver":
            # Imported once in the fork server, inherited by every worker it forks.
            self._ctx.set_forkserver_preload(["auvguide.sweep.worker", *preload])
        self._pool: cf.ProcessPoolExecutor | None = None
        self._slots = None
        self._generation = 0  # pools started so far; each handle remembers its pool's
        self._killed_generations: set[int] = set()
        self.description = f"local process pool ({n} workers, {start_method})"

    def _new_pool(self) -> cf.ProcessPoolExecutor:
        from auvguide.sweep.worker import ProgressSlots

        self._generation += 1
        self._slots = ProgressSlots(self._ctx, self.workers)
        return cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=self._ctx,
                                      initializer=_pool_initializer, initargs=(os.getpid(), self._slots))

    def submit(self, fn, *args):
        if self._pool is None:
            self._pool = self._new_pool()
        try:
            handle = self._pool.submit(fn, *args)
        except cf.process.BrokenProcessPool:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = self._new_pool()
            handle = self._pool.submit(fn, *args)
        handle.auvguide_generation = self._generation
        return handle

    def kill_overdue(self, timeout_s: float) -> list[tuple[int, str, float]]:
        """SIGKILL each pool process whose run started more than ``timeout_s`` s ago (contract 7)."""
        from auvguide.sweep.worker import _HOST

        if self._pool is None or self._slots is None:
            return []
        # Only processes of this pool are killed, by pid (None once the pool has shut down).
        procs = getattr(self._pool, "_processes", None) or {}
        now = time.monotonic()
        out = []
        for i in range(self._slots.n):
            pid, token, start = self._slots.read(i)
            if token == 0 or pid not in procs or now - start <= timeout_s:
                continue
            try:
                os.kill(pid, getattr(signal, "SIGKILL", signal.SIGTERM))
            except ProcessLookupError:
                continue
            self._slots.clear(i)
            self._killed_generations.add(self._generation)
            out.append((token, f"{_HOST}:{pid}", now - start))
        return out

    def killed(self, handle) -> bool:
        return getattr(handle, "auvguide_generation", None) in self._killed_generations

    def close(self, cancel: bool = False) -> None:
        if self._pool is not None:
            procs = list((getattr(self._pool, "_processes", None) or {}).values())
            self._pool.shutdown(wait=not cancel, cancel_futures=cancel)
            if cancel:
                # The runs in flight are dropped: stop them now, or a hung one would keep this
                # process from exiting (the pool joins its processes at interpreter exit).
                for proc in procs:
                    if proc.is_alive():
                        proc.kill()
            self._pool = None


class InlineExecutor(Executor):
    """Runs each call in this process at ``submit`` (debugging; a crashing run ends the sweep)."""

    workers = 1
    description = "inline (this process)"

    def submit(self, fn, *args):
        fut: cf.Future = cf.Future()
        try:
            fut.set_result(fn(*args))
        except Exception as exc:  # noqa: BLE001 - handed back through result()
            fut.set_exception(exc)
        return fut



class DaskExecutor(Executor):
    """Runs on an existing Dask distributed cluster (``tcp://HOST:PORT``); needs ``dask[distributed]``.

    ``workers`` is the cluster's total thread count when connecting (waiting up to
    ``connect_timeout_s`` for a first worker). Closing disconnects; the cluster keeps running.

    It cannot kill a run (contract 7): a run over its timeout is given up by a watchdog thread in
    the worker and keeps running there in its abandoned thread until it ends or the worker
    restarts. ``call_grace_s`` is the slack a call gets (start-up, transfer) before the engine
    gives it up as stuck.
    """

    def __init__(self, address: str, connect_timeout_s: float = 30.0, call_grace_s: float = DEFAULT_CALL_GRACE_S):
        if isinstance(call_grace_s, bool) or not isinstance(call_grace_s, (int, float)) or not call_grace_s >= 0:
            raise ConfigError("call_grace_s", f"must be a number >= 0, got {call_grace_s!r}")
        self.call_grace_s = float(call_grace_s)
        try:
            from distributed import Client
        except ImportError:
            raise AuvguideError("--scheduler needs dask[distributed]: pip install 'auvguide[dask]'") from None
        try:
            self.client = Client(address, timeout=connect_timeout_s, set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise AuvguideError(f"cannot connect to the Dask scheduler at {address}: {exc}") from None
        try:
            self.client.wait_for_workers(1, timeout=connect_timeout_s)
        except (TimeoutError, OSError) as exc:
            self.client.close()
            raise AuvguideError(f"the Dask cluster at {address} has no workers: {exc}") from None
        self.workers = max(1, sum(self.client.nthreads().values()))
        self.address = address
        self.description = f"dask cluster {address} ({self.workers} worker threads)"

    def submit(self, fn, *args):
        # Bridge to a concurrent.futures.Future, so waiting needs no default Dask client.
        dask_future = self.client.submit(fn, *args, pure=False)
        bridge: cf.Future = cf.Future()
        bridge.dask_future = dask_future  # keeps the task alive on the cluster

        def done(f) -> None:
            try:
                value = f.result()
            except BaseException as exc:  # noqa: BLE001 - handed back through result()
                outcome = (bridge.set_exception, exc)
            else:
                outcome = (bridge.set_result, value)
            try:
                outcome[0](outcome[1])
            except cf.InvalidStateError:  # the engine gave the call up (cancel) before it ended
                pass

        dask_future.add_done_callback(done)
        return bridge

    def cancel(self, handle) -> None:
        # The scheduler forgets the task; a thread already running it on a worker goes on.
        handle.dask_future.cancel()
        handle.cancel()

    def locate(self, handle) -> str | None:
        key = handle.dask_future.key
        try:
            processing = self.client.processing()
        except Exception:  # noqa: BLE001 - only for an error message
            return None
        return next((worker for worker, keys in processing.items() if key in keys), None)

    def result(self, handle):
        try:
            return handle.result()
        except Exception:
            if self.client.status not in ("running", "connecting"):
                raise AuvguideError(f"lost the Dask scheduler at {self.address} (client {self.client.status})") from None
            raise

    def close(self, cancel: bool = False) -> None:
        # Closing the client releases its futures: the scheduler forgets queued work either way.
        self.client.close()


def make_executor(scheduler: str | None = None, workers: int | None = None, task: str | None = None) -> Executor:
    """The CLI's choice: Dask if ``scheduler`` is given, else ``workers`` local processes (0 = inline).

    ``task`` (``"module:function"``) lets the local pool preload the task's module.
    """
    if scheduler:
        return DaskExecutor(scheduler)
    if workers == 0:
        return InlineExecutor()
    return LocalExecutor(workers, preload=[task.split(":")[0]] if task else ())
