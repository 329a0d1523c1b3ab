"""Every frame conversion of auvguide.ros.frames: known values, round trips, agreement with rotation matrices.

Pure Python: runs without rclpy."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from auvguide.ros import frames as F

ang = st.floats(-math.pi, math.pi, allow_nan=False)
pitch = st.floats(-1.5, 1.5, allow_nan=False)
coord = st.floats(-1e4, 1e4, allow_nan=False)


def test_position_known_values():
    # 10 m north, 3 m east, 2 m down -> 3 m east, 10 m north, 2 m below (z up = -2)
    assert F.enu_from_ned(10.0, 3.0, 2.0) == (3.0, 10.0, -2.0)
    assert F.ned_from_enu(3.0, 10.0, -2.0) == (10.0, 3.0, 2.0)


def test_body_known_values():
    # surge 1.5, sway 0.1 to starboard, heave 0.05 down -> FLU: left = -0.1, up = -0.05
    assert F.flu_from_frd(1.5, 0.1, 0.05) == (1.5, -0.1, -0.05)
    assert F.frd_from_flu(1.5, -0.1, -0.05) == (1.5, 0.1, 0.05)


def test_yaw_known_values():
    assert math.isclose(F.yaw_enu_from_ned(0.0), math.pi / 2)          # north
    assert math.isclose(F.yaw_enu_from_ned(math.pi / 2), 0.0, abs_tol=1e-15)  # east
    assert math.isclose(F.yaw_enu_from_ned(math.pi), -math.pi / 2)     # south
    assert math.isclose(F.yaw_enu_from_ned(-math.pi / 2), -math.pi)    # west (wrapped to [-pi, pi))
    assert math.isclose(F.psi_ned_from_enu(0.0), math.pi / 2)


def test_pitch_known_values():
    # library theta > 0 nose up; REP 103 pitch about the left axis > 0 nose down
    assert F.pitch_flu_from_frd(0.1) == -0.1
    assert F.theta_frd_from_flu(-0.1) == 0.1


@given(coord, coord, coord)
def test_position_round_trip(x, y, z):
    assert F.ned_from_enu(*F.enu_from_ned(x, y, z)) == (x, y, z)
    assert np.allclose(F.T_ENU_NED @ [x, y, z], F.enu_from_ned(x, y, z), rtol=0, atol=0)


@given(coord, coord, coord)
def test_body_round_trip(x, y, z):
    assert F.frd_from_flu(*F.flu_from_frd(x, y, z)) == (x, y, z)
    assert np.allclose(F.F_FRD_FLU @ [x, y, z], F.flu_from_frd(x, y, z), rtol=0, atol=0)


@given(ang)
def test_yaw_round_trip(psi):
    back = F.psi_ned_from_enu(F.yaw_enu_from_ned(psi))
    assert abs(math.remainder(back - psi, 2 * math.pi)) < 1e-12
    assert -math.pi <= F.yaw_enu_from_ned(psi) < math.pi


@given(pitch)
def test_pitch_round_trip(theta):
    assert F.theta_frd_from_flu(F.pitch_flu_from_frd(theta)) == theta


def test_quaternion_known_values():
    # level, heading north: base_link x (forward) points along map +y (north): yaw_enu = +90 deg
    q = F.quat_enu_flu_from_ned_euler(0.0, 0.0, 0.0)
    assert np.allclose(q, (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4)), atol=1e-15)
    # level, heading east: identity
    assert np.allclose(F.quat_enu_flu_from_ned_euler(0.0, 0.0, math.pi / 2), (0, 0, 0, 1), atol=1e-15)
    # heading east, nose up 30 deg (theta = +30 deg): forward axis points east and up
    R = F.quat_to_matrix(*F.quat_enu_flu_from_ned_euler(0.0, math.radians(30), math.pi / 2))
    assert np.allclose(R[:, 0], (math.cos(math.radians(30)), 0.0, math.sin(math.radians(30))), atol=1e-15)
    # heading east, right side down 20 deg (phi = +20 deg): the left axis (y) points up
    R = F.quat_to_matrix(*F.quat_enu_flu_from_ned_euler(math.radians(20), 0.0, math.pi / 2))
    assert R[2, 1] > 0 and math.isclose(R[2, 1], math.sin(math.radians(20)), rel_tol=1e-12)


@settings(max_examples=300)
@given(ang, st.floats(-1.4, 1.4), ang)
def test_quaternion_equals_matrix_conversion(phi, theta, psi):
    q = F.quat_enu_flu_from_ned_euler(phi, theta, psi)
    assert math.isclose(sum(c * c for c in q), 1.0, rel_tol=1e-12)
    assert np.allclose(F.quat_to_matrix(*q), F.matrix_enu_flu_from_ned_euler(phi, theta, psi), atol=1e-12)


@settings(max_examples=300)
@given(ang, st.floats(-1.4, 1.4), ang)
def test_quaternion_round_trip(phi, theta, psi):
    p2, t2, s2 = F.ned_euler_from_quat_enu_flu(*F.quat_enu_flu_from_ned_euler(phi, theta, psi))
    assert abs(math.remainder(p2 - phi, 2 * math.pi)) < 1e-9
    assert abs(t2 - theta) < 1e-9
    assert abs(math.remainder(s2 - psi, 2 * math.pi)) < 1e-9


def test_body_velocity_maps_to_the_same_world_velocity():
    # a body velocity rotated to the world must agree in both conventions
    phi, theta, psi = 0.1, -0.2, 2.0
    v_frd = np.array([1.4, 0.2, -0.1])
    world_ned = F.Rzyx(phi, theta, psi) @ v_frd
    R = F.quat_to_matrix(*F.quat_enu_flu_from_ned_euler(phi, theta, psi))
    world_enu = R @ np.array(F.flu_from_frd(*v_frd))
    assert np.allclose(world_enu, F.enu_from_ned(*world_ned), atol=1e-12)


def test_bad_quaternion_refused():
    import pytest

    with pytest.raises(ValueError):
        F.euler_from_quat(0.0, 0.0, 0.0, 0.0)
