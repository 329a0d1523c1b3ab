"""``compute_metrics``: the metric dictionary of one run, over a stated time span.

Reads the ``SimulationResult`` channel names fixed in ``docs/architecture.md`` through
``channels[name]`` only, so any mapping of name -> 1-D array works (a ``dict``, a
``SimulationResult``, a ``pandas.DataFrame``). Spans and keys are documented in ``docs/metrics.md``.

Completion: the path is completed at the first sample where ``k_active`` reaches the last waypoint
index ``n_waypoints - 1`` (the vehicle is on the extension past the last waypoint). A run that never
gets there is reported with ``completed = 0.0`` and its metrics count up to its last sample
(``span_end_s = t_end_s``); it must not be averaged silently with completed runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from auvguide.core.errors import ConfigError
from auvguide.metrics.effort import (
    fin_activity,
    propulsive_energy,
    saturation_time,
    shaft_energy,
    thrust_torque_kernel_params,
    water_relative_velocity,
)
from auvguide.metrics.signals import (
    angle_rmse_deg,
    mae,
    max_abs,
    rms,
    rms_rate,
    rmse,
    settling_time,
    total_variation,
)

SPAN_ENDS = ("complete", "run")


@dataclass(frozen=True)
class Span:
    """Which samples the metrics count.

    * ``start`` (s): first time counted; samples with ``t >= start``. Use it to exclude a start-up
      transient (default 0: the whole run from t = 0).
    * ``end``: ``"complete"`` (default) counts up to the last sample *before* the path is completed,
      i.e. the samples on the path's own segments, or to the run's end if it never completes;
      ``"run"`` counts every sample to the run's end (the extension past the last waypoint too).
    """

    start: float = 0.0
    end: str = "complete"

    def __post_init__(self):
        try:
            s = float(self.start)
        except (TypeError, ValueError):
            raise ConfigError("span.start", f"must be a number, got {self.start!r}") from None
        if not math.isfinite(s):
            raise ConfigError("span.start", f"must be finite, got {self.start!r}")
        object.__setattr__(self, "start", s)
        if self.end not in SPAN_ENDS:
            raise ConfigError("span.end", f"must be one of {SPAN_ENDS}, got {self.end!r}")


# Keys of the dictionary, in a stable order (sweeps build tables from it).
STATUS_KEYS = (
    "completed",
    "t_complete_s",
    "t_end_s",
    "span_start_s",
    "span_end_s",
    "n_samples",
    "n_missed_waypoints",
    "t_first_miss_s",
    "accepted_all",
)
TRACK_KEYS = (
    "rmse_cross_track_m",
    "rmse_vertical_track_m",
    "mae_cross_track_m",
    "mae_vertical_track_m",
    "max_cross_track_m",
    "max_vertical_track_m",
    "settling_time_cross_track_s",
    "settling_time_vertical_track_s",
)
CRAB_KEYS = ("rmse_beta_deg", "rmse_alpha_deg", "n_crab_samples")
EFFORT_KEYS = (
    "tv_psi_d_rad",
    "tv_theta_d_rad",
    "tv_delta_r_rad",
    "tv_delta_s_rad",
    "rms_theta_d_rad",
    "rms_delta_r_rad",
    "rms_delta_s_rad",
    "rms_rate_psi_d_rad_s",
    "rms_rate_theta_d_rad_s",
)
# Effort and energy (metrics/effort.py; docs/metrics.md "Effort and energy").
ENERGY_KEYS = (
    "fin_activity_delta_r_rad",
    "fin_activity_delta_s_rad",
    "t_saturated_delta_r_s",
    "t_saturated_delta_s_s",
    "energy_propulsive_J",
    "energy_shaft_J",
    "propulsive_efficiency",
)
EFFORT_KEYS = EFFORT_KEYS + ENERGY_KEYS
METRIC_KEYS = STATUS_KEYS + TRACK_KEYS + CRAB_KEYS + EFFORT_KEYS


class _Missing(Exception):
    pass


def _channel(channels: Mapping[str, Any], name: str, n: int | None) -> np.ndarray:
    try:
        raw = channels[name]
    except (KeyError, IndexError, AttributeError):
        raise _Missing(name) from None
    a = np.asarray(raw, dtype=float)
    if a.ndim != 1:
        raise ConfigError(f"channels[{name!r}]", f"must be 1-D, got shape {a.shape}")
    if n is not None and a.size != n:
        raise ConfigError(f"channels[{name!r}]", f"has {a.size} samples, 't' has {n}")
    return a


def completion_index(k_active, n_waypoints: int) -> int | None:
    """Index of the first sample with ``k_active >= n_waypoints - 1`` (path completed), else None."""
    k = np.asarray(k_active, dtype=float)
    hit = np.flatnonzero(k >= (n_waypoints - 1) - 0.5)  # k_active is an integer stored as float
    return int(hit[0]) if hit.size else None


def _missed_waypoints(channels, n: int, wpts: np.ndarray, R: float, k_active: np.ndarray):
    """``(number of missed waypoints, index of the first miss or None)`` from the trace."""
    if wpts.ndim != 2 or wpts.shape[1] != 3 or len(wpts) < 2:
        raise ConfigError("waypoints", f"must be N x 3 with N >= 2, got shape {wpts.shape}")
    if not (math.isfinite(R) and R > 0):
        raise ConfigError("acceptance_radius", f"must be finite and > 0, got {R!r}")
    try:
        p = np.column_stack([_channel(channels, c, n) for c in ("x", "y", "z")])
        x_e = _channel(channels, "x_e", n)
    except _Missing:
        return math.nan, None
    k = np.rint(k_active).astype(int)
    last = len(wpts) - 1
    tol = R * (1.0 + 1e-9)
    misses = []
    for j in np.flatnonzero(np.diff(k) > 0) + 1:
        reached = min(k[j], last)
        if np.linalg.norm(p[j] - wpts[reached]) > tol:
            misses.append(j)
    k_end = k[-1]
    if k_end < last:  # stuck on segment k_end: missed waypoint k_end + 1 when it passed it
        L = float(np.linalg.norm(wpts[k_end + 1] - wpts[k_end]))
        on = np.flatnonzero((k == k_end) & (x_e > L) & (np.linalg.norm(p - wpts[k_end + 1], axis=1) > tol))
        if on.size:
            misses.append(int(on[0]))
    return float(len(misses)), (min(misses) if misses else None)


_VEHICLES: dict[int, tuple[Any, np.ndarray]] = {}


def _vehicle_vector(vehicle):
    """``(vehicle, vehicle.to_kernel())``, the vector kept per vehicle object (a sweep worker asks
    for the same one every run); ``None`` = MSS HEAD."""
    from auvguide.vehicles.remus100 import Remus100Params

    if vehicle is None:
        vehicle = _default_vehicle()
    if not isinstance(vehicle, Remus100Params):
        raise ConfigError("vehicle", f"must be Remus100Params, got {type(vehicle).__name__}")
    hit = _VEHICLES.get(id(vehicle))
    if hit is None or hit[0] is not vehicle:
        if len(_VEHICLES) >= 16:
            _VEHICLES.clear()
        hit = _VEHICLES[id(vehicle)] = (vehicle, vehicle.to_kernel())
    return hit


_DEFAULT_VEHICLE: list = []


def _default_vehicle():
    if not _DEFAULT_VEHICLE:
        from auvguide.vehicles.remus100 import Remus100Params

        _DEFAULT_VEHICLE.append(Remus100Params())
    return _DEFAULT_VEHICLE[0]


def compute_metrics(
    channels: Mapping[str, Any],
    *,
    n_waypoints: int,
    span: Span | None = None,
    settling_threshold: float = 1.0,
    waypoints=None,
    acceptance_radius: float | None = None,
    crab_min_surge: float = 1.0,
    fin_limit: float | None = None,
    vehicle=None,
) -> dict[str, float]:
    """Metrics of one run as ``{key: float}`` with the keys of :data:`METRIC_KEYS`.

    ``channels``: mapping name -> 1-D array with at least ``t`` and ``k_active``.
    ``n_waypoints``: number of waypoints of the path the run followed (completion = ``k_active``
    reaching ``n_waypoints - 1``). ``span``: which samples count (:class:`Span`, default the whole
    run up to completion). ``settling_threshold`` (m): threshold of the settling times.

    A metric whose channels are missing is NaN (keys are always present). ``completed`` is 1.0 or
    0.0; ``t_complete_s`` is NaN for a run that never completes.

    With ``waypoints`` (N x 3) and ``acceptance_radius`` R (m), missed waypoints are detected from the
    trace (channels ``x y z k_active x_e``): a switch to segment k+1 at a sample farther than R from
    waypoint k+1 was made by a fallback rule (e.g. "passed the end"), i.e. the waypoint was missed;
    a run that never completes missed its active segment's end waypoint at the first sample with
    ``x_e > L_k`` (beyond the waypoint's plane) farther than R from it. ``n_missed_waypoints``,
    ``t_first_miss_s`` (NaN if none) and ``accepted_all`` (1.0: completed with every waypoint
    accepted inside R) report it; for a run that never completes the span ends at the first miss
    (``span.end == "complete"``), so its metrics do not average the time spent following the missed
    segment's extension.

    Effort and energy (``docs/metrics.md``): ``fin_activity_*`` from ``delta_r``/``delta_s``;
    ``t_saturated_*`` need ``fin_limit`` (rad, the autopilots' fin limit; NaN without it);
    ``energy_*`` and ``propulsive_efficiency`` come from ``n_rpm``, the body velocities, ``psi`` and
    the current channels through the propeller model of ``vehicle`` (Remus100Params, default MSS HEAD).
    """
    span = Span() if span is None else span
    if not isinstance(span, Span):
        raise ConfigError("span", f"must be a Span, got {type(span).__name__}")
    if isinstance(n_waypoints, bool) or not isinstance(n_waypoints, (int, np.integer)) or n_waypoints < 2:
        raise ConfigError("n_waypoints", f"must be an integer >= 2, got {n_waypoints!r}")
    thr = float(settling_threshold)
    try:
        crab_u = float(crab_min_surge)
    except (TypeError, ValueError):
        raise ConfigError("crab_min_surge", f"must be a number (m/s), got {crab_min_surge!r}") from None
    if not (math.isfinite(crab_u) and crab_u >= 0.0):
        raise ConfigError("crab_min_surge", f"must be finite and >= 0 (m/s), got {crab_min_surge!r}")
    if not (math.isfinite(thr) and thr > 0.0):
        raise ConfigError("settling_threshold", f"must be finite and > 0, got {settling_threshold!r}")

    fast = _compute_fast(channels, int(n_waypoints), span, thr, crab_u, waypoints, acceptance_radius, fin_limit, vehicle)
    if fast is not None:
        return fast
    return _compute_reference(channels, int(n_waypoints), span, thr, crab_u, waypoints, acceptance_radius,
                              fin_limit, vehicle)


_ROWS: dict[tuple, np.ndarray] = {}


def _block_rows(result) -> np.ndarray | None:
    """Record rows of the pass's channels in a closed-loop result's block (None: not usable there)."""
    from auvguide.metrics.fast import PASS_CHANNELS

    block, n = result._block
    names = tuple(result.channels)
    rows = _ROWS.get(names)
    if rows is None:
        try:
            rows = np.array([names.index(c) for c in PASS_CHANNELS], dtype=np.int64)
        except ValueError:
            return None
        rows.flags.writeable = False
        _ROWS[names] = rows
    if (not isinstance(block, np.ndarray) or block.dtype != np.float64 or block.ndim != 2 or block.flags.writeable
            or not block.flags.c_contiguous or not 0 <= n <= block.shape[1] or block.shape[0] != len(names)):
        return None
    return rows


def _readonly(raw, n: int | None) -> np.ndarray | None:
    a = np.ascontiguousarray(raw, dtype=np.float64)
    if a.ndim != 1 or (n is not None and a.size != n):
        return None
    if a.flags.writeable:  # one compiled signature for every caller: read-only C-contiguous float64
        a = a.view()
        a.flags.writeable = False
    return a


_NO_WAYPOINTS = np.zeros((2, 3))
_NO_WAYPOINTS.flags.writeable = False


def _fast_params(n_waypoints, span, thr, crab_u, waypoints, acceptance_radius, fin_limit, vehicle):
    """The compiled pass's arguments after the channels: ``(n_waypoints, span_start, span_to_run, thr,
    crab_u, lim, use_missed, wpts, R, P)``, or None when the reference code must decide."""
    use_missed = waypoints is not None and acceptance_radius is not None
    wpts, R = _NO_WAYPOINTS, 1.0
    if use_missed:
        try:
            wpts = _readonly(waypoints, None) if np.ndim(waypoints) == 1 else np.ascontiguousarray(waypoints, dtype=np.float64)
            R = float(acceptance_radius)
        except (TypeError, ValueError):
            return None
        if wpts is None or wpts.ndim != 2 or wpts.shape[1] != 3 or len(wpts) < 2 or not (math.isfinite(R) and R > 0):
            return None
        if wpts.flags.writeable:
            wpts = wpts.view()
            wpts.flags.writeable = False
    lim = math.nan
    if fin_limit is not None:
        try:
            lim = float(fin_limit)
        except (TypeError, ValueError):
            return None
        if not (math.isfinite(lim) and lim > 0):
            return None
    try:
        _, P = _vehicle_vector(vehicle)
    except ConfigError:
        return None
    return (n_waypoints, span.start, span.end == "run", thr, crab_u, lim, use_missed, wpts, R, P)


def _compute_fast(channels, n_waypoints, span, thr, crab_u, waypoints, acceptance_radius, fin_limit, vehicle):
    """The metrics from one compiled pass (:mod:`auvguide.metrics.fast`), or None when the reference
    code must run: a channel missing or malformed, an input it reports as an error."""
    from auvguide.metrics.fast import HAVE_NUMBA, PASS_CHANNELS, metrics_pass, metrics_pass_block

    if not HAVE_NUMBA:  # interpreted, the pass would be slower than the numpy code
        return None
    packed = getattr(channels, "_block", None)  # a closed-loop result: (its record block, samples)
    rows = _block_rows(channels) if packed is not None else None
    arrs = []
    n = None
    for name in (() if rows is not None else PASS_CHANNELS):
        try:
            raw = channels[name]
        except (KeyError, IndexError, AttributeError):
            return None
        try:
            a = _readonly(raw, n)
        except (TypeError, ValueError):
            return None
        if a is None:
            return None
        n = a.size
        arrs.append(a)
    args = _fast_params(n_waypoints, span, thr, crab_u, waypoints, acceptance_radius, fin_limit, vehicle)
    if args is None:
        return None
    out = np.empty(len(METRIC_KEYS))
    if rows is not None:
        if metrics_pass_block(packed[0], packed[1], rows, *args, out):
            return None
    elif metrics_pass(*arrs, *args, out):
        return None
    return dict(zip(METRIC_KEYS, out.tolist()))


def block_metrics(*, n_waypoints: int, span: Span | None = None, settling_threshold: float = 1.0, waypoints=None,
                  acceptance_radius: float | None = None, crab_min_surge: float = 1.0, fin_limit: float | None = None,
                  vehicle=None):
    """:func:`compute_metrics` with these arguments, prepared once for the record blocks of many closed-loop
    runs: a function ``(block, n) -> dict | None`` of a read-only C-contiguous ``(N_CH, >= n)`` record
    block (``sim.result.CHANNELS`` rows; its first ``n`` samples). It runs the same compiled pass on the
    same numbers as ``compute_metrics(SimulationResult.from_record(block, n), ...)`` and returns the same
    dictionary; None when that pass leaves the decision to the reference code (then call
    :func:`compute_metrics`). Returns None instead of a function when the pass is not available
    (interpreted mode) or the arguments need the reference code; invalid arguments raise as in
    :func:`compute_metrics`."""
    from auvguide.metrics.fast import HAVE_NUMBA, PASS_CHANNELS, metrics_pass_block
    from auvguide.sim.result import CHANNELS

    span = Span() if span is None else span
    if not isinstance(span, Span):
        raise ConfigError("span", f"must be a Span, got {type(span).__name__}")
    if isinstance(n_waypoints, bool) or not isinstance(n_waypoints, (int, np.integer)) or n_waypoints < 2:
        raise ConfigError("n_waypoints", f"must be an integer >= 2, got {n_waypoints!r}")
    thr = float(settling_threshold)
    crab_u = float(crab_min_surge)
    if not (math.isfinite(crab_u) and crab_u >= 0.0):
        raise ConfigError("crab_min_surge", f"must be finite and >= 0 (m/s), got {crab_min_surge!r}")
    if not (math.isfinite(thr) and thr > 0.0):
        raise ConfigError("settling_threshold", f"must be finite and > 0, got {settling_threshold!r}")
    if not HAVE_NUMBA:
        return None
    args = _fast_params(int(n_waypoints), span, thr, crab_u, waypoints, acceptance_radius, fin_limit, vehicle)
    if args is None:
        return None
    rows = np.array([CHANNELS.index(c) for c in PASS_CHANNELS], dtype=np.int64)
    rows.flags.writeable = False
    keys = METRIC_KEYS
    n_keys = len(keys)

    def metrics(block, n):
        out = np.empty(n_keys)
        if metrics_pass_block(block, n, rows, *args, out):
            return None
        return dict(zip(keys, out.tolist()))

    return metrics


def _compute_reference(channels, n_waypoints, span, thr, crab_u, waypoints, acceptance_radius, fin_limit, vehicle):
    """The per-metric numpy definition of :func:`compute_metrics` (the compiled pass repeats it)."""
    try:
        t = _channel(channels, "t", None)
        k_active = _channel(channels, "k_active", t.size)
    except _Missing as m:
        raise ConfigError("channels", f"missing required channel {m.args[0]!r}") from None
    if t.size == 0:
        raise ConfigError("channels['t']", "is empty")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        raise ConfigError("channels['t']", "must be strictly increasing")

    i_c = completion_index(k_active, int(n_waypoints))
    completed = i_c is not None
    t_complete = float(t[i_c]) if completed else math.nan

    n_missed, i_miss = math.nan, None
    if waypoints is not None and acceptance_radius is not None:
        n_missed, i_miss = _missed_waypoints(channels, t.size, np.asarray(waypoints, dtype=float), float(acceptance_radius), k_active)

    stop = t.size  # exclusive index
    if span.end == "complete" and completed:
        stop = i_c  # the samples before the first one on the extension
    elif span.end == "complete" and i_miss is not None:
        stop = i_miss + 1  # up to the sample at which the run missed its waypoint
    mask = np.zeros(t.size, dtype=bool)
    mask[:stop] = True
    mask &= t >= span.start
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        raise ConfigError(
            "span",
            f"selects no samples (start {span.start} s, run {t[0]}..{t[-1]} s, completion {t_complete} s)",
        )

    out: dict[str, float] = {k: math.nan for k in METRIC_KEYS}
    out.update(
        completed=1.0 if completed else 0.0,
        t_complete_s=t_complete,
        t_end_s=float(t[-1]),
        span_start_s=float(t[idx[0]]),
        span_end_s=float(t[idx[-1]]),
        n_samples=float(idx.size),
        n_missed_waypoints=float(n_missed),
        t_first_miss_s=float(t[i_miss]) if i_miss is not None else math.nan,
        accepted_all=(1.0 if (completed and n_missed == 0) else 0.0) if not math.isnan(n_missed) else math.nan,
    )
    # the span is one contiguous range of samples (t increases): slices are views, not copies
    sel = slice(int(idx[0]), int(idx[-1]) + 1)
    ts = t[sel]
    cache: dict[str, np.ndarray] = {}

    def get(name):
        a = cache.get(name)
        if a is None:
            a = cache[name] = _channel(channels, name, t.size)[sel]
        return a

    def fill(fn):
        try:
            fn()
        except _Missing:
            pass

    def track(name, label):
        e = get(name)
        out[f"rmse_{label}_m"] = rmse(e)
        out[f"mae_{label}_m"] = mae(e)
        out[f"max_{label}_m"] = max_abs(e)
        out[f"settling_time_{label}_s"] = settling_time(ts, e, thr)

    fill(lambda: track("y_e", "cross_track"))
    fill(lambda: track("z_e", "vertical_track"))

    try:
        keep = get("u") >= crab_u if crab_u > 0.0 else np.ones(idx.size, dtype=bool)
    except _Missing:
        keep = np.ones(idx.size, dtype=bool)
    out["n_crab_samples"] = float(np.count_nonzero(keep))

    def crab(est, true):
        if np.any(keep):
            out[f"rmse_{true}_deg"] = angle_rmse_deg(get(est)[keep], get(true)[keep])

    fill(lambda: crab("beta_hat", "beta"))
    fill(lambda: crab("alpha_hat", "alpha"))

    def yaw():
        psi_d = get("psi_d")
        out["tv_psi_d_rad"] = total_variation(psi_d, angular=True)
        if idx.size >= 2:
            out["rms_rate_psi_d_rad_s"] = rms_rate(ts, psi_d, angular=True)

    def pitch():
        theta_d = get("theta_d")
        out["tv_theta_d_rad"] = total_variation(theta_d)
        out["rms_theta_d_rad"] = rms(theta_d)
        if idx.size >= 2:
            out["rms_rate_theta_d_rad_s"] = rms_rate(ts, theta_d)

    def fin(name):
        x = get(name)
        out[f"tv_{name}_rad"] = total_variation(x)
        out[f"rms_{name}_rad"] = rms(x)

    fill(yaw)
    fill(pitch)
    fill(lambda: fin("delta_r"))
    fill(lambda: fin("delta_s"))

    lim = None
    if fin_limit is not None:
        try:
            lim = float(fin_limit)
        except (TypeError, ValueError):
            raise ConfigError("fin_limit", f"must be a number (rad), got {fin_limit!r}") from None
        if not (math.isfinite(lim) and lim > 0):
            raise ConfigError("fin_limit", f"must be finite and > 0 (rad), got {fin_limit!r}")

    def fin_effort(name):
        x = get(name)
        out[f"fin_activity_{name}_rad"] = fin_activity(x)
        if lim is not None:
            out[f"t_saturated_{name}_s"] = saturation_time(ts, x, lim)

    def energy():
        from auvguide.vehicles import remus100 as R

        veh, P = _vehicle_vector(vehicle)
        u_r, v_r, w_r = water_relative_velocity(get("u"), get("v"), get("w"), get("psi"), get("Vc"), get("betaVc"),
                                                get("w_c"))
        n = get("n_rpm")
        speed = np.sqrt(u_r * u_r + v_r * v_r + w_r * w_r) if P[R.P_VA_REL] != 0.0 else get("U")
        T, Q = thrust_torque_kernel_params(n, P[R.P_WAKE] * speed, P)
        e_p = propulsive_energy(ts, T, u_r, float(P[R.P_TPROP]))
        e_s = shaft_energy(ts, np.clip(n, -P[R.P_NMAX], P[R.P_NMAX]), Q)
        out["energy_propulsive_J"] = e_p
        out["energy_shaft_J"] = e_s
        out["propulsive_efficiency"] = e_p / e_s if e_s > 0 else math.nan

    fill(lambda: fin_effort("delta_r"))
    fill(lambda: fin_effort("delta_s"))
    fill(energy)
    return out


__all__ = ["Span", "compute_metrics", "block_metrics", "completion_index", "METRIC_KEYS", "ENERGY_KEYS", "SPAN_ENDS"]
