"""What a worker runs for a trial: the runs of one scenario for a list of seeds (picklable in and out).

``evaluate`` never raises for a failing run: the run's entry is ``{"error": "..."}``. It runs the
sweep task (:func:`auvguide.scenarios.runner.run_case`), so a worker parses and validates each
scenario/gain set once and then only simulates (the per-process case cache).
"""

from __future__ import annotations

import math
import time
from typing import Any, Mapping

# per-run metrics the objectives are made of (auvguide.tune.spec.OBJECTIVES)
KEEP = ("completed", "diverged", "n_missed_waypoints", "rmse_cross_track_m", "rmse_vertical_track_m",
        "fin_activity_delta_r_rad", "fin_activity_delta_s_rad", "rms_rate_psi_d_rad_s", "rms_rate_theta_d_rad_s",
        "t_saturated_delta_r_s", "t_saturated_delta_s_s", "energy_shaft_J", "energy_propulsive_J")


def evaluate(scenario: Any, law: str, params: Mapping[str, float], seeds: list[int]) -> list[dict[str, float | str]]:
    """Metrics (the :data:`KEEP` keys, and ``cpu_s``: the run's CPU time in this process) of ``law``
    with gains ``params`` on ``scenario`` for each seed."""
    from auvguide.scenarios.runner import run_case

    overrides = {f"guidance.{k}": float(v) for k, v in params.items()}
    out: list[dict[str, float | str]] = []
    for seed in seeds:
        c0 = time.process_time()
        try:
            m = run_case(scenario, law, overrides, int(seed))
            rec = {k: float(m.get(k, math.nan)) for k in KEEP}
            rec["cpu_s"] = time.process_time() - c0
            out.append(rec)
        except Exception as exc:  # noqa: BLE001 - a failing run is data for the trial
            out.append({"error": f"{type(exc).__name__}: {exc}"})
    return out


def objective_values(run: Mapping[str, float]) -> dict[str, float]:
    """The per-run value of every objective (auvguide.tune.spec.OBJECTIVES) from a run's metrics."""
    g = run.get
    return {
        "track_rmse_m": math.hypot(g("rmse_cross_track_m", math.nan), g("rmse_vertical_track_m", math.nan)),
        "cross_track_rmse_m": g("rmse_cross_track_m", math.nan),
        "vertical_track_rmse_m": g("rmse_vertical_track_m", math.nan),
        "fin_activity_rad": g("fin_activity_delta_r_rad", math.nan) + g("fin_activity_delta_s_rad", math.nan),
        "command_rate_rms_rad_s": math.hypot(g("rms_rate_psi_d_rad_s", math.nan), g("rms_rate_theta_d_rad_s", math.nan)),
        "t_saturated_s": g("t_saturated_delta_r_s", math.nan) + g("t_saturated_delta_s_s", math.nan),
        "energy_shaft_J": g("energy_shaft_J", math.nan),
        "energy_propulsive_J": g("energy_propulsive_J", math.nan),
    }


def aggregate(runs: list[Mapping[str, Any]], objectives: tuple[str, ...]) -> tuple[list[float] | None, str | None]:
    """``(objective means over runs, reason)``. ``reason`` is None for a valid gain set, else why
    not: a run failed, diverged or did not complete the path, or an objective is not finite (a
    waypoint missed on the way is not a failure: the tracking error it causes is in the objectives).
    The means are given whenever every run produced metrics (None otherwise)."""
    if not runs:
        return None, "no runs"
    bad = [r["error"] for r in runs if "error" in r]
    if bad:
        return None, f"{len(bad)} of {len(runs)} runs failed: {bad[0]}"
    vals = [objective_values(r) for r in runs]
    means = [math.fsum(v[o] for v in vals) / len(vals) for o in objectives]
    n_div = sum(1 for r in runs if r["diverged"] == 1.0)
    n_inc = sum(1 for r in runs if r["completed"] != 1.0)
    if n_div or n_inc:
        return means, f"of {len(runs)} runs {n_div} diverged, {n_inc} did not complete the path"
    if not all(math.isfinite(m) for m in means):
        return means, "an objective is not finite"
    return means, None
