"""LOS observer / reference filter between guidance and autopilots (MSS ``GNC/LOSobserver.m``).

    angle_{k+1} = angle_k + h (rate_k + K_f wrap(cmd_k - angle_k))
    xi_k        = angle_k - rate_k
    xi_{k+1}    = Phi xi_k + (1 - Phi) a,      Phi = exp(-h / T_f)
    rate_{k+1}  = angle_{k+1} - xi_{k+1}

The "rate" is the filtered differentiator ``T_f s / (T_f s + 1)`` applied to the angle, i.e. a
``T_f``-scaled derivative (MSS ``GNC/LOSobserver.m``: the rate output is not a true
derivative but one scaled by ``T_f``), reproduced as MSS has it.
The angle is not wrapped (the autopilots wrap the error). Versions (``version``):

| version     | T_f                                | differentiator input ``a`` |
|-------------|------------------------------------|----------------------------|
| ``"head"``    | ``1 / (1 + sqrt(K_f))^2`` (0.3431 s) | ``angle_k`` (2026-06-27 fix) |
| ``"2024-08"`` | ``1 / (1 + sqrt(K_f))^2``            | ``angle_{k+1}``               |
| ``"2024-04"`` | ``1 / (5 K_f)`` (0.4 s)              | ``angle_{k+1}``               |

``T_f`` can also be given explicitly (``T_f=...`` overrides the version's formula). ``rate_max``
(rad/s, ``inf`` = none) clips the rate after the update and the clipped value is fed back, as the MSS
demo does for the yaw observer (``r_d = sat(r_d, 5 deg/s)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from auvguide.control._validate import choice, finite, fix, positive, positive_or_inf
from auvguide.core.jit import njit
from auvguide.core.angles import wrap_scalar

OBS_P_NAMES = ("K_f", "T_f", "xi_uses_new_angle", "rate_max")
OBS_P_N = len(OBS_P_NAMES)
VERSIONS = ("head", "2024-08", "2024-04")


@njit
def los_observer_kernel(op, angle, rate, cmd, h):
    """One observer update: ``(angle_next, rate_next)``. ``op`` = ``OBS_P_NAMES``."""
    K_f = op[0]
    angle_next = angle + h * (rate + K_f * wrap_scalar(cmd - angle))
    phi = math.exp(-h / op[1])
    if op[2] != 0.0:
        a = angle_next
    else:
        a = angle
    xi = phi * (angle - rate) + (1.0 - phi) * a
    rate_next = angle_next - xi
    if rate_next > op[3]:
        rate_next = op[3]
    elif rate_next < -op[3]:
        rate_next = -op[3]
    return angle_next, rate_next


@dataclass(frozen=True)
class LOSObserverParams:
    """``K_f`` (1/s) observer gain; ``version`` (see module table); ``T_f`` (s) differentiator time
    constant (``None`` = the version's formula); ``rate_max`` (rad/s) clip of the rate output."""

    K_f: float = 0.5
    version: str = "head"
    T_f: float | None = None
    rate_max: float = math.inf

    def __post_init__(self):
        fix(self, "K_f", positive("K_f", self.K_f))
        choice("version", self.version, VERSIONS)
        if self.T_f is not None:
            fix(self, "T_f", positive("T_f", self.T_f))
        fix(self, "rate_max", positive_or_inf("rate_max", self.rate_max))

    @property
    def T_f_effective(self) -> float:
        if self.T_f is not None:
            return float(self.T_f)
        if self.version == "2024-04":
            return 1.0 / (5.0 * self.K_f)
        return 1.0 / (self.K_f + 2.0 * math.sqrt(self.K_f) + 1.0)

    def to_kernel(self) -> np.ndarray:
        new = 0.0 if self.version == "head" else 1.0
        return np.array([self.K_f, self.T_f_effective, new, self.rate_max], dtype=float)


class LOSObserverState(NamedTuple):
    """Filtered angle (rad, not wrapped) and its T_f-scaled rate (rad/s)."""

    angle: float = 0.0
    rate: float = 0.0


def los_observer_step(params: LOSObserverParams, state: LOSObserverState, command: float, h: float) -> LOSObserverState:
    """Pure observer step (MSS ``[angle, rate] = LOSobserver(angle, rate, command, h, K_f)``)."""
    h = positive("h", h)
    a, r = los_observer_kernel(params.to_kernel(), finite("angle", state.angle), finite("rate", state.rate),
                               finite("command", command), h)
    return LOSObserverState(float(a), float(r))
