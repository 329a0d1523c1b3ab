"""Parameter projection of the adaptation laws (paper, eq. (27)).

    Proj(theta_hat, tau) = (1 - c(theta_hat)) tau   if |theta_hat| > M and theta_hat * tau > 0
                         = tau                      otherwise
    c(theta_hat) = min{(theta_hat^2 - M^2) / (M_hat^2 - M^2), 1},   M_hat = M + epsilon

With ``mss_freeze=True`` the factor is ``c = 1`` whenever the projection is active, which is what MSS
``GNC/ALOS3D.m`` computes (a typo makes its denominator divide (M_hat^2 - M^2) by
itself): the estimate freezes once it exceeds ``M``.

Property (smooth form): for a forward-Euler update ``theta_hat += h * gain * Proj(theta_hat, tau)``
with ``0 <= h * gain * |tau| <= epsilon``-sized increments the estimate never exceeds ``M_hat`` by more
than one step; in continuous time it never leaves ``[-M_hat, M_hat]``.
"""

from __future__ import annotations

from auvguide.core.jit import njit


@njit
def projection_kernel(theta_hat, tau, M, epsilon, mss_freeze):
    """``Proj(theta_hat, tau)`` with bound ``M`` (rad) and margin ``epsilon`` (rad)."""
    if abs(theta_hat) > M and theta_hat * tau > 0.0:
        if mss_freeze:
            return 0.0
        M_hat = M + epsilon
        c = (theta_hat * theta_hat - M * M) / (M_hat * M_hat - M * M)
        if c > 1.0:
            c = 1.0
        return (1.0 - c) * tau
    return tau


def projection(theta_hat: float, tau: float, M: float, epsilon: float = 1e-3, mss_freeze: bool = False) -> float:
    """Python entry point of :func:`projection_kernel`."""
    return float(projection_kernel(float(theta_hat), float(tau), float(M), float(epsilon), bool(mss_freeze)))
