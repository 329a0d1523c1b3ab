"""FxTLOS, AFxTLOS, TVLD-AFxTLOS: equations, params, presets, invariances, compiled == interpreted."""

import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvguide.core.errors import ConfigError
from auvguide.core.jit import py_func
from auvguide.guidance import GuidanceState, get_law
from auvguide.guidance.base import DIAG_N, STATE_N
from auvguide.guidance.fxtlos import (
    THETA_D_MAX,
    AFxTLOSParams,
    FxTLOSParams,
    TVLDAFxTLOSParams,
    ceil_kernel,
    ceil_mu,
    paper_preset,
    sig_kernel,
    tvld_afxtlos_field_params,
)
from auvguide.paths.segment import Segment

FXT = get_law("fxtlos")
AFXT = get_law("afxtlos")
TVLD = get_law("tvld-afxtlos")
SEG = Segment(start=[0, 0, 0], end=[100, 0, 0])


def hand_ceil(z, mu):
    a = abs(z)
    return math.copysign(a ** (1 + 1 / mu) + a + a ** (1 - 1 / mu), z) if z else 0.0


# --- the fixed-time function -------------------------------------------------------------------


def test_ceil_values_and_oddness():
    assert ceil_kernel(4.0, 2.0) == pytest.approx(8.0 + 4.0 + 2.0)
    assert ceil_kernel(-4.0, 2.0) == pytest.approx(-14.0)
    assert ceil_kernel(0.0, 2.0) == 0.0
    assert ceil_kernel(1.0, 3.0) == pytest.approx(3.0)
    assert sig_kernel(-8.0, 1.0 / 3.0) == pytest.approx(-2.0)
    z = np.linspace(-50, 50, 201)
    np.testing.assert_allclose(ceil_mu(z, 2.5), [ceil_kernel(float(v), 2.5) for v in z], rtol=1e-14)
    np.testing.assert_allclose(ceil_mu(-z, 2.5), -ceil_mu(z, 2.5))
    # strictly increasing, infinite slope at 0 (the fixed-time term sig^(1-1/mu))
    assert np.all(np.diff(ceil_mu(z, 2.0)) > 0)
    assert ceil_kernel(1e-8, 2.0) / 1e-8 > 1e3


# --- commands ----------------------------------------------------------------------------------


def test_fxtlos_command_matches_equations():
    p = FxTLOSParams()
    seg = Segment(start=[10, -5, 3], end=[110, 95, -17])
    pos = np.array([40.0, 10.0, 0.0])
    alpha, beta = 0.04, -0.12
    cmd, diag, nxt = FXT.step(p, GuidanceState(), seg, pos, 0.1, crab=(alpha, beta))
    x_e, y_e, z_e = seg.track_errors(pos)
    psi = seg.pi_h - beta + math.atan(-1.0 * hand_ceil(y_e, 2.0) / 20.0)
    theta = seg.pi_v + alpha + math.atan(1.0 * hand_ceil(z_e, 2.0) / 20.0)
    assert cmd.psi_d == pytest.approx((psi + math.pi) % (2 * math.pi) - math.pi, abs=1e-14)
    assert cmd.theta_d == pytest.approx(theta, abs=1e-14)
    assert diag.alpha_hat == alpha and diag.beta_hat == beta
    assert (diag.Delta_h, diag.Delta_v) == (20.0, 20.0)
    assert diag.aux == pytest.approx(abs(y_e) + abs(z_e))  # V_1 of Appendix A
    assert nxt == GuidanceState()


def test_fxtlos_hand_numbers():
    # y_e = 5: ceil = 5^1.5 + 5 + 5^0.5 = 18.4164; psi_d = -0.1 + atan(-18.4164/20)
    cmd, diag, _ = FXT.step(FxTLOSParams(), GuidanceState(), SEG, [10, 5, -3], 0.1, crab=(0.05, 0.1))
    assert cmd.psi_d == pytest.approx(-0.1 - math.atan(18.416407864998739 / 20), abs=1e-12)
    assert cmd.theta_d == pytest.approx(0.05 - math.atan((3 ** 1.5 + 3 + 3 ** 0.5) / 20), abs=1e-12)


