"""``auvguide analyze LOG [LOG ...] [--mission FILE] [--out DIR]``: several runs against one plan.

LOG: a backseat log directory, a simulated trace (``.parquet``/``.csv``) or a ROS 2 bag (with the
``ros`` extra). Prints, per run, the per-leg and whole-mission mean and RMS horizontal and vertical
errors against the plan and the crab-angle comparison; with ``--out`` writes ``errors.csv``,
``summary.json``, ``summary.md``, the plan and tracks as GeoJSON and KML, and the figures (all or
nothing). See :mod:`auvguide.analysis.compare`.
"""

from __future__ import annotations

import math
from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("analyze", help="per-leg errors of several runs against one plan, figures, GeoJSON/KML export")
    p.add_argument("logdirs", nargs="+", metavar="LOG",
                   help="backseat log directories, simulated traces (.parquet/.csv) or ROS 2 bags")
    p.add_argument("--mission", help="mission file (TOML) whose waypoints are the plan (default: the first log's)")
    p.add_argument("--out", help="output directory (tables, figures, plan_tracks.geojson / .kml)")
    p.add_argument("--smooth-s", type=float, default=0.0, help="moving average (s) of the measured crab angles")
    p.add_argument("--csv", help="write the per-leg table of all runs to this CSV file")
    p.add_argument("--no-figures", action="store_true", help="with --out: tables and exports only")
    p.add_argument("--force", action="store_true",
                   help="write into a directory that holds other files (files of the same name are replaced)")
    p.set_defaults(func=run)


def _check(args):
    """Every input checked before any work (exit 2, one line naming the option); the checked output directory."""
    from auvguide.core.errors import ConfigError

    if not (math.isfinite(args.smooth_s) and args.smooth_s >= 0):
        raise ConfigError("--smooth-s", f"must be finite and >= 0, got {args.smooth_s}")
    for d in args.logdirs:
        if not Path(d).exists():
            raise ConfigError("LOG", f"{d}: no such file or directory")
    if args.mission and not Path(args.mission).is_file():
        raise ConfigError("--mission", f"{args.mission}: no such file")
    if args.csv and Path(args.csv).is_dir():
        raise ConfigError("--csv", f"{args.csv} is a directory")
    if args.out:
        from auvguide.scenarios.output import check_output_dir

        return check_output_dir(args.out, "analyze", force=args.force, argv="auvguide analyze")
    return None


def run(args) -> int:
    import pandas as pd

    from auvguide.analysis.backseat_logs import crab_comparison
    from auvguide.analysis.compare import analyze, load_any, run_names

    od = _check(args)
    mission = None
    if args.mission:
        from auvguide.backseat.mission import load_mission

        mission = load_mission(args.mission)
    summary = analyze(args.logdirs, od, mission=mission, figures=not args.no_figures)
    table = summary["table"]
    for name, p in zip(run_names(args.logdirs), args.logdirs):
        r = load_any(p)
        s = summary["runs"][name]
        print(f"== {name} ({p}): law {s['law']}, {len(r.active)} active samples")
        t = table[table["run"] == name].drop(columns="run").set_index("leg")
        print("errors against the plan (m; h = |y_e|, v = |z_e|):")
        print(t.to_string(float_format=lambda v: f"{v:.3f}"))
        if {"alpha", "beta", "alpha_hat", "beta_hat", "k_active"} <= set(r.cycles.columns):
            cc = crab_comparison(r, smooth_s=args.smooth_s)
            deg = cc.copy()
            for c in deg.columns:
                if c != "n":
                    deg[c] = deg[c].map(lambda v: math.degrees(v) if v == v else v)
            print(f"crab angles vs measured (deg; smoothed over {args.smooth_s:g} s):")
            print(deg.to_string(float_format=lambda v: f"{v:.2f}"))
    if args.csv:
        tmp = Path(args.csv + ".tmp")
        pd.DataFrame(table).to_csv(tmp, index=False)
        tmp.replace(args.csv)
        print(f"wrote {args.csv}")
    if args.out:
        print(f"wrote {args.out}: " + ", ".join(summary.get("files", [])))
    return 0
