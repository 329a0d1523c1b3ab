"""A small, real task with the ``run_case`` signature, for testing and benchmarking the sweep engine.

:func:`synthetic_case` integrates the kinematic cross-track and vertical-track error equations of a
LOS law with an adaptive crab-angle estimate (explicit Euler, ``dt = 0.5 s``, speed 1.5 m/s). The
initial errors, the constant crab angles and the measurement noise come from
``numpy.random.default_rng([seed, crc32(law)])``, so a run is a pure function of
(scenario, law, overrides, seed). A law whose name contains ``fxt`` uses the fixed-time error function
``sig^(1+1/mu) + sig + sig^(1-1/mu)``; any other law the linear one.

Overrides read (defaults in brackets): ``guidance.k1`` [1], ``guidance.k2`` [k1], ``guidance.mu`` [2],
``guidance.Delta_h`` [20 m], ``guidance.Delta_v`` [Delta_h], ``guidance.gamma_h`` [0.002],
``guidance.gamma_v`` [gamma_h]. Other overrides are accepted and ignored by a run;
``synthetic_case.check_overrides`` (what ``auvguide sweep`` checks before any run) refuses them.

A scenario given as a table may carry a ``[synthetic]`` table to steer the task::

    [synthetic]
    steps = 200                                # Euler steps (cost of a run)
    sleep_s = 0.0                              # extra wall time per run
    fail_above = { "guidance.k1" = 1.5 }       # raise RuntimeError when the override exceeds it
    nan_above = { "guidance.k1" = 1.5 }        # return rmse_cross_track_m = NaN instead
    crash_above = { "guidance.k1" = 1.5 }      # kill the worker process (os._exit(17))
    hang_above = { "guidance.k1" = 1.5 }       # hang: sleep for hang_s seconds (default: for ever)
    gil_hang_above = { "guidance.k1" = 1.5 }   # hang in C with the GIL held (ctypes), whole seconds
    hang_s = 3                                 # how long a hang lasts (default: for ever)

A GIL-holding hang is what compiled code that never releases the GIL does: no other thread of the
process runs meanwhile (a watchdog thread cannot give the run up; only killing the process stops it).

A scenario id (a string) runs with the defaults.
"""

from __future__ import annotations

import ctypes
import math
import os
import time
import zlib
from typing import Any, Mapping

import numpy as np

from auvguide.core.errors import ConfigError

TASK = "auvguide.sweep.testing:synthetic_case"
_OPTIONS = ("steps", "sleep_s", "fail_above", "nan_above", "crash_above", "hang_above", "gil_hang_above", "hang_s")
_U = 1.5
_DT = 0.5
_BOUND = 0.5  # projection bound of the crab-angle estimates (rad)


def _options(scenario: Any) -> Mapping[str, Any]:
    opts = scenario.get("synthetic", {}) if isinstance(scenario, Mapping) else {}
    for key in opts:
        if key not in _OPTIONS:
            raise ConfigError(f"synthetic.{key}", f"unknown key; allowed: {', '.join(_OPTIONS)}")
    return opts


def _above(table: Mapping[str, float] | None, overrides: Mapping[str, float]) -> str | None:
    for name, threshold in (table or {}).items():
        if name in overrides and overrides[name] > threshold:
            return f"{name} = {overrides[name]!r} > {threshold!r}"
    return None


def _hang(seconds: float, hold_gil: bool) -> None:
    """Sleep ``seconds`` (inf: for ever); with ``hold_gil``, in libc's sleep called with the GIL held."""
    sleep = ctypes.pythonapi.sleep if hold_gil else time.sleep  # PyDLL: the GIL stays held
    left = seconds
    while left > 0:
        step = min(left, 3600.0)
        sleep(max(1, round(step)) if hold_gil else step)
        left -= step


def _sig(y: float, mu: float, fixed_time: bool) -> float:
    if not fixed_time:
        return y
    a = abs(y)
    return math.copysign(a ** (1.0 + 1.0 / mu) + a + a ** (1.0 - 1.0 / mu), y)


