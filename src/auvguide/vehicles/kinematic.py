"""Kinematic amplitude-phase vehicle model (paper, eq. (9)) for theory and fast studies.

    x_dot = U_h cos(psi + beta),   y_dot = U_h sin(psi + beta),   z_dot = -U_v sin(theta - alpha)

The attitude follows the guidance command (Assumption 4): exactly (``T_psi = T_theta = 0``: the
command of a step is the attitude over the whole step), or through a first-order lag
``psi_dot = wrap(psi_d - psi) / T_psi``, ``theta_dot = (theta_d - theta) / T_theta`` solved exactly
with the command held over the step. Two speed modes (:data:`SPEED_MODES`):

* ``"independent"``: ``U_h`` and ``U_v`` as given (the setting of the paper's Appendix A, where
  both are only assumed bounded);
* ``"amplitude"``: ``U_v`` given and ``U_h = U_v cos(theta - alpha) sqrt(1 + tan^2(beta))``
  (paper eq. (13)), i.e. the vehicle's speed through the body frame is fixed, so a steep pitch
  reduces the horizontal speed.

The position is advanced by Simpson's rule over the exact attitude trajectory within the step (exact
for ``T = 0``, where the velocity is constant over the step).

This module is the vehicle only (it imports nothing above ``core``). The closed loop that runs a
guidance law on it is :mod:`auvguide.sim.kinematic`.
"""

from __future__ import annotations

import math

from auvguide.core.angles import wrap_scalar
from auvguide.core.jit import njit

SPEED_MODES = {"independent": 0, "amplitude": 1}
"""Speed modes: ``uh_mode`` of the kernels (0 independent, 1 amplitude)."""


@njit
def amplitude_velocity_kernel(psi, theta, U_h, U_v, alpha, beta, uh_mode):
    """NED velocity ``(x_dot, y_dot, z_dot)`` of eq. (9)."""
    if uh_mode == 1:
        U_h = U_v * math.cos(theta - alpha) / abs(math.cos(beta))
    return U_h * math.cos(psi + beta), U_h * math.sin(psi + beta), -U_v * math.sin(theta - alpha)


@njit
def kinematic_step_kernel(state, psi_d, theta_d, U_h, U_v, alpha, beta, uh_mode, T_psi, T_theta, dt, out):
    """Advance ``state = [x, y, z, psi, theta]`` by ``dt`` with the command held; writes ``out``."""
    x = state[0]
    y = state[1]
    z = state[2]
    if T_psi > 0.0:
        e_psi0 = wrap_scalar(state[3] - psi_d)
    else:
        e_psi0 = 0.0
    if T_theta > 0.0:
        e_th0 = state[4] - theta_d
    else:
        e_th0 = 0.0
    vx = 0.0
    vy = 0.0
    vz = 0.0
    # Simpson's rule over the exact attitude trajectory: weights 1, 4, 1 at 0, dt/2, dt
    for j in range(3):
        tau = 0.5 * dt * j
        w = 1.0 if j != 1 else 4.0
        f_psi = math.exp(-tau / T_psi) if T_psi > 0.0 else 0.0
        f_th = math.exp(-tau / T_theta) if T_theta > 0.0 else 0.0
        psi = psi_d + e_psi0 * f_psi
        theta = theta_d + e_th0 * f_th
        ax, ay, az = amplitude_velocity_kernel(psi, theta, U_h, U_v, alpha, beta, uh_mode)
        vx += w * ax
        vy += w * ay
        vz += w * az
    out[0] = x + dt * vx / 6.0
    out[1] = y + dt * vy / 6.0
    out[2] = z + dt * vz / 6.0
    f_psi = math.exp(-dt / T_psi) if T_psi > 0.0 else 0.0
    f_th = math.exp(-dt / T_theta) if T_theta > 0.0 else 0.0
    out[3] = wrap_scalar(psi_d + e_psi0 * f_psi)
    out[4] = theta_d + e_th0 * f_th
