"""``auvguide reproduce straight|curved [--seeds N] [--guidance NAME ...] --out DIR``."""

from __future__ import annotations

import sys


def register(sub) -> None:
    p = sub.add_parser(
        "reproduce",
        help="reproduce the paper's straight or curved experiment (three laws, N seeds, table + figures)",
        description="Runs ALOS, AFxTLOS and TVLD-AFxTLOS (and any law given with --guidance) on the paper's "
        "scenario over N disturbance seeds; writes results.json, results.md, the six figure panels and all traces.",
    )
    p.add_argument("experiment", choices=["straight", "curved", "field"],
                   help="straight / curved: the simulation study; field: the field protocol (four-waypoint mission, "
                   "two days of disturbances) run in simulation through the backseat driver and a simulated frontseat")
    p.add_argument("--seeds", type=int, default=1, help="number of disturbance seeds (default 1); for field: missions per day and law")
    p.add_argument("--guidance", action="append", default=None, metavar="NAME", help="law to run in addition (repeatable)")
    p.add_argument("--only", action="store_true", help="run only the laws given with --guidance")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value for every run, e.g. --set current.vertical=none")
    p.add_argument("--nav-filter", choices=["on", "off"], default=None,
                   help="field only: fly the study with (on) or without (off) the backseat's navigation filter and "
                   "fault-tolerant hold, and add the Day 1 comparison of both (>= 8 seeds, field_results.json 'nav_filter')")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    if args.experiment == "field":
        return _run_field(args)
    if args.nav_filter is not None:
        from auvguide.core.errors import ConfigError

        raise ConfigError("--nav-filter", "is only for the field experiment")
    from auvguide.cli.cmd_run import _parse_set
    from auvguide.scenarios.catalogue import load_scenario
    from auvguide.scenarios.reproduce import EXPERIMENTS, reproduce

    laws = list(load_scenario(EXPERIMENTS[args.experiment]).laws)
    if args.guidance:
        laws = list(args.guidance) if args.only else laws + [g for g in args.guidance if g not in laws]
    command = "auvguide " + " ".join(sys.argv[1:]) if sys.argv and sys.argv[0].endswith("auvguide") else ""
    doc = reproduce(
        args.experiment,
        args.out,
        seeds=args.seeds,
        laws=laws,
        progress=not args.no_progress,
        command=command or f"auvguide reproduce {args.experiment} --seeds {args.seeds} --out {args.out}",
        overrides=_parse_set(args.set),
    )
    print(f"wrote {args.out}/results.json, results.md, figures and traces ({doc['wall_time_s']:.1f} s)")
    for label, stats in doc["laws"].items():
        ct = stats.get("rmse_cross_track_m", {}).get("mean", float("nan"))
        vt = stats.get("rmse_vertical_track_m", {}).get("mean", float("nan"))
        comp = stats.get("completed", {}).get("mean", float("nan"))
        print(f"  {label:<14} RMSE y_e {ct:6.2f} m  RMSE z_e {vt:6.2f} m  completed {100 * comp:3.0f} %")
    return 0


def _run_field(args) -> int:
    from auvguide.scenarios.field import reproduce_field

    laws = tuple(args.guidance) if args.guidance and args.only else ("alos", "afxtlos", "tvld-afxtlos") + tuple(
        g for g in (args.guidance or []) if g not in ("alos", "afxtlos", "tvld-afxtlos"))
    if args.set:
        from auvguide.core.errors import ConfigError

        raise ConfigError("--set", "is not available for the field experiment (its settings are in docs/field.md)")
    if args.seeds < 1:
        from auvguide.core.errors import ConfigError

        raise ConfigError("--seeds", f"must be >= 1, got {args.seeds}")
    nf = f" --nav-filter {args.nav_filter}" if args.nav_filter else ""
    doc = reproduce_field(args.out, runs=args.seeds, laws=laws, progress=not args.no_progress, nav_filter=args.nav_filter,
                          command=f"auvguide reproduce field --seeds {args.seeds}{nf} --out {args.out}")
    print(f"wrote {args.out}/field_results.json, field_results.md, figures and logs (simulation of the field protocol)")
    for law, v in (doc.get("nav_filter") or {}).items():
        e, a, m = v["beta_hat_excursion_deg"], v["error_after_jump_m"], v["mean_cross_track_m"]
        print(f"  {law:<14} beta_hat excursion {e['off']:6.2f} -> {e['on']:6.2f} deg  error after jump "
              f"{a['off']:5.2f} -> {a['on']:5.2f} m  mean cross-track {m['off']:5.2f} -> {m['on']:5.2f} m")
    if not doc["all_completed"]:
        print(f"error: {doc['n_missions'] - doc['n_completed']} of {doc['n_missions']} missions did not complete",
              file=sys.stderr)
        return 1
    return 0
