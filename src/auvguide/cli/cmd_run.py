"""``auvguide run SCENARIO [--guidance NAME] [--seed N] --out DIR``: one closed-loop run."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("run", help="run one scenario (catalogue id or TOML file) with one law")
    p.add_argument("scenario", help="catalogue id (see `auvguide list`) or a scenario TOML file")
    p.add_argument("--guidance", default=None, help="law name (default: the scenario's first law)")
    p.add_argument("--seed", type=int, default=0, help="disturbance seed (default 0)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value, e.g. --set switching.radius_m=8 --set guidance.k1=2")
    p.add_argument("--out", required=True, help="output directory")
    p.set_defaults(func=run)


def _parse_set(items):
    from auvguide.core.errors import ConfigError

    out = {}
    for item in items:
        if "=" not in item:
            raise ConfigError("--set", f"expected KEY=VALUE, got {item!r}")
        k, v = item.split("=", 1)
        try:
            val = float(v)
        except ValueError:
            val = {"true": True, "false": False}.get(v.lower(), v)
        out[k.strip()] = val
    return out


def run(args) -> int:
    from auvguide.scenarios.runner import run_to_directory

    summary = run_to_directory(args.scenario, args.out, law=args.guidance, seed=args.seed, overrides=_parse_set(args.set))
    m = summary["metrics"]
    print(f"wrote {args.out}: trace, metrics.json, figures")
    print(
        f"  {summary['law']}: status {summary['status']}, RMSE y_e {m.get('rmse_cross_track_m', float('nan')):.3f} m, "
        f"RMSE z_e {m.get('rmse_vertical_track_m', float('nan')):.3f} m"
    )
    return 0
