"""REMUS 100 model against the MSS golden data (tests/data/mss, MSS commit 736a3d1, Octave 7.3).

Tolerance everywhere: relative error < 1e-9 with an absolute floor of 1e-12 (xdot and U).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvguide.core.errors import ConfigError
from auvguide.core.jit import HAVE_NUMBA, py_func
from auvguide.vehicles import hydro
from auvguide.vehicles._remus100_matrix import cross_flow_drag, remus100_matrix
from auvguide.vehicles.remus100 import (
    P_N,
    Current,
    Remus100,
    Remus100Params,
    mss_derivatives,
    remus100_xdot_kernel,
)
from tests.conftest import mss_csv
from tests.vehicles._refdata import assert_close, load

KINDS = ["euler", "quat", "edge"]
P0 = Remus100Params()
PK = P0.to_kernel()


def _kernel_call(fn, x, ui, cur, P=PK):
    xdot = np.empty_like(x)
    U = fn(np.ascontiguousarray(x), np.ascontiguousarray(ui), cur[0], cur[1], cur[2], P, xdot)
    return xdot, U


# --------------------------------------------------------------------------- reference rows
@pytest.mark.parametrize("kind", KINDS)
def test_compiled_kernel_reproduces_every_reference_row(kind):
    X, UI, CUR, XDOT, U, _ = load(kind)
    for i in range(len(X)):
        xd, u = _kernel_call(remus100_xdot_kernel, X[i], UI[i], CUR[i])
        assert_close(xd, XDOT[i], f"{kind} row {i} xdot")
        assert_close(u, U[i], f"{kind} row {i} U")


@pytest.mark.parametrize("kind", KINDS)
def test_interpreted_kernel_reproduces_every_reference_row(kind):
    fn = py_func(remus100_xdot_kernel)
    X, UI, CUR, XDOT, U, _ = load(kind)
    for i in range(len(X)):
        xd, u = _kernel_call(fn, X[i], UI[i], CUR[i])
        assert_close(xd, XDOT[i], f"{kind} row {i} xdot")
        assert_close(u, U[i], f"{kind} row {i} U")


@pytest.mark.parametrize("kind", KINDS)
def test_matrix_implementation_reproduces_every_reference_row(kind):
    X, UI, CUR, XDOT, U, _ = load(kind)
    for i in range(len(X)):
        xd, u = remus100_matrix(X[i], UI[i], *CUR[i])
        assert_close(xd, XDOT[i], f"{kind} row {i} xdot")
        assert_close(u, U[i], f"{kind} row {i} U")


@pytest.mark.parametrize("kind", KINDS)
def test_kernel_and_matrix_implementation_agree_to_1e12(kind):
    X, UI, CUR, _, _, _ = load(kind)
    for i in range(len(X)):
        a, _ = _kernel_call(remus100_xdot_kernel, X[i], UI[i], CUR[i])
        b, _ = remus100_matrix(X[i], UI[i], *CUR[i])
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-13)


def test_mss_derivatives_call_forms_of_the_edge_file():
    X, UI, CUR, XDOT, U, nargin = load("edge")
    assert set(nargin) == {2, 4, 5}
    for i in range(len(X)):
        if nargin[i] == 2:
            xd, u = mss_derivatives(X[i], UI[i])
        elif nargin[i] == 4:
            xd, u = mss_derivatives(X[i], UI[i], CUR[i, 0], CUR[i, 1])
        else:
            xd, u = mss_derivatives(X[i], UI[i], *CUR[i])
        assert xd.shape == (12,) and isinstance(u, float)
        assert_close(xd, XDOT[i], f"edge row {i}")
        assert_close(u, U[i], f"edge row {i} U")


def test_mss_derivatives_on_euler_and_quaternion_files():
    for kind in ("euler", "quat"):
        X, UI, CUR, XDOT, U, _ = load(kind)
        for i in range(0, len(X), 7):
            xd, u = mss_derivatives(X[i], UI[i], *CUR[i])
            assert xd.shape == X[i].shape
            assert_close(xd, XDOT[i], f"{kind} row {i}")
            assert_close(u, U[i], f"{kind} row {i} U")


def test_edge_saturation_rows_equal_the_rows_at_the_limit():
    X, UI, CUR, XDOT, _, _ = load("edge")
    # rows 1 and 3 (0-based 0 and 2): delta_r = 0.5 saturates to exactly the +20 deg row
    np.testing.assert_array_equal(XDOT[0], XDOT[2])
    a, _ = mss_derivatives(X[0], UI[0], *CUR[0])
    b, _ = mss_derivatives(X[2], UI[2], *CUR[2])
    np.testing.assert_array_equal(a, b)


def test_object_api_equals_mss_derivatives():
    X, UI, CUR, XDOT, _, _ = load("quat")
    model = Remus100()
    xd, U = model.derivatives(X[3], UI[3], Current(*CUR[3]))
    np.testing.assert_array_equal(xd, mss_derivatives(X[3], UI[3], *CUR[3])[0])
    assert_close(xd, XDOT[3])
    np.testing.assert_array_equal(model.M, P0.M)
    with pytest.raises(ConfigError, match="current"):
        model.derivatives(X[3], UI[3], (1.0, 2.0))
    with pytest.raises(ConfigError, match="current.Vc"):
        model.derivatives(X[3], UI[3], (float("nan"), 0.0, 0.0))


# --------------------------------------------------------------------------- mass matrix
# exact doubles from tests/data/mss/README.md ([~,~,M] = remus100(), MSS 736a3d1)
M_MSS = np.array([
    [32.76381711084337, 0, 0, 0, 0.63801030532713909, 0],
    [0, 62.194120778935854, 0, -0.63801030532713909, 0, 0],
    [0, 0, 62.194120778935854, 0, 0, 0],
    [0, -0.63801030532713909, 0, 0.16539189238402963, 0, 0],
    [0.63801030532713909, 0, 0, 0, 7.8273487154021915, 0],
    [0, 0, 0, 0, 0, 7.814588509295648],
])


def test_mass_matrix_equals_mss_exact_doubles():
    M = P0.M
    np.testing.assert_allclose(M, M_MSS, rtol=2e-16, atol=0)
    assert M[4, 4] == 7.8273487154021915  # the number the MSS pitch autopilot uses
    np.testing.assert_allclose(P0.M_inv @ M, np.eye(6), atol=1e-14)
    assert not M.flags.writeable


def test_derived_quantities_match_the_notes():
    assert P0.m == pytest.approx(31.9005, abs=5e-5)
    assert P0.g_mu == 9.821784864579081
    np.testing.assert_allclose(np.diag(P0.D), [1.6382, 3.1097, 3.1097, 0.6108, 11.2056, 7.8146], atol=5e-5)
    np.testing.assert_allclose(np.diag(P0.M_A), [0.86330, 30.2936, 30.2936, 0.035249, 3.59386, 3.59386],
                               rtol=5e-5)
    assert P0.CD_0 == pytest.approx(0.057039, abs=5e-7)
    assert P0.CL_alpha == pytest.approx(0.2660, abs=5e-5)
    k_sub, k_sup = P0.kappa
    assert k_sub == pytest.approx(0.62 + (1.6 / 0.19 - 5) / 5 * 0.06, rel=1e-15)
    assert k_sup == pytest.approx(0.80 + (1.6 / 0.19 - 5) / 5 * 0.02, rel=1e-15)


# --------------------------------------------------------------------------- cylinder table
def test_embedded_cylinder_table_equals_the_reference_csv():
    df = mss_csv("cylinder_drag.csv")
    cd = df[df.table == "cd"]
    np.testing.assert_array_equal(hydro.CYL_RE, cd.x.to_numpy(float))
    np.testing.assert_array_equal(hydro.CYL_CD, cd.y.to_numpy(float))
    sub = df[df.table == "kappa_subcritical"]
    sup = df[df.table == "kappa_supercritical"]
    np.testing.assert_array_equal(hydro.KAPPA_AR, sub.x.to_numpy(float))
    np.testing.assert_array_equal(hydro.KAPPA_AR, sup.x.to_numpy(float))
    np.testing.assert_array_equal(hydro.KAPPA_SUBCRITICAL, sub.y.to_numpy(float))
    np.testing.assert_array_equal(hydro.KAPPA_SUPERCRITICAL, sup.y.to_numpy(float))


@pytest.mark.parametrize("fn", [hydro.cylinder_cd_kernel, py_func(hydro.cylinder_cd_kernel)])
def test_cylinder_cd_interpolation_and_clamping(fn):
    re, cd = hydro.CYL_RE, hydro.CYL_CD
    assert fn(0.0) == cd[0] and fn(1e3) == cd[0]  # clamped below (no NaN at rest)
    assert fn(1e8) == cd[-1]  # clamped above (U_cf > 3.09 m/s)
    for k in range(len(re)):
        assert fn(re[k]) == pytest.approx(cd[k], rel=1e-15)
    mids = 0.5 * (re[:-1] + re[1:])
    got = np.array([fn(float(r)) for r in mids])
    np.testing.assert_allclose(got, np.interp(mids, re, cd), rtol=1e-14)
    # the drag crisis: ~1.21 below Re 2e5, ~0.28 near 6.4e5
    assert fn(1.9e5) > 1.2 and fn(6.38e5) < 0.29


def test_cylinder_cd2d_switches_kappa_at_re_2e5():
    # U_cf = 0.125 m/s with L = 1.6 m is Re = 2e5: the force is discontinuous there (as MSS)
    below = hydro.cylinder_cd2d(1.6, 0.19, 0.124999, 0.0)
    above = hydro.cylinder_cd2d(1.6, 0.19, 0.125001, 0.0)
    assert above / below == pytest.approx(P0.kappa[1] / P0.kappa[0], rel=1e-4)


# --------------------------------------------------------------------------- validation
def test_mss_derivatives_rejects_bad_input_naming_the_field():
    x = np.zeros(12)
    ui = np.zeros(3)
    with pytest.raises(ConfigError, match=r"^x: .*12 or 13"):
        mss_derivatives(np.zeros(14), ui)
    with pytest.raises(ConfigError, match=r"^x: .*12 or 13"):
        mss_derivatives(np.zeros(6), ui)
    with pytest.raises(ConfigError, match=r"^ui: .*3"):
        mss_derivatives(x, np.zeros(2))
    with pytest.raises(ConfigError, match=r"^x: .*finite"):
        mss_derivatives(np.r_[np.nan, np.zeros(11)], ui)
    with pytest.raises(ConfigError, match=r"^ui: .*finite"):
        mss_derivatives(x, [0.0, np.inf, 0.0])
    for name, args in (("Vc", (np.nan, 0, 0)), ("betaVc", (0, np.inf, 0)), ("w_c", (0, 0, np.nan))):
        with pytest.raises(ConfigError, match=rf"^{name}: "):
            mss_derivatives(x, ui, *args)
    with pytest.raises(ConfigError, match=r"^x: .*singular"):
        mss_derivatives(np.r_[np.zeros(10), math.pi / 2, 0.0], ui)
    with pytest.raises(ConfigError, match=r"^x: .*quaternion"):
        mss_derivatives(np.zeros(13), ui)
    with pytest.raises(ConfigError, match=r"^x: "):
        mss_derivatives("abc", ui)


def test_params_validation_names_the_field():
    for name, value in (("L", -1.0), ("rho", float("nan")), ("T1", 0.0), ("zeta4", -0.1),
                        ("delta_max", 2.0), ("crossflow_strips", 0), ("r_bG", (0.0, 0.0)),
                        ("D_hull", 2.0), ("uniform_density", 1), ("t_prop", 1.0)):
        with pytest.raises(ConfigError, match=rf"^{name}: "):
            Remus100Params(**{name: value})
    with pytest.raises(ConfigError, match=r"^r_bG: "):
        Remus100Params(r_bG=(0.0, 0.0, -0.1))


def test_params_are_frozen_and_documented():
    with pytest.raises(dataclasses.FrozenInstanceError):
        P0.rho = 1000.0  # type: ignore[misc]
    rows = Remus100Params.describe()
    assert len(rows) == len(dataclasses.fields(Remus100Params))
    assert all(unit and source for _, _, unit, _, source in rows)
    P = P0.to_kernel()
    assert P.shape == (P_N,) and P.dtype == np.float64 and np.all(np.isfinite(P))
    P[0] = 123.0  # a copy: the cached vector is not affected
    assert P0.to_kernel()[0] != 123.0
    assert Remus100Params() == P0


# --------------------------------------------------------------------------- quirk flags
X_REF = np.array([1.6, 0.05, -0.04, 0.03, -0.02, 0.05, 12, -7, 20, 0.1, -0.15, 2.0])


def _xd(params, x=X_REF, ui=(0.05, 0.1, 1200.0), cur=(0.3, 1.0, 0.05)):
    return _kernel_call(remus100_xdot_kernel, np.asarray(x, float), np.asarray(ui, float), cur,
                        params.to_kernel())[0]


def test_fix_surge_damping_speed_reduces_surge_damping_at_speed():
    fixed = Remus100Params(fix_surge_damping_speed=True)
    # U_g = sqrt(u + v^2) = 1.27 < sqrt(u^2 + v^2) = 1.60: the fix fades D11 more -> larger u_dot
    a, b = _xd(P0), _xd(fixed)
    assert b[0] > a[0]
    np.testing.assert_array_equal(a[6:], b[6:])
    # the change is M^-1[:, 0] (D11 e^{-3 U_mss} - D11 e^{-3 U_fix}) u_r (surge couples into pitch)
    psi = X_REF[11]
    u_r = X_REF[0] - 0.3 * math.cos(1.0 - psi)
    d11 = P0.D[0, 0]
    expect = P0.M_inv[:, 0] * d11 * (math.exp(-3 * math.sqrt(1.6 + 0.05**2))
                                     - math.exp(-3 * math.sqrt(1.6**2 + 0.05**2))) * u_r
    np.testing.assert_allclose(b[0:6] - a[0:6], expect, rtol=1e-7, atol=1e-15)


def test_surge_damping_is_real_valued_when_u_plus_v2_is_negative():
    x = X_REF.copy()
    x[0], x[1] = -0.5, 0.1  # u + v^2 < 0: MSS goes complex; here U_g = 0 (full D11)
    a = _xd(P0, x)
    assert np.all(np.isfinite(a))
    b, _ = remus100_matrix(x, (0.05, 0.1, 1200.0), 0.3, 1.0, 0.05)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-13)
    # continuity at the boundary u + v^2 = 0
    x0 = x.copy()
    x0[0] = -x0[1] ** 2
    x1 = x0.copy()
    x1[0] += 1e-12
    np.testing.assert_allclose(_xd(P0, x0), _xd(P0, x1), atol=1e-8)


def test_uniform_density_raises_mass_by_1026_over_1025():
    uni = Remus100Params(uniform_density=True)
    assert uni.m / P0.m == pytest.approx(1026 / 1025, rel=1e-14)
    assert np.all(np.diag(uni.M) > np.diag(P0.M))
    assert uni.to_kernel()[63] == 1026.0 and P0.to_kernel()[63] == 1025.0
    # pure cross-flow drag grows in the same ratio
    nu_r = np.array([0.0, 0.3, 0.0, 0.0, 0.0, 0.0])
    assert cross_flow_drag(uni, nu_r)[1] / cross_flow_drag(P0, nu_r)[1] == pytest.approx(1026 / 1025)


def test_stern_plane_nose_up_positive_flips_the_input_convention():
    nose_up = Remus100Params(stern_plane_nose_up_positive=True)
    base = _xd(P0, ui=(0.0, 0.0, 1200.0))
    mss_pos = _xd(P0, ui=(0.0, 0.1, 1200.0))
    assert mss_pos[4] < base[4]  # MSS: delta_s > 0 pitches the nose down
    flipped = _xd(nose_up, ui=(0.0, 0.1, 1200.0))
    assert flipped[4] > base[4]  # corrected: delta_s > 0 pitches the nose up
    np.testing.assert_array_equal(flipped, _xd(P0, ui=(0.0, -0.1, 1200.0)))


def test_pre2024_stern_moment_disagrees_with_the_heave_force():
    old = Remus100Params(stern_plane_moment_pre2024=True)
    base = _xd(P0, ui=(0.0, 0.0, 1200.0))
    a = _xd(P0, ui=(0.0, 0.1, 1200.0))
    b = _xd(old, ui=(0.0, 0.1, 1200.0))
    assert a[4] < base[4] < b[4]
    assert a[2] == b[2]  # same heave force, opposite moment


def test_propeller_relative_speed_lowers_thrust_in_a_head_current():
    rel = Remus100Params(propeller_relative_speed=True)
    x = np.zeros(12)
    x[0] = 1.5  # heading north at 1.5 m/s
    head = (0.5, math.pi, 0.0)  # current flowing south: U_r = 2.0 > U = 1.5
    follow = (0.5, 0.0, 0.0)  # U_r = 1.0 < U
    assert _xd(rel, x, (0, 0, 1200.0), head)[0] < _xd(P0, x, (0, 0, 1200.0), head)[0]
    assert _xd(rel, x, (0, 0, 1200.0), follow)[0] > _xd(P0, x, (0, 0, 1200.0), follow)[0]
    np.testing.assert_array_equal(_xd(rel, x, (0, 0, 1200.0), (0, 0, 0)), _xd(P0, x, (0, 0, 1200.0), (0, 0, 0)))


def test_munk_moments_option_adds_the_destabilising_pitch_moment():
    munk = Remus100Params(munk_moments=True)
    x = np.zeros(12)
    x[0], x[2] = 1.5, 0.1  # u_r, w_r > 0
    a = _xd(P0, x, (0, 0, 1000.0), (0, 0, 0))
    b = _xd(munk, x, (0, 0, 1000.0), (0, 0, 0))
    # Munk moment (A33 - A11) u_r w_r > 0 turns the nose further into the cross flow
    assert b[4] > a[4]


def test_crossflow_midpoints_remove_the_5_percent_overcount():
    mid = Remus100Params(crossflow_midpoints=True)
    nu_r = np.array([0.0, 0.3, 0.0, 0.0, 0.0, 0.0])
    assert cross_flow_drag(mid, nu_r)[1] / cross_flow_drag(P0, nu_r)[1] == pytest.approx(20 / 21, rel=1e-12)


ALL_FLAGS = Remus100Params(fix_surge_damping_speed=True, uniform_density=True, stern_plane_nose_up_positive=True,
                           stern_plane_moment_pre2024=True, propeller_relative_speed=True, munk_moments=True,
                           crossflow_midpoints=True)


@pytest.mark.parametrize("params", [P0, ALL_FLAGS], ids=["mss", "all-flags"])
def test_kernel_and_matrix_agree_with_flags(params):
    X, UI, CUR, _, _, _ = load("euler")
    for i in range(0, len(X), 5):
        a = _xd(params, X[i], UI[i], tuple(CUR[i]))
        b, _ = remus100_matrix(X[i], UI[i], *CUR[i], params=params)
        np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-12)


# --------------------------------------------------------------------------- properties
finite = st.floats(-1.0, 1.0, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(
    nu=st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3),
    rates=st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3),
    ang=st.lists(st.floats(-1.2, 1.2), min_size=2, max_size=2),
    psi=st.floats(-4.0, 4.0),
    ui=st.tuples(st.floats(-0.6, 0.6), st.floats(-0.6, 0.6), st.floats(-2000.0, 2000.0)),
    cur=st.tuples(st.floats(0.0, 2.0), st.floats(-4.0, 4.0), st.floats(-0.5, 0.5)),
)
def test_property_kernel_equals_matrix_form_anywhere(nu, rates, ang, psi, ui, cur):
    x = np.array([*nu, *rates, 1.0, 2.0, 3.0, ang[0], ang[1], psi])
    a = _xd(P0, x, ui, cur)
    b, _ = remus100_matrix(x, ui, *cur)
    assert np.all(np.isfinite(a))
    np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-10)


@settings(max_examples=40, deadline=None)
@given(shift=st.floats(-3.0, 3.0), psi=st.floats(-3.0, 3.0), beta=st.floats(-3.0, 3.0))
def test_property_yaw_symmetry(shift, psi, beta):
    """Rotating heading and current direction together leaves nu_dot unchanged, rotates p_dot."""
    x = X_REF.copy()
    x[11] = psi
    x2 = x.copy()
    x2[11] = psi + shift
    a = _xd(P0, x, cur=(0.4, beta, 0.05))
    b = _xd(P0, x2, cur=(0.4, beta + shift, 0.05))
    np.testing.assert_allclose(b[0:6], a[0:6], rtol=1e-9, atol=1e-12)
    c, s = math.cos(shift), math.sin(shift)
    np.testing.assert_allclose(b[6:8], [c * a[6] - s * a[7], s * a[6] + c * a[7]], atol=1e-12)
    np.testing.assert_allclose(b[8:], a[8:], atol=1e-12)


def test_quaternion_and_euler_forms_agree_on_the_same_attitude():
    Xe, UIe, CURe, _, _, _ = load("euler")
    Xq, UIq, CURq, _, _, _ = load("quat")
    for i in range(0, len(Xe), 10):
        a, _ = mss_derivatives(Xe[i], UIe[i], *CURe[i])
        b, _ = mss_derivatives(Xq[i], UIq[i], *CURq[i])
        np.testing.assert_allclose(b[0:9], a[0:9], rtol=1e-9, atol=1e-11)


def test_kernel_is_compiled_when_numba_is_available():
    assert HAVE_NUMBA == hasattr(remus100_xdot_kernel, "py_func")
