"""Executors behind one small interface: a local process pool (default), a Dask cluster, in-process.

Contract of an executor (the engine relies on nothing else):

1. ``workers`` is the number of runs it can execute at the same time (> 0); ``description`` names it.
2. ``submit(fn, *args)`` schedules ``fn(*args)`` (``fn`` importable by module path, args picklable)
   and returns a handle.
3. ``wait(handles, timeout)`` returns ``(done, not_done)`` as soon as one handle is done or after
   ``timeout`` seconds (then ``done`` may be empty). It never raises for a failed handle.
4. ``result(handle)`` returns the value or raises the error of the call. An executor that lost its
   workers (a pool process died) recovers by itself on the next ``submit``. It raises
   :class:`ExecutorLost` (an :class:`~auvguide.core.errors.AuvguideError`) only when it cannot go
   on at all (the connection to the Dask scheduler is lost); ``check()`` raises it too, and the
   engine calls it while it waits. The engine then stops the sweep and keeps what finished.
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
8. ``start()`` starts workers whose start is deferred to the first ``submit`` (optional; the engine
   calls it before it starts threads of its own, so that a local pool can be forked).
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import multiprocessing as mp
import os
import re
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
    # A forked child inherits the sweep process's Python signal handlers (its SIGTERM flush, for
    # one): they are the sweep's, never a worker's. Back to the defaults; Ctrl-C reaches the whole
    # process group, so only the sweep process handles SIGINT.
    for sig in signal.valid_signals():
        try:
            if callable(signal.getsignal(sig)):
                signal.signal(sig, signal.SIG_DFL)
        except (OSError, ValueError, TypeError):  # pragma: no cover - a signal Python cannot set
            pass
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from auvguide.sweep.worker import install_slot, watch_parent

    watch_parent(sweep_pid)
    install_slot(slots)


def _started() -> int:
    """The no-op call :meth:`LocalExecutor.start` submits: it makes the pool start its processes."""
    return os.getpid()


def choose_start_method(requested: str | None = None) -> str:
    """How a new pool starts its processes: ``requested`` if given, else ``fork`` where the platform has
    it and this process runs no other Python thread, else ``forkserver`` (``spawn`` where neither exists).

    A forked child starts as a copy of this process: modules imported, scenarios prepared and kernels
    loaded here are there at once (a pool of a warm process starts in about 0.1 s, against 1.5-3 s with
    the fork server on 2 cores, docs/sweep.md). ``fork`` is unsafe only when another thread may hold a
    lock at the moment of the fork (the child would wait on it forever); with one thread no lock is
    held by anyone else. Threads of C libraries (OpenBLAS) protect themselves with ``pthread_atfork``.
    A process with threads (a Dask client, a progress monitor, a pool's own manager thread when a
    broken pool is replaced) gets the fork server, whose children inherit no thread and no lock.
    """
    import threading

    methods = mp.get_all_start_methods()
    if requested is not None:
        if requested not in methods:
            raise ConfigError("start_method", f"must be one of {', '.join(methods)}, got {requested!r}")
        return requested
    if "fork" in methods and threading.active_count() == 1:
        return "fork"
    return "forkserver" if "forkserver" in methods else "spawn"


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

    def check(self) -> None:
        """Raise :class:`ExecutorLost` if the executor cannot go on (contract 4)."""

    def start(self) -> None:
        """Start the workers now if starting them is deferred (default: nothing to do)."""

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

    Each pool's children are started as :func:`choose_start_method` says (``start_method`` forces one):
    forked from this process when it runs no other thread, so they start with what it has loaded,
    else from the fork server (which imports the worker module and ``preload``, the task's modules,
    once), so they inherit no threads or locks of the sweep process. They ignore SIGINT, take no
    signal handler of the sweep process, and exit when the sweep process dies. A child that dies
    (segfault, ``os._exit``) breaks the pool: every call in flight then raises ``BrokenProcessPool``
    and the next ``submit`` starts a fresh pool.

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
        if start_method is not None:
            choose_start_method(start_method)  # an unknown method is refused here, not at the first submit
        self.workers = n
        self._start_method = start_method
        self._preload = ["auvguide.sweep.worker", *preload]
        self._ctx = None
        self.start_method: str | None = None  # of the current pool, once started
        self._pool: cf.ProcessPoolExecutor | None = None
        self._slots = None
        self._generation = 0  # pools started so far; each handle remembers its pool's
        self._killed_generations: set[int] = set()
        self.description = f"local process pool ({n} workers)"

    def _new_pool(self) -> cf.ProcessPoolExecutor:
        import sys

        from auvguide.sweep.worker import ProgressSlots

        method = choose_start_method(self._start_method)
        self._ctx = mp.get_context(method)
        if method == "forkserver":
            # Imported once in the fork server, inherited by every worker it forks.
            self._ctx.set_forkserver_preload(list(self._preload))
        elif method == "fork":
            for stream in (sys.stdout, sys.stderr):  # a child must not inherit (and repeat) buffered output
                try:
                    stream.flush()
                except (AttributeError, OSError, ValueError):
                    pass
        self.start_method = method
        self.description = f"local process pool ({self.workers} workers, {method})"
        self._generation += 1
        self._slots = ProgressSlots(self._ctx, self.workers)
        return cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=self._ctx,
                                      initializer=_pool_initializer, initargs=(os.getpid(), self._slots))

    def _pool_submit(self, fn, *args):
        if self.start_method != "fork":
            return self._pool.submit(fn, *args)
        import warnings

        # The pool forks its processes in its first submit. Python 3.12+ warns about a fork in a
        # process with other OS threads (it counts those of C libraries too); this process was checked
        # to run no other Python thread (choose_start_method).
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=r".*multi-threaded.*fork", category=DeprecationWarning)
            return self._pool.submit(fn, *args)

    def start(self) -> None:
        """Start the pool's processes now (the engine calls this before it starts any thread of its own,
        a progress bar's for one, so that the pool can be forked). Optional: ``submit`` starts it too."""
        if self._pool is None:
            self._pool = self._new_pool()
            self._pool_submit(_started)

    def submit(self, fn, *args):
        if self._pool is None:
            self._pool = self._new_pool()
        try:
            handle = self._pool_submit(fn, *args)
        except cf.process.BrokenProcessPool:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = self._new_pool()
            handle = self._pool_submit(fn, *args)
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



