"""The navigation filter's math as small pure kernels (numba; interpreted under ``AUVGUIDE_NO_JIT=1``).

One implementation for every user: :class:`~auvguide.navigation.filter.NavFilter` (the backseat, the
ROS nodes, the simulated frontseat) calls these kernels on its state vector, and the closed-loop
simulator (:mod:`auvguide.sim.loop`) calls the same kernels inside its compiled loop. The equations
are in :mod:`auvguide.navigation.filter`.

**State vector** ``st`` (float64, one flat array; layout ``S_*``)::

    x (4: n, e, c_n, c_e) | P (16, row-major 4 x 4) | t | t_last_reject | t_last_fix | n_accepted |
    n_rejected | v_last (2) | o (2) | ramp capacity | ramps in use | history capacity | history head |
    history count | ramps (capacity x 3: dp_n, dp_e, t_i) | history ring (capacity x 3: t, n, e)

The blend ramps and the delayed-fix history are **fixed-capacity arrays** sized by the owner
(:func:`state_size`): :class:`NavFilter` grows its vector (copying it) before a step that could fill
one, so it never drops anything; the simulator sizes them from its fixed rates (one ramp per GPS fix
alive for ``blend_s``, one history entry per guidance tick over ``history_s``), which bounds them. If a
kernel is ever called with a full ramp array it folds the oldest ramp out (dropped, as if its ramp had
ended); with a full history ring it overwrites the oldest entry.

**Params vector** ``pv``: :meth:`NavFilterParams.to_kernel` (layout ``P_*``).
"""

from __future__ import annotations

import math

import numpy as np

from auvguide.core.jit import njit

# params vector layout (NavFilterParams.to_kernel)
P_POS_WALK = 0
P_BIAS_WALK = 1
P_SIGMA_C0 = 2
P_SIGMA_P0 = 3
P_SIGMA_GPS = 4
P_GATE = 5
P_BLEND = 6
P_BLEND_HOLD = 7
P_REJECT_HOLD = 8
P_MAX_SIGMA = 9
P_DELAY = 10
P_HISTORY = 11
P_COAST = 12
PV_N = 13

# state vector layout
S_X = 0
S_P = 4
S_T = 20
S_T_REJECT = 21
S_T_FIX = 22
S_N_ACC = 23
S_N_REJ = 24
S_V_LAST = 25
S_O = 27
S_RCAP = 29
S_NR = 30
S_HCAP = 31
S_HHEAD = 32
S_HN = 33
S_HDR = 34

# quality codes (NavQuality.reason)
Q_OK = 0
Q_BLENDING = 1
Q_REJECTED = 2
Q_UNCERTAIN = 3
QUALITY_REASONS = ("ok", "blending", "rejected_fix", "uncertain")

# fix result layout (nav_fix_kernel's ``out``)
F_ACCEPTED = 0
F_NIS = 1
F_INNOV = 2
F_CORR = 4
FIX_N = 6


def state_size(ramp_cap: int, hist_cap: int) -> int:
    """Length of a state vector with room for ``ramp_cap`` ramps and ``hist_cap`` history entries."""
    return S_HDR + 3 * int(ramp_cap) + 3 * int(hist_cap)


def new_state(pv: np.ndarray, p0n: float, p0e: float, t0: float, ramp_cap: int, hist_cap: int) -> np.ndarray:
    """A fresh state vector (filter at ``(p0n, p0e)``, time ``t0``) with the given capacities."""
    st = np.zeros(state_size(ramp_cap, hist_cap))
    nav_init_kernel(st, pv, p0n, p0e, t0, float(ramp_cap), float(hist_cap))
    return st


def regrow(st: np.ndarray, ramp_cap: int, hist_cap: int) -> np.ndarray:
    """A copy of ``st`` with larger capacities (entries kept in order; the history ring unrolled)."""
    rc, nr = int(st[S_RCAP]), int(st[S_NR])
    hc, hh, hn = int(st[S_HCAP]), int(st[S_HHEAD]), int(st[S_HN])
    ramp_cap = max(ramp_cap, nr)
    hist_cap = max(hist_cap, hn)
    out = np.zeros(state_size(ramp_cap, hist_cap))
    out[:S_HDR] = st[:S_HDR]
    out[S_RCAP] = ramp_cap
    out[S_HCAP] = hist_cap
    out[S_HDR:S_HDR + 3 * nr] = st[S_HDR:S_HDR + 3 * nr]
    h0 = S_HDR + 3 * rc
    n0 = S_HDR + 3 * ramp_cap
    for j in range(hn):
        src = h0 + 3 * ((hh + j) % hc)
        out[n0 + 3 * j:n0 + 3 * j + 3] = st[src:src + 3]
    out[S_HHEAD] = 0.0
    return out


