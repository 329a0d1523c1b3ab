"""One compiled pass over a run's recorded channels: every metric of :func:`compute_metrics`.

:func:`compute_metrics` uses :func:`metrics_pass` when every channel it reads is present (a
``SimulationResult`` of the closed loop has them all); otherwise, or when the pass finds something
the reference code reports as an error (``t`` not increasing, a span that selects no samples, a
non-finite ``k_active``), it runs the per-metric numpy code of ``summary.py``, which stays the
reference definition.

The pass repeats that code's arithmetic operation for operation: sums are numpy's pairwise
summation (:func:`_pairwise`, the algorithm of numpy's ``add.reduce`` over a contiguous float64
array: blocks of 128 summed with 8 accumulators, halved recursively above), means are those sums
divided by the count, angle differences are wrapped with the same ``(a + pi) mod 2 pi - pi``. The
results agree with the numpy code to the last bit on the test runs (``tests/metrics/test_fast.py``
compares them at ``rtol = 1e-12`` and reports how many values differ at all); only ``sin``/``cos``
of the current's relative direction may round differently in the last bit in numpy's vectorised
implementations.
"""

from __future__ import annotations

import math

import numpy as np
from auvguide.core.jit import HAVE_NUMBA, njit

from auvguide.core.angles import wrap_scalar
from auvguide.vehicles import remus100 as R

_PW_BLOCK = 128


