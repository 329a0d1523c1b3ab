"""One switch for numba compilation.

Numeric kernels are written in the subset of Python that numba compiles and decorated with
:func:`njit`. When numba is missing, or the environment variable ``AUVGUIDE_NO_JIT=1`` is set
before ``auvguide`` is imported, :func:`njit` returns the plain Python function, so the same
source runs interpreted. Tests use that to check that the compiled and the interpreted paths agree.

Kernels are compiled with ``cache=True`` (on-disk cache next to the module) and without
``fastmath``, so compiled results follow IEEE semantics like the interpreted ones.
"""

from __future__ import annotations

import os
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


def njit(*args: Any, **kwargs: Any) -> Callable:
    """Decorate a kernel: ``@njit`` or ``@njit(cache=False)``.

    Defaults: ``cache=True``, ``nogil=True``; ``fastmath`` is never enabled.
    """
    opts = {"cache": True, "nogil": True}
    opts.update(kwargs)
    opts.pop("fastmath", None)

    def deco(fn: Callable) -> Callable:
        if not HAVE_NUMBA:
            return fn
        return _numba.njit(**opts)(fn)

    if len(args) == 1 and callable(args[0]) and not kwargs:
        return deco(args[0])
    return deco


def py_func(fn: Callable) -> Callable:
    """The interpreted Python function behind a kernel (itself when not compiled)."""
    return getattr(fn, "py_func", fn)
