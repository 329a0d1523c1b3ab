"""Crab angles against their definition (paper eqs. (9)-(13)) and against MSS's reference columns.

* Definition: with the paper's crab angles and amplitude speeds, the amplitude-phase form (9) must give the
  same NED velocity as ``J(eta) nu`` (eq. (8), written out here, not taken from the package).
* MSS: ``tests/data/mss/simremus100_trajectory_1400s_1Hz.csv`` holds ``alpha_c``/``beta_c`` as computed by
  MSS ``SIMremus100.m`` (its plot formulas, from each row's state). ``beta_c`` is the paper's beta by
  another formula (``U_v cos(theta - alpha) = u cos(theta) + (v sin(phi) + w cos(phi)) sin(theta)``);
  ``alpha_c = theta - gamma`` with the flight-path angle ``gamma`` of the speed ``U = |[u v w]|``, so that
  ``U sin(theta - alpha_c) = U_v sin(theta - alpha)`` (both are the sink rate).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from auvguide.vehicles.crab import crab_angles, crab_angles_kernel, crab_angles_mss_head

from tests.conftest import MSS


def J(phi, theta, psi):
    """eq. (8): the zyx Euler rotation from body to NED."""
    c, s = math.cos, math.sin
    return np.array([
        [c(theta) * c(psi), s(phi) * s(theta) * c(psi) - c(phi) * s(psi), c(phi) * s(theta) * c(psi) + s(phi) * s(psi)],
        [c(theta) * s(psi), s(phi) * s(theta) * s(psi) + c(phi) * c(psi), c(phi) * s(theta) * s(psi) - s(phi) * c(psi)],
        [-s(theta), s(phi) * c(theta), c(phi) * c(theta)],
    ])


@pytest.fixture(scope="module")
def traj():
    return pd.read_csv(MSS / "simremus100_trajectory_1400s_1Hz.csv", comment="#")


def test_amplitude_phase_form_reproduces_the_ned_velocity():
    rng = np.random.default_rng(7)
    for _ in range(500):
        u = rng.uniform(0.3, 3.0)
        v, w = rng.uniform(-0.8, 0.8, 2)
        phi, theta = rng.uniform(-0.4, 0.4), rng.uniform(-0.6, 0.6)
        psi = rng.uniform(-math.pi, math.pi)
        alpha, beta, U_v, U_h = crab_angles_kernel(u, v, w, phi, theta)
        eta_dot = J(phi, theta, psi) @ np.array([u, v, w])
        assert eta_dot == pytest.approx([U_h * math.cos(psi + beta), U_h * math.sin(psi + beta),
                                         -U_v * math.sin(theta - alpha)], abs=1e-12)
        # and the paper's closed forms (10)-(13), where they apply (u > 0, |theta - alpha| < 90 deg)
        a_ref = math.atan((v * math.sin(phi) + w * math.cos(phi)) / u)
        Uv_ref = u * math.sqrt(1 + math.tan(a_ref) ** 2)
        if math.cos(theta - a_ref) <= 0.0:
            continue
        b_ref = math.atan((v * math.cos(phi) - w * math.sin(phi)) / (Uv_ref * math.cos(theta - a_ref)))
        Uh_ref = Uv_ref * math.cos(theta - a_ref) * math.sqrt(1 + math.tan(b_ref) ** 2)
        assert (alpha, beta, U_v, U_h) == pytest.approx((a_ref, b_ref, Uv_ref, Uh_ref), abs=1e-12)


def test_signs_on_hand_cases():
    # sway to starboard (v > 0) on a level vehicle heading north: the velocity points east of the bow
    assert crab_angles(2.0, 0.5, 0.0, 0.0, 0.0) == pytest.approx((0.0, math.atan(0.25)))
    # heave down (w > 0), level: the vehicle sinks, alpha > 0 (the path is below the nose)
    assert crab_angles(2.0, 0.0, 0.3, 0.0, 0.0) == pytest.approx((math.atan(0.15), 0.0))


def test_beta_equals_mss_beta_c_column(traj):
    moving = traj[traj["u"] > 0.5]
    assert len(moving) > 1300
    for row in moving.itertuples():
        _, beta = crab_angles(row.u, row.v, row.w, row.phi, row.theta)
        assert beta == pytest.approx(row.beta_c, abs=1e-9), row.t


def test_alpha_and_mss_alpha_c_give_the_same_sink_rate(traj):
    moving = traj[traj["u"] > 0.5]
    worst = 0.0
    for row in moving.itertuples():
        alpha, _, U_v, _ = crab_angles_kernel(row.u, row.v, row.w, row.phi, row.theta)
        U = math.sqrt(row.u ** 2 + row.v ** 2 + row.w ** 2)
        assert U * math.sin(row.theta - row.alpha_c) == pytest.approx(U_v * math.sin(row.theta - alpha), abs=1e-9)
        worst = max(worst, abs(alpha - row.alpha_c))
    # they are different angles (U != U_v when v != 0), and the difference is visible in this data
    assert worst > 1e-4


def test_mss_head_formula_equals_the_mss_columns(traj):
    for row in traj[traj["u"] > 0.5].itertuples():
        assert crab_angles_mss_head(row.u, row.v, row.w, row.phi, row.theta) == pytest.approx(
            (row.alpha_c, row.beta_c), abs=1e-9)
