"""Rotation matrices (zyx Euler convention, Fossen 2021). Body {b} to NED {n}."""

from __future__ import annotations

import math

import numpy as np


def Rz(psi: float) -> np.ndarray:
    """Rotation about the down axis by ``psi`` (rad)."""
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def Ry(theta: float) -> np.ndarray:
    """Rotation about the y axis by ``theta`` (rad)."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def Rx(phi: float) -> np.ndarray:
    """Rotation about the x axis by ``phi`` (rad)."""
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def Rzyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """R = Rz(psi) Ry(theta) Rx(phi): body to NED (MSS ``Rzyx``)."""
    return Rz(psi) @ Ry(theta) @ Rx(phi)


def Tzyx(phi: float, theta: float) -> np.ndarray:
    """Euler-angle rate matrix (MSS ``Tzyx``); raises ValueError at cos(theta) = 0."""
    cth = math.cos(theta)
    if cth == 0.0:
        raise ValueError("Tzyx is singular at theta = +-90 deg")
    sph, cph, tth = math.sin(phi), math.cos(phi), math.tan(theta)
    return np.array(
        [[1.0, sph * tth, cph * tth], [0.0, cph, -sph], [0.0, sph / cth, cph / cth]]
    )


def eulerang(phi: float, theta: float, psi: float) -> np.ndarray:
    """6x6 J(eta) = blockdiag(Rzyx, Tzyx) (MSS ``eulerang``)."""
    J = np.zeros((6, 6))
    J[:3, :3] = Rzyx(phi, theta, psi)
    J[3:, 3:] = Tzyx(phi, theta)
    return J


def Smtrx(a) -> np.ndarray:
    """Skew-symmetric matrix with ``a x b = S(a) b``."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
