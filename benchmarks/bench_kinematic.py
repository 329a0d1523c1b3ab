"""Kinematic-vehicle throughput and FxTLOS-family step cost. Prints figures.

    python3 benchmarks/bench_kinematic.py [--repeats 5] [--duration 3600] [--calls 200000]

Part 1, ``sim.kinematic.simulate`` (one compiled loop shared by every law, FunctionType
arguments): simulated seconds per wall-clock second, best of ``--repeats`` end-to-end calls
(validation, per-step input arrays, the compiled loop, result assembly), dt = 0.1 s, recording every
step. Cases: a single segment (no switching) with the attitude equal to the command, the same with a
0.5 s first-order attitude lag, and a 7-waypoint path with sphere switching (R = 4 m) and the lag.
``first call`` is the first ``simulate`` of that law in this process (loads the cached loop and the
law kernel for the loop's signature; compiles them if the cache is cold or stale).

Part 2, FxTLOS-family kernel cost per call (median of ``--repeats`` batches, microseconds):
``in-loop`` called from a compiled loop (what the simulators pay), ``dispatch`` the compiled kernel
called from Python, ``interp`` the same source interpreted (as with ``AUVGUIDE_NO_JIT=1``), ``step``
the pure Python API ``law.step``.

One process, one thread. The development machine has 2 cores shared with other developers, so the
figures are indicative only; no test asserts on them.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

LAWS = ("fxtlos", "afxtlos", "tvld-afxtlos", "alos")
WAYPOINTS = [[0, 0, 0], [-20, 200, 10], [-100, 600, 100], [0, 950, 100], [200, 1300, 50], [200, 1800, 50],
             [400, 2200, 50]]


def best_rate(fn, duration: float, repeats: int) -> float:
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return duration / best


def median_us(fn, calls: int, repeats: int) -> float:
    per = []
    for _ in range(repeats):
        t0 = time.perf_counter_ns()
        fn(calls)
        per.append((time.perf_counter_ns() - t0) / calls / 1e3)
    return statistics.median(per)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--duration", type=float, default=3600.0)
    ap.add_argument("--calls", type=int, default=200000)
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    from auvguide.core.jit import HAVE_NUMBA, njit, py_func
    from auvguide.guidance import get_law
    from auvguide.guidance.base import DIAG_N, STATE_N
    from auvguide.paths.segment import Segment
    from auvguide.paths.switching import AcceptanceSphere
    from auvguide.sim.kinematic import simulate

    t_import = time.perf_counter() - t0
    print(f"numba compiled: {HAVE_NUMBA}; import {t_import:.2f} s; figures indicative (2 shared cores)")
    print()
    print(f"kinematic simulate, dt = 0.1 s, {args.duration:g} s simulated, best of {args.repeats}")
    print(f"{'law':<14} {'first call (s)':>14} {'segment':>12} {'seg + lag':>12} {'7 wpts + lag':>13}   (sim s / wall s)")
    seg = Segment([0.0, 0.0, 0.0], [5000.0, 0.0, 0.0])
    for name in LAWS:
        crab = "exact" if get_law(name).needs_crab else None
        common = dict(duration=args.duration, dt=0.1, alpha=0.05, beta=0.1, crab=crab)
        t1 = time.perf_counter()
        simulate(name, seg, p0=(0, 50, 10), **common)
        first = time.perf_counter() - t1
        a = best_rate(lambda: simulate(name, seg, p0=(0, 50, 10), **common), args.duration, args.repeats)
        b = best_rate(lambda: simulate(name, seg, p0=(0, 50, 10), T_psi=0.5, T_theta=0.5, **common),
                      args.duration, args.repeats)
        c = best_rate(lambda: simulate(name, WAYPOINTS, policy=AcceptanceSphere(R=4.0), T_psi=0.5, T_theta=0.5,
                                       **common), args.duration, args.repeats)
        print(f"{name:<14} {first:14.2f} {a:12.0f} {b:12.0f} {c:13.0f}")

    print()
    print(f"kernel cost, us per call, median of {args.repeats} batches")
    print(f"{'law':<14} {'in-loop':>9} {'dispatch':>9} {'interp':>9} {'step':>9}")

    @njit(cache=False)
    def loop(kernel, p, s0, seg_k, crab, dt, n):
        s = s0.copy()
        s_next = np.empty(STATE_N)
        diag = np.empty(DIAG_N)
        pos = np.zeros(3)
        acc = 0.0
        for i in range(n):
            pos[0] = 0.01 * i
            pos[1] = 3.0 + 1e-4 * i
            pos[2] = 1.0 - 1e-4 * i
            psi_d, theta_d = kernel(p, s, seg_k, pos, crab, dt, s_next, diag)
            for j in range(STATE_N):
                s[j] = s_next[j]
            acc += psi_d + theta_d
        return acc

    for name in ("fxtlos", "afxtlos", "tvld-afxtlos"):
        law = get_law(name)
        params = law.default_params()
        state = law.initial_state(params)
        pk, sk, segk = params.to_kernel(), state.to_kernel(), seg.to_kernel()
        crab = (0.05, 0.1) if law.needs_crab else None
        crab_k = np.array(crab if crab else (math.nan, math.nan))
        pos = np.array([10.0, 3.0, 1.0])
        s_next, diag = np.empty(STATE_N), np.empty(DIAG_N)
        loop(law.kernel, pk, sk, segk, crab_k, 0.1, 10)
        in_loop = median_us(lambda n: loop(law.kernel, pk, sk, segk, crab_k, 0.1, n), args.calls * 10, args.repeats)
        k = law.kernel
        k(pk, sk, segk, pos, crab_k, 0.1, s_next, diag)

        def dispatch(n):
            for _ in range(n):
                k(pk, sk, segk, pos, crab_k, 0.1, s_next, diag)

        interp_fn = py_func(k)

        def interp(n):
            for _ in range(n):
                interp_fn(pk, sk, segk, pos, crab_k, 0.1, s_next, diag)

        def step(n):
            s = state
            for _ in range(n):
                _, _, s = law.step(params, s, seg, pos, 0.1, crab=crab)

        few = max(args.calls // 20, 100)
        print(f"{name:<14} {in_loop:9.3f} {median_us(dispatch, args.calls, args.repeats):9.3f} "
              f"{median_us(interp, few, args.repeats):9.2f} {median_us(step, few, args.repeats):9.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