def test_on_path_command_is_path_angle_minus_crab():
    seg = Segment(start=[0, 0, 0], end=[100, 100, -30])
    for law, kw in ((FXT, {"crab": (0.03, 0.2)}), (AFXT, {}), (TVLD, {})):
        p = law.default_params()
        state = GuidanceState(alpha_hat=0.03, beta_hat=0.2)
        # exactly on the path (at its start): a rounding-level error would show, since the fixed-time
        # term sig^(1/2) has infinite slope at 0 (1e-14 m of y_e moves psi_d by 5e-9 rad)
        cmd, diag, nxt = law.step(p, state, seg, seg.start, 0.1, **kw)
        assert cmd.psi_d == pytest.approx(seg.pi_h - 0.2, abs=1e-12)
        assert cmd.theta_d == pytest.approx(seg.pi_v + 0.03, abs=1e-12)
        if law is not FXT:
            assert (nxt.alpha_hat, nxt.beta_hat) == pytest.approx((0.03, 0.2), abs=1e-15)  # zero error: no update


def test_fxtlos_needs_crab():
    with pytest.raises(ConfigError) as exc:
        FXT.step(FxTLOSParams(), GuidanceState(), SEG, [0, 1, 0], 0.1)
    assert exc.value.field == "crab"
    assert FXT.needs_crab and not AFXT.needs_crab and not TVLD.needs_crab


def test_afxtlos_uses_pre_update_estimates_and_euler_update():
    p = AFxTLOSParams(gamma_h=0.01, gamma_v=0.02)
    s = GuidanceState(alpha_hat=0.02, beta_hat=-0.05, y_int=7.0, z_int=-2.0)
    pos = [30.0, 4.0, -2.5]
    dt = 0.2
    cmd, diag, nxt = AFXT.step(p, s, SEG, pos, dt)
    ref, _, _ = FXT.step(FxTLOSParams(), GuidanceState(), SEG, pos, dt, crab=(0.02, -0.05))
    assert cmd == ref  # the command uses the estimates before this step's update
    assert (diag.alpha_hat, diag.beta_hat) == (0.02, -0.05)
    tau_h = hand_ceil(4.0, 2.0)
    tau_v = hand_ceil(-2.5, 2.0)
    beta_next = -0.05 + dt * 0.01 * 20 / math.sqrt(400 + tau_h**2) * tau_h
    alpha_next = 0.02 + dt * 0.02 * 20 / math.sqrt(400 + tau_v**2) * tau_v
    assert nxt.beta_hat == pytest.approx(beta_next, abs=1e-15)
    assert nxt.alpha_hat == pytest.approx(alpha_next, abs=1e-15)
    assert (nxt.y_int, nxt.z_int) == (7.0, -2.0)  # untouched
    assert diag.aux == 0.0


def test_afxtlos_adaptation_signs():
    # vehicle to starboard (y_e > 0) => beta_hat grows; below the path (z_e > 0) => alpha_hat grows
    _, _, nxt = AFXT.step(AFxTLOSParams(), GuidanceState(), SEG, [0, 3, 2], 0.1)
    assert nxt.beta_hat > 0 and nxt.alpha_hat > 0


def test_afxtlos_with_gamma_zero_is_fxtlos_with_frozen_crab():
    p = AFxTLOSParams(gamma_h=0.0, gamma_v=0.0, alpha_hat0=0.03, beta_hat0=0.1)
    s = AFXT.initial_state(p)
    assert (s.alpha_hat, s.beta_hat) == (0.03, 0.1)
    rng = np.random.default_rng(3)
    for pos in rng.normal(0, 40, (20, 3)):
        a = AFXT.step(p, s, SEG, pos, 0.1)
        b = FXT.step(FxTLOSParams(), GuidanceState(), SEG, pos, 0.1, crab=(0.03, 0.1))
        assert a[0] == b[0]
        assert a[2] == s


