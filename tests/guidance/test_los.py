"""LOS and ILOS: equations by hand and steady states on a kinematic vehicle with constant crab angles.

Kinematics (the vehicle holds the commanded attitude exactly; paper, amplitude-phase form with a
common speed): x' = U cos(theta - alpha) cos(psi + beta), y' = U cos(theta - alpha) sin(psi + beta),
z' = -U sin(theta - alpha).
"""

import math

import numpy as np
import pytest

from auvguide.core.errors import ConfigError
from auvguide.guidance import GuidanceState, get_law
from auvguide.guidance.ilos import ILOSParams
from auvguide.guidance.los import THETA_D_MAX, LOSParams
from auvguide.paths.segment import Segment

LOS = get_law("los")
ILOS = get_law("ilos")
SEG = Segment(start=[0, 0, 0], end=[150, 50, 20])


def simulate(law, params, alpha, beta, T=1500.0, dt=0.1, U=2.0, p0=(0.0, 30.0, -10.0)):
    seg = Segment(start=[0, 0, 20], end=[1e6, 0, 20])  # level, due north, 20 m deep
    p = np.array(p0) + [0, 0, 20]
    s = law.initial_state(params)
    for _ in range(int(T / dt)):
        cmd, diag, s = law.step(params, s, seg, p, dt)
        psi, th = cmd
        p = p + dt * U * np.array(
            [math.cos(th - alpha) * math.cos(psi + beta), math.cos(th - alpha) * math.sin(psi + beta), -math.sin(th - alpha)]
        )
    return diag, s


def test_los_equations_and_stateless():
    p = LOSParams(Delta_h=15.0, Delta_v=10.0)
    s = GuidanceState(alpha_hat=0.3, beta_hat=0.2, y_int=1.0, z_int=2.0)
    pos = np.array([40.0, 30.0, 5.0])
    cmd, diag, nxt = LOS.step(p, s, SEG, pos, 0.1, crab=(0.1, 0.1))
    _, y_e, z_e = SEG.track_errors(pos)
    assert cmd.psi_d == pytest.approx(SEG.pi_h - math.atan(y_e / 15.0), abs=1e-15)
    assert cmd.theta_d == pytest.approx(SEG.pi_v + math.atan(z_e / 10.0), abs=1e-15)
    assert nxt == s
    assert (diag.alpha_hat, diag.beta_hat, diag.aux) == (0.0, 0.0, 0.0)


def test_ilos_equations_match_ilospsi_form():
    p = ILOSParams(Delta_h=15.0, Delta_v=10.0, kappa_h=0.4, kappa_v=0.7)
    s = GuidanceState(y_int=3.0, z_int=-2.0)
    pos = np.array([40.0, 30.0, 5.0])
    cmd, diag, nxt = ILOS.step(p, s, SEG, pos, 0.2)
    _, y_e, z_e = SEG.track_errors(pos)
    ey, ez = y_e + 0.4 * 3.0, z_e + 0.7 * (-2.0)
    assert cmd.psi_d == pytest.approx(SEG.pi_h - math.atan(ey / 15.0), abs=1e-15)
    assert cmd.theta_d == pytest.approx(SEG.pi_v + math.atan(ez / 10.0), abs=1e-15)
    assert nxt.y_int == pytest.approx(3.0 + 0.2 * 15.0 * y_e / (15.0**2 + ey**2), abs=1e-15)
    assert nxt.z_int == pytest.approx(-2.0 + 0.2 * 10.0 * z_e / (10.0**2 + ez**2), abs=1e-15)
    # equivalent crab compensation in the ALOS form: psi_d = pi_h - beta_hat - atan(y_e / Delta_h)
    assert cmd.psi_d == pytest.approx(SEG.pi_h - diag.beta_hat - math.atan(y_e / 15.0), abs=1e-14)
    assert cmd.theta_d == pytest.approx(SEG.pi_v + diag.alpha_hat + math.atan(z_e / 10.0), abs=1e-14)
    assert diag.aux == 3.0
    assert (nxt.alpha_hat, nxt.beta_hat) == (0.0, 0.0)


@pytest.mark.parametrize("cls, field", [(LOSParams, "Delta_h"), (LOSParams, "Delta_v"),
                                        (ILOSParams, "kappa_h"), (ILOSParams, "kappa_v")])
def test_validation(cls, field):
    for bad in (0.0, -2.0, math.nan):
        with pytest.raises(ConfigError) as exc:
            cls(**{field: bad})
        assert exc.value.field == field


def test_pitch_clamped_inside_open_interval_on_vertical_segment():
    seg = Segment(start=[0, 0, 0], end=[1e-3, 0, -100])  # straight up: pi_v ~ +90 deg
    cmd, _, _ = LOS.step(LOSParams(), GuidanceState(), seg, [0.0, 0.0, 50.0], 0.1)  # far below
    assert cmd.theta_d == THETA_D_MAX < math.pi / 2


def test_los_leaves_the_textbook_steady_offsets():
    alpha, beta = math.radians(3.0), math.radians(8.0)
    diag, _ = simulate(LOS, LOSParams(), alpha, beta, T=600.0)
    assert diag.y_e == pytest.approx(20.0 * math.tan(beta), abs=1e-3)
    assert diag.z_e == pytest.approx(20.0 * math.tan(alpha), abs=1e-3)


def test_ilos_removes_the_offsets_and_integrators_hold_the_crab():
    alpha, beta = math.radians(3.0), math.radians(8.0)
    p = ILOSParams()
    diag, s = simulate(ILOS, p, alpha, beta, T=1500.0)
    assert abs(diag.y_e) < 1e-3 and abs(diag.z_e) < 1e-3
    # at rest on the path: atan(kappa y_int / Delta) = beta, atan(kappa z_int / Delta) = alpha
    assert math.atan(p.kappa_h * s.y_int / p.Delta_h) == pytest.approx(beta, abs=1e-4)
    assert math.atan(p.kappa_v * s.z_int / p.Delta_v) == pytest.approx(alpha, abs=1e-4)
    assert diag.beta_hat == pytest.approx(beta, abs=1e-4) and diag.alpha_hat == pytest.approx(alpha, abs=1e-4)


def test_alos_estimates_converge_to_the_crab_angles():
    alpha, beta = math.radians(3.0), math.radians(8.0)
    alos = get_law("alos")
    diag, s = simulate(alos, alos.default_params(gamma_h=0.01, gamma_v=0.01), alpha, beta, T=1500.0)
    assert abs(diag.y_e) < 1e-3 and abs(diag.z_e) < 1e-3
    assert s.beta_hat == pytest.approx(beta, abs=1e-4) and s.alpha_hat == pytest.approx(alpha, abs=1e-4)
