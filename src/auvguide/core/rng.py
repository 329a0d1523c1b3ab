"""``numpy.random.default_rng(seed)`` for one run, made cheaply.

Every run of a sweep draws its disturbance from ``numpy.random.default_rng(seed)``. Building that
generator goes through numpy's ``SeedSequence`` in Python-level code (entropy coercion, array
concatenation, an ``errstate`` context): about 25 us in a warm process, and 150-250 us in a sweep
worker, where it runs right after a compiled loop has filled the caches with other data.

:func:`seeded_generator` gives a generator in the same state. It computes the seeding in a compiled
kernel and sets the state of one generator per thread:

1. The seed's 32-bit words go through ``SeedSequence``'s mixing (pool of four words, the hash
   constants of O'Neill's ``seed_seq`` alternative as numpy uses them) and its ``generate_state(4,
   uint64)``.
2. Those four words seed PCG64 as numpy does (``initstate`` = words 0-1, ``initseq`` = words 2-3:
   ``inc = 2 initseq + 1``, one step, add ``initstate``, one step).

On its first use in a process, the result is compared with ``numpy.random.default_rng`` for a set of
seeds (state and a few draws). If any differs, for example because a future numpy seeds another way,
every call falls back to ``default_rng``. Seeds outside ``0 .. 2**63 - 1`` always take
``default_rng``. ``tests/core/test_rng.py`` compares the two on 4,000 seeds.
"""

from __future__ import annotations

import threading

import numpy as np

from auvguide.core.jit import njit

_M32 = 0xFFFFFFFF
_M64 = (1 << 64) - 1
_M128 = (1 << 128) - 1
_PCG_MULT = 0x2360ED051FC65DA44385DF649FCCF645  # PCG's default 128-bit LCG multiplier

_INIT_A = 0x43B0D7E5
_MULT_A = 0x931E8875
_INIT_B = 0x8B51F9DD
_MULT_B = 0x58F38DED
_MIX_L = 0xCA01F9DD
_MIX_R = 0x4973F715


@njit
def _seed_state_kernel(seed, out):
    """The four 64-bit words ``SeedSequence(seed).generate_state(4, uint64)`` for ``0 <= seed < 2**63``,
    written to the uint64 array ``out``. 32-bit arithmetic in int64 (wrapping), masked; the pool's
    entries are read as ``int`` so that the interpreted kernel works on Python integers."""
    n_ent = 2 if seed > _M32 else 1
    ent0 = seed & _M32
    ent1 = (seed >> 32) & _M32
    h = _INIT_A
    pool = np.empty(4, np.int64)
    for i in range(4):
        v = ent0 if i == 0 else (ent1 if (i == 1 and n_ent == 2) else 0)
        v ^= h
        h = (h * _MULT_A) & _M32
        v = (v * h) & _M32
        pool[i] = v ^ (v >> 16)
    for s in range(4):
        for d in range(4):
            if s != d:
                v = int(pool[s]) ^ h
                h = (h * _MULT_A) & _M32
                v = (v * h) & _M32
                v ^= v >> 16
                r = (_MIX_L * int(pool[d]) - _MIX_R * v) & _M32
                pool[d] = r ^ (r >> 16)
    hb = _INIT_B
    for i in range(4):
        lo = 0
        for half in range(2):
            v = int(pool[(2 * i + half) % 4]) ^ hb
            hb = (hb * _MULT_B) & _M32
            v = (v * hb) & _M32
            v ^= v >> 16
            if half == 0:
                lo = v
            else:
                out[i] = lo | (v << 32)


def _pcg64_state(seed: int) -> tuple[int, int]:
    """PCG64's ``(state, inc)`` for ``default_rng(seed)``."""
    w = np.empty(4, np.uint64)
    _seed_state_kernel(seed, w)
    u = [int(x) & _M64 for x in w]
    initstate = (u[0] << 64) | u[1]
    initseq = (u[2] << 64) | u[3]
    inc = ((initseq << 1) | 1) & _M128
    st = inc  # state 0, one step
    st = (st + initstate) & _M128
    st = (st * _PCG_MULT + inc) & _M128
    return st, inc


_LOCAL = threading.local()
_CHECKED: list = []  # [True] when the self-check passed, [False] when it failed
_CHECK_SEEDS = (0, 1, 7, 12345, 2**32 - 1, 2**32, 2**32 + 7, 987654321987, 2**63 - 1)


def _set(seed: int) -> np.random.Generator:
    g = getattr(_LOCAL, "gen", None)
    if g is None:
        g = _LOCAL.gen = np.random.Generator(np.random.PCG64(0))
    st, inc = _pcg64_state(seed)
    g.bit_generator.state = {"bit_generator": "PCG64", "state": {"state": st, "inc": inc}, "has_uint32": 0,
                             "uinteger": 0}
    return g


def _self_check() -> bool:
    try:
        for s in _CHECK_SEEDS:
            ref = np.random.default_rng(s)
            if ref.bit_generator.state != _set(s).bit_generator.state:
                return False
            if not np.array_equal(ref.standard_normal(8), _set(s).standard_normal(8)):
                return False
    except Exception:  # noqa: BLE001 - any surprise means: use numpy's own path
        return False
    return True


def seeded_generator(seed) -> np.random.Generator:
    """A generator in the state of ``numpy.random.default_rng(seed)``: the same draws.

    For ``0 <= seed < 2**63`` (an int) it is this thread's one generator, reseeded by every call.
    Use it before the next call in the same thread; keep ``default_rng`` for a generator that must
    live on. Other seeds, or a failed self-check, give ``default_rng(seed)`` itself."""
    if not _CHECKED:
        _CHECKED.append(_self_check())
    if _CHECKED[0] and type(seed) is int and 0 <= seed < 2**63:
        return _set(seed)
    return np.random.default_rng(seed)


__all__ = ["seeded_generator"]
