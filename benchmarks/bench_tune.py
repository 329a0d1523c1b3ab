"""Wall time of ``auvguide tune`` of the example spec (AFxTLOS, 20 runs per trial). Prints figures.

    python3 benchmarks/bench_tune.py                    # 200 trials, local pool on every core
    python3 benchmarks/bench_tune.py --trials 50 --workers 2

Printed: wall time of the whole command (pool start, trials, the paper's gains and the held-out
re-evaluation of the front, outputs), the number of runs, the CPU time the runs took inside the
workers (sum over runs of ``time.process_time``, recorded per trial in ``trials.csv``), the CPU time
of the tuning process itself (Optuna, scheduling, outputs), and the load average before and after.
``CPU in workers / workers`` is what the runs would take on idle cores; on a shared machine the wall
time is larger by however much of the cores other work takes.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import tempfile
import time
from pathlib import Path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--heldout", type=int, default=None, help="held-out seeds (default: the example's 5)")
    args = ap.parse_args(argv)

    import tomllib

    from auvguide.sweep.executors import LocalExecutor, available_cores
    from auvguide.tune.engine import run_tune
    from auvguide.tune.spec import EXAMPLE_SPEC, parse_spec

    doc = tomllib.loads(EXAMPLE_SPEC)
    doc["tune"]["trials"] = args.trials
    if args.heldout is not None:
        doc["tune"]["heldout_seeds"] = args.heldout
    spec = parse_spec(doc)
    workers = args.workers or available_cores()
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="bench-tune-") as tmp:
        out = Path(tmp) / "out"
        c0 = time.process_time()
        t0 = time.perf_counter()
        with LocalExecutor(workers) as ex:
            summary = run_tune(spec, out, ex, quiet=True)
        wall = time.perf_counter() - t0
        parent_cpu = time.process_time() - c0
        rows = list(csv.DictReader((out / "trials.csv").open()))
        cpu = sum(float(r["cpu_s"]) for r in rows if r["cpu_s"] not in ("", "nan"))
        n_front = sum(1 for _ in csv.DictReader((out / "pareto.csv").open()))
    n_trial_runs = len(rows) * spec.runs_per_trial
    n_extra = spec.runs_per_trial + n_front * spec.heldout_seeds * len(spec.scenarios)
    print(f"tune benchmark: {spec.laws[0]}, {args.trials} trials x {spec.runs_per_trial} runs, {workers} workers, "
          f"{available_cores()} cores; load average {load0:.2f} before, {os.getloadavg()[0]:.2f} after")
    print(f"wall {wall:.1f} s for {n_trial_runs} trial runs + {n_extra} runs (paper gains, {n_front} front points "
          f"on {spec.heldout_seeds} held-out seeds); {summary.trials[spec.laws[0]]} trials finished")
    print(f"CPU in workers for the trial runs: {cpu:.1f} s ({cpu / max(1, n_trial_runs) * 1e3:.2f} ms per run); "
          f"/ {workers} workers = {cpu / workers:.1f} s")
    print(f"CPU of the tuning process: {parent_cpu:.1f} s ({parent_cpu / max(1, len(rows)) * 1e3:.1f} ms per trial)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