@njit
def nav_init_kernel(st, pv, p0n, p0e, t0, ramp_cap, hist_cap):
    """Initialise ``st``: position ``(p0n, p0e)``, correction 0, ``P = diag(sigma_p0^2 I, sigma_c0^2 I)``,
    time ``t0``, no ramps, the history holding the start."""
    for j in range(st.shape[0]):
        st[j] = 0.0
    st[S_X] = p0n
    st[S_X + 1] = p0e
    sp2 = pv[P_SIGMA_P0] * pv[P_SIGMA_P0]
    sc2 = pv[P_SIGMA_C0] * pv[P_SIGMA_C0]
    st[S_P + 0] = sp2
    st[S_P + 5] = sp2
    st[S_P + 10] = sc2
    st[S_P + 15] = sc2
    st[S_T] = t0
    st[S_T_REJECT] = -math.inf
    st[S_T_FIX] = -math.inf
    st[S_RCAP] = ramp_cap
    st[S_HCAP] = hist_cap
    _push(st, pv)


@njit
def _hist_base(st):
    return S_HDR + 3 * int(st[S_RCAP])


@njit
def _push(st, pv):
    """History: drop entries older than ``t - history_s``, then append ``(t, n, e)``."""
    hc = int(st[S_HCAP])
    hh = int(st[S_HHEAD])
    hn = int(st[S_HN])
    base = _hist_base(st)
    t = st[S_T]
    lim = t - pv[P_HISTORY] - 1e-9
    while hn > 0 and st[base + 3 * hh] < lim:
        hh = (hh + 1) % hc
        hn -= 1
    if hn == hc:  # full (an owner that sized it too small): overwrite the oldest
        hh = (hh + 1) % hc
        hn -= 1
    j = base + 3 * ((hh + hn) % hc)
    st[j] = t
    st[j + 1] = st[S_X]
    st[j + 2] = st[S_X + 1]
    st[S_HHEAD] = hh
    st[S_HN] = hn + 1


@njit
def _update_offset(st, pv):
    """Drop finished ramps (order kept) and set ``o = -sum_i dp_i max(0, 1 - (t - t_i) / blend_s)``."""
    b = pv[P_BLEND]
    t = st[S_T]
    nr = int(st[S_NR])
    keep = 0
    for j in range(nr):
        a = S_HDR + 3 * j
        if t - st[a + 2] < b - 1e-12:
            if keep != j:
                d = S_HDR + 3 * keep
                st[d] = st[a]
                st[d + 1] = st[a + 1]
                st[d + 2] = st[a + 2]
            keep += 1
    st[S_NR] = keep
    on = 0.0
    oe = 0.0
    for j in range(keep):
        a = S_HDR + 3 * j
        w = 1.0 - (t - st[a + 2]) / b
        on -= st[a] * w
        oe -= st[a + 1] * w
    st[S_O] = on
    st[S_O + 1] = oe


@njit
def nav_predict_kernel(st, pv, dt, vn, ve):
    """Advance by ``dt`` (s > 0) with the measured NED velocity ``(vn, ve)`` (m/s); a non-finite
    velocity (no bottom lock) coasts on the last valid one with the extra ``coast_std`` error."""
    if math.isfinite(vn) and math.isfinite(ve):
        st[S_V_LAST] = vn
        st[S_V_LAST + 1] = ve
        q_extra = 0.0
    else:
        vn = st[S_V_LAST]
        ve = st[S_V_LAST + 1]
        q_extra = pv[P_COAST] * pv[P_COAST]
    st[S_X] += dt * (vn + st[S_X + 2])
    st[S_X + 1] += dt * (ve + st[S_X + 3])
    # P = F P F^T + Q with F = [[I, dt I], [0, I]]
    P = st[S_P:S_P + 16]
    A = np.empty(16)
    for r in range(4):  # A = F P
        for c in range(4):
            v = P[4 * r + c]
            if r < 2:
                v += dt * P[4 * (r + 2) + c]
            A[4 * r + c] = v
    for r in range(4):  # P = A F^T
        for c in range(4):
            v = A[4 * r + c]
            if c < 2:
                v += dt * A[4 * r + c + 2]
            P[4 * r + c] = v
    q_p = pv[P_POS_WALK] * pv[P_POS_WALK] * dt + q_extra * dt * dt
    q_c = pv[P_BIAS_WALK] * pv[P_BIAS_WALK] * dt
    P[0] += q_p
    P[5] += q_p
    P[10] += q_c
    P[15] += q_c
    st[S_T] += dt
    _update_offset(st, pv)
    _push(st, pv)