class ExecutorLost(AuvguideError):
    """The executor cannot go on at all (the Dask scheduler is gone): the sweep stops, resumable."""


#: Address schemes of a Dask scheduler that ``auvguide sweep`` accepts.
SCHEDULER_SCHEMES = ("tcp", "tls")
_LABEL = r"[A-Za-z0-9]([A-Za-z0-9\-]{0,61}[A-Za-z0-9])?"
_HOSTNAME = re.compile(rf"^(?=.{{1,253}}$){_LABEL}(\.{_LABEL})*$")


def parse_scheduler_address(address: Any, fieldname: str = "scheduler") -> tuple[str, str, int]:
    """``(scheme, host, port)`` of ``tcp://HOST:PORT`` or ``tls://HOST:PORT`` (``[v6]`` hosts too).

    A ``HOST:PORT`` without a scheme means ``tcp://``. Anything that cannot be a scheduler address
    raises :class:`ConfigError` naming ``fieldname``; nothing is resolved or opened here.
    """
    import ipaddress

    expected = "expected tcp://HOST:PORT or tls://HOST:PORT"
    if not isinstance(address, str) or not address.strip():
        raise ConfigError(fieldname, f"must be a Dask scheduler address, got {address!r} ({expected})")
    text = address.strip()
    scheme, sep, rest = text.partition("://")
    if not sep:
        scheme, rest = "tcp", text
    if scheme not in SCHEDULER_SCHEMES:
        raise ConfigError(fieldname, f"unsupported scheme {scheme!r} in {address!r} ({expected})")
    if rest.startswith("["):
        host, bracket, tail = rest[1:].partition("]")
        if not bracket or not tail.startswith(":"):
            raise ConfigError(fieldname, f"{address!r} is not a scheduler address ({expected})")
        port_text = tail[1:]
        try:
            ipaddress.IPv6Address(host)
        except ValueError:
            raise ConfigError(fieldname, f"{host!r} in {address!r} is not an IPv6 address") from None
    else:
        host, colon, port_text = rest.rpartition(":")
        if not colon or not host:
            raise ConfigError(fieldname, f"{address!r} is not a scheduler address: no port ({expected})")
        if not _HOSTNAME.match(host):
            raise ConfigError(fieldname, f"{host!r} in {address!r} is not a host name or IP address")
    if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise ConfigError(fieldname, f"port {port_text!r} in {address!r} must be an integer in 1..65535")
    return scheme, host, int(port_text)


