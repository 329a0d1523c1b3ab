"""``auvguide analyze LOGDIR [LOGDIR ...]``: per-leg track errors and crab-angle comparison of backseat logs."""

from __future__ import annotations

import math


def register(sub) -> None:
    p = sub.add_parser("analyze", help="per-leg errors and crab-angle comparison of backseat log directories")
    p.add_argument("logdirs", nargs="+", help="backseat log directories (from auvguide backseat --log)")
    p.add_argument("--smooth-s", type=float, default=0.0, help="moving average (s) of the DVL crab angles")
    p.add_argument("--csv", help="write the per-leg table of all runs to this CSV file")
    p.set_defaults(func=run)


def run(args) -> int:
    import pandas as pd

    from auvguide.analysis.backseat_logs import crab_comparison, leg_errors, load_run, summary
    from auvguide.core.errors import ConfigError

    tables = []
    for d in args.logdirs:
        try:
            from auvguide.analysis.rosbag import is_bag, load_bag  # ROS bags: docs/ros2.md

            r = load_bag(d) if is_bag(d) else load_run(d)
        except FileNotFoundError as exc:
            raise ConfigError("logdir", f"{d}: not a backseat log directory ({exc.filename} missing)") from None
        s = summary(r)
        print(f"== {d}: law {s['law']}, mode {s['mode']}, {s['status']}, {s['cycles']} cycles "
              f"({s['active_cycles']} active), rejected lines {s['garbage'] or 0}, watchdog {s['watchdog'] or 'none'}")
        le = leg_errors(r)
        print("per-leg track errors (m):")
        print(le.to_string(float_format=lambda v: f"{v:.3f}"))
        cc = crab_comparison(r, smooth_s=args.smooth_s)
        deg = cc.copy()
        for c in deg.columns:
            if c != "n":
                deg[c] = deg[c].map(lambda v: math.degrees(v) if v == v else v)
        print(f"crab angles vs DVL (deg; DVL smoothed over {args.smooth_s:g} s):")
        print(deg.to_string(float_format=lambda v: f"{v:.2f}"))
        le = le.join(cc.drop(columns="n"))
        le.insert(0, "run", str(d))
        tables.append(le.reset_index())
    if args.csv:
        pd.concat(tables).to_csv(args.csv, index=False)
        print(f"wrote {args.csv}")
    return 0