@njit
def _block(a, lo, n):
    """numpy's pairwise sum of ``a[lo:lo + n]`` for ``n <= 128`` (8 accumulators)."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0 = a[lo]
    r1 = a[lo + 1]
    r2 = a[lo + 2]
    r3 = a[lo + 3]
    r4 = a[lo + 4]
    r5 = a[lo + 5]
    r6 = a[lo + 6]
    r7 = a[lo + 7]
    i = 8
    m = n - (n % 8)
    while i < m:
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit
def _pairwise(a, lo, n):
    """``a[lo:lo + n].sum()`` with numpy's pairwise summation (same additions in the same tree:
    blocks of at most 128, halves rounded down to a multiple of 8). Iterative: the halving is
    walked with an explicit stack (a recursive compiled function does not load from numba's cache)."""
    if n <= _PW_BLOCK:
        return _block(a, lo, n)
    los = np.empty(128, np.int64)
    ns = np.empty(128, np.int64)
    st = np.zeros(128, np.int64)
    vs = np.empty(128)
    sp = 0
    vp = 0
    los[0] = lo
    ns[0] = n
    while sp >= 0:
        m = ns[sp]
        if m <= _PW_BLOCK:
            vs[vp] = _block(a, los[sp], m)
            vp += 1
            sp -= 1
        elif st[sp] == 0:
            st[sp] = 1
            n2 = m // 2
            n2 -= n2 % 8
            l0 = los[sp]
            sp += 1  # the right half, summed second
            los[sp] = l0 + n2
            ns[sp] = m - n2
            st[sp] = 0
            sp += 1  # the left half, summed first
            los[sp] = l0
            ns[sp] = n2
            st[sp] = 0
        else:
            vs[vp - 2] = vs[vp - 2] + vs[vp - 1]
            vp -= 1
            sp -= 1
    return vs[0]


@njit
def _sum(a):
    # numpy's add.reduce starts from the identity 0.0
    return 0.0 + _pairwise(a, 0, a.shape[0])


@njit
def _mean_sq(a, n):
    """``mean(a[:n] ** 2)`` as numpy forms it (the squares, their pairwise sum, / n)."""
    sq = np.empty(n)
    for i in range(n):
        sq[i] = a[i] * a[i]
    return (0.0 + _pairwise(sq, 0, n)) / n


@njit
def _dist(x, y, z, i, wp, j):
    dx = x[i] - wp[j, 0]
    dy = y[i] - wp[j, 1]
    dz = z[i] - wp[j, 2]
    return math.sqrt(dx * dx + dy * dy + dz * dz)


@njit
def _track(e, ts, thr, out, i_rmse, i_mae, i_max, i_set):
    n = e.shape[0]
    out[i_rmse] = math.sqrt(_mean_sq(e, n))
    ab = np.empty(n)
    any_nan = False
    mx = 0.0
    for i in range(n):
        ab[i] = abs(e[i])
        if e[i] != e[i]:
            any_nan = True
        elif ab[i] > mx or i == 0:
            mx = ab[i]
    out[i_mae] = _sum(ab) / n
    out[i_max] = math.nan if any_nan else mx
    last = -1
    for i in range(n):
        if not (ab[i] < thr):
            last = i
    if last < 0:
        out[i_set] = ts[0]
    elif last == n - 1:
        out[i_set] = math.nan
    else:
        out[i_set] = ts[last + 1]


@njit
def _diffs(x, angular):
    n = x.shape[0]
    d = np.empty(max(n - 1, 0))
    for i in range(n - 1):
        v = x[i + 1] - x[i]
        d[i] = wrap_scalar(v) if angular else v
    return d


@njit
def _tv(d):
    a = np.empty(d.shape[0])
    for i in range(d.shape[0]):
        a[i] = abs(d[i])
    return _sum(a)


@njit
def _rms_rate(d, dt):
    n = d.shape[0]
    r = np.empty(n)
    for i in range(n):
        r[i] = d[i] / dt[i]
    return math.sqrt(_mean_sq(r, n))


@njit
def _clip(x, lim):
    if x < -lim:
        return -lim
    if x > lim:
        return lim
    return x


@njit
def metrics_pass(t, k_active, y_e, z_e, u, v, w, psi, U, x, y, z, x_e, beta_hat, beta, alpha_hat, alpha,
                 psi_d, theta_d, delta_r, delta_s, n_rpm, Vc, betaVc, w_c,
                 n_waypoints, span_start, span_to_run, thr, crab_u, lim, use_missed, wpts, acc_R, P, out):
    """Fill ``out`` (the values of ``METRIC_KEYS`` in order) from the full-length channels.

    Returns 0 when done, 1 when the reference code must decide (it raises an error or handles an
    input this pass does not): ``t`` empty or not strictly increasing, ``k_active`` not finite,
    a span that selects no samples."""
    n = t.shape[0]
    if n == 0:
        return 1
    for i in range(n - 1):
        if not (t[i + 1] - t[i] > 0.0):
            return 1
    for i in range(n):
        if not math.isfinite(k_active[i]):
            return 1
    for i in range(out.shape[0]):
        out[i] = math.nan
    # completion: first sample with k_active >= n_waypoints - 1 (within 0.5)
    i_c = -1
    goal = (n_waypoints - 1) - 0.5
    for i in range(n):
        if k_active[i] >= goal:
            i_c = i
            break
    completed = i_c >= 0
    # missed waypoints
    n_missed = math.nan
    i_miss = -1
    if use_missed:
        last = wpts.shape[0] - 1
        tol = acc_R * (1.0 + 1e-9)
        cnt = 0
        kp = int(np.rint(k_active[0]))
        for j in range(1, n):
            kj = int(np.rint(k_active[j]))
            if kj > kp:
                reached = min(kj, last)
                if _dist(x, y, z, j, wpts, reached) > tol:
                    cnt += 1
                    if i_miss < 0 or j < i_miss:
                        i_miss = j
            kp = kj
        k_end = int(np.rint(k_active[n - 1]))
        if k_end < last:
            a = wpts[k_end + 1] - wpts[k_end]
            L = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
            for i in range(n):
                if int(np.rint(k_active[i])) == k_end and x_e[i] > L and _dist(x, y, z, i, wpts, k_end + 1) > tol:
                    cnt += 1
                    if i_miss < 0 or i < i_miss:
                        i_miss = i
                    break
        n_missed = float(cnt)
    stop = n
    if not span_to_run and completed:
        stop = i_c
    elif not span_to_run and i_miss >= 0:
        stop = i_miss + 1
    i0 = -1
    for i in range(stop):
        if t[i] >= span_start:
            i0 = i
            break
    if i0 < 0:
        return 1
    m = stop - i0
    out[0] = 1.0 if completed else 0.0
    out[1] = t[i_c] if completed else math.nan
    out[2] = t[n - 1]
    out[3] = t[i0]
    out[4] = t[stop - 1]
    out[5] = float(m)
    out[6] = n_missed
    out[7] = t[i_miss] if i_miss >= 0 else math.nan
    if n_missed == n_missed:
        out[8] = 1.0 if (completed and n_missed == 0) else 0.0
    ts = t[i0:stop]
    _track(y_e[i0:stop], ts, thr, out, 9, 11, 13, 15)
    _track(z_e[i0:stop], ts, thr, out, 10, 12, 14, 16)
    # crab angles over the samples with u >= crab_u
    us = u[i0:stop]
    ncrab = 0
    db = np.empty(m)
    da = np.empty(m)
    for i in range(m):
        if crab_u <= 0.0 or us[i] >= crab_u:
            db[ncrab] = wrap_scalar(beta_hat[i0 + i] - beta[i0 + i])
            da[ncrab] = wrap_scalar(alpha_hat[i0 + i] - alpha[i0 + i])
            ncrab += 1
    out[19] = float(ncrab)
    deg = 180.0 / math.pi
    if ncrab > 0:
        out[17] = math.sqrt(_mean_sq(db, ncrab)) * deg
        out[18] = math.sqrt(_mean_sq(da, ncrab)) * deg
    # effort
    dt = _diffs(ts, False)
    dpsi = _diffs(psi_d[i0:stop], True)
    dth = _diffs(theta_d[i0:stop], False)
    ddr = _diffs(delta_r[i0:stop], False)
    dds = _diffs(delta_s[i0:stop], False)
    out[20] = _tv(dpsi)
    out[21] = _tv(dth)
    out[22] = _tv(ddr)
    out[23] = _tv(dds)
    out[24] = math.sqrt(_mean_sq(theta_d[i0:stop], m))
    out[25] = math.sqrt(_mean_sq(delta_r[i0:stop], m))
    out[26] = math.sqrt(_mean_sq(delta_s[i0:stop], m))
    if m >= 2:
        out[27] = _rms_rate(dpsi, dt)
        out[28] = _rms_rate(dth, dt)
    out[29] = out[22] if m > 1 else 0.0
    out[30] = out[23] if m > 1 else 0.0
    # zero-order-hold weights: t[i+1] - t[i], the mean interval for the last sample
    hw = np.empty(m)
    if m == 1:
        hw[0] = 0.0
    else:
        for i in range(m - 1):
            hw[i] = dt[i]
        hw[m - 1] = (ts[m - 1] - ts[0]) / (m - 1)
    if lim == lim:
        th = lim * (1.0 - 1e-9)
        for c in range(2):
            d = delta_r[i0:stop] if c == 0 else delta_s[i0:stop]
            nan = False
            sel = np.empty(m)
            ns = 0
            for i in range(m):
                if d[i] != d[i]:
                    nan = True
                if abs(d[i]) >= th:
                    sel[ns] = hw[i]
                    ns += 1
            out[31 + c] = math.nan if nan else 0.0 + _pairwise(sel, 0, ns)
    # energy through the propeller model
    nmax = P[R.P_NMAX]
    rho, D = P[R.P_RHO], P[R.P_DP]
    ct = (P[R.P_KTMAX] - P[R.P_KT0]) / P[R.P_JAMAX]
    cq = (P[R.P_KQMAX] - P[R.P_KQ0]) / P[R.P_JAMAX]
    kt = rho * P[R.P_DP4]
    kq = rho * P[R.P_DP5]
    one_td = 1.0 - P[R.P_TPROP]
    rel = P[R.P_VA_REL] != 0.0
    ep = np.empty(m)
    es = np.empty(m)
    for i in range(m):
        k = i0 + i
        b = betaVc[k] - psi[k]
        u_r = u[k] - Vc[k] * math.cos(b)
        if rel:
            v_r = v[k] - Vc[k] * math.sin(b)
            w_r = w[k] - w_c[k]
            speed = math.sqrt(u_r * u_r + v_r * v_r + w_r * w_r)
        else:
            speed = U[k]
        va = P[R.P_WAKE] * speed
        nc = _clip(n_rpm[k], nmax)
        n_p = _clip(nc, nmax) / 60.0
        an = abs(n_p)
        st = ct * (va / D) * an
        sq = cq * (va / D) * an
        pos = n_p > 0.0
        T = kt * (P[R.P_KT0] * an * n_p + (st if pos else 0.0))
        Q = kq * (P[R.P_KQ0] * an * n_p + (sq if pos else 0.0))
        ep[i] = hw[i] * one_td * T * u_r
        es[i] = hw[i] * 2.0 * math.pi * (nc / 60.0) * Q
    e_p = _sum(ep)
    e_s = _sum(es)
    out[33] = e_p
    out[34] = e_s
    out[35] = e_p / e_s if e_s > 0 else math.nan
    return 0


#: the channels :func:`metrics_pass` reads, in its argument order
PASS_CHANNELS = ("t", "k_active", "y_e", "z_e", "u", "v", "w", "psi", "U", "x", "y", "z", "x_e", "beta_hat", "beta",
                 "alpha_hat", "alpha", "psi_d", "theta_d", "delta_r", "delta_s", "n_rpm", "Vc", "betaVc", "w_c")


@njit
def metrics_pass_block(block, n, rows, n_waypoints, span_start, span_to_run, thr, crab_u, lim, use_missed, wpts,
                       acc_R, P, out):
    """:func:`metrics_pass` on the first ``n`` samples of the rows ``rows`` (the record rows of
    :data:`PASS_CHANNELS`, in that order) of a read-only C-contiguous channels x samples ``block`` (a
    closed-loop ``SimulationResult``'s record): the same pass, without building and handing over 25
    arrays one by one."""
    return metrics_pass(block[rows[0], :n], block[rows[1], :n], block[rows[2], :n], block[rows[3], :n], block[rows[4], :n],
                        block[rows[5], :n], block[rows[6], :n], block[rows[7], :n], block[rows[8], :n], block[rows[9], :n],
                        block[rows[10], :n], block[rows[11], :n], block[rows[12], :n], block[rows[13], :n], block[rows[14], :n],
                        block[rows[15], :n], block[rows[16], :n], block[rows[17], :n], block[rows[18], :n], block[rows[19], :n],
                        block[rows[20], :n], block[rows[21], :n], block[rows[22], :n], block[rows[23], :n], block[rows[24], :n],
                        n_waypoints, span_start, span_to_run, thr, crab_u, lim, use_missed, wpts, acc_R, P, out)

__all__ = ["metrics_pass", "metrics_pass_block", "PASS_CHANNELS", "HAVE_NUMBA"]
