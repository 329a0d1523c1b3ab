"""``auvguide tune SPEC --out DIR [--trials N] [--scheduler URL] [--resume]``: multi-objective gain tuning.

Exit codes: 0 every law has its trials and the outputs are written; 1 runtime failure (cannot reach
the scheduler, storage error); 2 bad spec, bad option or a DIR it must not write into (one line,
checked before any run); 130 interrupted (SIGINT/SIGTERM: the finished trials are in DIR/trials.jsonl,
``--resume`` continues).
"""

from __future__ import annotations

import signal
import sys


def register(sub) -> None:
    p = sub.add_parser(
        "tune",
        help="multi-objective gain tuning: Pareto fronts of tracking error against control effort",
        description="Tune each law's gains with Optuna (NSGA-II by default), every trial a Monte-Carlo over seeds "
        "and scenarios run on the sweep executors; writes DIR/pareto.csv, front figures, compromise points and a "
        "held-out re-evaluation (docs/tuning.md).",
    )
    p.add_argument("spec", nargs="?", help="tune spec (TOML with a [tune] table; see --example)")
    p.add_argument("--out", metavar="DIR", help="study and results directory (created; resumable)")
    p.add_argument("--trials", type=int, metavar="N", help="finished trials per law (overrides the spec's trials)")
    p.add_argument("--scheduler", metavar="URL", help="run on this Dask scheduler (tcp://HOST:PORT)")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: every core; 0 = here)")
    p.add_argument("--resume", action="store_true", help="continue the study in DIR (finished trials are kept)")
    p.add_argument("--no-figures", action="store_true", help="do not draw the front figures")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument("--example", action="store_true", help="print a complete commented spec and exit")
    p.set_defaults(func=run)


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def run(args) -> int:
    from auvguide.core.errors import ConfigError
    from auvguide.tune.spec import EXAMPLE_SPEC, load_spec

    if args.example:
        print(EXAMPLE_SPEC, end="")
        return 0
    if not args.spec:
        raise ConfigError("spec", "missing: auvguide tune SPEC --out DIR (see --example)")
    spec = load_spec(args.spec)
    if not args.out:
        raise ConfigError("out", "missing: pass --out DIR")
    if args.trials is not None and args.trials < 1:
        raise ConfigError("trials", f"must be >= 1, got {args.trials}")
    if args.workers is not None and args.workers < 0:
        raise ConfigError("workers", f"must be >= 0, got {args.workers}")
    if args.scheduler and args.workers is not None:
        raise ConfigError("workers", "--workers is for the local pool; the Dask cluster has its own workers")
    from auvguide.tune.engine import check_out_dir, run_tune

    check_out_dir(args.out, spec, args.resume)
    from auvguide.sweep import make_executor

    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        with make_executor(args.scheduler, args.workers, "auvguide.tune.worker:evaluate") as executor:
            summary = run_tune(spec, args.out, executor, resume=args.resume, trials=args.trials, quiet=args.quiet,
                               figures=not args.no_figures)
    except KeyboardInterrupt:
        print(f"auvguide: tune interrupted; finished trials are in {args.out}/trials.jsonl, continue with --resume",
              file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    for law in spec.laws:
        print(f"{law}: {summary.trials[law]} trials finished ({summary.evaluated[law]} evaluated now, "
              f"{summary.interrupted[law]} interrupted earlier); front on held-out seeds: "
              f"{summary.verdicts.get(law, 'not re-evaluated')}")
    print(f"{summary.wall_time_s:.1f} s on {summary.executor}; results in {summary.out_dir}:")
    for f in summary.files:
        print(f"  {f}")
    return 0
