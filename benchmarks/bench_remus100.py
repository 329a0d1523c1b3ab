"""Cost of the REMUS 100 model and its integrators. Prints figures; asserts nothing.

    python3 benchmarks/bench_remus100.py [--repeats 7] [--calls 20000]

Reports microseconds per call (median over repeats) for:
  * the compiled derivative kernel, called from Python and inside a compiled loop;
  * the interpreted kernel (same source, ``py_func``);
  * the numpy 6x6-matrix cross-check implementation;
  * the ``mss_derivatives`` wrapper (validation + kernel);
  * one RK4 step and one MSS quaternion step (inside a compiled loop and from Python);
and the numba compile time of the derivative kernel and of the RK4 step (fresh compilation, no
on-disk cache). Figures are indicative: the machine is shared.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from auvguide.core.jit import HAVE_NUMBA, py_func
from auvguide.sim.integrators import WORK_N, quat_step_kernel, rk4_step_kernel
from auvguide.vehicles._remus100_matrix import remus100_matrix
from auvguide.vehicles.remus100 import Remus100Params, mss_derivatives, remus100_xdot_kernel

X12 = np.array([1.6, 0.05, -0.04, 0.03, -0.02, 0.05, 12.0, -7.0, 20.0, 0.1, -0.15, 2.0])
X13 = np.array([1.6, 0.05, -0.04, 0.03, -0.02, 0.05, 12.0, -7.0, 20.0,
                0.99, 0.05, -0.07, 0.1])
X13[9:] /= np.linalg.norm(X13[9:])
UI = np.array([0.1, -0.05, 1200.0])
CUR = (0.3, 1.0, 0.05)


def per_call_us(fn, calls: int, repeats: int) -> float:
    fn()  # warm up (compilation, caches)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - t0) / calls * 1e6)
    return statistics.median(times)


def loop_us(loop, calls: int, repeats: int, *args) -> float:
    loop(1, *args)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        loop(calls, *args)
        times.append((time.perf_counter() - t0) / calls * 1e6)
    return statistics.median(times)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--calls", type=int, default=20000)
    args = ap.parse_args(argv)
    R, N = args.repeats, args.calls
    P = Remus100Params().to_kernel()
    xdot = np.empty(12)
    xdot13 = np.empty(13)
    xn = np.empty(12)
    xn13 = np.empty(13)
    work = np.empty(WORK_N)

    print(f"numba available: {HAVE_NUMBA}; repeats={R}, calls={N}; median microseconds per call")
    rows = []
    if HAVE_NUMBA:
        import numba

        t0 = time.perf_counter()
        k_fresh = numba.njit(cache=False)(py_func(remus100_xdot_kernel))
        k_fresh(X12, UI, *CUR, P, xdot)
        t_c1 = time.perf_counter() - t0
        t0 = time.perf_counter()
        k_fresh(X13, UI, *CUR, P, xdot13)
        t_c1q = time.perf_counter() - t0
        t0 = time.perf_counter()
        rk_fresh = numba.njit(cache=False)(py_func(rk4_step_kernel))
        rk_fresh(X12, UI, *CUR, P, 0.05, xn, work)
        t_c2 = time.perf_counter() - t0
        print(f"compile: derivative kernel {t_c1:.2f} s (first signature) + {t_c1q:.2f} s "
              f"(second call, same array types); RK4 step on top of it {t_c2:.2f} s")

        @numba.njit(cache=False)
        def loop_xdot(n, x, ui, P, out):
            s = 0.0
            for _ in range(n):
                s += remus100_xdot_kernel(x, ui, 0.3, 1.0, 0.05, P, out)
            return s

        @numba.njit(cache=False)
        def loop_rk4(n, x, ui, P, out, work):
            s = 0.0
            for _ in range(n):
                s += rk4_step_kernel(x, ui, 0.3, 1.0, 0.05, P, 0.05, out, work)
            return s

        @numba.njit(cache=False)
        def loop_quat(n, x, ui, P, out, work):
            s = 0.0
            for _ in range(n):
                s += quat_step_kernel(x, ui, 0.3, 1.0, 0.05, P, 0.05, out, work)
            return s

        rows.append(("derivative kernel, compiled, inside a compiled loop (12 states)",
                     loop_us(loop_xdot, N * 10, R, X12, UI, P, xdot)))
        rows.append(("derivative kernel, compiled, inside a compiled loop (13 states)",
                     loop_us(loop_xdot, N * 10, R, X13, UI, P, xdot13)))
        rows.append(("RK4 step (4 derivatives), inside a compiled loop",
                     loop_us(loop_rk4, N * 5, R, X12, UI, P, xn, work)))
        rows.append(("MSS quaternion step, inside a compiled loop",
                     loop_us(loop_quat, N * 5, R, X13, UI, P, xn13, work)))
        rows.append(("derivative kernel, compiled, called from Python",
                     per_call_us(lambda: remus100_xdot_kernel(X12, UI, 0.3, 1.0, 0.05, P, xdot), N, R)))
        rows.append(("RK4 step kernel, called from Python",
                     per_call_us(lambda: rk4_step_kernel(X12, UI, 0.3, 1.0, 0.05, P, 0.05, xn, work), N, R)))
    pyk = py_func(remus100_xdot_kernel)
    rows.append(("derivative kernel, interpreted (py_func; helpers still compiled if numba)",
                 per_call_us(lambda: pyk(X12, UI, 0.3, 1.0, 0.05, P, xdot), max(N // 20, 50), R)))
    rows.append(("numpy 6x6-matrix implementation", per_call_us(lambda: remus100_matrix(X12, UI, *CUR),
                                                                max(N // 50, 20), R)))
    rows.append(("mss_derivatives wrapper (validation + kernel)",
                 per_call_us(lambda: mss_derivatives(X12, UI, *CUR), max(N // 5, 100), R)))
    w = max(len(r[0]) for r in rows)
    for name, us in rows:
        print(f"  {name:<{w}}  {us:10.3f} us")


if __name__ == "__main__":
    main()