def _probe(scheme: str, host: str, port: int, timeout_s: float, security) -> None:
    """Open a TCP connection (and, for tls, complete the TLS handshake) to fail fast and clearly.

    Raises :class:`AuvguideError` with the OS / TLS reason (refused, unknown host, time-out,
    certificate not trusted).
    """
    import socket
    import ssl

    address = f"{scheme}://{host}:{port}"
    ctx = None
    if scheme == "tls":
        try:
            ctx = security.get_connection_args("client")["ssl_context"]
        except (ssl.SSLError, OSError, ValueError) as exc:  # a PEM file that is no certificate or key
            raise ConfigError("tls-cert", f"cannot load the TLS files: "
                                          f"{getattr(exc, 'reason', None) or exc}") from None
        if ctx is None:
            raise ConfigError("tls-cert", "a tls:// scheduler needs this client's certificate and key")
    try:
        sock = socket.create_connection((host, port), timeout=timeout_s)
    except socket.gaierror as exc:
        raise AuvguideError(f"cannot connect to the Dask scheduler at {address}: cannot resolve {host!r} "
                            f"({exc.strerror or exc})") from None
    except (TimeoutError, socket.timeout):
        raise AuvguideError(f"cannot connect to the Dask scheduler at {address}: no answer within "
                            f"{timeout_s:g} s") from None
    except OSError as exc:
        raise AuvguideError(f"cannot connect to the Dask scheduler at {address}: "
                            f"{exc.strerror or exc}") from None
    try:
        if ctx is not None:
            try:
                tls = ctx.wrap_socket(sock, server_hostname=host if ctx.check_hostname else None)
            except (ssl.SSLError, OSError) as exc:
                raise AuvguideError(f"TLS handshake with the Dask scheduler at {address} failed: "
                                    f"{getattr(exc, 'reason', None) or exc}") from None
            with tls:
                # With TLS 1.3 the server checks the client's certificate after the client's side of the
                # handshake is done: its refusal is an alert (or a close) on the first read.
                tls.settimeout(min(timeout_s, 1.0))
                try:
                    data = tls.recv(1)
                except (TimeoutError, socket.timeout):
                    data = None  # the scheduler waits for the client to speak: accepted
                except (ssl.SSLError, OSError) as exc:
                    raise AuvguideError(f"the Dask scheduler at {address} refused this client's certificate: "
                                        f"{getattr(exc, 'reason', None) or exc}") from None
                if data == b"":
                    raise AuvguideError(f"the Dask scheduler at {address} closed the connection after the TLS "
                                        "handshake (it did not accept this client's certificate?)")
    finally:
        sock.close()


def _client_class(start_timeout_s: float):
    """``distributed.Client`` whose start gives up after ``start_timeout_s`` (a server that accepts
    the connection and never answers would hold it for ever) and, when its start fails, closes at
    once (its ``__del__`` would wait twice the connect time-out and print a traceback at exit)."""
    from contextlib import suppress

    from distributed import Client

    class _Client(Client):
        def start(self, **kwargs):
            try:
                super().start(callback_timeout=start_timeout_s, **kwargs)
            except BaseException:
                with suppress(Exception):
                    self.close(timeout=1)
                self.status = "closed"
                with suppress(Exception):
                    self._loop_runner.stop()
                raise

    return _Client


