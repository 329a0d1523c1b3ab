"""A surfacing with a GPS jump in the closed-loop simulator: each adaptive law without and with the
navigation filter and the hold. Prints a Markdown table (docs/navigation.md shows it).

    PYTHONPATH=src python3 scripts/nav_jump_study.py [--seeds 8] [--jump-m 8]

Mission: from the surface to 5 m, 450 m at 5 m, up to the surface for 150 m, back to 5 m (the
paper's current, the paper's autopilots, sphere-or-passed-end switching, R = 4 m). Sensors: typical
datasheet values (``SensorSpec()``), a 1 Hz GPS at the surface, the first fix after the dive off by
``--jump-m`` north. *off*: raw dead reckoning set to each fix, no hold; *on*: the navigation filter
(defaults) and ``freeze_unreliable`` + ``freeze_saturated``. Per run, from the first fix after the dive
(t_j): the peak |beta_hat - beta_hat(t_j)| over 60 s, the mean true |y_e| over 30 s, the mission's mean
true |y_e|, and the largest one-tick step of the y_e the guidance saw; means over the seeds.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--jump-m", type=float, default=8.0)
    ap.add_argument("--laws", nargs="*", default=["alos", "afxtlos", "tvld-afxtlos"])
    args = ap.parse_args(argv)
    if args.seeds < 1 or not math.isfinite(args.jump_m):
        print("nav_jump_study: --seeds must be >= 1 and --jump-m finite", file=sys.stderr)
        return 2

    from auvguide.environment import PaperCurrent
    from auvguide.guidance import get_law
    from auvguide.navigation import NavFilterParams, NavSimConfig
    from auvguide.paths.switching import SphereOrPassedEnd
    from auvguide.sim import SimConfig
    from auvguide.sim.loop import prepare_loop, run_plan

    wp = [[0, 0, 0], [50, 0, 5], [500, 0, 5], [550, 0, 0], [700, 0, 0], [750, 0, 5], [1100, 0, 5]]
    print("| law | nav | beta_hat excursion after the jump (deg) | true error 30 s after (m) | mission mean true abs(y_e) (m) "
          "| largest y_e step seen (m) | completed |")
    print("|---|---|---|---|---|---|---|")
    for law in args.laws:
        gl = get_law(law)
        for mode in ("off", "on"):
            on = mode == "on"
            nav = NavSimConfig(filter=NavFilterParams() if on else None, first_fix_jump_m=(args.jump_m, 0.0))
            prm = gl.default_params(freeze_unreliable=on, freeze_saturated=on)
            plan = prepare_loop(wp, gl, prm, config=SimConfig(t_max=700.0), current=PaperCurrent(),
                                switching=SphereOrPassedEnd(R=4.0), navigation=nav)
            exc, err30, mean, step, done = [], [], [], [], 0
            for seed in range(args.seeds):
                r = run_plan(plan, np.random.default_rng(seed))
                t = r["t"]
                after_dive = np.flatnonzero((r["nav_fix"] != 0.0) & (t > 60.0))
                if after_dive.size == 0:
                    continue
                g = int(after_dive[0])
                w60 = (t >= t[g]) & (t <= t[g] + 60.0)
                w30 = (t >= t[g]) & (t <= t[g] + 30.0)
                exc.append(math.degrees(float(np.max(np.abs(r["beta_hat"][w60] - r["beta_hat"][g])))))
                err30.append(float(np.mean(np.abs(r["y_e_true"][w30]))))
                mean.append(float(np.mean(np.abs(r["y_e_true"]))))
                step.append(float(np.max(np.abs(np.diff(r["y_e"])))))
                done += r.status == "completed"
            n = len(exc)
            if n == 0:
                print(f"| {law} | {mode} | no surfacing fix in any run | | | | 0/{args.seeds} |")
                continue
            print(f"| {law} | {mode} | {np.mean(exc):.2f} | {np.mean(err30):.2f} | {np.mean(mean):.2f} | "
                  f"{np.mean(step):.2f} | {done}/{args.seeds} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
