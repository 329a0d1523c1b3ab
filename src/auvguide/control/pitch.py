"""Pitch autopilot on the stern plane (PID), paper eq. (37) and the MSS demo form.

    delta_s = sat(-K_p wrap(theta - theta_d) - K_d D - K_i theta_int - K_w w,  delta_max)
    theta_int_{k+1} = theta_int_k + dt wrap(theta_k - theta_d)

with the derivative term ``D``:

* ``derivative="mss"`` (MSS ``SIMremus100``): ``D = q`` (body pitch rate; the desired rate is not used);
* ``derivative="paper"`` (eq. (37)): ``D = theta_dot - theta_d_dot`` with the Euler-angle
  rate ``theta_dot = q cos(phi) - r sin(phi)`` and the desired rate supplied by the caller (the LOS
  observer's rate output, or a difference of the reference; the closed loop chooses).

Sign: this is MSS's controller output. The closed loop sends ``-delta_s`` to the REMUS model (MSS since
2024-06, ``remus100.m``), in which a positive stern-plane angle pitches the nose down;
so through the loop a positive controller ``delta_s`` pitches the nose *up* (theta < theta_d gives
delta_s > 0).

Gain presets: :meth:`PitchPIDParams.mss_head` (pole placement on M55 = 7.8273, omega = 0.8 rad/s,
zeta = 0.8: K_p = 5.0095, K_d = 10.019, K_i = 0.40076, limit 20 deg) and :meth:`PitchPIDParams.mss_2024`
(K_p = 5, K_d = 2, K_i = 0.3, heave feedback K_w = 5 as in v2024-11, limit 15 deg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from auvguide.control._validate import choice, finite, fix, nonneg, positive
from auvguide.core.angles import sat_scalar, wrap_scalar
from auvguide.core.jit import njit

#: ``PitchPIDParams.to_kernel()`` layout.
PITCH_P_NAMES = ("Kp", "Kd", "Ki", "K_w", "delta_max", "deriv_mode")
PITCH_P_N = len(PITCH_P_NAMES)
DERIV_MSS = 0.0
DERIV_PAPER = 1.0

#: HEAD MSS mass-matrix entry M(5,5) (kg m^2) used by the pole-placement recipe.
M55_HEAD = 7.8273487154021915


@njit
def pitch_pid_kernel(pp, theta, theta_d, q, theta_dot, theta_d_dot, w, theta_int):
    """Stern-plane controller output ``delta_s`` (rad, saturated; the model gets ``-delta_s``). ``pp`` = ``PITCH_P_NAMES``.

    ``q`` (rad/s) is used by the MSS form, ``theta_dot - theta_d_dot`` by the paper form.
    """
    if pp[5] == DERIV_PAPER:
        d = theta_dot - theta_d_dot
    else:
        d = q
    delta = -pp[0] * wrap_scalar(theta - theta_d) - pp[1] * d - pp[2] * theta_int - pp[3] * w
    return sat_scalar(delta, pp[4])


@dataclass(frozen=True)
class PitchPIDParams:
    """Pitch PID gains.

    ``Kp`` (k_{p_v}, 1), ``Kd`` (k_{d_v}, s), ``Ki`` (k_{i_v}, 1/s): eq. (37);
    ``K_w`` (s/m) heave-velocity feedback of MSS v2024-11 (0 = off); ``delta_max`` (rad) stern-plane
    limit; ``derivative`` ``"mss"`` (-K_d q) or ``"paper"`` (-K_d (theta_dot - theta_d_dot)).
    """

    Kp: float = 5.0
    Kd: float = 2.0
    Ki: float = 0.3
    K_w: float = 0.0
    delta_max: float = math.radians(20.0)
    derivative: str = "mss"

    def __post_init__(self):
        for name in ("Kp", "Kd", "Ki", "K_w"):
            fix(self, name, nonneg(name, getattr(self, name)))
        fix(self, "delta_max", positive("delta_max", self.delta_max))
        choice("derivative", self.derivative, ("mss", "paper"))

    @classmethod
    def mss_head(cls, **kw) -> "PitchPIDParams":
        """HEAD ``SIMremus100`` gains: K_p = M55 w^2, K_d = 2 (0.8) w M55, K_i = K_p w / 10, w = 0.8."""
        w = 0.8
        Kp = M55_HEAD * w * w
        base = dict(Kp=Kp, Kd=M55_HEAD * 2 * 0.8 * w, Ki=Kp * w / 10, K_w=0.0, delta_max=math.radians(20.0))
        base.update(kw)
        return cls(**base)

    @classmethod
    def mss_2024(cls, heave_feedback: bool = True, **kw) -> "PitchPIDParams":
        """2024 demo gains K_p = 5, K_d = 2, K_i = 0.3 (v2024-11 adds K_w = 5), 15 deg limit."""
        base = dict(Kp=5.0, Kd=2.0, Ki=0.3, K_w=5.0 if heave_feedback else 0.0, delta_max=math.radians(15.0))
        base.update(kw)
        return cls(**base)

    def to_kernel(self) -> np.ndarray:
        mode = DERIV_PAPER if self.derivative == "paper" else DERIV_MSS
        return np.array([self.Kp, self.Kd, self.Ki, self.K_w, self.delta_max, mode], dtype=float)


class PitchPIDState(NamedTuple):
    """Integral ``theta_int`` (rad s) of ``wrap(theta - theta_d)``."""

    theta_int: float = 0.0


def pitch_pid_step(
    params: PitchPIDParams,
    state: PitchPIDState,
    theta: float,
    theta_d: float,
    q: float,
    dt: float,
    *,
    theta_dot: float | None = None,
    theta_d_dot: float = 0.0,
    w: float = 0.0,
) -> tuple[float, PitchPIDState]:
    """Pure step: ``(delta_s, next_state)``. ``theta_dot`` defaults to ``q`` (zero roll)."""
    dt = positive("dt", dt)
    th_dot = q if theta_dot is None else float(theta_dot)
    vals = [finite(n, v) for n, v in (("theta", theta), ("theta_d", theta_d), ("q", q), ("theta_dot", th_dot),
                                       ("theta_d_dot", theta_d_dot), ("w", w))]
    delta = float(pitch_pid_kernel(params.to_kernel(), *vals, float(state.theta_int)))
    nxt = PitchPIDState(state.theta_int + dt * wrap_scalar(vals[0] - vals[1]))
    return delta, nxt
