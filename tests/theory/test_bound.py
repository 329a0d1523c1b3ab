"""The settling-time formulas of auvguide.sim.theory, checked against independent computations."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad, solve_ivp

from auvguide.core.errors import ConfigError
from auvguide.guidance.fxtlos import AFxTLOSParams, TVLDAFxTLOSParams, ceil_mu
from auvguide.sim.theory import (
    CEIL_INV_INTEGRAL_PER_MU,
    T_max,
    T_max_for,
    T_max_from_kappa,
    T_max_local,
    alos_plane_settling_time,
    gains_for_T_max,
    lemma_kappa,
    lookahead_for_T_max,
    plane_settling_bound,
    plane_settling_time,
    radius_within_T_max,
    settling_bound,
    settling_time,
    transit_lower_bound,
    vertical_residual,
)


def test_T_max_of_the_paper_gains():
    # kappa = k U / Delta = 0.1 1/s; Lemma 1 with p = 1/2, q = 3/2: 2/kappa + 2 sqrt(2)/kappa
    assert lemma_kappa() == pytest.approx(0.1)
    assert T_max() == pytest.approx(20.0 * (1.0 + math.sqrt(2.0)), rel=1e-14)  # 48.28 s
    # Lemma 1 written out with its own symbols (alpha V^p + beta V^q, k = 1)
    kappa, mu = 0.37, 3.0
    a, p, b, q = kappa, 1 - 1 / mu, kappa * 2 ** (-1 / mu), 1 + 1 / mu
    assert T_max_from_kappa(kappa, mu) == pytest.approx(1 / (a * (1 - p)) + 1 / (b * (q - 1)), rel=1e-14)
    # the slower plane decides
    assert T_max(k1=1, k2=2, Delta_h=20, Delta_v=20, U_h_min=2, U_v_min=0.5) == pytest.approx(T_max_from_kappa(0.05))
    # field gains (Delta 30): 1.5 x
    assert T_max(Delta_h=30, Delta_v=30) == pytest.approx(1.5 * T_max())
    assert T_max_for(AFxTLOSParams(), 2.0) == pytest.approx(T_max())
    assert T_max_for(TVLDAFxTLOSParams(), 2.0) == pytest.approx(1.5 * T_max())  # worst case Delta_max = 30


@settings(max_examples=50, deadline=None)
@given(T=st.floats(1.0, 1e4), mu=st.floats(1.01, 10.0), D=st.floats(1.0, 100.0), U=st.floats(0.2, 5.0))
def test_inverse_design_round_trips(T, mu, D, U):
    k1, k2 = gains_for_T_max(T, mu, D, 2 * D, U, U / 2)
    assert T_max(k1, k2, mu, D, 2 * D, U, U / 2) == pytest.approx(T, rel=1e-12)
    Dh, Dv = lookahead_for_T_max(T, mu, 1.5, 0.5, U, U)
    assert T_max(1.5, 0.5, mu, Dh, Dv, U, U) == pytest.approx(T, rel=1e-12)


def test_inputs_are_validated():
    for bad in (0.0, -1.0, math.nan, "x"):
        with pytest.raises(ConfigError):
            T_max(k1=bad)
    with pytest.raises(ConfigError) as exc:
        T_max(mu=1.0)
    assert exc.value.field == "mu"


def test_inverse_ceil_integral_constant():
    for mu in (1.2, 2.0, 3.5):
        num = quad(lambda e: 1.0 / float(ceil_mu(e, mu)), 0, 1)[0] + quad(lambda e: 1.0 / float(ceil_mu(e, mu)), 1, np.inf)[0]
        assert num == pytest.approx(mu * CEIL_INV_INTEGRAL_PER_MU, rel=1e-7)


@pytest.mark.parametrize("e0", [0.5, 7.0, 120.0])
@pytest.mark.parametrize("k, mu, Delta, U", [(1.0, 2.0, 20.0, 2.0), (2.5, 3.0, 10.0, 1.2)])
def test_exact_settling_time_equals_ode_integration(e0, k, mu, Delta, U):
    def rhs(t, y):
        c = float(ceil_mu(y[0], mu))
        return [-U * k * c / math.hypot(Delta, k * c)]

    tol = 1e-3
    hit = lambda t, y: y[0] - tol  # noqa: E731
    hit.terminal = True
    sol = solve_ivp(rhs, (0, 1e4), [e0], events=hit, rtol=1e-10, atol=1e-12, max_step=1.0)
    assert sol.t_events[0][0] == pytest.approx(plane_settling_time(e0, k=k, mu=mu, Delta=Delta, U=U, tol=tol), rel=1e-6)


def test_alos_closed_form_equals_quadrature():
    for e0, tol in ((1.0, 0.1), (100.0, 0.1), (1000.0, 1e-3)):
        num = quad(lambda e: math.sqrt(1 + 400.0 / e**2), tol, e0, limit=200)[0] / 2.0
        assert alos_plane_settling_time(e0, Delta=20.0, U=2.0, tol=tol) == pytest.approx(num, rel=1e-9)
    # asymptotic, not finite-time: each decade of tolerance costs (Delta/U) ln 10 more
    t1 = alos_plane_settling_time(10.0, tol=1e-3)
    t2 = alos_plane_settling_time(10.0, tol=1e-4)
    assert t2 - t1 == pytest.approx(10.0 * math.log(10.0), rel=1e-6)


@settings(max_examples=60, deadline=None)
@given(e0=st.floats(1e-3, 1e5), k=st.floats(0.1, 10.0), mu=st.floats(1.1, 6.0), D=st.floats(1.0, 100.0), U=st.floats(0.3, 4.0))
def test_settling_time_is_sandwiched_between_transit_and_transit_plus_fixed_time(e0, k, mu, D, U):
    T = plane_settling_time(e0, k=k, mu=mu, Delta=D, U=U)
    assert transit_lower_bound(e0, U) <= T * (1 + 1e-9)
    assert T <= plane_settling_bound(e0, k=k, mu=mu, Delta=D, U=U) * (1 + 1e-9)


def test_fixed_part_tends_to_a_constant_and_no_global_bound_exists():
    # T(e0) - e0/U converges as e0 grows: settling grows linearly with slope 1/U, no fixed-time bound
    excess = [plane_settling_time(e) - e / 2.0 for e in (1e2, 1e3, 1e4, 1e5)]
    assert np.all(np.diff(excess) > 0) and excess[-1] - excess[-2] < 1e-2
    assert excess[-1] < plane_settling_bound(0.0)  # below the fixed part 1.209 mu Delta/(kU) = 24.2 s
    assert plane_settling_time(1e5) > 1000 * T_max()


def test_radius_within_T_max():
    R = radius_within_T_max()
    assert R == pytest.approx(64.727, abs=1e-3)  # paper gains; m
    assert plane_settling_time(R) == pytest.approx(T_max(), rel=1e-9)
    # independent of the speed (T(e0) scales with 1/U like T_max), shrinks with the gain
    assert radius_within_T_max(U=0.5) == pytest.approx(R, rel=1e-9)
    assert radius_within_T_max(k=2.0) < R
    # with gains designed for a wanted T, the bound holds only within U T
    k1, _ = gains_for_T_max(10.0)
    assert radius_within_T_max(k=k1, T=10.0) < 2.0 * 10.0


def test_local_lemma_bound():
    assert T_max_local(1e-9) == pytest.approx(T_max(), rel=1e-9)
    Rs = [0.1, 1.0, 10.0, 100.0]
    vals = [T_max_local(R) for R in Rs]
    assert np.all(np.diff(vals) > 0)
    for R in Rs:  # valid: the exact time from |e0| = R (V1 = R in one plane) is below it
        assert plane_settling_time(R) <= T_max_local(R)


def test_two_plane_bound_and_vertical_residual():
    assert settling_bound(100.0, 10.0) == pytest.approx(plane_settling_bound(100.0))
    assert settling_bound(1.0, 10.0, U_v_min=0.5) == pytest.approx(plane_settling_bound(10.0, U=0.5))
    assert vertical_residual(0.0, 0.3) == 0.0 and vertical_residual(0.2, 0.0) == 0.0
    z = vertical_residual(0.2, 0.1)
    target = math.tan(math.atan(math.tan(0.2) / math.cos(0.1)) - 0.2) * 20.0
    assert float(ceil_mu(z, 2.0)) == pytest.approx(target, rel=1e-10) and z > 0


def test_settling_time_helper():
    t = np.arange(6.0)
    assert settling_time(t, [1.0, 0.5, 0.05, 0.2, 0.01, 0.0], tol=0.1) == 4.0
    assert settling_time(t, [0.0] * 6, tol=0.1) == 0.0
    assert math.isnan(settling_time(t, [0.0] * 5 + [1.0], tol=0.1))
    assert settling_time(t, [0.0] * 6, [0.5, 0.5, 0, 0, 0, 0], tol=0.1) == 2.0
