"""Pure metric functions over simulation results (no plotting, no I/O).

* :mod:`auvguide.metrics.signals`: primitives over arrays (RMSE, MAE, max, settling time, wrapped
  angle RMSE, total variation, RMS, RMS rate).
* :mod:`auvguide.metrics.effort`: fin activity, time at saturation, the REMUS 100 propeller's
  thrust and torque, propulsive and shaft energy.
* :mod:`auvguide.metrics.summary`: :func:`compute_metrics` reads the ``SimulationResult`` channel
  names and returns a ``dict[str, float]`` with unit-suffixed keys over a stated :class:`Span`.

See ``docs/metrics.md`` for every key and the span it uses.
"""

from auvguide.metrics.effort import (
    fin_activity,
    propeller_thrust_torque,
    propulsive_energy,
    saturation_time,
    shaft_energy,
)
from auvguide.metrics.signals import (
    angle_error,
    angle_rmse_deg,
    mae,
    max_abs,
    rms,
    rms_rate,
    rmse,
    settling_time,
    total_variation,
)
from auvguide.metrics.summary import ENERGY_KEYS, METRIC_KEYS, Span, completion_index, compute_metrics

__all__ = [
    "rmse",
    "mae",
    "max_abs",
    "rms",
    "rms_rate",
    "settling_time",
    "angle_error",
    "angle_rmse_deg",
    "total_variation",
    "Span",
    "compute_metrics",
    "completion_index",
    "METRIC_KEYS",
    "ENERGY_KEYS",
    "fin_activity",
    "saturation_time",
    "propeller_thrust_torque",
    "propulsive_energy",
    "shaft_energy",
]
