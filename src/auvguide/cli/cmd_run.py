"""``auvguide run SCENARIO [--guidance NAME] [--seed N] [--set KEY=VALUE ...] --out DIR``: one closed-loop run.

Exit 0 when the run completed the path; 1 when it diverged or timed out (its files are written all the
same, with its ``status``); 2 for bad input (scenario, key, value, law or output directory), found before
the run starts.
"""

from __future__ import annotations

import math
import sys


def register(sub) -> None:
    p = sub.add_parser("run", help="run one scenario (catalogue id or TOML file) with one law")
    p.add_argument("scenario", help="catalogue id (see `auvguide list`) or a scenario TOML file")
    p.add_argument("--guidance", default=None, help="law name (default: the scenario's first law)")
    p.add_argument("--seed", type=int, default=0, help="disturbance seed (default 0)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value, e.g. --set switching.radius_m=8 --set guidance.k1=2")
    p.add_argument("--out", required=True,
                   help="output directory: new, empty, or written before by `auvguide run` (replaced whole)")
    p.add_argument("--force", action="store_true",
                   help="write into a directory that holds other files (files of the same name are replaced)")
    p.add_argument("--no-figures", action="store_true", help="write no figures (the trace is kept for `auvguide plot`)")
    p.add_argument("--no-traces", action="store_true", help="write no trace (metrics.json and figures only)")
    p.set_defaults(func=run)


def _parse_set(items):
    from auvguide.core.errors import ConfigError

    out = {}
    for item in items:
        if "=" not in item:
            raise ConfigError("--set", f"expected KEY=VALUE, got {item!r}")
        k, v = item.split("=", 1)
        if not k.strip():
            raise ConfigError("--set", f"expected KEY=VALUE, got {item!r}")
        try:
            val = float(v)
        except ValueError:
            val = {"true": True, "false": False}.get(v.lower(), v)
        out[k.strip()] = val
    return out


def _f(v, nd=3) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{v:.{nd}f}"


def describe(summary: dict) -> str:
    """One line on how the run went (what `auvguide run` prints)."""
    m = summary["metrics"]
    law, status = summary["law"], summary["status"]
    if status == "diverged":
        return f"{law}: diverged at t = {summary['t_end_s']:.2f} s (the state became non-finite or left the model's range)"
    if status != "completed":
        return f"{law}: did not complete the path by t = {summary['t_end_s']:.1f} s (status {status})"
    missed = m.get("n_missed_waypoints", 0.0)
    tail = ""
    if missed and math.isfinite(missed) and missed > 0:
        tail = (f"; missed {int(missed)} waypoint(s), the first at t = {_f(m.get('t_first_miss_s'), 1)} s "
                "(passed without entering the acceptance sphere)")
    return (f"{law}: completed at t = {_f(summary['t_complete_s'], 1)} s, RMSE y_e {_f(m.get('rmse_cross_track_m'))} m, "
            f"RMSE z_e {_f(m.get('rmse_vertical_track_m'))} m{tail}")


def run(args) -> int:
    from auvguide.scenarios.output import check_output_dir
    from auvguide.scenarios.runner import run_to_directory

    overrides = _parse_set(args.set)
    od = check_output_dir(args.out, "run", force=args.force, argv=getattr(args, "command_line", "auvguide run"))
    summary = run_to_directory(args.scenario, od, law=args.guidance, seed=args.seed, overrides=overrides,
                               figures=not args.no_figures, traces=not args.no_traces)
    parts = ["metrics.json"] + (["trace"] if not args.no_traces else []) + (["figures"] if not args.no_figures else [])
    line = describe(summary)
    if summary["status"] != "completed":
        print(f"auvguide: run failed: {line}; {', '.join(parts)} written to {args.out}", file=sys.stderr)
        return 1
    print(f"wrote {args.out}: {', '.join(parts)} ({summary['wall_time_s']:.1f} s)")
    print(f"  {line}")
    return 0