@njit
def nav_position_at_kernel(st, t):
    """The filter's position estimate at time ``t`` (linear interpolation in the history)."""
    hc = int(st[S_HCAP])
    hh = int(st[S_HHEAD])
    hn = int(st[S_HN])
    base = _hist_base(st)
    first = base + 3 * hh
    lastj = base + 3 * ((hh + hn - 1) % hc)
    if t >= st[lastj]:
        return st[lastj + 1], st[lastj + 2]
    if t <= st[first]:
        return st[first + 1], st[first + 2]
    for j in range(hn - 1):
        a = base + 3 * ((hh + j) % hc)
        b = base + 3 * ((hh + j + 1) % hc)
        t0 = st[a]
        t1 = st[b]
        if t0 <= t <= t1:
            w = 0.0 if t1 == t0 else (t - t0) / (t1 - t0)
            return st[a + 1] + w * (st[b + 1] - st[a + 1]), st[a + 2] + w * (st[b + 2] - st[a + 2])
    return st[lastj + 1], st[lastj + 2]


@njit
def nav_fix_kernel(st, pv, zn, ze, s, out):
    """A fix ``(zn, ze)`` (m, finite) that is ``delay_s`` old, 1-sigma ``s`` (m): NIS gate, Kalman
    update (Joseph form), the correction ramped into the output. Writes ``out`` (``F_*``); returns
    True when accepted."""
    if pv[P_DELAY] > 0.0:
        rn, re = nav_position_at_kernel(st, st[S_T] - pv[P_DELAY])
    else:
        rn = st[S_X]
        re = st[S_X + 1]
    yn = zn - rn
    ye = ze - re
    P = st[S_P:S_P + 16]
    s2 = s * s
    a = P[0] + s2
    b = P[1]
    c = P[4]
    d = P[5] + s2
    det = a * d - b * c
    i00 = d / det
    i01 = -b / det
    i10 = -c / det
    i11 = a / det
    nis = yn * (i00 * yn + i01 * ye) + ye * (i10 * yn + i11 * ye)
    out[F_NIS] = nis
    out[F_INNOV] = yn
    out[F_INNOV + 1] = ye
    if not (nis <= pv[P_GATE]):
        st[S_T_REJECT] = st[S_T]
        st[S_N_REJ] += 1.0
        out[F_ACCEPTED] = 0.0
        out[F_CORR] = 0.0
        out[F_CORR + 1] = 0.0
        return False
    K = np.empty(8)  # 4 x 2: P[:, 0:2] S^-1
    for r in range(4):
        p0 = P[4 * r]
        p1 = P[4 * r + 1]
        K[2 * r] = p0 * i00 + p1 * i10
        K[2 * r + 1] = p0 * i01 + p1 * i11
    for r in range(4):
        st[S_X + r] += K[2 * r] * yn + K[2 * r + 1] * ye
    dxn = K[0] * yn + K[1] * ye
    dxe = K[2] * yn + K[3] * ye
    # Joseph form: P = (I - K H) P (I - K H)^T + s^2 K K^T, then symmetrised
    M = np.empty(16)
    for r in range(4):
        for cc in range(4):
            v = 1.0 if r == cc else 0.0
            if cc < 2:
                v -= K[2 * r + cc]
            M[4 * r + cc] = v
    A = np.empty(16)
    for r in range(4):
        for cc in range(4):
            v = 0.0
            for k in range(4):
                v += M[4 * r + k] * P[4 * k + cc]
            A[4 * r + cc] = v
    B = np.empty(16)
    for r in range(4):
        for cc in range(4):
            v = 0.0
            for k in range(4):
                v += A[4 * r + k] * M[4 * cc + k]
            B[4 * r + cc] = v + s2 * (K[2 * r] * K[2 * cc] + K[2 * r + 1] * K[2 * cc + 1])
    for r in range(4):
        for cc in range(4):
            P[4 * r + cc] = 0.5 * (B[4 * r + cc] + B[4 * cc + r])
    # keep the output where it was: this correction is ramped out over blend_s
    nr = int(st[S_NR])
    if nr == int(st[S_RCAP]):  # full (an owner that sized it too small): fold the oldest out
        for j in range(nr - 1):
            dst = S_HDR + 3 * j
            st[dst] = st[dst + 3]
            st[dst + 1] = st[dst + 4]
            st[dst + 2] = st[dst + 5]
        nr -= 1
    r0 = S_HDR + 3 * nr
    st[r0] = dxn
    st[r0 + 1] = dxe
    st[r0 + 2] = st[S_T]
    st[S_NR] = nr + 1
    _update_offset(st, pv)
    st[S_T_FIX] = st[S_T]
    st[S_N_ACC] += 1.0
    # the history moves with the state (a later delayed fix compares with the corrected track)
    hc = int(st[S_HCAP])
    hh = int(st[S_HHEAD])
    base = _hist_base(st)
    for j in range(int(st[S_HN])):
        e = base + 3 * ((hh + j) % hc)
        st[e + 1] += dxn
        st[e + 2] += dxe
    out[F_ACCEPTED] = 1.0
    out[F_CORR] = dxn
    out[F_CORR + 1] = dxe
    return True


