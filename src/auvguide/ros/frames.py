"""Frame conversions at the ROS 2 node boundary (pure functions, no ROS import).

The library works in NED (north, east, down) for positions and FRD (forward, right, down) for the
body, with Fossen's zyx Euler angles ``(phi, theta, psi)``: ``psi`` from north towards east,
``theta > 0`` nose up, ``phi > 0`` right side down. ROS (REP 103/105) uses ENU for ``map`` and FLU
for ``base_link``. The conversions:

* position / any world vector: ``(x_e, y_n, z_u) = (y_ned, x_ned, -z_ned)`` (an involution);
* body vector (linear and angular velocity): ``(x_f, y_l, z_u) = (x, -y, -z)`` (an involution);
* yaw: ``yaw_enu = wrap(pi/2 - psi)`` (from east towards north), and back ``psi = wrap(pi/2 - yaw_enu)``;
* pitch: ``pitch_flu = -theta`` (REP 103: rotation about the left axis, positive nose *down*);
* roll: ``roll_flu = phi`` (same forward axis, same sense);
* orientation: the quaternion ``(x, y, z, w)`` of ``base_link`` in ``map`` is the zyx Euler
  quaternion of ``(roll_flu, pitch_flu, yaw_enu)``; it equals ``T R_nb(phi, theta, psi) F`` with
  ``T`` the NED->ENU swap and ``F = diag(1, -1, -1)`` (tested).

Angles in radians, everything SI.
"""

from __future__ import annotations

import math

import numpy as np

from auvguide.core.angles import wrap_scalar
from auvguide.core.rotations import Rzyx

T_ENU_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
"""World vector NED -> ENU (its own inverse)."""
F_FRD_FLU = np.diag([1.0, -1.0, -1.0])
"""Body vector FLU <-> FRD (its own inverse)."""


def enu_from_ned(x: float, y: float, z: float) -> tuple[float, float, float]:
    return (float(y), float(x), -float(z))


def ned_from_enu(x: float, y: float, z: float) -> tuple[float, float, float]:
    return (float(y), float(x), -float(z))


def flu_from_frd(x: float, y: float, z: float) -> tuple[float, float, float]:
    return (float(x), -float(y), -float(z))


def frd_from_flu(x: float, y: float, z: float) -> tuple[float, float, float]:
    return (float(x), -float(y), -float(z))


def yaw_enu_from_ned(psi: float) -> float:
    return wrap_scalar(0.5 * math.pi - float(psi))


def psi_ned_from_enu(yaw: float) -> float:
    return wrap_scalar(0.5 * math.pi - float(yaw))


def pitch_flu_from_frd(theta: float) -> float:
    return -float(theta)


def theta_frd_from_flu(pitch: float) -> float:
    return -float(pitch)


def quat_from_euler(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """zyx Euler angles -> unit quaternion ``(x, y, z, w)`` (ROS order)."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return (sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def euler_from_quat(x: float, y: float, z: float, w: float) -> tuple[float, float, float]:
    """Unit quaternion ``(x, y, z, w)`` -> zyx Euler ``(roll, pitch, yaw)``; normalised first;
    pitch clipped to ``[-pi/2, pi/2]``."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not (n > 0.0 and math.isfinite(n)):
        raise ValueError("quaternion must be finite and non-zero")
    x, y, z, w = x / n, y / n, z / n, w / n
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = max(-1.0, min(1.0, 2.0 * (w * y - z * x)))
    pitch = math.asin(s)
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def quat_to_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def quat_enu_flu_from_ned_euler(phi: float, theta: float, psi: float) -> tuple[float, float, float, float]:
    """Orientation of ``base_link`` (FLU) in ``map`` (ENU) from the library's NED/FRD Euler angles."""
    return quat_from_euler(float(phi), pitch_flu_from_frd(theta), yaw_enu_from_ned(psi))


def ned_euler_from_quat_enu_flu(x: float, y: float, z: float, w: float) -> tuple[float, float, float]:
    """``(phi, theta, psi)`` NED/FRD from the ``base_link``-in-``map`` quaternion (ENU/FLU)."""
    roll, pitch, yaw = euler_from_quat(x, y, z, w)
    return roll, theta_frd_from_flu(pitch), psi_ned_from_enu(yaw)


CRAB_MIN_SURGE = 0.2
"""Below this surge (m/s) the crab angles are taken as 0 (undefined at rest), as the backseat's navigation does."""


def crab_from_body(u: float, v: float, w: float, phi: float, theta: float) -> tuple[float, float]:
    """Crab angles ``(alpha, beta)`` (rad, paper definitions) from FRD body velocities and attitude,
    with the backseat's rule: 0 below :data:`CRAB_MIN_SURGE`, NaN when the velocities are not measured."""
    if not all(math.isfinite(c) for c in (u, v, w)):
        return (math.nan, math.nan)
    if u <= CRAB_MIN_SURGE:
        return (0.0, 0.0)
    from auvguide.vehicles.crab import crab_angles

    return crab_angles(u, v, w, phi, theta)


def matrix_enu_flu_from_ned_euler(phi: float, theta: float, psi: float) -> np.ndarray:
    """``T R_nb F``: the rotation FLU -> ENU built from the NED/FRD one (the reference of the tests)."""
    return T_ENU_NED @ Rzyx(phi, theta, psi) @ F_FRD_FLU
