"""Wall time of an N-run Monte-Carlo sweep, on the local process pool and on a loopback Dask cluster.

    python benchmarks/bench_sweep.py                       # 1,000 runs of paper/straight-v1 (afxtlos)
    python benchmarks/bench_sweep.py --runs 200 --no-dask
    python benchmarks/bench_sweep.py --task synthetic      # the engine's test task instead of run_case
    python benchmarks/bench_sweep.py --run-timeout 60      # with the per-run timeout machinery on

The sweep is N seeds of one law on one scenario (every run a full closed-loop REMUS 100 simulation
with its own disturbance draws). Printed per executor: wall time, runs/s, and two overheads:

* wall - N x per-run cost / workers, the per-run cost measured first by timing a few runs in this
  process after a warm-up (numba cache load). Includes worker start-up (each pool process or Dask
  worker loads the compiled kernels once), result writing, and any slowdown of the runs themselves
  when the cores are shared with other work;
* wall - (sum of the in-worker run times) / workers: the time the workers were not running a run
  (start-up, scheduling, transfer). It does not grow when the machine is busy elsewhere.
Before the sweeps, the per-run cost is split into the compiled closed-loop call (timed alone on the
same seeds) and the rest of a run outside it (case lookup, current sampling, result wrapping, metrics).
The Dask cluster is a ``distributed.LocalCluster`` on 127.0.0.1 (one single-threaded worker process
per core), started and stopped here. Metrics of the two executors are compared run by run.
``--run-timeout S`` turns the per-run timeout on (no run should reach it): on the local pool the
sweep process then polls the pool's progress slots, on Dask each run goes through a watchdog thread.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from auvguide.sweep import DEFAULT_TASK, LocalExecutor, SweepSpec, load_results, run_sweep
from auvguide.sweep.executors import available_cores
from auvguide.sweep.spec import resolve_task
from auvguide.sweep.testing import TASK as SYNTHETIC_TASK


CPU_TIMES: dict[str, float] = {}  # the same means in CPU time of this process (less sensitive to load)


def _loop_call(plan, seed: int):
    """The compiled closed-loop call alone, with the arguments ``run_plan`` builds for ``seed`` (the
    current sampled before, outside the timed call). Returns a callable that makes the call."""
    import numpy as np

    from auvguide.sim import loop as L
    from auvguide.sim.result import N_CH

    cur = [np.ascontiguousarray(a, dtype=np.float64)
           for a in plan.current.sample(plan.n_ticks, plan.h, np.random.default_rng(seed))]
    law = L.law_argument(plan.law.kernel) if hasattr(L, "law_argument") else plan.law.kernel
    fn = L.compiled_loop()

    def call():
        args = list(plan.args)
        args[1], args[11] = args[1].copy(), args[11].copy()
        rec = np.empty((N_CH, plan.n_rec_max))
        fn(law, *args, *cur, rec, np.empty(plan.n_waypoints), np.empty_like(args[11]), np.zeros(L.INFO_N))

    return call


def cost_split(spec: SweepSpec, n: int) -> tuple[float, float]:
    """Mean wall time of a whole run (the sweep task, in this process after a warm-up) and of the
    compiled loop alone, timed seed by seed in alternation (run, loop, run, loop, ...) so that a
    change of the machine's load affects both alike. CPU-time means go to ``CPU_TIMES``; the median
    of the per-seed CPU differences (run - loop) to ``CPU_TIMES["outside"]``."""
    from auvguide.scenarios.runner import cached_case

    fn = resolve_task(spec.task)
    run = spec.runs()[0]
    fn(spec.scenario, run.law, dict(run.params), 10**6)  # warm-up: numba cache load, imports
    plan = None
    if spec.task == DEFAULT_TASK:
        plan = cached_case(spec.scenario, run.law, {f"guidance.{k}" if not k.startswith("guidance.") else k: v
                                                   for k, v in run.params.items()}).plan
        _loop_call(plan, 10**6)()
    wall, cpu, lwall, lcpu, diff, sim = [], [], [], [], [], []
    for seed in range(10**6 + 1, 10**6 + 1 + n):
        c0, t0 = time.process_time(), time.perf_counter()
        m = fn(spec.scenario, run.law, dict(run.params), seed)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        sim.append(float(m.get("t_end_s", math.nan)))
        if plan is not None:
            call = _loop_call(plan, seed)
            c0, t0 = time.process_time(), time.perf_counter()
            call()
            lwall.append(time.perf_counter() - t0)
            lcpu.append(time.process_time() - c0)
            diff.append(cpu[-1] - lcpu[-1])
    CPU_TIMES["run"] = statistics.fmean(cpu)
    CPU_TIMES["sim_s"] = statistics.fmean(sim)
    if plan is not None:
        CPU_TIMES["loop"] = statistics.fmean(lcpu)
        CPU_TIMES["outside"] = statistics.median(diff)
    return statistics.fmean(wall), (statistics.fmean(lwall) if lwall else math.nan)


def report(name: str, summary, n: int, cost: float, workers: int, out: Path) -> None:
    df = load_results(out)
    ideal = n * cost / workers
    busy = df["wall_time_s"].sum() / workers
    print(f"{name:<28} wall {summary.wall_time_s:7.2f} s   {n / summary.wall_time_s:6.1f} runs/s   "
          f"overhead vs per-run cost {summary.wall_time_s - ideal:6.2f} s (ideal {ideal:.2f} s)   "
          f"overhead vs in-worker run times {summary.wall_time_s - busy:6.2f} s "
          f"(median in-worker run {df['wall_time_s'].median() * 1e3:.1f} ms)   {summary.failed} failed, chunk {summary.chunksize}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--task", choices=("run_case", "synthetic"), default="run_case")
    ap.add_argument("--scenario", default="paper/straight-v1")
    ap.add_argument("--law", default="afxtlos")
    ap.add_argument("--workers", type=int, default=available_cores())
    ap.add_argument("--chunksize", type=int, default=None)
    ap.add_argument("--cost-runs", type=int, default=200, help="runs timed in this process for the per-run cost")
    ap.add_argument("--run-timeout", type=float, default=None, metavar="S", help="per-run timeout (s)")
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--start-method", choices=("auto", "fork", "forkserver", "spawn"), default="auto",
                    help="how the local pool starts its processes (auto: fork from this single-threaded process)")
    args = ap.parse_args(argv)

    task = DEFAULT_TASK if args.task == "run_case" else SYNTHETIC_TASK
    scenario = args.scenario if args.task == "run_case" else {"synthetic": {"steps": 400}}
    spec = SweepSpec(scenario=scenario, laws=(args.law,), seeds=tuple(range(args.runs)), task=task,
                     run_timeout_s=args.run_timeout)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"sweep benchmark: {args.runs} runs of {task} on {args.scenario if args.task == 'run_case' else 'synthetic'} "
          f"({args.law}), {args.workers} workers, {available_cores()} cores, load average {load:.2f}, "
          f"run timeout {args.run_timeout if args.run_timeout is not None else 'none'}")
    cost, loop_cost = cost_split(spec, args.cost_runs)
    print(f"per-run cost (this process, mean of {args.cost_runs} after warm-up): {cost * 1e3:.2f} ms")
    if args.task == "run_case":
        print(f"  of which the compiled loop: {loop_cost * 1e3:.2f} ms; outside it (case lookup, current sampling, "
              f"result wrapping, metrics): {(cost - loop_cost) * 1e3:.2f} ms per run (wall)")
        print(f"  in CPU time of this process: run {CPU_TIMES['run'] * 1e3:.2f} ms, compiled loop "
              f"{CPU_TIMES['loop'] * 1e3:.2f} ms; per-run cost outside the compiled loop "
              f"{CPU_TIMES['outside'] * 1e3:.3f} ms CPU (median over the seeds of run - loop, timed alternately)")
        print(f"  simulated {CPU_TIMES['sim_s']:.1f} s per run: {CPU_TIMES['sim_s'] / cost:,.0f} sim s per wall s, "
              f"{CPU_TIMES['sim_s'] / CPU_TIMES['run']:,.0f} per CPU s (whole run), "
              f"{CPU_TIMES['sim_s'] / CPU_TIMES['loop']:,.0f} per CPU s (compiled loop alone)")

    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        tmp = Path(tmp)
        # kernels are in numba's on-disk cache now (the cost runs above compiled or loaded them): the
        # figure below is a fresh pool's start plus the sweep plus the pool's shut-down. This process
        # runs no other thread, so by default the pool is forked from it and its workers start with
        # the kernels it loaded (the library's behaviour for such a process; `auvguide sweep` forks
        # too, from a process that has not loaded the kernels, so its workers load them: about 1.4 s
        # more). --start-method forkserver gives the fork server's start (imports and cache loads in
        # the workers) for comparison.
        t_pool = time.perf_counter()
        method = None if args.start_method == "auto" else args.start_method
        with LocalExecutor(args.workers, start_method=method, preload=[task.split(":")[0]]) as ex:
            local = run_sweep(spec, tmp / "local", executor=ex, chunksize=args.chunksize)
            started = ex.start_method
        t_pool = time.perf_counter() - t_pool
        report(f"local pool ({args.workers} procs, {started})", local, args.runs, cost, args.workers, tmp / "local")
        print(f"  {args.runs} runs on the local pool, pool start and shut-down included, kernels cached: "
              f"{t_pool:.2f} s wall ({args.runs / t_pool:.1f} runs/s; run_sweep alone {local.wall_time_s:.2f} s)")
        if args.task == "run_case":
            df = load_results(tmp / "local")
            sim_s = df["metric.t_end_s"].sum()
            print(f"  simulated {sim_s:.0f} s: {sim_s / t_pool:,.0f} sim s per wall s on {args.workers} workers "
                  f"(pool start included); per CPU s of the workers' run loop see the CPU figures above")

        if not args.no_dask:
            try:
                from distributed import LocalCluster
            except ImportError:
                print("dask: distributed not installed, skipped")
                return 0
            from auvguide.sweep import DaskExecutor

            t0 = time.perf_counter()
            with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                              dashboard_address="127.0.0.1:0") as cluster:
                print(f"loopback Dask cluster started in {time.perf_counter() - t0:.2f} s ({cluster.scheduler_address})")
                with DaskExecutor(cluster.scheduler_address) as ex:
                    dask = run_sweep(spec, tmp / "dask", executor=ex, chunksize=args.chunksize)
            report(f"dask loopback ({args.workers} workers)", dask, args.runs, cost, args.workers, tmp / "dask")
            a = load_results(tmp / "local").sort_values("run_id").reset_index(drop=True)
            b = load_results(tmp / "dask").sort_values("run_id").reset_index(drop=True)
            cols = [c for c in a.columns if c.startswith("metric.")]
            same = a[["run_id", *cols]].equals(b[["run_id", *cols]])
            print(f"local and Dask metrics identical run by run: {same}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
