"""Cost of one guidance-law call, per registered law, and of one switching decision. Prints figures.

    python3 benchmarks/bench_guidance.py [--repeats 7] [--calls 20000]

Columns (median over ``--repeats`` batches, microseconds per call):

* ``in-loop``: the compiled kernel called from inside a compiled loop (what the closed-loop
  simulator pays; includes the loop and the position update, which are a few ns).
* ``dispatch``: the compiled kernel called from Python (numba dispatch overhead included).
* ``interp``: the same kernel source run by the Python interpreter (``py_func``), as with
  ``AUVGUIDE_NO_JIT=1``.
* ``step``: ``law.step(params, state, segment, p_ned, dt)``, the pure Python API (validation,
  conversion to arrays, NamedTuple/dataclass results).

Compilation happens before timing. Figures depend on the machine and its load (the development
machine has 2 shared cores): indicative only; no test asserts on them.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from auvguide.core.jit import HAVE_NUMBA, njit, py_func
from auvguide.guidance import get_law, law_names
from auvguide.guidance.base import DIAG_N, STATE_N
from auvguide.paths.segment import SEG_N
from auvguide.paths.switching import POLICIES, WaypointSwitcher, switch_kernel
from auvguide.paths.waypoints import Waypoints, segment_kernel

WP = Waypoints([[0, 0, 0], [150, 50, 20], [250, 200, 40], [200, 350, 30]])


@njit(cache=False)
def _law_loop(kernel, p, s0, seg, crab, dt, n):
    s = s0.copy()
    s_next = np.empty(STATE_N)
    diag = np.empty(DIAG_N)
    pos = np.zeros(3)
    acc = 0.0
    for i in range(n):
        pos[0] = 0.01 * i
        pos[1] = 3.0 + 1e-4 * i
        pos[2] = 1.0
        psi_d, theta_d = kernel(p, s, seg, pos, crab, dt, s_next, diag)
        for j in range(STATE_N):
            s[j] = s_next[j]
        acc += psi_d + theta_d
    return acc


@njit(cache=False)
def _switch_loop(sw, wpts, n):
    seg = np.empty(SEG_N)
    k = 0
    pending = 0
    acc = 0.0
    for i in range(n):
        x = 0.02 * i
        k, pending = switch_kernel(sw, wpts, k, pending, x, x / 3.0, x / 7.5)
        segment_kernel(wpts, k, seg)
        acc += seg[6]
    return acc


def median_us(fn, calls: int, repeats: int) -> float:
    """Median over ``repeats`` batches of the per-call time (us) of ``fn(calls)``."""
    per = []
    for _ in range(repeats):
        t0 = time.perf_counter_ns()
        fn(calls)
        per.append((time.perf_counter_ns() - t0) / calls / 1e3)
    return statistics.median(per)


def bench_law(name: str, calls: int, repeats: int) -> tuple[float, float, float, float]:
    law = get_law(name)
    params = law.default_params()
    state = law.initial_state(params)
    segment = WP.segment(0)
    crab = (0.02, -0.05) if law.needs_crab else None
    pk, sk, segk = params.to_kernel(), state.to_kernel(), segment.to_kernel()
    crab_k = np.array(crab if crab is not None else (math.nan, math.nan))
    dt = 0.1
    pos = np.array([10.0, 3.0, 1.0])
    s_next, diag = np.empty(STATE_N), np.empty(DIAG_N)

    _law_loop(law.kernel, pk, sk, segk, crab_k, dt, 10)  # compile
    in_loop = median_us(lambda n: _law_loop(law.kernel, pk, sk, segk, crab_k, dt, n), calls * 10, repeats)

    kernel = law.kernel
    kernel(pk, sk, segk, pos, crab_k, dt, s_next, diag)

    def dispatch(n):
        for _ in range(n):
            kernel(pk, sk, segk, pos, crab_k, dt, s_next, diag)

    interp_fn = py_func(law.kernel)

    def interp(n):
        for _ in range(n):
            interp_fn(pk, sk, segk, pos, crab_k, dt, s_next, diag)

    def step(n):
        s = state
        for _ in range(n):
            _, _, s = law.step(params, s, segment, pos, dt, crab=crab)

    return (
        in_loop,
        median_us(dispatch, calls, repeats),
        median_us(interp, max(calls // 5, 100), repeats),
        median_us(step, max(calls // 5, 100), repeats),
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--calls", type=int, default=20000)
    args = ap.parse_args(argv)
    print(f"numba compiled: {HAVE_NUMBA}; median of {args.repeats} batches; us per call (indicative)")
    print(f"{'law':<14} {'in-loop':>9} {'dispatch':>9} {'interp':>9} {'step':>9}")
    for name in law_names():
        a, b, c, d = bench_law(name, args.calls, args.repeats)
        print(f"{name:<14} {a:9.3f} {b:9.3f} {c:9.2f} {d:9.2f}")
    print()
    print(f"{'switching policy':<22} {'in-loop switch+segment':>23} {'WaypointSwitcher.update':>24}")
    wpts = WP.to_kernel()
    for pname, cls in POLICIES.items():
        pol = cls(R=4.0)
        sw = pol.to_kernel()
        _switch_loop(sw, wpts, 10)
        a = median_us(lambda n: _switch_loop(sw, wpts, n), args.calls * 10, args.repeats)
        switcher = WaypointSwitcher(WP, pol)

        def upd(n, switcher=switcher):
            st = switcher.initial_state()
            for i in range(n):
                x = 0.02 * (i % 10000)
                st = switcher.update(st, (x, x / 3.0, x / 7.5)).state

        b = median_us(upd, max(args.calls // 5, 100), args.repeats)
        print(f"{pname:<22} {a:23.3f} {b:24.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