def test_projection_activity_code():
    p = AFxTLOSParams()
    M = p.M_alpha
    s = GuidanceState(alpha_hat=M + 0.001, beta_hat=-(M + 0.001))
    # z_e > 0 pushes alpha_hat outward; y_e < 0 pushes beta_hat outward
    _, diag, nxt = AFXT.step(p, s, SEG, [0, -2, 2], 0.1)
    assert diag.aux == 3.0
    assert M < nxt.alpha_hat < M + p.epsilon and -(M + p.epsilon) < nxt.beta_hat < -M
    _, diag, _ = AFXT.step(p, s, SEG, [0, 2, -2], 0.1)  # both inward
    assert diag.aux == 0.0


def test_tvld_lookahead_and_equivalence_with_afxtlos():
    p = TVLDAFxTLOSParams()
    _, diag, _ = TVLD.step(p, GuidanceState(), SEG, [0, 0, 0], 0.1)
    assert (diag.Delta_h, diag.Delta_v) == (30.0, 30.0)
    _, diag, _ = TVLD.step(p, GuidanceState(), SEG, [0, 50, -50], 0.1)
    assert (diag.Delta_h, diag.Delta_v) == pytest.approx((10.0, 10.0), abs=1e-12)
    y, z = 0.7, -1.3
    _, diag, nxt = TVLD.step(p, GuidanceState(0.01, 0.02), SEG, [5, y, z], 0.1)
    dh = 20 * math.exp(-y * y) + 10
    dv = 20 * math.exp(-z * z) + 10
    assert (diag.Delta_h, diag.Delta_v) == pytest.approx((dh, dv), abs=1e-13)
    # with the look-ahead of this step frozen into AFxTLOS the step (command and update) is identical
    a = AFXT.step(AFxTLOSParams(Delta_h=dh, Delta_v=dv), GuidanceState(0.01, 0.02), SEG, [5, y, z], 0.1)
    assert a[0].psi_d == pytest.approx(TVLD.step(p, GuidanceState(0.01, 0.02), SEG, [5, y, z], 0.1)[0].psi_d, abs=1e-14)
    assert a[2].alpha_hat == pytest.approx(nxt.alpha_hat, abs=1e-15)
    assert a[2].beta_hat == pytest.approx(nxt.beta_hat, abs=1e-15)


def test_huge_errors_stay_finite():
    for law, kw in ((FXT, {"crab": (0.0, 0.0)}), (AFXT, {}), (TVLD, {})):
        cmd, diag, nxt = law.step(law.default_params(), GuidanceState(), SEG, [0, 1e150, -1e150], 0.1, **kw)
        assert cmd.psi_d == pytest.approx(-math.pi / 2, abs=1e-9)  # far to starboard: turn to port
        assert cmd.theta_d == -THETA_D_MAX  # far above the path: nose down, clamped inside (-pi/2, pi/2)
        assert all(math.isfinite(v) for v in nxt.to_kernel())


# --- params ------------------------------------------------------------------------------------


def test_defaults_are_the_simulation_table():
    assert FxTLOSParams().to_kernel().tolist() == [20.0, 20.0, 1.0, 1.0, 2.0]
    a = AFxTLOSParams()
    assert (a.Delta_h, a.Delta_v, a.gamma_h, a.gamma_v, a.k1, a.k2, a.mu) == (20, 20, 0.002, 0.002, 1, 1, 2)
    assert a.M_alpha == pytest.approx(math.radians(20)) and a.epsilon == pytest.approx(math.radians(1))
    t = TVLDAFxTLOSParams()
    assert (t.Delta_h_max, t.Delta_h_min, t.Delta_v_max, t.Delta_v_min, t.k_Delta_y, t.k_Delta_z) == (30, 10, 30, 10, 1, 1)
    assert len(a.to_kernel()) == 10 and len(t.to_kernel()) == 14


