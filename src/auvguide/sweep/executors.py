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
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
import signal
from typing import Any, Callable, Iterable

from auvguide.core.errors import AuvguideError, ConfigError


def available_cores() -> int:
    """Cores this process may run on (the CPU affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


def _pool_initializer(sweep_pid: int) -> None:
    # Ctrl-C reaches the whole process group: let only the sweep process handle it.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from auvguide.sweep.worker import watch_parent

    watch_parent(sweep_pid)


class Executor:
    """Base class; see the module docstring for the contract."""

    workers: int = 1
    description: str = "executor"

    def submit(self, fn: Callable, *args: Any):  # pragma: no cover - interface
        raise NotImplementedError

    # Every executor here hands out concurrent.futures.Future handles, so waiting is shared.
    def wait(self, handles: Iterable, timeout: float | None):
        done, not_done = cf.wait(list(handles), timeout=timeout, return_when=cf.FIRST_COMPLETED)
        return set(done), set(not_done)

    def result(self, handle):
        return handle.result()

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
    """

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
        self.description = f"local process pool ({n} workers, {start_method})"

    def _new_pool(self) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=self._ctx,
                                      initializer=_pool_initializer, initargs=(os.getpid(),))

    def submit(self, fn, *args):
        if self._pool is None:
            self._pool = self._new_pool()
        try:
            return self._pool.submit(fn, *args)
        except cf.process.BrokenProcessPool:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = self._new_pool()
            return self._pool.submit(fn, *args)

    def close(self, cancel: bool = False) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=not cancel, cancel_futures=cancel)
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
    """

    def __init__(self, address: str, connect_timeout_s: float = 30.0):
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
                bridge.set_result(f.result())
            except BaseException as exc:  # noqa: BLE001 - handed back through result()
                bridge.set_exception(exc)

        dask_future.add_done_callback(done)
        return bridge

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
