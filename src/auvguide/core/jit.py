"""One switch for numba compilation.

Numeric kernels are written in the subset of Python that numba compiles and decorated with
:func:`njit`. When numba is missing, or the environment variable ``AUVGUIDE_NO_JIT=1`` is set
before ``auvguide`` is imported, :func:`njit` returns the plain Python function, so the same
source runs interpreted. Tests use that to check that the compiled and the interpreted paths agree.

Kernels are compiled with ``cache=True`` and without ``fastmath``, so compiled results follow IEEE
semantics like the interpreted ones, and with ``error_model="numpy"``: a floating-point division
is the machine's IEEE division, without the zero-divisor test and branch that numba's default
(``"python"``) adds to every division to raise ``ZeroDivisionError``. The results of every
division by a non-zero number are the same bit for bit (the loop runs about 5 % faster); a division
by zero gives +-inf or nan where the interpreted code raises. Validated inputs never divide by zero
in the kernels; a state that does becomes non-finite, which the closed loop reports as divergence
and the backseat and ROS nodes as a non-finite command (``guidance_failed``).

**Where the cache lives, and why not next to each module.** numba keys a cached function on its own
source file only: a kernel that calls a kernel of another file (the closed loop calls the REMUS 100
model, the laws call ``wrap_scalar``) keeps its old machine code after that other file changes. So
every kernel of the package is cached in one directory named after a fingerprint of *all* the
package's sources (``numba-<sha1 of every .py file's path and content>``): any source change gives a
fresh directory and a full recompile, never a stale kernel. The directory is under ``NUMBA_CACHE_DIR``
when that is set, else the package's ``__pycache__`` when writable, else ``~/.cache/auvguide``.
Directories of other fingerprints untouched for a day are removed (best effort).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import time
from typing import Any, Callable

JIT_DISABLED: bool = os.environ.get("AUVGUIDE_NO_JIT", "").strip() not in ("", "0", "false", "False")

try:  # pragma: no branch
    if JIT_DISABLED:
        raise ImportError("disabled by AUVGUIDE_NO_JIT")
    import numba as _numba

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised in the no-JIT subprocess test
    _numba = None
    HAVE_NUMBA = False


_PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_CACHE_DIR: str | None = None
_STALE_AGE_S = 86400.0


def source_fingerprint(package_dir: str = _PACKAGE_DIR) -> str:
    """sha1 over the relative path and content of every ``.py`` file of the package (sorted)."""
    h = hashlib.sha1()
    for root, dirs, files in os.walk(package_dir):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__" and not d.startswith("."))
        for name in sorted(files):
            if name.endswith(".py"):
                path = os.path.join(root, name)
                h.update(os.path.relpath(path, package_dir).encode())
                h.update(b"\0")
                with open(path, "rb") as f:
                    h.update(f.read())
                h.update(b"\0")
    return h.hexdigest()


def _writable_dir(path: str) -> bool:
    try:
        os.makedirs(path, exist_ok=True)
    except OSError:
        return False
    return os.access(path, os.W_OK | os.X_OK)


def cache_dir() -> str:
    """The package's numba cache directory for the sources as they are now (created)."""
    global _CACHE_DIR
    if _CACHE_DIR is None:
        user = os.environ.get("NUMBA_CACHE_DIR", "").strip()
        bases = [user] if user else [os.path.join(_PACKAGE_DIR, "__pycache__"),
                                     os.path.join(os.path.expanduser("~"), ".cache", "auvguide")]
        base = next((b for b in bases if _writable_dir(b)), tempfile.gettempdir())
        name = "numba-" + source_fingerprint()[:20]
        _CACHE_DIR = os.path.join(base, name)
        os.makedirs(_CACHE_DIR, exist_ok=True)
        _prune(base, name)
    return _CACHE_DIR


def _prune(base: str, keep: str) -> None:
    """Remove the cache directories of other fingerprints not touched for a day (best effort)."""
    try:
        entries = os.listdir(base)
    except OSError:
        return
    now = time.time()
    for e in entries:
        if e.startswith("numba-") and e != keep:
            path = os.path.join(base, e)
            try:
                if now - os.path.getmtime(path) > _STALE_AGE_S:
                    shutil.rmtree(path, ignore_errors=True)
            except OSError:
                pass


def njit(*args: Any, **kwargs: Any) -> Callable:
    """Decorate a kernel: ``@njit`` or ``@njit(cache=False)``.

    Defaults: ``cache=True`` (in :func:`cache_dir`), ``nogil=True``, ``error_model="numpy"`` (see the
    module docstring); ``fastmath`` is never enabled.
    """
    opts = {"cache": True, "nogil": True, "error_model": "numpy"}
    opts.update(kwargs)
    opts.pop("fastmath", None)

    def deco(fn: Callable) -> Callable:
        if not HAVE_NUMBA:
            return fn
        if not opts.get("cache"):
            return _numba.njit(**opts)(fn)
        # numba picks a function's cache locator when it is decorated: point it at our directory
        # for this decoration only (numba.config.CACHE_DIR, restored at once)
        from numba.core import config as _config

        saved = _config.CACHE_DIR
        _config.CACHE_DIR = cache_dir()
        try:
            return _numba.njit(**opts)(fn)
        finally:
            _config.CACHE_DIR = saved

    if len(args) == 1 and callable(args[0]) and not kwargs:
        return deco(args[0])
    return deco


def py_func(fn: Callable) -> Callable:
    """The interpreted Python function behind a kernel (itself when not compiled)."""
    return getattr(fn, "py_func", fn)
