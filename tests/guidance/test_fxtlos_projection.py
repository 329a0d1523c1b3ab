"""The adaptive laws' estimates never leave the projection bound, for any error sequence and steps.

Forward Euler with the smooth projection (eq. (27)): each step changes an estimate by
at most ``delta = dt gamma Delta`` (``|Delta tau / sqrt(Delta^2 + tau^2)| < Delta``). By induction:

* always ``|hat| <= M + epsilon + delta_max`` (once beyond ``M_hat = M + epsilon`` the outward update is
  exactly 0; from inside, one step adds at most ``delta``);
* if ``delta_max <= epsilon (2M + epsilon) / (2M + 2 epsilon)`` then ``|hat| <= M_hat`` (the step from
  ``M + x`` outward is ``(1 - c) delta`` with ``1 - c = (epsilon - x)(2M + epsilon + x) / (epsilon (2M +
  epsilon))``, which never crosses ``M_hat``). The defaults satisfy this at the paper's 10 Hz:
  ``0.1 * 0.002 * 30 = 0.006 < 0.0174``.
"""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from auvguide.guidance import get_law
from auvguide.guidance.base import DIAG_N, STATE_N
from auvguide.guidance.fxtlos import AFxTLOSParams, TVLDAFxTLOSParams
from auvguide.paths.segment import Segment

SEG = Segment(start=[0, 0, 0], end=[100, 0, 0]).to_kernel()
AFXT = get_law("afxtlos")
TVLD = get_law("tvld-afxtlos")

errors = st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False)


def drive(law, params, s0, seq, dts):
    """Run the kernel over the error sequence; return the estimates (alpha_hat, beta_hat) after each step."""
    p = params.to_kernel()
    s = np.array([s0[0], s0[1], 0.0, 0.0])
    s_next, diag = np.empty(STATE_N), np.empty(DIAG_N)
    crab = np.array([math.nan, math.nan])
    out = np.empty((len(seq), 2))
    for i, ((y, z), dt) in enumerate(zip(seq, dts)):
        law.kernel(p, s, SEG, np.array([10.0, y, z]), crab, dt, s_next, diag)
        s[:] = s_next
        out[i] = s[:2]
    return out


@st.composite
def case(draw, tight: bool):
    law = draw(st.sampled_from(["afxtlos", "tvld-afxtlos"]))
    M_alpha = draw(st.floats(0.01, 1.5))
    M_beta = draw(st.floats(0.01, 1.5))
    eps = draw(st.floats(1e-4, 0.1))
    g_h = draw(st.floats(0.0, 1.0))
    g_v = draw(st.floats(0.0, 1.0))
    mu = draw(st.floats(1.05, 5.0))
    k1 = draw(st.floats(0.05, 10.0))
    k2 = draw(st.floats(0.05, 10.0))
    if law == "afxtlos":
        Dh = draw(st.floats(0.5, 100.0))
        Dv = draw(st.floats(0.5, 100.0))
        params = AFxTLOSParams(Delta_h=Dh, Delta_v=Dv, k1=k1, k2=k2, mu=mu, gamma_h=g_h, gamma_v=g_v,
                               M_alpha=M_alpha, M_beta=M_beta, epsilon=eps)
        Dh_max, Dv_max = Dh, Dv
    else:
        Dh_max = draw(st.floats(0.5, 100.0))
        Dv_max = draw(st.floats(0.5, 100.0))
        params = TVLDAFxTLOSParams(Delta_h_max=Dh_max, Delta_h_min=draw(st.floats(0.1, 1.0)) * Dh_max,
                                   Delta_v_max=Dv_max, Delta_v_min=draw(st.floats(0.1, 1.0)) * Dv_max,
                                   k_Delta_y=draw(st.floats(0.0, 2.0)), k_Delta_z=draw(st.floats(0.0, 2.0)),
                                   k1=k1, k2=k2, mu=mu, gamma_h=g_h, gamma_v=g_v, M_alpha=M_alpha,
                                   M_beta=M_beta, epsilon=eps)
    n = draw(st.integers(1, 120))
    seq = draw(st.lists(st.tuples(errors, errors), min_size=n, max_size=n))
    if tight:
        # largest step allowed by the tight condition, for the worse of the two planes
        lim = []
        for M, g, D in ((M_alpha, g_v, Dv_max), (M_beta, g_h, Dh_max)):
            cap = eps * (2 * M + eps) / (2 * M + 2 * eps)
            lim.append(cap / (g * D) if g * D > 0 else 1.0)  # g * D underflows to 0 for a subnormal g
        dt_max = min(1.0, min(lim))
        dts = draw(st.lists(st.floats(dt_max * 1e-3, dt_max), min_size=n, max_size=n))
    else:
        dts = draw(st.lists(st.floats(1e-3, 1.0), min_size=n, max_size=n))
    a0 = draw(st.floats(-1.0, 1.0)) * M_alpha
    b0 = draw(st.floats(-1.0, 1.0)) * M_beta
    return get_law(law), params, (a0, b0), seq, dts, (Dv_max, Dh_max)


@settings(max_examples=100, deadline=None)
@given(case(tight=False))
def test_estimates_never_exceed_M_plus_epsilon_plus_one_step(c):
    law, params, s0, seq, dts, (Dv_max, Dh_max) = c
    est = drive(law, params, s0, seq, dts)
    assert np.all(np.isfinite(est))
    dt_max = max(dts)
    bound_a = params.M_alpha + params.epsilon + dt_max * params.gamma_v * Dv_max
    bound_b = params.M_beta + params.epsilon + dt_max * params.gamma_h * Dh_max
    assert np.all(np.abs(est[:, 0]) <= bound_a * (1 + 1e-12))
    assert np.all(np.abs(est[:, 1]) <= bound_b * (1 + 1e-12))


@settings(max_examples=100, deadline=None)
@given(case(tight=True))
def test_estimates_never_exceed_M_hat_when_steps_are_small(c):
    law, params, s0, seq, dts, _ = c
    est = drive(law, params, s0, seq, dts)
    assert np.all(np.abs(est[:, 0]) <= (params.M_alpha + params.epsilon) * (1 + 1e-12))
    assert np.all(np.abs(est[:, 1]) <= (params.M_beta + params.epsilon) * (1 + 1e-12))


def test_persistent_error_drives_estimate_into_margin_but_not_beyond():
    # a constant 100 m error for 10^4 steps at the paper's 10 Hz: the estimate rises to M, enters the
    # margin and settles just below M_hat = M + epsilon (smooth projection, not MSS's freeze at M)
    p = AFxTLOSParams()
    est = drive(AFXT, p, (0.0, 0.0), [(100.0, -100.0)] * 10_000, [0.1] * 10_000)
    M_hat = p.M_beta + p.epsilon
    assert np.all(np.abs(est) <= M_hat)
    assert est[-1, 1] > p.M_beta + 0.9 * p.epsilon  # beta_hat pushed up (y_e > 0)
    assert est[-1, 0] < -(p.M_alpha + 0.9 * p.epsilon)  # alpha_hat pushed down (z_e < 0)
    # and it comes back when the error changes sign
    back = drive(AFXT, p, tuple(est[-1]), [(-100.0, 100.0)] * 100, [0.1] * 100)
    assert back[-1, 1] < p.M_beta and back[-1, 0] > -p.M_alpha
