"""The paper's settling-time claim examined on the kinematic model (docs/theory.md).

Setting (unless a test says otherwise): level straight path, U_h = U_v = 2 m/s independent
(Appendix A's setting), attitude = command (Assumption 4), dt = 0.1 s, constant crab angles
alpha = 0.05 rad, beta = 0.1 rad supplied exactly to FxTLOS; settled = |Y_e| and |Z_e| <= 0.1 m for
the rest of the run. Paper gains: Delta = 20 m, k = 1, mu = 2, so T_max = 48.28 s.

What the tests assert is what was found to be true, not the paper's wording:
* the settling time is the exact integral of the error dynamics (theory.plane_settling_time), grows
  linearly with the initial error (slope 1/U) and lies in [e0/U, e0/U + 1.209 mu Delta/(kU)];
* T_max bounds it only for initial errors below radius_within_T_max (64.7 m); 100 m and 1000 m break it;
* no gain beats the transit time e0/U;
* ALOS with exact crab compensation is slower at every initial error and only asymptotic.
"""

import math

import numpy as np
import pytest

from auvguide.guidance import GuidanceState
from auvguide.guidance.fxtlos import FxTLOSParams
from auvguide.sim.theory import (
    T_max,
    T_max_local,
    alos_exact_params,
    alos_plane_settling_time,
    plane_settling_bound,
    plane_settling_time,
    radius_within_T_max,
    settling_bound,
    settling_time,
    vertical_residual,
)
from auvguide.paths.segment import Segment
from auvguide.sim.kinematic import simulate

U, ALPHA, BETA, DT, TOL = 2.0, 0.05, 0.1, 0.1, 0.1
LINE = Segment([0.0, 0.0, 0.0], [1000.0, 0.0, 0.0])
ERRORS = (1.0, 10.0, 100.0, 1000.0)
TMAX = T_max()


def run(law="fxtlos", y0=0.0, z0=0.0, *, params=None, crab="exact", state0=None, duration=None, **kw):
    duration = duration or (max(abs(y0), abs(z0)) / U + 300.0)
    return simulate(law, LINE, duration=duration, dt=DT, params=params, p0=(0.0, y0, z0), U_h=U, U_v=U,
                    alpha=ALPHA, beta=BETA, crab=crab, state0=state0, **kw)


def T_settle(r, tol=TOL):
    return settling_time(r["t"], r["y_e"], r["z_e"], tol=tol)


@pytest.fixture(scope="module")
def fxt_times():
    return {e0: T_settle(run(y0=e0)) for e0 in ERRORS}


def test_paper_bound_value():
    assert TMAX == pytest.approx(48.284, abs=1e-3)


@pytest.mark.parametrize("e0", ERRORS)
def test_fxtlos_settling_equals_exact_integral_and_lies_in_the_correct_bounds(fxt_times, e0):
    T = fxt_times[e0]
    theory = plane_settling_time(e0, tol=TOL, U=U)
    # discrete time (dt = 0.1 s, command held over the step: forward Euler on the error, global
    # error O(dt)) against continuous time: within 5 steps
    assert T == pytest.approx(theory, abs=5 * DT)
    assert e0 / U <= T <= plane_settling_bound(e0, U=U)


def test_paper_T_max_holds_only_below_a_radius(fxt_times):
    assert fxt_times[1.0] < TMAX and fxt_times[10.0] < TMAX
    assert fxt_times[100.0] > TMAX  # 60.4 s
    assert fxt_times[1000.0] > 10 * TMAX  # 510 s: the transit time 1000/U = 500 s alone exceeds T_max
    R = radius_within_T_max(U=U)  # 64.7 m
    assert T_settle(run(y0=0.95 * R), tol=1e-3) < TMAX < T_settle(run(y0=1.05 * R), tol=1e-3)


def test_settling_grows_linearly_with_slope_one_over_U(fxt_times):
    slope = (fxt_times[1000.0] - fxt_times[100.0]) / 900.0
    assert slope == pytest.approx(1.0 / U, rel=0.01)


def test_local_lemma_bound_holds_in_both_planes():
    for e0 in ERRORS:
        r = run(y0=e0 / 2, z0=-e0 / 2)  # V_1(0) = e0
        assert T_settle(r) <= T_max_local(e0, U_h_min=U)