def make_security(tls_ca_file=None, tls_cert=None, tls_key=None):
    """A ``distributed.security.Security`` for a ``tls://`` scheduler, from the three files (PEM).

    A file not given comes from Dask's own configuration (``distributed.comm.tls.ca-file``,
    ``distributed.comm.tls.client.cert`` / ``.key``, e.g. in ``~/.config/dask/distributed.yaml``).
    Dask's TLS is mutual: the client needs a certificate signed by a CA the scheduler trusts, and
    trusts the scheduler's certificate through the CA file. Files are checked here (ConfigError
    naming the option): each must exist, be readable and PEM; a key needs a certificate.
    """
    for option, path in (("tls-ca-file", tls_ca_file), ("tls-cert", tls_cert), ("tls-key", tls_key)):
        if path is None:
            continue
        try:
            with open(path, "rb") as fh:
                head = fh.read(4096)
        except OSError as exc:
            raise ConfigError(option, f"cannot read {path}: {exc.strerror or exc}") from None
        if b"-----BEGIN " not in head:
            raise ConfigError(option, f"{path} is not a PEM file")
    if tls_key is not None and tls_cert is None:
        raise ConfigError("tls-key", "needs --tls-cert (the certificate of that key)")
    try:
        from distributed.security import Security
    except ImportError:
        raise ConfigError("scheduler", "needs the 'sweep' extra (no module named 'distributed'): "
                                           "pip install 'auvguide[sweep]'") from None
    config = Security()  # Dask's configuration (distributed.comm.tls.*)
    ca_file = tls_ca_file or config.tls_ca_file
    cert, key = (tls_cert, tls_key) if tls_cert is not None else (config.tls_client_cert, config.tls_client_key)
    if not ca_file:
        raise ConfigError("tls-ca-file", "a tls:// scheduler needs the cluster's CA certificate "
                                         "(--tls-ca-file, or distributed.comm.tls.ca-file in the Dask config)")
    if not cert:
        raise ConfigError("tls-cert", "a tls:// scheduler needs this client's certificate, Dask's TLS is mutual "
                                      "(--tls-cert/--tls-key, or distributed.comm.tls.client.cert in the Dask config)")
    security = Security(tls_ca_file=ca_file, tls_client_cert=cert, tls_client_key=key, require_encryption=True)
    import ssl

    try:  # loads the files: a PEM that holds no certificate or no matching key is refused here
        security.get_connection_args("client")
    except (ssl.SSLError, OSError, ValueError) as exc:
        raise ConfigError("tls-cert", f"cannot load the TLS files ({ca_file}, {cert}, {key}): "
                                      f"{getattr(exc, 'reason', None) or exc}") from None
    return security


