"""``auvguide sweep SPEC --out DIR`` and ``auvguide sweep-report DIR``: Monte-Carlo and gain sweeps.

Exit codes: 0 the sweep ran to the end (failed runs are results, not errors), 1 runtime failure
(cannot reach the scheduler, directory locked), 2 bad spec or usage, 130 interrupted (SIGINT/SIGTERM;
the finished runs are on disk, ``--resume`` continues).
"""

from __future__ import annotations

import signal
import sys

EXAMPLE_SPEC = """\
[sweep]
name = "afxtlos-gains"
scenario = "paper/straight-v1"      # catalogue id, or a path to a scenario .toml (relative to this file)
laws = ["afxtlos"]
seeds = 10                          # seeds 0..9 (or a list: [1, 2, 3])
# task = "auvguide.scenarios.runner:run_case"   # default; "module:function" with the run_case signature
# run_timeout_s = 600               # a run still going after this is recorded as failed (or --run-timeout)

[sweep.grid]
"guidance.k1" = [0.5, 1, 2]
"guidance.Delta_h" = [10, 20, 30]

# [sweep.random]                    # joint random draws, seeded by [sweep] draw_seed
# "guidance.mu" = {low = 1.5, high = 3, n = 20}

# [sweep.fixed]
# "guidance.gamma_h" = 0.002
"""


def register(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="run a Monte-Carlo / gain sweep (local process pool, or a Dask cluster)",
        description="Run every (law, parameter set, seed) of a sweep spec and append one Parquet row per run "
        "to DIR/runs as runs finish.",
    )
    p.add_argument("spec", nargs="?", help="sweep spec (TOML with a [sweep] table)")
    p.add_argument("--out", metavar="DIR", help="results directory (created)")
    p.add_argument("--resume", action="store_true", help="continue the sweep in DIR: skip the run ids it holds")
    p.add_argument("--retry-failed", action="store_true",
                   help="with --resume: run again the runs whose stored row is failed (the newest row counts)")
    p.add_argument("--run-timeout", type=float, metavar="S",
                   help="record a run still going after S seconds as failed (overrides the spec's run_timeout_s)")
    p.add_argument("--scheduler", metavar="ADDR", help="run on this Dask scheduler (tcp://HOST:PORT)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="local worker processes (default: every core; 0 = run in this process)")
    p.add_argument("--chunksize", type=int, metavar="N", help="runs per task sent to a worker (default: auto)")
    p.add_argument("--flush-interval", type=float, default=1.0, metavar="S",
                   help="write finished runs to disk at least every S seconds (default 1)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--dry-run", action="store_true", help="validate the spec and print the run count")
    p.add_argument("--example", action="store_true", help="print an example spec and exit")
    p.set_defaults(func=run)

    r = sub.add_parser(
        "sweep-report",
        help="tables and plots of a sweep's results",
        description="Summary tables (Markdown and CSV), box plots per law, heat maps of two-parameter grids "
        "and the best parameter set per metric, written to DIR/report (or --out).",
    )
    r.add_argument("dir", metavar="DIR", help="results directory of `auvguide sweep`")
    r.add_argument("--out", metavar="REPORT_DIR", help="where to write the report (default DIR/report)")
    r.add_argument("--include-incomplete", action="store_true",
                   help="count runs that did not complete the path in the statistics (default: only in the counts)")
    r.add_argument("--metrics", metavar="LIST",
                   help="metrics to plot, comma-separated names or globs ('rmse_*,tv_psi_d_rad'), 'all' or 'none' "
                        "(default: tracking errors, crab-angle RMSE, settling times, missed waypoints, control "
                        "effort); the tables always hold every metric")
    r.set_defaults(func=run_report)


class _TqdmProgress:
    """The engine's Progress as a tqdm bar on stderr: runs done, failed, time left."""

    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.bar = None
        self.failed = 0

    def start(self, todo: int, skipped: int, executor: str) -> None:
        print(f"sweep: {todo} runs to do ({skipped} already done) on {executor}", file=sys.stderr)
        if self.enabled and todo:
            from tqdm import tqdm

            self.bar = tqdm(total=todo, file=sys.stderr, unit="run", dynamic_ncols=True,
                            bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} runs{postfix} "
                                       "[{elapsed}<{remaining}, {rate_fmt}]")
            self.bar.set_postfix_str("0 failed", refresh=False)

    def advance(self, done: int, failed: int) -> None:
        self.failed += failed
        if self.bar is not None:
            self.bar.set_postfix_str(f"{self.failed} failed", refresh=False)
            self.bar.update(done)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def run(args) -> int:
    from auvguide.core.errors import ConfigError
    from auvguide.sweep import load_spec, make_executor, run_sweep

    if args.example:
        print(EXAMPLE_SPEC, end="")
        return 0
    if not args.spec:
        raise ConfigError("spec", "missing: auvguide sweep SPEC --out DIR (see --example)")
    spec = load_spec(args.spec)
    runs = spec.runs()
    if args.retry_failed and not args.resume:
        raise ConfigError("retry-failed", "needs --resume (it re-runs the failed runs of an existing sweep)")
    if args.run_timeout is not None:
        from auvguide.sweep.spec import check_timeout

        check_timeout("run-timeout", args.run_timeout)
    if args.dry_run:
        n_sets = len(spec.parameter_sets())
        print(f"{len(runs)} runs = {len(spec.laws)} laws x {n_sets} parameter sets x {len(spec.seeds)} seeds")
        return 0
    if not args.out:
        raise ConfigError("out", "missing: pass --out DIR")
    if args.workers is not None and args.workers < 0:
        raise ConfigError("workers", f"must be >= 0, got {args.workers}")
    if args.scheduler and args.workers is not None:
        raise ConfigError("workers", "--workers is for the local pool; the Dask cluster has its own workers")

    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        with make_executor(args.scheduler, args.workers, spec.task) as executor:
            summary = run_sweep(spec, args.out, executor=executor, resume=args.resume,
                                retry_failed=args.retry_failed, run_timeout_s=args.run_timeout,
                                chunksize=args.chunksize, flush_interval_s=args.flush_interval,
                                progress=_TqdmProgress(enabled=not args.no_progress))
    except KeyboardInterrupt:
        print(f"auvguide: sweep interrupted; finished runs are in {args.out}/runs, "
              f"continue with --resume", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    extra = "".join([f", {summary.retried} failed runs re-run" if args.retry_failed else "",
                     f", {summary.timed_out} timed out" if summary.timed_out else ""])
    print(f"{summary.total} runs: {summary.ok} ok, {summary.failed} failed, {summary.skipped} skipped "
          f"(already done){extra}; {summary.wall_time_s:.1f} s on {summary.executor}; results in {summary.out_dir}/runs")
    if summary.timed_out and args.scheduler:
        print(f"auvguide: {summary.timed_out} runs timed out on the Dask cluster; they may still be running in "
              "abandoned threads of the workers named in the `worker` column (restart those workers to stop "
              "them)", file=sys.stderr)
    return 0


def run_report(args) -> int:
    from auvguide.sweep import sweep_report

    report = sweep_report(args.dir, args.out, include_incomplete=args.include_incomplete, metrics=args.metrics)
    print(f"report of {report.n_runs} runs ({report.n_failed} failed, {report.n_counted} in the statistics) "
          f"in {report.out_dir}:")
    for path in report.files:
        print(f"  {path}")
    return 0
