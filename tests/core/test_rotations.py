"""core.rotations: the zyx rotation used by the ROS frame conversions (ros/frames.py)."""

import math

import numpy as np
import pytest

from auvguide.core.rotations import Rx, Ry, Rz, Rzyx


def test_rzyx_equals_the_closed_form_of_fossen_2021_eq_2_18():
    phi, theta, psi = 0.3, -0.7, 2.1
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    R = np.array([
        [cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth],
        [spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi],
        [-sth, cth * sphi, cth * cphi],
    ])
    np.testing.assert_allclose(Rzyx(phi, theta, psi), R, atol=1e-15)


@pytest.mark.parametrize("angles", [(0.0, 0.0, 0.5), (1.0, -0.4, -2.8), (-0.2, 1.2, 3.0)])
def test_rotations_are_proper_and_compose_in_zyx_order(angles):
    phi, theta, psi = angles
    R = Rzyx(phi, theta, psi)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(R, Rz(psi) @ Ry(theta) @ Rx(phi), atol=1e-15)


def test_a_heading_of_90_degrees_turns_body_forward_into_east():
    np.testing.assert_allclose(Rzyx(0.0, 0.0, math.pi / 2) @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)
    # nose up (theta > 0): body forward has a negative down component
    assert (Rzyx(0.0, 0.2, 0.0) @ [1.0, 0.0, 0.0])[2] == pytest.approx(-math.sin(0.2))
