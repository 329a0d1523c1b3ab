"""Closed-loop throughput: simulated seconds per wall-clock second, per guidance law. Prints figures.

    python3 benchmarks/bench_closed_loop.py [--repeats 5] [--t-max 600] [--cold]

Setting: REMUS 100 (MSS HEAD model), RK4 at h = 0.05 s, guidance at 10 Hz, paper autopilots (PID
heading and pitch, speed PI) at 10 Hz, the paper's current profile (change at 300 s, per-sample noise,
heave current), the paper's straight path with R = 4 m sphere switching, recording every 2nd step,
run to ``--t-max`` (no stop at completion). A run that diverges stops early; the simulated time is
then the steps actually taken times h.

Columns:

* ``first call (s)``: the first ``simulate`` of the law in this process. It includes loading (or,
  with ``--cold`` or after a source change, compiling) the closed-loop kernel, which is shared by all
  laws, and compiling or loading the law's kernel for the loop's FunctionType signature.
  With ``--cold`` numba's cache goes to a fresh temporary directory, so the first law pays the full
  compile of the loop, integrator and model.
* ``sim s / wall s``: best of ``--repeats`` end-to-end ``simulate`` calls (current sampling, config
  validation, the compiled loop, result assembly). ``us/step`` is the same figure per base step.
* ``prepared``: best of ``--repeats`` ``run_plan`` calls on one ``prepare_loop`` plan (what a
  Monte-Carlo sweep runs per seed: current sampling, the compiled loop, result assembly).
* ``sim s / CPU s``: the same best ``run_plan`` call in CPU time of this process
  (``time.process_time``), which a busy machine inflates much less than wall time.

One process, one thread (numba kernels are single-threaded; no parallel loops). Figures depend on the
machine and its load; the development machine has 2 cores shared with other developers, so they are
indicative only. No test asserts on them.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--t-max", type=float, default=600.0)
    ap.add_argument("--cold", action="store_true", help="use an empty numba cache (measures full compile time)")
    ap.add_argument("--laws", nargs="*", default=None)
    args = ap.parse_args(argv)
    if args.cold:
        os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="auvguide-numba-")

    t_import = time.perf_counter()
    import numpy as np

    from auvguide.control import AutopilotConfig
    from auvguide.core.jit import HAVE_NUMBA
    from auvguide.environment import PaperCurrent
    from auvguide.guidance import law_names
    from auvguide.paths.switching import AcceptanceSphere
    from auvguide.sim.loop import SimConfig, prepare_loop, run_plan, simulate

    t_import = time.perf_counter() - t_import
    waypoints = [[0, 0, 0], [-5, 50, 2.5], [-25, 150, 25], [0, 240, 25], [25, 325, 12.5], [12.5, 450, 2.5], [5, 550, 7.5]]
    cfg = SimConfig(h=0.05, t_max=args.t_max, integrator="rk4", guidance_period=0.1, autopilot_period=0.1,
                    record_every=2, run_on=None, initial_heading="path")
    autopilot = AutopilotConfig.paper()
    current = PaperCurrent(t_change=args.t_max / 2)

    def run(law):
        return simulate(waypoints, law, config=cfg, autopilot=autopilot, switching=AcceptanceSphere(R=4.0),
                        current=current, rng=np.random.default_rng(1))

    print(f"auvguide closed-loop benchmark: numba={'on' if HAVE_NUMBA else 'OFF (AUVGUIDE_NO_JIT)'}"
          f"{', cold cache' if args.cold else ''}; RK4, h = 0.05 s, guidance/autopilots 10 Hz, "
          f"t_max = {args.t_max:g} s, best of {args.repeats}")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"import time: {t_import:.2f} s (python {sys.version.split()[0]}); load average {load:.2f}")
    print(f"{'law':14s} {'first call (s)':>14s} {'status':>10s} {'sim s':>8s} {'wall s':>8s} {'sim s / wall s':>15s} "
          f"{'us/step':>8s} {'prepared':>9s} {'sim s / CPU s':>14s}")
    for name in args.laws or law_names():
        t0 = time.perf_counter()
        r = run(name)
        first = time.perf_counter() - t0
        best = float("inf")
        for _ in range(max(1, args.repeats)):
            t0 = time.perf_counter()
            r = run(name)
            best = min(best, time.perf_counter() - t0)
        steps = r.meta["steps"]
        sim_s = steps * cfg.h
        plan = prepare_loop(waypoints, name, config=cfg, autopilot=autopilot, switching=AcceptanceSphere(R=4.0),
                            current=current)
        best_p = best_c = float("inf")
        for _ in range(max(1, args.repeats)):
            c0 = time.process_time()
            t0 = time.perf_counter()
            run_plan(plan, np.random.default_rng(1))
            best_p = min(best_p, time.perf_counter() - t0)
            best_c = min(best_c, time.process_time() - c0)
        print(f"{name:14s} {first:14.2f} {r.status:>10s} {sim_s:8.1f} {best:8.4f} {sim_s / best:15.0f} "
              f"{best / steps * 1e6:8.2f} {sim_s / best_p:9.0f} {sim_s / best_c:14.0f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