def test_field_presets():
    assert paper_preset("fxtlos", "field") == FxTLOSParams(Delta_h=30.0, Delta_v=30.0)
    assert paper_preset("afxtlos", "field").Delta_h == 30.0
    f = tvld_afxtlos_field_params()
    assert (f.Delta_h_max, f.Delta_h_min, f.Delta_v_max, f.Delta_v_min) == (50.0, 30.0, 50.0, 30.0)
    assert paper_preset("tvld-afxtlos") == TVLDAFxTLOSParams()
    assert paper_preset("afxtlos", "field", gamma_h=0.001).gamma_h == 0.001
    with pytest.raises(ConfigError) as exc:
        paper_preset("alos", "field")
    assert exc.value.field == "preset"


@pytest.mark.parametrize(
    "cls, kwargs, field",
    [
        (FxTLOSParams, {"mu": 1.0}, "mu"),
        (FxTLOSParams, {"mu": 0.5}, "mu"),
        (FxTLOSParams, {"Delta_h": 0.0}, "Delta_h"),
        (FxTLOSParams, {"k2": -1.0}, "k2"),
        (FxTLOSParams, {"k1": True}, "k1"),
        (AFxTLOSParams, {"gamma_v": -0.1}, "gamma_v"),
        (AFxTLOSParams, {"M_beta": 2.0}, "M_beta"),
        (AFxTLOSParams, {"epsilon": 0.0}, "epsilon"),
        (AFxTLOSParams, {"alpha_hat0": 0.5}, "alpha_hat0"),
        (TVLDAFxTLOSParams, {"Delta_h_min": 40.0}, "Delta_h_min"),
        (TVLDAFxTLOSParams, {"k_Delta_z": -1.0}, "k_Delta_z"),
        (TVLDAFxTLOSParams, {"beta_hat0": -1.0}, "beta_hat0"),
    ],
)
def test_params_validation_names_the_field(cls, kwargs, field):
    with pytest.raises(ConfigError) as exc:
        cls(**kwargs)
    assert exc.value.field == field


# --- invariances (hypothesis) ------------------------------------------------------------------

