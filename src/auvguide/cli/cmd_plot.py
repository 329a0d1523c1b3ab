"""``auvguide plot DIR``: remake the figures of a ``reproduce`` or ``run`` output from its saved traces."""

from __future__ import annotations

from pathlib import Path

from auvguide.core.errors import ConfigError


def register(sub) -> None:
    p = sub.add_parser("plot", help="remake figures from the traces saved in DIR")
    p.add_argument("dir", help="output directory of `reproduce` or `run`")
    p.add_argument("--seed", type=int, default=0, help="which seed's traces to plot (default 0)")
    p.add_argument("--out", default=None, help="where to write the PNGs (default: DIR)")
    p.set_defaults(func=run)


def run(args) -> int:
    import json

    import numpy as np

    from auvguide.plotting.figures import paper_figures, save_figures
    from auvguide.sim.result import SimulationResult

    d = Path(args.dir)
    traces = sorted((d / "traces").glob(f"*_seed{args.seed}.parquet")) if (d / "traces").is_dir() else []
    if not traces:
        raise ConfigError("dir", f"no traces for seed {args.seed} under {d}/traces")
    runs = {p.name[: -len(f"_seed{args.seed}.parquet")]: SimulationResult.load(p) for p in traces}
    wp_file = d / "waypoints.csv"
    if not wp_file.is_file():
        raise ConfigError("dir", f"{wp_file} is missing")
    waypoints = np.loadtxt(wp_file, delimiter=",", skiprows=1, ndmin=2)
    experiment = "run"
    if (d / "results.json").is_file():
        experiment = json.loads((d / "results.json").read_text()).get("experiment", "run")
    figs = paper_figures(runs, waypoints, title=f"{experiment} path (seed {args.seed})")
    paths = save_figures(figs, args.out or d, experiment)
    for p in paths:
        print(p)
    return 0
