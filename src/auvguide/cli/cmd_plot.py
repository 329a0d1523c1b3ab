"""``auvguide plot DIR [--seed N] [--out OUT]``: remake the figures of a ``reproduce`` or ``run`` output
from its saved traces.

The figures go to ``OUT`` (default ``DIR/figures-seed<N>``), a directory made by ``plot``: the figures
that ``reproduce``/``run`` wrote into ``DIR`` are never overwritten, and a later ``reproduce``/``run``
into ``DIR`` removes these derived figures together with the traces they were drawn from.
"""

from __future__ import annotations

from pathlib import Path

from auvguide.core.errors import ConfigError


def register(sub) -> None:
    p = sub.add_parser("plot", help="remake figures from the traces saved in DIR")
    p.add_argument("dir", help="output directory of `reproduce` or `run`")
    p.add_argument("--seed", type=int, default=0, help="which seed's traces to plot (default 0)")
    p.add_argument("--out", default=None, help="where to write the PNGs (default: DIR/figures-seed<N>)")
    p.add_argument("--force", action="store_true", help="write into a directory that holds other files")
    p.set_defaults(func=run)


def run(args) -> int:
    import json

    import numpy as np

    from auvguide.scenarios.output import check_output_dir, read_manifest

    d = Path(args.dir)
    if not d.is_dir():
        raise ConfigError("dir", f"{d} is not a directory")
    if args.seed < 0:
        raise ConfigError("--seed", f"must be >= 0, got {args.seed}")
    traces = sorted((d / "traces").glob(f"*_seed{args.seed}.parquet")) if (d / "traces").is_dir() else []
    made = read_manifest(d)
    if made is not None:  # only the traces the command wrote, not a user's own files beside them
        listed = set(made.get("files", []))
        traces = [p for p in traces if str(p.relative_to(d)) in listed]
    if not traces:
        raise ConfigError("dir", f"no traces for seed {args.seed} under {d}/traces")
    wp_file = d / "waypoints.csv"
    if not wp_file.is_file():
        raise ConfigError("dir", f"{wp_file} is missing")
    out = Path(args.out) if args.out else d / f"figures-seed{args.seed}"
    od = check_output_dir(out, "plot", force=args.force, argv=getattr(args, "command_line", "auvguide plot"))
    od.extra["source"] = str(d.resolve())

    from auvguide.plotting.figures import paper_figures, save_figures
    from auvguide.sim.result import SimulationResult

    runs = {p.name[: -len(f"_seed{args.seed}.parquet")]: SimulationResult.load(p) for p in traces}
    waypoints = np.loadtxt(wp_file, delimiter=",", skiprows=1, ndmin=2)
    experiment = "run"
    if (d / "results.json").is_file():
        experiment = json.loads((d / "results.json").read_text()).get("experiment", "run")
    figs = paper_figures(runs, waypoints, title=f"{experiment} path (seed {args.seed})")
    with od.staged() as tmp:
        names = [p.name for p in save_figures(figs, tmp, experiment)]
    for name in names:
        print(out / name)
    return 0
