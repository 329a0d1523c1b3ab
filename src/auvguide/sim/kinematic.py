"""Closed loop of a guidance law on the kinematic amplitude-phase vehicle (:mod:`auvguide.vehicles.kinematic`).

    x_dot = U_h cos(psi + beta),   y_dot = U_h sin(psi + beta),   z_dot = -U_v sin(theta - alpha)

The attitude follows the guidance command (Assumption 4): exactly (``T_psi = T_theta = 0``: the
command of step k is the attitude over ``[t_k, t_k + dt)``), or through a first-order lag
``psi_dot = wrap(psi_d - psi) / T_psi``, ``theta_dot = (theta_d - theta) / T_theta`` solved exactly
with the command held over the step. The crab angles ``(alpha, beta)`` and amplitude speeds are
constants or given per step (arrays of length ``n_steps``). Two speed modes:

* ``"independent"``: ``U_h`` and ``U_v`` as given (the setting of the paper's Appendix A, where
  both are only assumed bounded);
* ``"amplitude"``: ``U_v`` given and ``U_h = U_v cos(theta - alpha) sqrt(1 + tan^2(beta))``
  (paper eq. (13)), i.e. the vehicle's speed through the body frame is fixed, so a steep pitch
  reduces the horizontal speed.

The position is advanced by Simpson's rule over the exact attitude trajectory within the step (exact
for ``T = 0``, where the velocity is constant over the step).

The loop is one compiled kernel, :func:`simulate_kinematic_kernel`, which takes the guidance kernel
and the waypoint-switching kernels as first-class numba functions. It is compiled once for explicit
``numba.types.FunctionType`` argument types (:func:`compiled_simulate_kernel`), so one machine-code
loop serves every law and is cached on disk across processes. (Passing dispatchers to a lazily
compiled ``cache=True`` function specialises per law *and misses the disk cache in every new
process* with numba 0.68: the dispatcher type is keyed by object identity.) :func:`simulate` is the validated Python entry point; it runs a single :class:`Segment`
(followed as an infinite line, no switching) or a waypoint list with a
:mod:`auvguide.paths.switching` policy.

Per-step order (k = 0 .. n_steps-1, t_k = k dt): (1) switching decides the active segment from the
position at t_k; (2) the law computes ``(psi_d, theta_d)`` from that position and the measured crab
angles of step k; (3) row k is recorded (state at t_k, command, diagnostics); (4) attitude and
position are advanced to t_{k+1}; (5) the law state becomes ``s_next``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvguide.core.angles import wrap_scalar
from auvguide.core.errors import ConfigError
from auvguide.core.jit import HAVE_NUMBA, njit
from auvguide.guidance.base import DIAG_N, STATE_N, GuidanceLaw, GuidanceState, get_law
from auvguide.paths.segment import SEG_N, Segment, fill_segment_kernel
from auvguide.vehicles.kinematic import SPEED_MODES, amplitude_velocity_kernel, kinematic_step_kernel  # noqa: F401

CHANNELS = (
    "t", "x", "y", "z", "psi", "theta", "psi_d", "theta_d",
    "x_e", "y_e", "z_e", "alpha_hat", "beta_hat", "Delta_h", "Delta_v", "aux",
    "k_active", "alpha", "beta", "U_h", "U_v", "U",
)
"""Recorded channels (names as ``SimulationResult`` in docs/architecture.md, plus ``U_h``, ``U_v``)."""
CH = {name: i for i, name in enumerate(CHANNELS)}
N_CH = len(CHANNELS)


# ---------------------------------------------------------------------------------------------
# kernels
# ---------------------------------------------------------------------------------------------


@njit
def no_switch_kernel(sw, wpts, k, pending, x, y, z):
    """Switching kernel for a single segment: the active segment never changes."""
    return int(k), 0


@njit
def single_segment_kernel(wpts, k, seg):
    """Segment kernel for a single segment: always waypoint 0 -> waypoint 1 (an infinite line)."""
    fill_segment_kernel(seg, wpts[0, 0], wpts[0, 1], wpts[0, 2], wpts[1, 0], wpts[1, 1], wpts[1, 2])


@njit
def simulate_kinematic_kernel(law, switch_fn, segment_fn, p, s0, wpts, sw, x0, dt, U_h, U_v, alpha, beta,
                              crab_meas, T_psi, T_theta, uh_mode, record_every, stop_at_completion,
                              out, s_final):
    """Closed loop of a guidance ``law`` kernel and the kinematic vehicle.

    ``x0 = [x, y, z, psi, theta]``; ``U_h, U_v, alpha, beta`` (length n_steps) per step;
    ``crab_meas`` (n_steps x 2) the crab angles given to the law; ``out`` (n_rec x N_CH) receives
    every ``record_every``-th step. Returns ``(n_rows_written, n_steps_done, k_complete_step)``;
    ``k_complete_step`` is the first step at which the active segment is the extension past the last
    waypoint (-1 if never). ``s_final`` receives the final law state.
    """
    n_steps = U_h.shape[0]
    last = wpts.shape[0] - 1
    state = np.empty(5)
    nxt = np.empty(5)
    for i in range(5):
        state[i] = x0[i]
    s = np.empty(STATE_N)
    s_next = np.empty(STATE_N)
    for i in range(STATE_N):
        s[i] = s0[i]
    seg = np.empty(SEG_N)
    diag = np.empty(DIAG_N)
    pos = np.empty(3)
    crab = np.empty(2)
    k = 0
    pending = 0
    k_seg_filled = -1
    k_complete = -1
    row = 0
    steps = 0
    for step in range(n_steps):
        k, pending = switch_fn(sw, wpts, k, pending, state[0], state[1], state[2])
        if k != k_seg_filled:
            segment_fn(wpts, k, seg)
            k_seg_filled = k
        if k >= last and k_complete < 0:
            k_complete = step
            if stop_at_completion:
                break
        pos[0] = state[0]
        pos[1] = state[1]
        pos[2] = state[2]
        crab[0] = crab_meas[step, 0]
        crab[1] = crab_meas[step, 1]
        psi_d, theta_d = law(p, s, seg, pos, crab, dt, s_next, diag)
        if step % record_every == 0 and row < out.shape[0]:
            o = out[row]
            o[0] = step * dt
            o[1] = state[0]
            o[2] = state[1]
            o[3] = state[2]
            o[4] = state[3]
            o[5] = state[4]
            o[6] = psi_d
            o[7] = theta_d
            for i in range(DIAG_N):
                o[8 + i] = diag[i]
            o[16] = k
            o[17] = alpha[step]
            o[18] = beta[step]
            # speeds at the state of row k (attitude at t_k)
            vx, vy, vz = amplitude_velocity_kernel(state[3], state[4], U_h[step], U_v[step], alpha[step],
                                                   beta[step], uh_mode)
            uh = U_h[step] if uh_mode == 0 else math.sqrt(vx * vx + vy * vy)
            o[19] = uh
            o[20] = U_v[step]
            o[21] = math.sqrt(vx * vx + vy * vy + vz * vz)
            row += 1
        kinematic_step_kernel(state, psi_d, theta_d, U_h[step], U_v[step], alpha[step], beta[step], uh_mode,
                              T_psi, T_theta, dt, nxt)
        for i in range(5):
            state[i] = nxt[i]
        for i in range(STATE_N):
            s[i] = s_next[i]
        steps += 1
    for i in range(STATE_N):
        s_final[i] = s[i]
    return row, steps, k_complete


_SIM_COMPILED = False


def kernel_signatures():
    """Numba types of the first-class function arguments: ``(law, switch, segment)`` FunctionTypes.

    law:     ``(p, s, seg, pos, crab, dt, s_next, diag) -> (psi_d, theta_d)`` (guidance/base.py)
    switch:  ``(sw, wpts, k, pending, x, y, z) -> (k_new, pending_new)`` (paths/switching.py)
    segment: ``(wpts, k, seg) -> None`` (paths/waypoints.py)
    """
    from numba import types

    a1 = types.Array(types.float64, 1, "C")
    a2 = types.Array(types.float64, 2, "C")
    f8 = types.float64
    i8 = types.int64
    law = types.FunctionType(types.UniTuple(f8, 2)(a1, a1, a1, a1, a1, f8, a1, a1))
    switch = types.FunctionType(types.UniTuple(i8, 2)(a1, a2, i8, i8, f8, f8, f8))
    segment = types.FunctionType(types.none(a2, i8, a1))
    return law, switch, segment


def compiled_simulate_kernel():
    """:func:`simulate_kinematic_kernel`, compiled once for FunctionType arguments (cached on disk).

    With ``AUVGUIDE_NO_JIT=1`` (or without numba) the plain Python function.
    """
    global _SIM_COMPILED
    if HAVE_NUMBA and not _SIM_COMPILED:
        from numba import types

        law, switch, segment = kernel_signatures()
        a1 = types.Array(types.float64, 1, "C")
        a2 = types.Array(types.float64, 2, "C")
        f8 = types.float64
        i8 = types.int64
        sig = types.UniTuple(i8, 3)(
            law, switch, segment, a1, a1, a2, a1, a1, f8, a1, a1, a1, a1, a2, f8, f8, i8, i8,
            types.boolean, a2, a1,
        )
        simulate_kinematic_kernel.compile(sig)
        simulate_kinematic_kernel.disable_compile()
        _SIM_COMPILED = True
    return simulate_kinematic_kernel


# ---------------------------------------------------------------------------------------------
# Python entry point
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class KinematicRun:
    """Result of :func:`simulate`: channels (``CHANNELS``, equal-length float64 arrays), meta, status.

    ``status`` is ``"completed"`` when the last waypoint was reached (waypoint runs), else
    ``"timeout"``; a single-segment run is ``"timeout"`` by construction (the line never ends).
    ``t_complete`` (s) is the time the extension became active (NaN if never).
    ``final_state`` is the law state after the last step.
    """

    channels: dict
    meta: dict = field(default_factory=dict)
    status: str = "timeout"
    t_complete: float = math.nan
    final_state: GuidanceState = GuidanceState()

    def __getitem__(self, name: str) -> np.ndarray:
        return self.channels[name]

    def to_dataframe(self):
        import pandas as pd

        return pd.DataFrame({k: self.channels[k] for k in CHANNELS})


def _per_step(name: str, value, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    elif arr.shape != (n,):
        raise ConfigError(name, f"must be a number or an array of length n_steps = {n}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(name, "must be finite")
    return np.array(arr, dtype=float, order="C")


def _nonneg(name: str, v) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ConfigError(name, f"must be a number, got {v!r}") from None
    if not (math.isfinite(f) and f >= 0.0):
        raise ConfigError(name, f"must be finite and >= 0, got {v!r}")
    return f


def simulate(
    law: GuidanceLaw | str,
    path,
    *,
    duration: float,
    dt: float = 0.1,
    params=None,
    p0=(0.0, 0.0, 0.0),
    psi0: float | None = None,
    theta0: float = 0.0,
    U_h=2.0,
    U_v=2.0,
    alpha=0.0,
    beta=0.0,
    crab: Any = "exact",
    speed_mode: str = "independent",
    T_psi: float = 0.0,
    T_theta: float = 0.0,
    policy=None,
    state0: GuidanceState | None = None,
    record_every: int = 1,
    stop_at_completion: bool = False,
) -> KinematicRun:
    """Run ``law`` on the kinematic vehicle along ``path`` for ``duration`` seconds.

    Args:
        law: a registered :class:`GuidanceLaw` or its name.
        path: a :class:`Segment` (followed as an infinite line) or waypoints (N x 3, NED, m), which
            need ``policy`` (a :mod:`auvguide.paths.switching` policy; default ``AcceptanceSphere(R=4)``).
        duration: simulated time (s); ``n_steps = round(duration / dt)``.
        dt: guidance and integration step (s).
        params: law params (default ``law.default_params()``).
        p0: initial NED position (m). psi0: initial heading (rad, default the first segment's
            azimuth). theta0: initial pitch (rad). Both matter only with ``T_psi``/``T_theta`` > 0.
        U_h, U_v: amplitude speeds (m/s), numbers or per-step arrays. ``U_h`` is ignored in
            ``speed_mode="amplitude"``.
        alpha, beta: true vertical / horizontal crab angles (rad), numbers or per-step arrays.
        crab: crab angles given to the law: ``"exact"`` (the true ones), ``None`` (unknown, NaN),
            a pair ``(alpha, beta)`` (rad) or an ``n_steps x 2`` array.
        speed_mode: ``"independent"`` or ``"amplitude"`` (module docstring).
        T_psi, T_theta: attitude lag time constants (s); 0 = the attitude equals the command.
        state0: initial law state (default ``law.initial_state(params)``).
        record_every: record every n-th step. stop_at_completion: stop when the last waypoint is reached.
    """
    if isinstance(law, str):
        law = get_law(law)
    if not isinstance(law, GuidanceLaw):
        raise ConfigError("law", f"must be a GuidanceLaw or a registered name, got {law!r}")
    if params is None:
        params = law.default_params()
    if not isinstance(params, law.params_type):
        raise ConfigError("params", f"{law.name} expects {law.params_type.__name__}, got {type(params).__name__}")
    dt = _nonneg("dt", dt)
    if dt == 0.0:
        raise ConfigError("dt", "must be > 0")
    duration = _nonneg("duration", duration)
    n = int(round(duration / dt))
    if n < 1:
        raise ConfigError("duration", f"must cover at least one step of dt = {dt}, got {duration}")
    if speed_mode not in SPEED_MODES:
        raise ConfigError("speed_mode", f"must be one of {sorted(SPEED_MODES)}, got {speed_mode!r}")
    if isinstance(record_every, bool) or not isinstance(record_every, (int, np.integer)) or record_every < 1:
        raise ConfigError("record_every", f"must be an integer >= 1, got {record_every!r}")
    T_psi = _nonneg("T_psi", T_psi)
    T_theta = _nonneg("T_theta", T_theta)

    U_h_a = _per_step("U_h", U_h, n)
    U_v_a = _per_step("U_v", U_v, n)
    alpha_a = _per_step("alpha", alpha, n)
    beta_a = _per_step("beta", beta, n)
    if np.any(U_v_a <= 0.0):
        raise ConfigError("U_v", "must be > 0 (Assumption 1)")
    if speed_mode == "independent" and np.any(U_h_a <= 0.0):
        raise ConfigError("U_h", "must be > 0 (Assumption 1)")
    if np.any(np.abs(alpha_a) >= 0.5 * math.pi) or np.any(np.abs(beta_a) >= 0.5 * math.pi):
        raise ConfigError("crab", "true crab angles must satisfy |alpha|, |beta| < pi/2")

    if isinstance(crab, str):
        if crab != "exact":
            raise ConfigError("crab", f"must be 'exact', None, a pair or an n_steps x 2 array, got {crab!r}")
        crab_a = np.column_stack([alpha_a, beta_a])
    elif crab is None:
        if law.needs_crab:
            raise ConfigError("crab", f"{law.name} needs crab angles (alpha, beta); pass crab='exact' or values")
        crab_a = np.full((n, 2), math.nan)
    else:
        c = np.asarray(crab, dtype=float)
        if c.shape == (2,):
            crab_a = np.tile(c, (n, 1))
        elif c.shape == (n, 2):
            crab_a = c.copy()
        else:
            raise ConfigError("crab", f"must be a pair or an n_steps x 2 array, got shape {c.shape}")
        if law.needs_crab and not np.all(np.isfinite(crab_a)):
            raise ConfigError("crab", f"{law.name} needs finite crab angles")
    crab_a = np.array(crab_a, dtype=float, order="C")

    if isinstance(path, Segment):
        wpts = np.array(np.vstack([path.start, path.end]), dtype=float, order="C")
        sw = np.zeros(1)
        switch_fn, segment_fn = no_switch_kernel, single_segment_kernel
        mode = "segment"
        first = path
    else:
        from auvguide.paths.switching import AcceptanceSphere, SwitchingPolicy, segment_kernel, switch_kernel
        from auvguide.paths.waypoints import Waypoints

        wp = path if isinstance(path, Waypoints) else Waypoints(path)
        if policy is None:
            policy = AcceptanceSphere(R=4.0)
        if not isinstance(policy, SwitchingPolicy):
            raise ConfigError("policy", f"must be a SwitchingPolicy, got {type(policy).__name__}")
        policy.validate_for(wp)
        wpts = np.array(wp.to_kernel(), dtype=float, order="C")  # writeable copy (exact kernel type)
        sw = policy.to_kernel()
        switch_fn, segment_fn = switch_kernel, segment_kernel
        mode = "waypoints"
        first = Segment(wpts[0], wpts[1])

    pos0 = np.asarray(p0, dtype=float).reshape(-1)
    if pos0.shape != (3,) or not np.all(np.isfinite(pos0)):
        raise ConfigError("p0", f"must be a finite NED 3-vector, got {p0!r}")
    psi0 = first.pi_h if psi0 is None else float(psi0)
    x0 = np.array([pos0[0], pos0[1], pos0[2], wrap_scalar(psi0), float(theta0)])
    if not np.all(np.isfinite(x0)):
        raise ConfigError("psi0", "initial attitude must be finite")
    if state0 is None:
        state0 = law.initial_state(params)
    s0 = state0.to_kernel()

    n_rec = (n - 1) // record_every + 1
    out = np.full((n_rec, N_CH), math.nan)
    s_final = np.empty(STATE_N)
    kernel = compiled_simulate_kernel()
    rows, steps, k_complete = kernel(
        law.kernel, switch_fn, segment_fn, np.array(params.to_kernel(), dtype=float), np.array(s0, dtype=float),
        wpts, np.array(sw, dtype=float), x0, dt, U_h_a, U_v_a,
        alpha_a, beta_a, crab_a, T_psi, T_theta, SPEED_MODES[speed_mode], int(record_every),
        bool(stop_at_completion), out, s_final,
    )
    out = out[: int(rows)]
    channels = {name: np.ascontiguousarray(out[:, i]) for i, name in enumerate(CHANNELS)}
    completed = int(k_complete) >= 0 and mode == "waypoints"
    meta = {
        "model": "kinematic",
        "law": law.name,
        "params": {f: getattr(params, f) for f in params.__dataclass_fields__},
        "dt": dt,
        "n_steps": int(steps),
        "speed_mode": speed_mode,
        "T_psi": T_psi,
        "T_theta": T_theta,
        "path": mode,
        "waypoints": wpts.tolist(),
        "policy": None if policy is None else type(policy).__name__,
    }
    return KinematicRun(
        channels=channels,
        meta=meta,
        status="completed" if completed else "timeout",
        t_complete=float(k_complete) * dt if completed else math.nan,
        final_state=GuidanceState.from_kernel(s_final),
    )