def synthetic_case(scenario: Any, law: str, overrides: Mapping[str, float], seed: int) -> dict[str, float]:
    """Metrics of one kinematic run (see the module docstring)."""
    opts = _options(scenario)
    if _above(opts.get("crash_above"), overrides) is not None:
        os._exit(17)
    if (why := _above(opts.get("fail_above"), overrides)) is not None:
        raise RuntimeError(f"synthetic failure: {why}")
    if opts.get("sleep_s", 0.0) > 0:
        time.sleep(float(opts["sleep_s"]))
    for key, hold_gil in (("hang_above", False), ("gil_hang_above", True)):
        if _above(opts.get(key), overrides) is not None:
            _hang(float(opts.get("hang_s", math.inf)), hold_gil)

    g = {k.split(".", 1)[1]: float(v) for k, v in overrides.items() if k.startswith("guidance.")}
    k1 = g.get("k1", 1.0)
    k2 = g.get("k2", k1)
    mu = g.get("mu", 2.0)
    d_h = g.get("Delta_h", 20.0)
    d_v = g.get("Delta_v", d_h)
    gam_h = g.get("gamma_h", 0.002)
    gam_v = g.get("gamma_v", gam_h)
    fixed_time = "fxt" in law

    rng = np.random.default_rng([int(seed), zlib.crc32(law.encode("utf-8"))])
    y, z = rng.normal(0.0, 10.0), rng.normal(0.0, 3.0)
    beta, alpha = rng.normal(0.0, 0.15), rng.normal(0.0, 0.05)
    steps = int(opts.get("steps", 200))
    noise = rng.normal(0.0, 0.05, size=(steps, 2))

    b_hat = a_hat = 0.0
    sy = sz = sb = sa = 0.0
    for i in range(steps):
        ym, zm = y + noise[i, 0], z + noise[i, 1]
        s_y, s_z = k1 * _sig(ym, mu, fixed_time), k2 * _sig(zm, mu, fixed_time)
        n_h, n_v = d_h / math.hypot(d_h, s_y), d_v / math.hypot(d_v, s_z)
        y += _DT * _U * math.sin(beta - b_hat + math.atan(-s_y / d_h))
        z += _DT * _U * math.sin(alpha - a_hat + math.atan(-s_z / d_v))
        b_hat = min(max(b_hat + _DT * gam_h * n_h * s_y, -_BOUND), _BOUND)
        a_hat = min(max(a_hat + _DT * gam_v * n_v * s_z, -_BOUND), _BOUND)
        sy += y * y
        sz += z * z
        sb += (beta - b_hat) ** 2
        sa += (alpha - a_hat) ** 2
    completed = abs(y) < 1.0 and abs(z) < 1.0
    rmse_y = math.sqrt(sy / steps)
    if _above(opts.get("nan_above"), overrides) is not None:
        rmse_y = math.nan
    return {
        "rmse_cross_track_m": rmse_y,
        "rmse_vertical_track_m": math.sqrt(sz / steps),
        "rmse_beta_deg": math.degrees(math.sqrt(sb / steps)),
        "rmse_alpha_deg": math.degrees(math.sqrt(sa / steps)),
        "completed": 1.0 if completed else 0.0,
        "t_complete_s": steps * _DT if completed else math.nan,
    }


#: The overrides :func:`synthetic_case` reads.
PARAMETERS = tuple(f"guidance.{p}" for p in ("k1", "k2", "mu", "Delta_h", "Delta_v", "gamma_h", "gamma_v"))


def check_overrides(scenario: Any, law: str, overrides: Mapping[str, float]) -> None:
    """ConfigError for an override :func:`synthetic_case` does not read, or a bad ``[synthetic]`` key."""
    _options(scenario)
    for name, value in overrides.items():
        if name not in PARAMETERS:
            raise ConfigError(name, f"unknown key; the synthetic task reads {', '.join(PARAMETERS)}")
        if not math.isfinite(float(value)):
            raise ConfigError(name, f"must be finite, got {value!r}")


synthetic_case.check_overrides = check_overrides


#: Set by a test in the sweep process before a pool starts; a forked worker sees the value.
PROBE_MARK: str | None = None


def probe_worker() -> dict[str, Any]:
    """What a pool process inherited: its parent's pid, :data:`PROBE_MARK`, and its SIGTERM and
    SIGINT dispositions (``"default"``, ``"ignore"`` or ``"handler"``)."""
    import signal

    def disp(sig) -> str:
        h = signal.getsignal(sig)
        return "default" if h == signal.SIG_DFL else "ignore" if h == signal.SIG_IGN else "handler"

    return {"pid": os.getpid(), "ppid": os.getppid(), "mark": PROBE_MARK, "sigterm": disp(signal.SIGTERM),
            "sigint": disp(signal.SIGINT)}
