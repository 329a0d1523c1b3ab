"""Sensitivity of the paper reproduction to the choices the paper leaves open.

Runs `reproduce` for each variant below (one override of the catalogue scenario at a time) over N seeds
and writes a Markdown table (law x variant: RMSE y_e / z_e, missed waypoints) to stdout or --out.

    python3 scripts/sensitivity.py straight --seeds 5 --out docs/sensitivity-straight.md
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time

from auvguide.scenarios.reproduce import reproduce

VARIANTS = {
    "catalogue default": {},
    "paper sphere only (no passed fallback)": {"switching.policy": "sphere"},
    "horizontal circle + fallback": {"switching.policy": "circle-or-passed"},
    "vertical: zero-mean wave": {"current.vertical": "zero-mean-wave"},
    "vertical: none": {"current.vertical": "none"},
    "current direction read as 'from'": {"current.direction_convention": "from"},
    "speed after change = 0.15 m/s": {"current.speed_reading": "new-mean"},
    "direction std in rad": {"current.direction_std_unit": "rad"},
    "noise per base step": {"current.noise": "per-step"},
    "heading PID of MSS 2024 (1.875/7.5/0.094)": {"autopilot.heading.kp": 1.875, "autopilot.heading.kd": 7.5, "autopilot.heading.ki": 0.09375},
    "pitch PID of MSS HEAD (5.01/10.02/0.40)": {"autopilot.pitch.kp": 5.009503177857403, "autopilot.pitch.kd": 10.019006355714806, "autopilot.pitch.ki": 0.40076025422859224},
    "initial heading 0 (north)": {"vehicle.initial_heading": "fixed", "vehicle.initial_heading_deg": 0.0},
    "LOS observer on": {"autopilot.los_observer": True},
    "autopilots at 20 Hz": {"autopilot.rate_hz": 20.0},
}
CURVED_ONLY = {
    "Dubins word LRL": {"path.word": "LRL"},
    "helix on the last arc": {"path.helix": "last"},
    "max flight-path angle 10 deg": {"path.max_flight_path_angle_deg": 10.0},
}


def fmt(x, nd=2):
    return "n/a" if not math.isfinite(x) else f"{x:.{nd}f}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("experiment", choices=["straight", "curved"])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    variants = dict(VARIANTS)
    if args.experiment == "curved":
        variants.update(CURVED_ONLY)
    rows = []
    t0 = time.perf_counter()
    labels = None
    for name, ov in variants.items():
        with tempfile.TemporaryDirectory() as d:
            doc = reproduce(args.experiment, d, seeds=args.seeds, progress=False, overrides=ov)
        labels = labels or list(doc["laws"])
        cells = []
        for label in labels:
            s = doc["laws"][label]
            cells.append(
                f"{fmt(s['rmse_cross_track_m']['mean'])} / {fmt(s['rmse_vertical_track_m']['mean'])}"
                f" ({fmt(s['n_missed_waypoints']['mean'], 1)})"
            )
        rows.append(f"| {name} | " + " | ".join(cells) + " |")
        print(rows[-1], file=sys.stderr, flush=True)
    head = [
        f"Sensitivity of `reproduce {args.experiment}` ({args.seeds} seeds each; made by "
        f"`python3 scripts/sensitivity.py {args.experiment} --seeds {args.seeds}` in {time.perf_counter() - t0:.0f} s).",
        "Cells: RMSE y_e / RMSE z_e (m), mean over seeds, and in brackets the mean number of missed waypoints.",
        "",
        "| variant | " + " | ".join(f"`{l}`" for l in labels) + " |",
        "|---|" + "---|" * len(labels),
    ]
    text = "\n".join(head + rows) + "\n"
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)
    else:
        print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