def test_vertical_plane_behaves_like_the_horizontal_one(fxt_times):
    for e0 in (10.0, 100.0):
        assert T_settle(run(z0=-e0)) == pytest.approx(fxt_times[e0], abs=DT)
        assert T_settle(run(y0=e0, z0=e0)) == pytest.approx(fxt_times[e0], abs=DT)  # decoupled


def test_no_gain_beats_the_transit_time():
    e0 = 100.0
    for k in (2.0, 10.0, 50.0):
        p = FxTLOSParams(k1=k, k2=k)
        T = T_settle(run(y0=e0, params=p))
        assert T_max(k, k) < e0 / U <= T  # the bound promises 9.7, 4.8, 1.0 s; the vehicle needs >= 50 s
        assert T <= plane_settling_bound(e0, k=k, U=U)


def test_discrete_time_chatter_band():
    # near 0 the sampled law maps Y -> Y - a sqrt|Y| sgn(Y), a = dt U k / Delta: a 2-cycle at (a/2)^2
    r = run(y0=10.0, duration=200.0)
    band = (DT * U * 1.0 / 20.0 / 2.0) ** 2  # 2.5e-5 m
    tail = np.abs(r["y_e"][-500:])
    assert tail.max() == pytest.approx(band, rel=0.02)
    assert tail.min() > 0.5 * band


def test_alos_exact_crab_matches_closed_form_and_is_slower(fxt_times):
    for e0 in ERRORS:
        r = run("alos", y0=e0, params=alos_exact_params(), crab=None,
                state0=GuidanceState(alpha_hat=ALPHA, beta_hat=BETA))
        T = T_settle(r)
        assert T == pytest.approx(alos_plane_settling_time(e0, tol=TOL, U=U), abs=5 * DT)
        assert T > fxt_times[e0]


def test_fxtlos_is_finite_time_alos_is_asymptotic():
    e0 = 10.0
    f = run(y0=e0, duration=200.0)
    a = run("alos", y0=e0, params=alos_exact_params(), crab=None, state0=GuidanceState(ALPHA, BETA), duration=400.0)
    # Near 0, FxTLOS obeys e_dot ~ -(U k / Delta) sqrt(e): from 0.1 m it reaches 0 within
    # 2 sqrt(0.1) Delta / (k U) = 6.3 s, whatever the tolerance. ALOS needs (Delta/U) ln(100) = 46 s
    # from 0.1 m to 1e-3 m, and 23 s more for every further decade.
    gap_f = T_settle(f, 1e-3) - T_settle(f, 0.1)
    assert gap_f == pytest.approx(plane_settling_time(0.1, tol=1e-3), abs=5 * DT)
    assert T_settle(f, 1e-4) - T_settle(f, 0.1) < 2 * math.sqrt(0.1) * 20.0 / U
    assert T_settle(a, 1e-3) - T_settle(a, 0.1) == pytest.approx(10.0 * math.log(100.0), abs=5 * DT)
    assert T_settle(a, 1e-4) - T_settle(a, 1e-3) == pytest.approx(10.0 * math.log(10.0), abs=5 * DT)


def test_amplitude_speed_mode_couples_the_planes():
    # U_h = U_v cos(theta - alpha) / cos(beta): while the pitch is steep the horizontal speed collapses,
    # so from large errors in both planes the errors are removed one after the other.
    for e0 in (10.0, 100.0, 1000.0):
        r = run(y0=e0, z0=e0, speed_mode="amplitude", duration=2 * e0 / U + 300.0)
        T = T_settle(r)
        per_plane = plane_settling_time(e0, tol=TOL, U=U)
        assert T >= per_plane - 2 * DT
        assert T <= 2 * settling_bound(e0, e0, U_h_min=U)  # vertical, then horizontal
    assert T > 1.8 * per_plane  # at 1000 m: about 980 s against 510 s for one plane


def test_sloped_path_vertical_residual():
    # amplitude mode, pi_v = 0.2 rad, beta = 0.1 rad: Z_e settles to the residual of eq. (perturbation)
    L, pv = 2000.0, 0.2
    seg = Segment([0, 0, 0], [L * math.cos(pv), 0, -L * math.sin(pv)])
    r = simulate("fxtlos", seg, duration=300.0, dt=DT, p0=(0, 10, 5), U_v=U, alpha=ALPHA, beta=BETA,
                 speed_mode="amplitude")
    z_res = vertical_residual(pv, BETA)  # 3.68e-4 m
    assert np.mean(r["z_e"][-500:]) == pytest.approx(z_res, rel=0.02)
    assert abs(r["y_e"][-1]) < 1e-4
