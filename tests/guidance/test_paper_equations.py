"""Every law against an independent formula written from the published equations, with random gains.

The oracle below is written from the paper (Section "Preliminaries", eqs. (14), (17)-(18) for the path
frame; the notation ``⌈z, mu⌋`` of Section "Notations"; eqs. (23)-(24) FxTLOS, (25)-(26) adaptation,
(27) projection, (28)-(29) AFxTLOS, (35)-(36) TVLD look-ahead) and, for the baselines, from their
sources (ALOS: Fossen & Aguiar 2024, with the paper's projection; LOS: Fossen 2021 eq. (12.79);
ILOS: Borhaug, Pavlov & Pettersen 2008 as MSS ``ILOSpsi.m``, K_p = 1/Delta). It shares no code with
``auvguide.guidance``: not the error computation, not ``ceil``, not the projection.

The gains are drawn at random far from the defaults (k1 != k2, mu != 2, Delta_h != Delta_v, large
adaptation gains), so that a swapped gain, a dropped factor or a wrong sign changes the numbers.
Discretisation, as documented for every adaptive law: the command of a step uses the estimates held
before the step, the next state is one forward-Euler step of the adaptation law.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvguide.guidance import GuidanceState, get_law
from auvguide.paths.segment import Segment

N_CASES = 150
THETA_MAX = 0.5 * math.pi - 1e-6  # documented clamp of theta_d (never reached by these cases' bulk)


# ------------------------------------------------------------------ the oracle (from the equations)

def path_frame(p0, p1, p):
    """eqs. (14), (17)-(18): azimuth pi_h, elevation pi_v and eta_e = J_Y^T J_Z^T (eta - eta_n)."""
    dx, dy, dz = (p1[i] - p0[i] for i in range(3))
    pi_h = math.atan2(dy, dx)
    pi_v = math.atan2(-dz, math.sqrt(dx * dx + dy * dy))
    ch, sh, cv, sv = math.cos(pi_h), math.sin(pi_h), math.cos(pi_v), math.sin(pi_v)
    J_Z = [[ch, -sh, 0.0], [sh, ch, 0.0], [0.0, 0.0, 1.0]]
    J_Y = [[cv, 0.0, sv], [0.0, 1.0, 0.0], [-sv, 0.0, cv]]
    d = [p[i] - p0[i] for i in range(3)]
    a = [sum(J_Z[r][c] * d[r] for r in range(3)) for c in range(3)]  # J_Z^T d
    e = [sum(J_Y[r][c] * a[r] for r in range(3)) for c in range(3)]  # J_Y^T (J_Z^T d)
    return pi_h, pi_v, e[0], e[1], e[2]


def sgn(x):
    return (x > 0) - (x < 0)


def sig(x, y):
    """sig^x(y) = |y|^x sign(y)."""
    return abs(y) ** x * sgn(y)


def lceil(z, mu):
    """⌈z, mu⌋ = sig^(1+1/mu)(z) + sig(z) + sig^(1-1/mu)(z), with sig(z) = sig^1(z)."""
    return sig(1 + 1 / mu, z) + sig(1.0, z) + sig(1 - 1 / mu, z)


def proj(v, tau, M, eps):
    """eq. (27): (1 - c) tau if |v| > M and v tau > 0, else tau; c = min((v^2 - M^2)/(Mhat^2 - M^2), 1)."""
    if abs(v) > M and v * tau > 0:
        Mh = M + eps
        return (1 - min((v * v - M * M) / (Mh * Mh - M * M), 1.0)) * tau
    return tau


def wrapped_diff(a, b):
    return (a - b + math.pi) % (2 * math.pi) - math.pi


def clamp(theta):
    return max(-THETA_MAX, min(THETA_MAX, theta))


def oracle_fxt(P, alpha, beta, pi_h, pi_v, Ye, Ze, Dh, Dv):
    """eqs. (23)-(24) / (28)-(29) with the crab angles or their estimates."""
    psi = pi_h - beta + math.atan(-P["k1"] * lceil(Ye, P["mu"]) / Dh)
    theta = pi_v + alpha + math.atan(P["k2"] * lceil(Ze, P["mu"]) / Dv)
    return psi, clamp(theta)


def oracle_adapt(P, a_hat, b_hat, Ye, Ze, Dh, Dv, dt):
    """eqs. (25)-(26), (27), one forward-Euler step of length dt."""
    tau_v = P["k2"] * lceil(Ze, P["mu"])
    tau_h = P["k1"] * lceil(Ye, P["mu"])
    da = P["gamma_v"] * Dv / math.sqrt(Dv ** 2 + tau_v ** 2) * proj(a_hat, tau_v, P["M_alpha"], P["epsilon"])
    db = P["gamma_h"] * Dh / math.sqrt(Dh ** 2 + tau_h ** 2) * proj(b_hat, tau_h, P["M_beta"], P["epsilon"])
    return a_hat + dt * da, b_hat + dt * db


def tvld(e, dmax, dmin, k):
    """eqs. (35)-(36)."""
    return (dmax - dmin) * math.exp(-k * e * e) + dmin


# ------------------------------------------------------------------ random cases

def random_case(rng):
    p0 = rng.uniform(-200, 200, 3)
    L = rng.uniform(30, 300)
    az = rng.uniform(-math.pi, math.pi)
    el = rng.uniform(-0.5, 0.5)
    p1 = p0 + L * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), -math.sin(el)])
    s = rng.uniform(-0.2, 1.2)
    off = rng.normal(0.0, 1.0, 3) * rng.choice([0.3, 3.0, 15.0])
    p = p0 + s * (p1 - p0) + off
    dt = float(rng.choice([0.02, 0.05, 0.1, 0.2]))
    return [float(v) for v in p0], [float(v) for v in p1], [float(v) for v in p], dt


def random_fxt_gains(rng, adaptive=True):
    g = dict(k1=rng.uniform(0.2, 3.0), k2=rng.uniform(0.2, 3.0), mu=rng.uniform(1.1, 6.0))
    while abs(g["k1"] - g["k2"]) < 0.3:
        g["k2"] = rng.uniform(0.2, 3.0)
    if adaptive:
        g.update(gamma_h=rng.uniform(0.01, 0.3), gamma_v=rng.uniform(0.01, 0.3),
                 M_alpha=rng.uniform(0.1, 0.5), M_beta=rng.uniform(0.1, 0.5), epsilon=rng.uniform(0.005, 0.05))
        while abs(g["gamma_h"] - g["gamma_v"]) < 0.03:
            g["gamma_v"] = rng.uniform(0.01, 0.3)
    return {k: float(v) for k, v in g.items()}


def random_estimates(rng, P):
    """Estimates inside, near and just past the projection bounds (so the projection acts sometimes)."""
    a = float(rng.uniform(-1, 1) * P["M_alpha"] * rng.choice([0.5, 1.02, 1.0 + 0.5 * P["epsilon"] / P["M_alpha"]]))
    b = float(rng.uniform(-1, 1) * P["M_beta"] * rng.choice([0.5, 1.02, 1.0 + 0.5 * P["epsilon"] / P["M_beta"]]))
    return a, b


def _check_errors(diag, pi_h, pi_v, Xe, Ye, Ze):
    assert diag.x_e == pytest.approx(Xe, abs=1e-9)
    assert diag.y_e == pytest.approx(Ye, abs=1e-9)
    assert diag.z_e == pytest.approx(Ze, abs=1e-9)


def _check_cmd(cmd, psi, theta):
    assert abs(wrapped_diff(cmd.psi_d, psi)) < 1e-9, (cmd.psi_d, psi)
    assert -math.pi <= cmd.psi_d < math.pi
    assert cmd.theta_d == pytest.approx(theta, abs=1e-9)


# ------------------------------------------------------------------ the tests

def test_fxtlos_eqs_23_24():
    rng = np.random.default_rng(101)
    law = get_law("fxtlos")
    for _ in range(N_CASES):
        p0, p1, p, dt = random_case(rng)
        g = random_fxt_gains(rng, adaptive=False)
        Dh, Dv = float(rng.uniform(3, 60)), float(rng.uniform(3, 60))
        params = law.default_params(Delta_h=Dh, Delta_v=Dv, **g)
        alpha, beta = float(rng.uniform(-0.4, 0.4)), float(rng.uniform(-0.4, 0.4))
        state = law.initial_state(params)
        cmd, diag, nxt = law.step(params, state, Segment(p0, p1), p_ned=p, dt=dt, crab=(alpha, beta))
        pi_h, pi_v, Xe, Ye, Ze = path_frame(p0, p1, p)
        _check_errors(diag, pi_h, pi_v, Xe, Ye, Ze)
        _check_cmd(cmd, *oracle_fxt(g, alpha, beta, pi_h, pi_v, Ye, Ze, Dh, Dv))
        assert diag.alpha_hat == alpha and diag.beta_hat == beta
        assert nxt == state  # FxTLOS holds no estimates


@pytest.mark.parametrize("name", ["afxtlos", "tvld-afxtlos"])
def test_afxtlos_and_tvld_eqs_25_to_29_35_36_over_several_steps(name):
    rng = np.random.default_rng(202 if name == "afxtlos" else 303)
    law = get_law(name)
    n_proj = 0
    for _ in range(N_CASES):
        g = random_fxt_gains(rng)
        if name == "afxtlos":
            look = dict(Delta_h=float(rng.uniform(3, 60)), Delta_v=float(rng.uniform(3, 60)))
        else:
            hmin, vmin = float(rng.uniform(2, 15)), float(rng.uniform(2, 15))
            look = dict(Delta_h_min=hmin, Delta_h_max=hmin + float(rng.uniform(5, 40)),
                        Delta_v_min=vmin, Delta_v_max=vmin + float(rng.uniform(5, 40)),
                        k_Delta_y=float(rng.uniform(0.01, 2.0)), k_Delta_z=float(rng.uniform(0.01, 2.0)))
        params = law.default_params(**g, **look)
        a_hat, b_hat = random_estimates(rng, g)
        state = GuidanceState(alpha_hat=a_hat, beta_hat=b_hat)
        p0, p1, p, dt = random_case(rng)
        for _step in range(3):  # the estimates propagate from step to step
            cmd, diag, state = law.step(params, state, Segment(p0, p1), p_ned=p, dt=dt)
            pi_h, pi_v, Xe, Ye, Ze = path_frame(p0, p1, p)
            if name == "afxtlos":
                Dh, Dv = look["Delta_h"], look["Delta_v"]
            else:
                Dh = tvld(Ye, look["Delta_h_max"], look["Delta_h_min"], look["k_Delta_y"])
                Dv = tvld(Ze, look["Delta_v_max"], look["Delta_v_min"], look["k_Delta_z"])
            _check_errors(diag, pi_h, pi_v, Xe, Ye, Ze)
            assert diag.Delta_h == pytest.approx(Dh, rel=1e-12) and diag.Delta_v == pytest.approx(Dv, rel=1e-12)
            _check_cmd(cmd, *oracle_fxt(g, a_hat, b_hat, pi_h, pi_v, Ye, Ze, Dh, Dv))
            assert diag.alpha_hat == pytest.approx(a_hat, abs=1e-15) and diag.beta_hat == pytest.approx(b_hat, abs=1e-15)
            a_next, b_next = oracle_adapt(g, a_hat, b_hat, Ye, Ze, Dh, Dv, dt)
            if (abs(a_hat) > g["M_alpha"] and a_hat * Ze > 0) or (abs(b_hat) > g["M_beta"] and b_hat * Ye > 0):
                n_proj += 1
            assert state.alpha_hat == pytest.approx(a_next, rel=1e-9, abs=1e-13)
            assert state.beta_hat == pytest.approx(b_next, rel=1e-9, abs=1e-13)
            a_hat, b_hat = a_next, b_next
            p = [p[i] + float(rng.normal(0, 1.0)) for i in range(3)]
    assert n_proj > 20  # the projection branch was exercised, not only the free adaptation


def test_alos_fossen_aguiar_2024_with_projection():
    rng = np.random.default_rng(404)
    law = get_law("alos")
    for _ in range(N_CASES):
        Dh, Dv = float(rng.uniform(3, 60)), float(rng.uniform(3, 60))
        gh, gv = float(rng.uniform(0.01, 0.3)), float(rng.uniform(0.01, 0.3))
        M, eps = float(rng.uniform(0.1, 0.5)), float(rng.uniform(0.005, 0.05))
        params = law.default_params(Delta_h=Dh, Delta_v=Dv, gamma_h=gh, gamma_v=gv, M_theta=M, epsilon=eps)
        a_hat, b_hat = random_estimates(rng, dict(M_alpha=M, M_beta=M, epsilon=eps))
        state = GuidanceState(alpha_hat=a_hat, beta_hat=b_hat)
        p0, p1, p, dt = random_case(rng)
        cmd, diag, nxt = law.step(params, state, Segment(p0, p1), p_ned=p, dt=dt)
        pi_h, pi_v, Xe, Ye, Ze = path_frame(p0, p1, p)
        _check_errors(diag, pi_h, pi_v, Xe, Ye, Ze)
        _check_cmd(cmd, pi_h - b_hat - math.atan(Ye / Dh), clamp(pi_v + a_hat + math.atan(Ze / Dv)))
        a_next = a_hat + dt * gv * Dv / math.sqrt(Dv ** 2 + Ze ** 2) * proj(a_hat, Ze, M, eps)
        b_next = b_hat + dt * gh * Dh / math.sqrt(Dh ** 2 + Ye ** 2) * proj(b_hat, Ye, M, eps)
        assert nxt.alpha_hat == pytest.approx(a_next, rel=1e-9, abs=1e-13)
        assert nxt.beta_hat == pytest.approx(b_next, rel=1e-9, abs=1e-13)


def test_los_fossen_2021():
    rng = np.random.default_rng(505)
    law = get_law("los")
    for _ in range(N_CASES):
        Dh, Dv = float(rng.uniform(3, 60)), float(rng.uniform(3, 60))
        params = law.default_params(Delta_h=Dh, Delta_v=Dv)
        p0, p1, p, dt = random_case(rng)
        cmd, diag, nxt = law.step(params, law.initial_state(params), Segment(p0, p1), p_ned=p, dt=dt)
        pi_h, pi_v, Xe, Ye, Ze = path_frame(p0, p1, p)
        _check_errors(diag, pi_h, pi_v, Xe, Ye, Ze)
        _check_cmd(cmd, pi_h - math.atan(Ye / Dh), clamp(pi_v + math.atan(Ze / Dv)))


def test_ilos_borhaug_2008_over_several_steps():
    rng = np.random.default_rng(606)
    law = get_law("ilos")
    for _ in range(N_CASES // 3):
        Dh, Dv = float(rng.uniform(3, 60)), float(rng.uniform(3, 60))
        kh, kv = float(rng.uniform(0.05, 2.0)), float(rng.uniform(0.05, 2.0))
        params = law.default_params(Delta_h=Dh, Delta_v=Dv, kappa_h=kh, kappa_v=kv)
        yi, zi = float(rng.uniform(-5, 5)), float(rng.uniform(-5, 5))
        state = GuidanceState(y_int=yi, z_int=zi)
        p0, p1, p, dt = random_case(rng)
        for _step in range(3):
            cmd, diag, state = law.step(params, state, Segment(p0, p1), p_ned=p, dt=dt)
            pi_h, pi_v, Xe, Ye, Ze = path_frame(p0, p1, p)
            _check_errors(diag, pi_h, pi_v, Xe, Ye, Ze)
            _check_cmd(cmd, pi_h - math.atan((Ye + kh * yi) / Dh), clamp(pi_v + math.atan((Ze + kv * zi) / Dv)))
            yi = yi + dt * Dh * Ye / (Dh ** 2 + (Ye + kh * yi) ** 2)
            zi = zi + dt * Dv * Ze / (Dv ** 2 + (Ze + kv * zi) ** 2)
            assert state.y_int == pytest.approx(yi, rel=1e-9, abs=1e-13)
            assert state.z_int == pytest.approx(zi, rel=1e-9, abs=1e-13)
            p = [p[i] + float(rng.normal(0, 1.0)) for i in range(3)]


def test_oracle_itself_on_hand_values():
    """The oracle's pieces on numbers worked by hand (so that the oracle is not wrong in the same way)."""
    # ⌈z, 2⌋ at z = 4: 4^1.5 + 4 + 4^0.5 = 8 + 4 + 2; odd in z
    assert lceil(4.0, 2.0) == pytest.approx(14.0) and lceil(-4.0, 2.0) == pytest.approx(-14.0)
    # a path north (pi_h = 0), level: y_e is east, z_e is down
    assert path_frame([0, 0, 0], [10, 0, 0], [3, 2, 1])[2:] == pytest.approx((3, 2, 1))
    # a path east (pi_h = 90 deg): y_e = -(north offset)
    assert path_frame([0, 0, 0], [0, 10, 0], [1, 3, 0])[1:] == pytest.approx((0.0, 3, -1, 0))
    # a climbing path (dz < 0): pi_v > 0
    assert path_frame([0, 0, 0], [10, 0, -10], [0, 0, 0])[1] == pytest.approx(math.pi / 4)
    # projection: inside the bound, or pointing inwards, tau passes; at M + eps it is cut to zero
    assert proj(0.1, 2.0, 0.2, 0.01) == 2.0 and proj(0.3, -2.0, 0.2, 0.01) == -2.0
    assert proj(0.21, 2.0, 0.2, 0.01) == pytest.approx(0.0, abs=1e-12)
    assert proj(0.205, 2.0, 0.2, 0.01) == pytest.approx(2.0 * (1 - (0.205 ** 2 - 0.04) / (0.21 ** 2 - 0.04)))
