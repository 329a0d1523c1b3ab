"""``auvguide sweep SPEC --out DIR`` and ``auvguide sweep-report DIR``: Monte-Carlo and gain sweeps.

Exit codes: 0 every run of the spec ran and is ok; 1 the sweep ran but some runs failed (one line:
how many, the first error), or it could not run or finish (cannot reach the scheduler, the scheduler
died mid-sweep, directory locked; the finished runs are on disk and ``--resume`` continues); 2 bad
spec or usage (one line naming the option or key, before any work); 130 interrupted (SIGINT/SIGTERM;
the finished runs are on disk, ``--resume`` continues).
"""

from __future__ import annotations

import os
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
    p.add_argument("--scheduler", metavar="ADDR",
                   help="run on this Dask scheduler (tcp://HOST:PORT, or tls://HOST:PORT with the --tls-* options)")
    p.add_argument("--connect-timeout", type=float, default=10.0, metavar="S",
                   help="give up connecting to the scheduler (and waiting for a first worker) after S s "
                        "(default 10)")
    p.add_argument("--no-workers-timeout", type=float, default=60.0, metavar="S",
                   help="stop the sweep (exit 1, resumable) when the Dask cluster has had no worker for S s "
                        "(default 60)")
    p.add_argument("--tls-ca-file", metavar="PEM",
                   help="tls:// scheduler: CA certificate of the cluster (default: the Dask config's "
                        "distributed.comm.tls.ca-file)")
    p.add_argument("--tls-cert", metavar="PEM", help="tls:// scheduler: this client's certificate (PEM)")
    p.add_argument("--tls-key", metavar="PEM",
                   help="tls:// scheduler: this client's private key (PEM; omit if it is in --tls-cert)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="local worker processes (default: every core; 0 = run in this process)")
    p.add_argument("--chunksize", type=int, metavar="N", help="runs per task sent to a worker (default: auto)")
    p.add_argument("--flush-interval", type=float, default=1.0, metavar="S",
                   help="write finished runs to disk at least every S seconds (default 1)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--dry-run", action="store_true",
                   help="validate the spec, its parameters against the task and the options (nothing is "
                        "connected or written), and print the run count")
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


def _check_out(out: str) -> None:
    """DIR must be a directory that is new, empty, or a sweep's (it holds sweep.json)."""
    from pathlib import Path

    from auvguide.core.errors import ConfigError
    from auvguide.sweep.store import MANIFEST

    path = Path(out)
    if path.exists() and not path.is_dir():
        raise ConfigError("out", f"{path} exists and is not a directory")
    # A sweep killed between taking its lock and writing its manifest leaves only these.
    own = {".lock", f".{MANIFEST}.tmp"}
    if path.is_dir() and not (path / MANIFEST).exists() and any(p.name not in own for p in path.iterdir()):
        raise ConfigError("out", f"{path} is not empty and holds no sweep; choose a new or empty directory")
    parent = next((q for q in [path, *path.parents] if q.exists()), Path("."))
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError("out", f"cannot create or write {path}: {parent} is not a writable directory")


def _scheduler_options(args):
    """(security or None) for --scheduler, every option checked (ConfigError) before any connection."""
    from auvguide.core.errors import ConfigError
    from auvguide.sweep.executors import make_security, parse_scheduler_address

    tls = {"tls-ca-file": args.tls_ca_file, "tls-cert": args.tls_cert, "tls-key": args.tls_key}
    given = [k for k, v in tls.items() if v is not None]
    if args.scheduler is None:
        if given:
            raise ConfigError(given[0], "is for a tls:// scheduler; pass --scheduler tls://HOST:PORT")
        return None
    scheme, _, _ = parse_scheduler_address(args.scheduler)
    if not (0 < args.connect_timeout < float("inf")):
        raise ConfigError("connect-timeout", f"must be > 0 seconds, got {args.connect_timeout!r}")
    if not (0 < args.no_workers_timeout < float("inf")):
        raise ConfigError("no-workers-timeout", f"must be > 0 seconds, got {args.no_workers_timeout!r}")
    if scheme != "tls":
        if given:
            raise ConfigError(given[0], f"is for a tls:// scheduler, not {args.scheduler!r}")
        return None
    return make_security(args.tls_ca_file, args.tls_cert, args.tls_key)


def run(args) -> int:
    from auvguide.core.errors import ConfigError
    from auvguide.sweep.spec import check_parameters, load_spec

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
    check_parameters(spec)  # a misspelt parameter is bad input, not 90 failed runs
    if args.workers is not None and args.workers < 0:
        raise ConfigError("workers", f"must be >= 0, got {args.workers}")
    if args.scheduler is not None and args.workers is not None:
        raise ConfigError("workers", "--workers is for the local pool; the Dask cluster has its own workers")
    if args.chunksize is not None and args.chunksize < 1:
        raise ConfigError("chunksize", f"must be an integer >= 1, got {args.chunksize}")
    if not (0 < args.flush_interval < float("inf")):
        raise ConfigError("flush-interval", f"must be > 0 seconds, got {args.flush_interval!r}")
    security = _scheduler_options(args)  # the address and the TLS files; nothing is opened yet
    if args.out:
        _check_out(args.out)
    if args.dry_run:
        n_sets = len(spec.parameter_sets())
        print(f"{len(runs)} runs = {len(spec.laws)} laws x {n_sets} parameter sets x {len(spec.seeds)} seeds")
        return 0
    if not args.out:
        raise ConfigError("out", "missing: pass --out DIR")
    if not args.no_progress:
        _require_tqdm()

    from auvguide.sweep.engine import run_sweep
    from auvguide.sweep.executors import make_executor

    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        with make_executor(args.scheduler, args.workers, spec.task, connect_timeout_s=args.connect_timeout,
                           security=security, no_workers_timeout_s=args.no_workers_timeout) as executor:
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
                     f", {summary.timed_out} timed out" if summary.timed_out else "",
                     f", {summary.skipped_failed} of the skipped failed" if summary.skipped_failed else ""])
    print(f"{summary.total} runs: {summary.ok} ok, {summary.failed} failed, {summary.skipped} skipped "
          f"(already done){extra}; {summary.wall_time_s:.1f} s on {summary.executor}; results in {summary.out_dir}/runs")
    if summary.timed_out and args.scheduler is not None:
        print(f"auvguide: {summary.timed_out} runs timed out on the Dask cluster; they may still be running in "
              "abandoned threads of the workers named in the `worker` column (restart those workers to stop "
              "them)", file=sys.stderr)
    if summary.failed_total:
        first = " ".join(str(summary.first_error).split())  # one line
        if len(first) > 300:
            first = first[:297] + "..."
        print(f"auvguide: error: {summary.failed_total} of {summary.total} runs failed (first: {first}); "
              f"see {summary.out_dir}/runs, re-run them with --resume --retry-failed", file=sys.stderr)
        return 1
    return 0


def _require_tqdm() -> None:
    try:
        import tqdm  # noqa: F401
    except ImportError:
        from auvguide.core.errors import ConfigError

        raise ConfigError("sweep", "the progress bar needs the 'sweep' extra (no module named 'tqdm'): "
                                   "pip install 'auvguide[sweep]', or pass --no-progress") from None


def run_report(args) -> int:
    from auvguide.sweep import sweep_report

    report = sweep_report(args.dir, args.out, include_incomplete=args.include_incomplete, metrics=args.metrics)
    print(f"report of {report.n_runs} runs ({report.n_failed} failed, {report.n_counted} in the statistics) "
          f"in {report.out_dir}:")
    for path in report.files:
        print(f"  {path}")
    return 0