@njit
def nav_reset_kernel(st, pv, pn, pe, t):
    """Position to ``(pn, pe)``, its covariance rows/columns back to ``sigma_p0^2``, no ramps, the
    history restarted; time set to ``t`` unless it is NaN."""
    st[S_X] = pn
    st[S_X + 1] = pe
    for j in range(4):
        for i in range(2):
            st[S_P + 4 * i + j] = 0.0
            st[S_P + 4 * j + i] = 0.0
    sp2 = pv[P_SIGMA_P0] * pv[P_SIGMA_P0]
    st[S_P] = sp2
    st[S_P + 5] = sp2
    st[S_O] = 0.0
    st[S_O + 1] = 0.0
    st[S_NR] = 0.0
    if not math.isnan(t):
        st[S_T] = t
    st[S_HHEAD] = 0.0
    st[S_HN] = 0.0
    _push(st, pv)


@njit
def nav_sigma_kernel(st):
    """1-sigma horizontal uncertainty (m): sqrt of the trace of the position block."""
    v = st[S_P] + st[S_P + 5]
    return math.sqrt(v) if v > 0.0 else 0.0


@njit
def nav_quality_kernel(st, pv):
    """``(code, sigma_m, offset_m)``: code ``Q_*`` (``Q_OK`` = reliable). Unreliable while a ramp
    larger than ``blend_hold_m`` is blended in, for ``reject_hold_s`` after a rejected fix, and while
    the 1-sigma horizontal uncertainty exceeds ``max_sigma_m``."""
    off = math.hypot(st[S_O], st[S_O + 1])
    sig = nav_sigma_kernel(st)
    for j in range(int(st[S_NR])):
        a = S_HDR + 3 * j
        if math.hypot(st[a], st[a + 1]) > pv[P_BLEND_HOLD]:
            return Q_BLENDING, sig, off
    if st[S_T] - st[S_T_REJECT] < pv[P_REJECT_HOLD]:
        return Q_REJECTED, sig, off
    if sig > pv[P_MAX_SIGMA]:
        return Q_UNCERTAIN, sig, off
    return Q_OK, sig, off


@njit
def body_to_ned_kernel(u, v, w, phi, theta, psi):
    """Horizontal NED velocity (m/s) of body velocities ``(u, v, w)`` at zyx Euler angles (rad)."""
    cphi = math.cos(phi)
    sphi = math.sin(phi)
    cth = math.cos(theta)
    sth = math.sin(theta)
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    vn = cpsi * cth * u + (cpsi * sth * sphi - spsi * cphi) * v + (spsi * sphi + cpsi * cphi * sth) * w
    ve = spsi * cth * u + (cpsi * cphi + sphi * sth * spsi) * v + (spsi * sth * cphi - cpsi * sphi) * w
    return vn, ve