class DaskExecutor(Executor):
    """Runs on an existing Dask distributed cluster (``tcp://HOST:PORT`` or ``tls://HOST:PORT``);
    needs ``dask[distributed]`` (the ``sweep`` extra).

    The address is checked first (:func:`parse_scheduler_address`, ConfigError), then a plain TCP
    connection (and TLS handshake) is tried, so an unreachable scheduler fails within
    ``connect_timeout_s`` with the OS reason. ``security`` (a ``distributed.security.Security``,
    see :func:`make_security`) is needed for ``tls://``. ``workers`` is the cluster's total thread
    count when connecting (waiting up to ``connect_timeout_s`` for a first worker). Closing
    disconnects; the cluster keeps running.

    When the connection to the scheduler is lost (the scheduler died), :meth:`result` and
    :meth:`check` raise :class:`ExecutorLost`: the engine stops the sweep, keeps what finished.
    So does :meth:`check` when the cluster has had no worker for ``no_workers_timeout_s`` seconds
    (the scheduler would hold the queued calls until a worker joins).

    It cannot kill a run (contract 7): a run over its timeout is given up by a watchdog thread in
    the worker and keeps running there in its abandoned thread until it ends or the worker
    restarts. ``call_grace_s`` is the slack a call gets (start-up, transfer) before the engine
    gives it up as stuck.
    """

    def __init__(self, address: str, connect_timeout_s: float = 10.0, call_grace_s: float = DEFAULT_CALL_GRACE_S,
                 security=None, no_workers_timeout_s: float = 60.0):
        if isinstance(call_grace_s, bool) or not isinstance(call_grace_s, (int, float)) or not call_grace_s >= 0:
            raise ConfigError("call_grace_s", f"must be a number >= 0, got {call_grace_s!r}")
        if (isinstance(connect_timeout_s, bool) or not isinstance(connect_timeout_s, (int, float))
                or not 0 < connect_timeout_s < float("inf")):
            raise ConfigError("connect_timeout_s", f"must be a number > 0, got {connect_timeout_s!r}")
        if (isinstance(no_workers_timeout_s, bool) or not isinstance(no_workers_timeout_s, (int, float))
                or not 0 < no_workers_timeout_s < float("inf")):
            raise ConfigError("no_workers_timeout_s", f"must be a number > 0, got {no_workers_timeout_s!r}")
        scheme, host, port = parse_scheduler_address(address)
        self.call_grace_s = float(call_grace_s)
        self.no_workers_timeout_s = float(no_workers_timeout_s)
        self._no_workers_since: float | None = None  # the first check that found no worker (since then)
        self._workers_checked = -math.inf
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise ConfigError("scheduler", "needs the 'sweep' extra (no module named 'distributed'): "
                                           "pip install 'auvguide[sweep]'") from None
        if scheme == "tls" and security is None:
            security = make_security()
        if scheme == "tcp" and security is not None and getattr(security, "require_encryption", False):
            raise ConfigError("scheduler", f"{address!r} is tcp:// but TLS options were given; use tls://")
        address = f"{scheme}://[{host}]:{port}" if ":" in host else f"{scheme}://{host}:{port}"
        _probe(scheme, host, port, connect_timeout_s, security)
        try:
            client_class = _client_class(connect_timeout_s + 1.0)
            self.client = client_class(address, timeout=connect_timeout_s, set_as_default=False,
                                       **({"security": security} if security is not None else {}))
        except Exception as exc:  # noqa: BLE001 - a server that is not a Dask scheduler, TLS refused, ...
            text = str(exc).splitlines()[0] if str(exc) else ""
            raise AuvguideError(f"no Dask scheduler answered at {address} (something accepted the connection; "
                                f"is it a Dask scheduler, and is the scheme tcp:// or tls:// right?): "
                                f"{type(exc).__name__}{': ' + text[:200] if text else ''}") from None
        try:
            self.client.wait_for_workers(1, timeout=connect_timeout_s)
        except Exception as exc:  # noqa: BLE001 - TimeoutError, OSError, a closed client
            self._close_quietly()
            raise AuvguideError(f"the Dask cluster at {address} has no workers (waited {connect_timeout_s:g} s): "
                                f"{type(exc).__name__}") from None
        self.workers = max(1, sum(self.client.nthreads().values()))
        self.address = address
        self.description = f"dask cluster {address} ({self.workers} worker threads)"

    def submit(self, fn, *args):
        self.check()
        # Bridge to a concurrent.futures.Future, so waiting needs no default Dask client.
        dask_future = self.client.submit(fn, *args, pure=False)
        bridge: cf.Future = cf.Future()
        bridge.dask_future = dask_future  # keeps the task alive on the cluster

        def done(f) -> None:
            # Runs in Dask's callback thread, which the interpreter joins at exit: it only marks the
            # bridge done and never waits. (It used to fetch the value here with ``f.result()``, a
            # ``sync`` on the client's event loop without a time-out: for the futures the closing
            # client cancels, the loop had stopped, the call never returned and the process hung at
            # exit after its error message.) The value is fetched by :meth:`result`, bounded.
            try:
                bridge.set_result(None)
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

    def _lost(self, why: str = "") -> ExecutorLost:
        # From here on the client only logs its failing reconnection (tracebacks on stderr) while it
        # closes: the ExecutorLost message says what happened, once.
        import logging

        for name in ["distributed", *logging.root.manager.loggerDict]:
            if name == "distributed" or name.startswith("distributed."):
                logging.getLogger(name).setLevel(logging.CRITICAL + 1)
        return ExecutorLost(f"lost the connection to the Dask scheduler at {self.address} "
                            f"({why or 'client ' + str(self.client.status)})")

    def check(self) -> None:
        """Raise :class:`ExecutorLost` if the client is no longer connected to the scheduler, or if the
        cluster has had no worker for ``no_workers_timeout_s`` (its queued calls would wait for ever)."""
        if str(self.client.status) not in ("running", "Status.running"):
            raise self._lost()
        now = time.monotonic()
        if now - self._workers_checked < 1.0:
            return
        self._workers_checked = now
        try:
            n = len(self.client.nthreads())
        except Exception:  # noqa: BLE001 - the scheduler went away meanwhile: the status says so next time
            return
        if n:
            self._no_workers_since = None
            return
        if self._no_workers_since is None:
            self._no_workers_since = now
        elif now - self._no_workers_since > self.no_workers_timeout_s:
            raise ExecutorLost(f"the Dask cluster at {self.address} has had no workers for "
                               f"{now - self._no_workers_since:.0f} s (limit {self.no_workers_timeout_s:g} s): "
                               "its workers died or were stopped")

    #: Seconds the first attempt to fetch a finished call's value may take (then twice that, up to
    #: :attr:`FETCH_MAX_S`); between attempts :meth:`check` ends a sweep whose cluster is gone.
    FETCH_FIRST_S = 2.0
    FETCH_MAX_S = 8.0

    def result(self, handle):
        handle.result()  # CancelledError if the engine gave the call up
        future = handle.dask_future
        attempt_s = self.FETCH_FIRST_S
        while True:
            try:
                return future.result(timeout=attempt_s)
            except TimeoutError:
                if future.status == "error":  # the call itself raised a TimeoutError
                    raise
                # Its value is not here yet (its worker died, it is computed again): only as long as
                # the cluster can still deliver it.
                self.check()
                attempt_s = min(2 * attempt_s, self.FETCH_MAX_S)
            except Exception as exc:
                if "scheduler-connection-lost" in str(exc):
                    raise self._lost("scheduler-connection-lost") from None
                self.check()
                raise

    def _close_quietly(self) -> None:
        from contextlib import suppress

        try:  # a scheduler that is gone: do not wait twice the connect time-out
            self.client.close(timeout=2)
        except Exception:  # noqa: BLE001 - it did not close in time: drop it, do not wait at exit
            # Marked closed, its __del__ does not try again (for twice the connect time-out); its
            # event loop thread is a daemon and is stopped here as far as it lets itself.
            self.client.status = "closed"
            with suppress(Exception):
                self.client._loop_runner.stop(timeout=1)

    def close(self, cancel: bool = False) -> None:
        # Closing the client releases its futures: the scheduler forgets queued work either way.
        self._close_quietly()


def make_executor(scheduler: str | None = None, workers: int | None = None, task: str | None = None,
                  *, connect_timeout_s: float = 10.0, security=None, no_workers_timeout_s: float = 60.0) -> Executor:
    """The CLI's choice: Dask if ``scheduler`` is given, else ``workers`` local processes (0 = inline).

    ``task`` (``"module:function"``) lets the local pool preload the task's module.
    """
    if scheduler is not None:
        return DaskExecutor(scheduler, connect_timeout_s=connect_timeout_s, security=security,
                            no_workers_timeout_s=no_workers_timeout_s)
    if workers == 0:
        return InlineExecutor()
    return LocalExecutor(workers, preload=[task.split(":")[0]] if task else ())