coord = st.floats(-500, 500, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(
    start=st.tuples(coord, coord, coord),
    d=st.tuples(st.floats(-300, 300), st.floats(-300, 300), st.floats(-100, 100)),
    rel=st.tuples(coord, coord, coord),
    shift=st.tuples(coord, coord, coord),
    rot=st.floats(-math.pi, math.pi),
    law_name=st.sampled_from(["fxtlos", "afxtlos", "tvld-afxtlos"]),
)
def test_translation_and_rotation_invariance(start, d, rel, shift, rot, law_name):
    if math.hypot(d[0], d[1]) < 1.0:
        return
    law = get_law(law_name)
    p = law.default_params()
    s = GuidanceState(alpha_hat=0.02, beta_hat=-0.04)
    kw = {"crab": (0.02, -0.04)} if law.needs_crab else {}
    a = np.array(start)
    b = a + np.array(d)
    pos = a + np.array(rel)
    cmd0, diag0, nxt0 = law.step(p, s, Segment(a, b), pos, 0.1, **kw)
    # Tolerance: moving the problem changes the track errors by rounding (~1e-13 m here), and the
    # fixed-time term sig^(1/2) turns an error change d into k sqrt(d) / Delta rad near e = 0
    # (1e-13 m -> 1.6e-8 rad). Away from e = 0 the agreement is ~1e-12.
    tol = 1e-6
    t = np.array(shift)
    cmd1, diag1, nxt1 = law.step(p, s, Segment(a + t, b + t), pos + t, 0.1, **kw)
    np.testing.assert_allclose([diag1.y_e, diag1.z_e], [diag0.y_e, diag0.z_e], atol=1e-9)
    assert abs((cmd1.psi_d - cmd0.psi_d + math.pi) % (2 * math.pi) - math.pi) < tol
    assert cmd1.theta_d == pytest.approx(cmd0.theta_d, abs=tol)
    np.testing.assert_allclose(nxt1.to_kernel(), nxt0.to_kernel(), atol=1e-9)
    c, sn = math.cos(rot), math.sin(rot)
    R = np.array([[c, -sn, 0], [sn, c, 0], [0, 0, 1]])
    cmd2, diag2, nxt2 = law.step(p, s, Segment(R @ a, R @ b), R @ pos, 0.1, **kw)
    dpsi = (cmd2.psi_d - cmd0.psi_d - rot + math.pi) % (2 * math.pi) - math.pi
    assert abs(dpsi) < tol
    assert cmd2.theta_d == pytest.approx(cmd0.theta_d, abs=tol)
    np.testing.assert_allclose([diag2.y_e, diag2.z_e], [diag0.y_e, diag0.z_e], atol=1e-8)


# --- compiled and interpreted ------------------------------------------------------------------


def test_python_functions_equal_compiled_kernels():
    rng = np.random.default_rng(11)
    seg = Segment(start=[0, 0, 0], end=[80, 60, -25]).to_kernel()
    for law in (FXT, AFXT, TVLD):
        p = law.default_params().to_kernel()
        for pos in rng.normal(0, 30, (25, 3)):
            s = np.array([0.05, -0.1, 0.0, 0.0])
            crab = np.array([0.05, -0.1])
            outs = []
            for fn in (law.kernel, py_func(law.kernel)):
                s_next, diag = np.empty(STATE_N), np.empty(DIAG_N)
                cmd = fn(p, s, seg, pos, crab, 0.1, s_next, diag)
                outs.append((tuple(cmd), s_next.copy(), diag.copy()))
            np.testing.assert_allclose(outs[0][0], outs[1][0], rtol=0, atol=1e-15)
            np.testing.assert_allclose(outs[0][1], outs[1][1], rtol=0, atol=1e-15)
            np.testing.assert_allclose(outs[0][2], outs[1][2], rtol=0, atol=1e-12)


def test_no_jit_subprocess_matches_compiled():
    """The whole source (laws + kinematic loop) runs interpreted with AUVGUIDE_NO_JIT=1 and gives the same run."""
    code = textwrap.dedent(
        """
        import numpy as np
        from auvguide.core.jit import HAVE_NUMBA
        from auvguide.sim.kinematic import simulate
        assert not HAVE_NUMBA
        out = []
        for law in ("fxtlos", "afxtlos", "tvld-afxtlos"):
            r = simulate(law, [[0, 0, 0], [60, 0, 0], [60, 60, -10]], duration=60.0, p0=(0, 8, -3),
                         alpha=0.03, beta=0.08, crab="exact" if law == "fxtlos" else None, T_psi=0.5)
            out.append(np.column_stack([r["x"], r["y"], r["z"], r["psi_d"], r["beta_hat"]]))
        np.save(OUT, np.stack(out))
        """
    )
    import tempfile

    from auvguide.sim.kinematic import simulate

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "nojit.npy")
        env = dict(os.environ, AUVGUIDE_NO_JIT="1")
        subprocess.run([sys.executable, "-c", f"OUT = {path!r}\n" + code], check=True, env=env, timeout=120)
        interp = np.load(path)
    for i, law in enumerate(("fxtlos", "afxtlos", "tvld-afxtlos")):
        r = simulate(law, [[0, 0, 0], [60, 0, 0], [60, 60, -10]], duration=60.0, p0=(0, 8, -3),
                     alpha=0.03, beta=0.08, crab="exact" if law == "fxtlos" else None, T_psi=0.5)
        comp = np.column_stack([r["x"], r["y"], r["z"], r["psi_d"], r["beta_hat"]])
        np.testing.assert_allclose(comp, interp[i], rtol=0, atol=1e-9)
