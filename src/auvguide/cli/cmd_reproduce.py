"""``auvguide reproduce straight|curved [--seeds N] [--guidance NAME ...] --out DIR``.

Exit 0 when every run of the study completed the path; 1 when the study was written but some run diverged
or timed out (the line names them); 2 for bad input, found before the first run.
"""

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
    p.add_argument("--seeds", "--runs", dest="seeds", type=int, default=1,
                   help="number of disturbance seeds (default 1); for field: missions per day and law (--runs)")
    p.add_argument("--guidance", action="append", default=None, metavar="NAME", help="law to run in addition (repeatable)")
    p.add_argument("--only", action="store_true", help="run only the laws given with --guidance")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value for every run, e.g. --set current.vertical=none")
    p.add_argument("--nav-filter", choices=["on", "off"], default=None,
                   help="field only: fly the study with (on) or without (off) the backseat's navigation filter and "
                   "fault-tolerant hold, and add the Day 1 comparison of both (>= 8 seeds, field_results.json 'nav_filter')")
    p.add_argument("--out", required=True,
                   help="output directory: new, empty, or written before by the same `auvguide reproduce` experiment")
    p.add_argument("--force", action="store_true",
                   help="write into a directory that holds other files (files of the same name are replaced)")
    p.add_argument("--no-figures", action="store_true", help="write no figures")
    p.add_argument("--no-traces", action="store_true",
                   help="write no traces (a 20-seed curved study writes about 46 MB of them; `plot` needs them)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    from auvguide.cli.cmd_run import _parse_set
    from auvguide.core.errors import ConfigError

    if args.only and not args.guidance:
        raise ConfigError("--only", "needs at least one --guidance NAME (the laws to run)")
    if args.seeds < 1:
        raise ConfigError("--seeds", f"must be >= 1, got {args.seeds}")
    if args.experiment == "field":
        return _run_field(args)
    if args.nav_filter is not None:
        raise ConfigError("--nav-filter", "is only for the field experiment")
    from auvguide.guidance import law_names
    from auvguide.scenarios.catalogue import load_scenario
    from auvguide.scenarios.output import check_output_dir
    from auvguide.scenarios.reproduce import EXPERIMENTS, reproduce

    for g in args.guidance or []:
        if g not in law_names():
            raise ConfigError("--guidance", f"unknown guidance law {g!r}; known: {', '.join(law_names())}")
    overrides = _parse_set(args.set)
    command = getattr(args, "command_line", "") or f"auvguide reproduce {args.experiment} --seeds {args.seeds}"
    od = check_output_dir(args.out, f"reproduce {args.experiment}", force=args.force, argv=command)
    laws = list(load_scenario(EXPERIMENTS[args.experiment]).laws)
    if args.guidance:
        laws = list(dict.fromkeys(args.guidance)) if args.only else laws + [g for g in args.guidance if g not in laws]
    doc = reproduce(
        args.experiment,
        od,
        seeds=args.seeds,
        laws=laws,
        progress=not args.no_progress,
        command=command,
        overrides=overrides,
        figures=not args.no_figures,
        traces=not args.no_traces,
    )
    what = ["results.json", "results.md"] + (["figures"] if not args.no_figures else []) + (["traces"] if not args.no_traces else [])
    print(f"wrote {args.out}: {', '.join(what)} ({doc['wall_time_s']:.1f} s, {args.seeds} seed{'s' if args.seeds != 1 else ''})")
    n = args.seeds
    for label, stats in doc["laws"].items():
        rows = doc["runs"][label]
        ct = stats.get("rmse_cross_track_m", {}).get("mean", float("nan"))
        vt = stats.get("rmse_vertical_track_m", {}).get("mean", float("nan"))
        done = sum(1 for r in rows if r["status"] == "completed")
        clean = sum(1 for r in rows if r["status"] == "completed" and r.get("n_missed_waypoints", 0) == 0)
        print(f"  {label:<14} RMSE y_e {ct:6.2f} m  RMSE z_e {vt:6.2f} m  completed {done}/{n}, "
              f"every waypoint accepted {clean}/{n}")
    failed = {label: seeds for label, seeds in doc["not_completed"].items() if seeds}
    if failed:
        parts = ", ".join(f"{label} (seeds {', '.join(map(str, s))})" for label, s in failed.items())
        print(f"auvguide: {sum(map(len, failed.values()))} run(s) did not complete the path: {parts}; "
              f"results written to {args.out}", file=sys.stderr)
        return 1
    return 0


def _run_field(args) -> int:
    from auvguide.scenarios.field import reproduce_field

    laws = tuple(args.guidance) if args.guidance and args.only else ("alos", "afxtlos", "tvld-afxtlos") + tuple(
        g for g in (args.guidance or []) if g not in ("alos", "afxtlos", "tvld-afxtlos"))
    if args.set:
        from auvguide.core.errors import ConfigError

        raise ConfigError("--set", "is not available for the field experiment (its settings are in docs/field.md)")
    if args.no_figures or args.no_traces:
        from auvguide.core.errors import ConfigError

        raise ConfigError("--no-figures" if args.no_figures else "--no-traces",
                          "is not available for the field experiment (it writes its logs and figures)")
    from auvguide.scenarios.output import check_output_dir

    # the field study stages its own output (command "output" in the manifest): check the directory first
    check_output_dir(args.out, "output", force=args.force)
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
