"""Wall time of `auvguide reproduce straight` (three laws) for 1 and 20 seeds, as a user runs it.

    python3 benchmarks/bench_reproduce.py [--repeat 3] [--cold]

Each run is a fresh `python -m auvguide reproduce ...` process (imports, loading the cached compiled
loop, simulation, metrics, figures, traces). The first run warms the numba on-disk cache unless it
is already warm; `--cold` first deletes the caches of the installed package to show the compile cost
a fresh install pays once. Targets (issue 4): one seed < 10 s, 20 seeds < 60 s on this 2-core machine.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run(seeds: int, out: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "auvguide", "reproduce", "straight", "--seeds", str(seeds), "--out", str(out), "--no-progress"],
        check=True, capture_output=True, env=dict(os.environ, MPLBACKEND="Agg"),
    )
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cold", action="store_true", help="delete numba caches first and report the cold run")
    args = ap.parse_args()
    import auvguide

    pkg = Path(auvguide.__file__).parent
    with tempfile.TemporaryDirectory() as d:
        if args.cold:
            for f in pkg.rglob("*.nb[ci]"):
                f.unlink()
            print(f"cold (compile + run) 1 seed: {run(1, Path(d) / 'cold'):.2f} s")
        else:
            run(1, Path(d) / "warm")  # make sure the cache is warm
        for seeds in (1, 20):
            times = [run(seeds, Path(d) / f"s{seeds}_{i}") for i in range(args.repeat)]
            print(f"reproduce straight --seeds {seeds:2d}: median {statistics.median(times):6.2f} s  "
                  f"(min {min(times):.2f}, max {max(times):.2f}, {args.repeat} runs; 3 laws x {seeds} seeds = {3 * seeds} simulations)")
    print(f"cpus: {os.cpu_count()}, python {sys.version.split()[0]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
