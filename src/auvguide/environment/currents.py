"""Ocean currents and the vertical disturbance, sampled on the simulation grid before the run.

Contract of a current model (checked by ``tests/environment/test_currents.py``):

1. A current model is a frozen dataclass validated in ``__post_init__`` (ConfigError naming the field).
   SI units and radians; the ``*_deg`` helpers exist only at the config boundary.
2. ``model.sample(n, h, rng=None) -> CurrentSeries`` returns three float64 arrays of length ``n``:
   the values used over the base steps ``[t_i, t_i + h)``, ``t_i = i h``, ``i = 0 .. n-1``:

   * ``Vc``     horizontal speed (m/s, >= 0 unless a model says otherwise),
   * ``betaVc`` direction **towards which** the current flows, from north towards east (rad;
     MSS ``remus100``'s ``betaVc``: ``u_c = Vc cos(betaVc - psi)``),
   * ``w_c``    vertical component (m/s), used by the REMUS model directly as a body-frame heave
     current (positive down, MSS).

3. Randomness comes only from the ``numpy.random.Generator`` passed in; models that draw random
   numbers raise ``ConfigError("rng", ...)`` without one. The same generator state gives the same arrays.
4. Time switches are integer tick counts (``round(t / h)``), never float comparisons.

Models: :class:`ConstantCurrent`, :class:`GaussMarkovCurrent`, :class:`MSSDemoCurrent` (HEAD and 2024
variants of the ``SIMremus100`` method-4 profile), :class:`PaperCurrent` (the paper's Section
"Simulation", every ambiguous reading an option; see ``docs/simulation.md``), :class:`ReplayCurrent`
(given arrays, e.g. the logged columns of the MSS reference trajectory). :func:`make_current` builds
one by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from auvguide.core.errors import ConfigError
from auvguide.core.jit import njit

CURRENT_TYPES = ("none", "constant", "gauss-markov", "mss-demo", "paper", "replay")


class CurrentSeries(NamedTuple):
    """Current over each base step: ``Vc`` (m/s), ``betaVc`` (rad, towards), ``w_c`` (m/s, down)."""

    Vc: np.ndarray
    betaVc: np.ndarray
    w_c: np.ndarray

    def __len__(self) -> int:  # type: ignore[override]
        return int(self.Vc.shape[0])


# ----------------------------------------------------------------------------------------------
# validation helpers


def _num(field: str, v, *, lo: float | None = None, strict: bool = False, allow_inf: bool = False) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ConfigError(field, f"must be a number, got {v!r}") from None
    if math.isnan(x) or (math.isinf(x) and not allow_inf):
        raise ConfigError(field, f"must be finite, got {v!r}")
    if lo is not None and (x < lo or (strict and x == lo)):
        raise ConfigError(field, f"must be {'>' if strict else '>='} {lo:g}, got {v!r}")
    return x


def _choice(field: str, v, options) -> str:
    if v not in options:
        raise ConfigError(field, f"must be one of {', '.join(repr(o) for o in options)}, got {v!r}")
    return v


def _set(obj, name, value):
    object.__setattr__(obj, name, value)


def _check_grid(n, h) -> tuple[int, float]:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ConfigError("n", f"must be a positive integer number of steps, got {n!r}")
    h = _num("h", h, lo=0.0, strict=True)
    return int(n), h


def _need_rng(rng) -> np.random.Generator:
    if not isinstance(rng, np.random.Generator):
        raise ConfigError("rng", "this current model is random: pass a seeded numpy.random.Generator")
    return rng


def _ticks(field: str, t: float, h: float) -> int:
    """Tick count of time ``t`` (s) on a grid of step ``h``; ``t`` must be a whole number of steps."""
    k = t / h
    kr = round(k)
    if abs(k - kr) > 1e-9 * max(1.0, abs(k)):
        raise ConfigError(field, f"{t:g} s is not a whole number of base steps h = {h:g} s")
    return int(kr)


def _direction(beta: np.ndarray, convention: str) -> np.ndarray:
    """Map a direction in ``convention`` to MSS's 'towards' ``betaVc`` (wrapped to [-pi, pi))."""
    if convention == "from":
        beta = beta + math.pi
    return np.mod(beta + math.pi, 2.0 * math.pi) - math.pi


# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class NoCurrent:
    """Still water: ``Vc = betaVc = w_c = 0``."""

    def sample(self, n: int, h: float, rng: np.random.Generator | None = None) -> CurrentSeries:
        n, h = _check_grid(n, h)
        z = np.zeros(n)
        return CurrentSeries(z, z.copy(), z.copy())


@dataclass(frozen=True)
class ConstantCurrent:
    """Constant current: ``Vc`` (m/s, >= 0), ``betaVc`` (rad, direction in ``convention``:
    ``"towards"`` = MSS, ``"from"`` = where it comes from), ``w_c`` (m/s, body heave, down)."""

    Vc: float = 0.5
    betaVc: float = math.radians(150.0)
    w_c: float = 0.0
    convention: str = "towards"

    def __post_init__(self):
        _set(self, "Vc", _num("Vc", self.Vc, lo=0.0))
        _set(self, "betaVc", _num("betaVc", self.betaVc))
        _set(self, "w_c", _num("w_c", self.w_c))
        _choice("convention", self.convention, ("towards", "from"))

    def sample(self, n: int, h: float, rng: np.random.Generator | None = None) -> CurrentSeries:
        n, h = _check_grid(n, h)
        beta = _direction(np.full(n, self.betaVc), self.convention)
        return CurrentSeries(np.full(n, self.Vc), beta, np.full(n, self.w_c))


@njit
def _first_order_kernel(x0, mean, phi, drive, lo, hi, out):
    """``x_{k+1} = mean + phi (x_k - mean) + drive_k``, clamped to [lo, hi]; ``out[0] = x0``."""
    x = x0
    for k in range(out.shape[0]):
        out[k] = x
        x = mean + phi * (x - mean) + drive[k]
        if x < lo:
            x = lo
        elif x > hi:
            x = hi


@dataclass(frozen=True)
class GaussMarkovCurrent:
    """First-order Gauss-Markov current (Fossen 2021, ``Vc_dot + Vc / T = w``), exact discretisation
    around a mean with stationary standard deviation ``sigma``:

        x_{k+1} = mean + e^{-h/T} (x_k - mean) + sigma sqrt(1 - e^{-2h/T}) N(0, 1)

    Speed: ``Vc_mean`` (m/s), ``Vc_sigma`` (m/s), ``T_Vc`` (s), clamped to ``[Vc_min, Vc_max]``.
    Direction: ``betaVc_mean`` (rad, towards), ``betaVc_sigma`` (rad), ``T_beta`` (s).
    ``w_c`` (m/s) constant heave. Both processes start at their means.
    """

    Vc_mean: float = 0.5
    Vc_sigma: float = 0.05
    T_Vc: float = 60.0
    Vc_min: float = 0.0
    Vc_max: float = 2.0
    betaVc_mean: float = math.radians(150.0)
    betaVc_sigma: float = 0.0
    T_beta: float = 60.0
    w_c: float = 0.0
    convention: str = "towards"

    def __post_init__(self):
        for name in ("Vc_mean", "Vc_sigma", "Vc_min", "betaVc_sigma"):
            _set(self, name, _num(name, getattr(self, name), lo=0.0))
        for name in ("T_Vc", "T_beta"):
            _set(self, name, _num(name, getattr(self, name), lo=0.0, strict=True))
        _set(self, "Vc_max", _num("Vc_max", self.Vc_max, lo=0.0, strict=True))
        if not self.Vc_min <= self.Vc_mean <= self.Vc_max:
            raise ConfigError("Vc_mean", f"must lie in [Vc_min, Vc_max] = [{self.Vc_min}, {self.Vc_max}]")
        _set(self, "betaVc_mean", _num("betaVc_mean", self.betaVc_mean))
        _set(self, "w_c", _num("w_c", self.w_c))
        _choice("convention", self.convention, ("towards", "from"))

    def sample(self, n: int, h: float, rng: np.random.Generator | None = None) -> CurrentSeries:
        n, h = _check_grid(n, h)
        rng = _need_rng(rng)
        noise = rng.standard_normal((n, 2))
        Vc = np.empty(n)
        beta = np.empty(n)
        phi_v = math.exp(-h / self.T_Vc)
        phi_b = math.exp(-h / self.T_beta)
        _first_order_kernel(self.Vc_mean, self.Vc_mean, phi_v, self.Vc_sigma * math.sqrt(1 - phi_v**2) * noise[:, 0],
                            self.Vc_min, self.Vc_max, Vc)
        _first_order_kernel(self.betaVc_mean, self.betaVc_mean, phi_b,
                            self.betaVc_sigma * math.sqrt(1 - phi_b**2) * noise[:, 1], -math.inf, math.inf, beta)
        return CurrentSeries(Vc, _direction(beta, self.convention), np.full(n, self.w_c))


@njit
def _mss_demo_kernel(n, h, k_V, k_beta, w_V, w_beta, Vc_d, beta_d, Vc0, beta0, s_beta, s_V, nz, Vc, beta):
    """MSS ``SIMremus100`` method 4, step i: relax (or reset) speed, then direction, then add noise."""
    v = 0.0
    b = 0.0
    aV = math.exp(-h * w_V)
    aB = math.exp(-h * w_beta)
    for i in range(n):
        if i > k_V:
            v = aV * v + (1.0 - aV) * Vc_d
        else:
            v = Vc0
        if i > k_beta:
            b = aB * b + (1.0 - aB) * beta_d
        else:
            b = beta0
        b = b + s_beta * nz[i, 0]
        v = v + s_V * nz[i, 1]
        Vc[i] = v
        beta[i] = b


@dataclass(frozen=True)
class MSSDemoCurrent:
    """The current of MSS ``SIMremus100`` control method 4 (``CRAFT/AUV/SIMremus100.m``).

    Every step ``i`` (``t_i = i h``): ``Vc = 0.5`` for ``t_i <= 800`` s, afterwards
    ``Vc <- e^{-h w_V} Vc + (1 - e^{-h w_V}) 0.65``; ``betaVc = 150 deg`` for ``t_i <= 500`` s,
    afterwards it relaxes to 160 deg with ``w_beta = 0.1``; then ``betaVc += s_beta N(0,1)`` and
    ``Vc += 0.002 N(0,1)``. ``variant="head"``: ``w_V = 0.05``, ``s_beta = 0.001`` rad;
    ``variant="2024"``: ``w_V = 0.1``, ``s_beta = 0.05 deg``. ``w_c`` = 0.1 m/s constant.

    Octave's random stream cannot be reproduced; to replay the reference run use :class:`ReplayCurrent`
    on the logged ``Vc``/``betaVc`` columns.
    """

    variant: str = "head"
    w_c: float = 0.1
    t_speed_change: float = 800.0
    t_direction_change: float = 500.0

    def __post_init__(self):
        _choice("variant", self.variant, ("head", "2024"))
        _set(self, "w_c", _num("w_c", self.w_c))
        _set(self, "t_speed_change", _num("t_speed_change", self.t_speed_change, lo=0.0))
        _set(self, "t_direction_change", _num("t_direction_change", self.t_direction_change, lo=0.0))

    def sample(self, n: int, h: float, rng: np.random.Generator | None = None) -> CurrentSeries:
        n, h = _check_grid(n, h)
        rng = _need_rng(rng)
        nz = rng.standard_normal((n, 2))
        head = self.variant == "head"
        Vc = np.empty(n)
        beta = np.empty(n)
        _mss_demo_kernel(
            n, h,
            _ticks("t_speed_change", self.t_speed_change, h), _ticks("t_direction_change", self.t_direction_change, h),
            0.05 if head else 0.1, 0.1, 0.65, math.radians(160.0), 0.5, math.radians(150.0),
            0.001 if head else math.radians(1.0) / 20.0, 0.002, nz, Vc, beta,
        )
        return CurrentSeries(Vc, beta, np.full(n, self.w_c))


@njit
def _wrap_towards(b, two_pi):
    """``(b + pi) % two_pi - pi`` (Python's float modulo), bit for bit, without the modulo when
    ``b + pi`` already lies in ``[0, two_pi)`` (where the modulo returns its argument exactly)."""
    t = b + math.pi
    if t >= 0.0 and t < two_pi:
        return t - math.pi
    return t % two_pi - math.pi


@njit
def _paper_held_kernel(per, k_c, m_v, s_v, beta_after, s_b, z_v, z_b, u_w, vertical, zero_mean, mid, sign,
                       conv_from, Vc, beta, w):
    """:class:`PaperCurrent` with white noise held over ``per`` base steps: fills ``Vc`` and ``beta``
    from tick ``k_c`` on (before it they hold the initial values), wraps ``beta`` to MSS's
    'towards' direction in [-pi, pi) and fills ``w`` from the uniform draws ``u_w`` (zero when
    ``vertical`` is false). Element for element the same arithmetic as the numpy expressions of
    :meth:`PaperCurrent.sample` for the other options."""
    n = Vc.shape[0]
    two_pi = 2.0 * math.pi
    # every value depends on the tick only through its sample j = i // per (and i >= k_c): compute
    # each held sample once and store it over its ticks (the same operations as per tick)
    n_samp = (n + per - 1) // per
    for j in range(n_samp):
        i0 = j * per
        i1 = min(i0 + per, n)
        if vertical:
            wv = u_w[j]
            if zero_mean:
                wv = wv - mid
            wj = sign * wv
        else:
            wj = sign * 0.0
        if i1 <= k_c or i0 >= k_c:
            if i0 >= k_c:
                v = m_v + s_v * z_v[j]
                vc = v if v >= 0.0 or v != v else 0.0
                b = beta_after + s_b * z_b[j]
            else:
                vc = Vc[i0]
                b = beta[i0]
            if conv_from:
                b = b + math.pi
            bj = _wrap_towards(b, two_pi)
            for i in range(i0, i1):
                Vc[i] = vc
                beta[i] = bj
                w[i] = wj
        else:  # the change falls inside this sample's ticks
            for i in range(i0, i1):
                if i >= k_c:
                    v = m_v + s_v * z_v[j]
                    Vc[i] = v if v >= 0.0 or v != v else 0.0
                    beta[i] = beta_after + s_b * z_b[j]
                b = beta[i]
                if conv_from:
                    b = b + math.pi
                beta[i] = _wrap_towards(b, two_pi)
                w[i] = wj


PAPER_SPEED_READINGS = ("added", "new-mean")
PAPER_NOISE = ("per-sample", "per-step", "gauss-markov")
PAPER_VERTICAL = ("uniform-current", "zero-mean-uniform", "zero-mean-wave", "none")


@dataclass(frozen=True)
class PaperCurrent:
    """The paper's disturbance (Section "Simulation"), every ambiguous reading an option.

    "A horizontal current with a constant speed of 0.5 m/s ... at a constant angle of 150 degrees.
    After running half of the simulation, the current is turned to time-varying signal by adding a
    normally distributed noise with an average value of 0.15 m/s and standard deviation of 0.02, and
    its direction is changed to be normally distributed with an average value of 160 degrees and
    standard deviation of 0.1. In the vertical plane, the ocean wave is simulated as a uniformly
    distributed random signal ranging in [0.4, 0.8] m/s."

    Fields (defaults = the readings chosen in ``docs/simulation.md``):

    * ``Vc0`` (m/s) = 0.5, ``betaVc0`` (rad) = 150 deg: before the change.
    * ``t_change`` (s): time of the change; ``None`` = half of the sampled horizon ``n h / 2``.
    * ``speed_reading``: ``"added"`` (mean after = Vc0 + ``speed_offset`` = 0.65 m/s, the MSS demo's
      value) or ``"new-mean"`` (mean after = ``speed_offset`` = 0.15 m/s).
    * ``speed_offset`` (m/s) = 0.15, ``speed_std`` (m/s) = 0.02.
    * ``betaVc_after`` (rad) = 160 deg; ``direction_std`` = 0.1 in ``direction_std_unit``
      (``"deg"`` default, or ``"rad"``).
    * ``noise``: ``"per-sample"`` (a new draw every ``sample_period`` s, held; the paper's 10 Hz),
      ``"per-step"`` (every base step), ``"gauss-markov"`` (MSS-like: from the change on, the values
      relax from the old to the new means with time constants ``tau_Vc``/``tau_beta`` = 20 s / 10 s
      (MSS HEAD's 1/0.05 and 1/0.1), driven by noise every base step; stationary std = the given std).
      In ``"per-sample"``/``"per-step"`` the change is a step and the noise is white.
    * ``vertical``: ``"uniform-current"`` (w_c ~ U[low, high], drawn like the noise, mean 0.6: the
      literal reading), ``"zero-mean-uniform"`` (U[low, high] minus its midpoint),
      ``"zero-mean-wave"`` (``A_j sin(2 pi t / wave_period)`` with amplitude ``A_j ~ U[low, high]``
      redrawn each period) or ``"none"``; ``vertical_sign`` = +1 (positive down, MSS) or -1.
      The vertical disturbance acts for the whole run.
    * ``convention``: ``"towards"`` (MSS ``betaVc``) or ``"from"`` (150 deg is where it comes from).
    """

    Vc0: float = 0.5
    betaVc0: float = math.radians(150.0)
    t_change: float | None = None
    speed_reading: str = "added"
    speed_offset: float = 0.15
    speed_std: float = 0.02
    betaVc_after: float = math.radians(160.0)
    direction_std: float = 0.1
    direction_std_unit: str = "deg"
    noise: str = "per-sample"
    sample_period: float = 0.1
    tau_Vc: float = 20.0
    tau_beta: float = 10.0
    vertical: str = "uniform-current"
    vertical_low: float = 0.4
    vertical_high: float = 0.8
    vertical_sign: float = 1.0
    wave_period: float = 8.0
    convention: str = "towards"

    def __post_init__(self):
        _set(self, "Vc0", _num("Vc0", self.Vc0, lo=0.0))
        _set(self, "betaVc0", _num("betaVc0", self.betaVc0))
        if self.t_change is not None:
            _set(self, "t_change", _num("t_change", self.t_change, lo=0.0))
        _choice("speed_reading", self.speed_reading, PAPER_SPEED_READINGS)
        _set(self, "speed_offset", _num("speed_offset", self.speed_offset))
        _set(self, "speed_std", _num("speed_std", self.speed_std, lo=0.0))
        _set(self, "betaVc_after", _num("betaVc_after", self.betaVc_after))
        _set(self, "direction_std", _num("direction_std", self.direction_std, lo=0.0))
        _choice("direction_std_unit", self.direction_std_unit, ("deg", "rad"))
        _choice("noise", self.noise, PAPER_NOISE)
        for name in ("sample_period", "tau_Vc", "tau_beta", "wave_period"):
            _set(self, name, _num(name, getattr(self, name), lo=0.0, strict=True))
        _choice("vertical", self.vertical, PAPER_VERTICAL)
        _set(self, "vertical_low", _num("vertical_low", self.vertical_low))
        _set(self, "vertical_high", _num("vertical_high", self.vertical_high))
        if self.vertical_high < self.vertical_low:
            raise ConfigError("vertical_high", f"must be >= vertical_low ({self.vertical_low}), got {self.vertical_high}")
        if self.vertical_sign not in (1, -1, 1.0, -1.0):
            raise ConfigError("vertical_sign", f"must be +1 or -1, got {self.vertical_sign!r}")
        _set(self, "vertical_sign", float(self.vertical_sign))
        _choice("convention", self.convention, ("towards", "from"))

    @property
    def Vc_after_mean(self) -> float:
        """Mean speed after the change (m/s)."""
        return self.Vc0 + self.speed_offset if self.speed_reading == "added" else self.speed_offset

    @property
    def direction_std_rad(self) -> float:
        return math.radians(self.direction_std) if self.direction_std_unit == "deg" else self.direction_std

    def sample(self, n: int, h: float, rng: np.random.Generator | None = None) -> CurrentSeries:
        n, h = _check_grid(n, h)
        rng = _need_rng(rng)
        k_c = n // 2 if self.t_change is None else _ticks("t_change", self.t_change, h)
        k_c = min(k_c, n)
        per = 1 if self.noise == "per-step" else _ticks("sample_period", self.sample_period, h)
        if per < 1:
            raise ConfigError("sample_period", f"must be at least one base step h = {h:g} s")
        n_samp = -(-n // per)
        Vc = np.full(n, self.Vc0)
        beta = np.full(n, self.betaVc0)
        m_v = self.Vc_after_mean
        s_b = self.direction_std_rad
        if self.noise == "gauss-markov":
            idx = np.arange(n) // per  # sample index of each base step
            # MSS-like: from the change on, first-order relaxation from the old values towards the new
            # means, driven every base step; stationary std = speed_std / direction_std
            z = rng.standard_normal((n, 2))
            if k_c < n:
                phi_v = math.exp(-h / self.tau_Vc)
                phi_b = math.exp(-h / self.tau_beta)
                out_v = np.empty(n - k_c)
                out_b = np.empty(n - k_c)
                _first_order_kernel(self.Vc0, m_v, phi_v, self.speed_std * math.sqrt(1 - phi_v**2) * z[k_c:, 0],
                                    0.0, math.inf, out_v)
                _first_order_kernel(self.betaVc0, self.betaVc_after, phi_b, s_b * math.sqrt(1 - phi_b**2) * z[k_c:, 1],
                                    -math.inf, math.inf, out_b)
                Vc[k_c:] = out_v
                beta[k_c:] = out_b
        elif self.vertical in ("uniform-current", "zero-mean-uniform", "none"):
            # compiled fill of the held samples: the same draws in the same order, the same arithmetic
            z_v = rng.standard_normal(n_samp)
            z_b = rng.standard_normal(n_samp)
            if self.vertical == "none":
                u_w = np.zeros(0)
            else:
                u_w = rng.uniform(self.vertical_low, self.vertical_high, n_samp)
            w = np.empty(n)
            _paper_held_kernel(per, k_c, m_v, self.speed_std, self.betaVc_after, s_b, z_v, z_b, u_w,
                               self.vertical != "none", self.vertical == "zero-mean-uniform",
                               0.5 * (self.vertical_low + self.vertical_high), self.vertical_sign,
                               self.convention == "from", Vc, beta, w)
            return CurrentSeries(Vc, beta, w)
        else:
            idx = np.arange(n) // per  # sample index of each base step
            z_v = rng.standard_normal(n_samp)
            z_b = rng.standard_normal(n_samp)
            if k_c < n:
                j = idx[k_c:]
                Vc[k_c:] = np.maximum(m_v + self.speed_std * z_v[j], 0.0)
                beta[k_c:] = self.betaVc_after + s_b * z_b[j]

        t = np.arange(n) * h
        if self.vertical in ("uniform-current", "zero-mean-uniform"):
            w = rng.uniform(self.vertical_low, self.vertical_high, n_samp)[idx]
            if self.vertical == "zero-mean-uniform":
                w = w - 0.5 * (self.vertical_low + self.vertical_high)
        elif self.vertical == "zero-mean-wave":
            period_idx = np.floor(t / self.wave_period).astype(np.int64)
            amps = rng.uniform(self.vertical_low, self.vertical_high, int(period_idx[-1]) + 1)
            w = amps[period_idx] * np.sin(2.0 * math.pi * t / self.wave_period)
        else:
            w = np.zeros(n)
        return CurrentSeries(Vc, _direction(beta, self.convention), self.vertical_sign * np.asarray(w, dtype=float))


@dataclass(frozen=True)
class ReplayCurrent:
    """Replay given samples ``(t, Vc, betaVc, w_c)`` on the simulation grid.

    ``t`` (s, strictly increasing), ``Vc`` (m/s), ``betaVc`` (rad, towards) arrays of one length;
    ``w_c`` an array of that length or a scalar (m/s). ``method``: ``"hold"`` (zero-order hold: the
    last sample at or before ``t_i``) or ``"linear"`` (linear interpolation; the direction is unwrapped
    first). Before the first / after the last sample the end values are held.
    """

    t: tuple
    Vc: tuple
    betaVc: tuple
    w_c: object = 0.0
    method: str = "hold"

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float).reshape(-1)
        if t.size < 1 or not np.all(np.isfinite(t)):
            raise ConfigError("t", "must be a non-empty finite array of times (s)")
        if t.size > 1 and not np.all(np.diff(t) > 0):
            raise ConfigError("t", "must be strictly increasing")
        arrs = {}
        for name in ("Vc", "betaVc"):
            a = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            if a.shape != t.shape:
                raise ConfigError(name, f"must have the length of t ({t.size}), got {a.size}")
            if not np.all(np.isfinite(a)):
                raise ConfigError(name, "must be finite")
            arrs[name] = a
        w = np.asarray(self.w_c, dtype=float)
        if w.ndim == 0:
            w = np.full(t.shape, float(w))
        w = w.reshape(-1)
        if w.shape != t.shape or not np.all(np.isfinite(w)):
            raise ConfigError("w_c", f"must be a finite scalar or an array of length {t.size}")
        _choice("method", self.method, ("hold", "linear"))
        for name, a in (("t", t), ("Vc", arrs["Vc"]), ("betaVc", arrs["betaVc"]), ("w_c", w)):
            a.flags.writeable = False
            _set(self, name, a)

    def sample(self, n: int, h: float, rng: np.random.Generator | None = None) -> CurrentSeries:
        n, h = _check_grid(n, h)
        tg = np.arange(n) * h
        if self.method == "linear":
            beta_u = np.unwrap(self.betaVc)
            return CurrentSeries(np.interp(tg, self.t, self.Vc), np.interp(tg, self.t, beta_u),
                                 np.interp(tg, self.t, self.w_c))
        # zero-order hold; a tolerance of 1e-9 h so that grid times equal to sample times pick that sample
        j = np.searchsorted(self.t, tg + 1e-9 * h, side="right") - 1
        j = np.clip(j, 0, self.t.size - 1)
        return CurrentSeries(self.Vc[j].copy(), self.betaVc[j].copy(), self.w_c[j].copy())


_TYPES = {
    "none": NoCurrent,
    "constant": ConstantCurrent,
    "gauss-markov": GaussMarkovCurrent,
    "mss-demo": MSSDemoCurrent,
    "paper": PaperCurrent,
    "replay": ReplayCurrent,
}


def make_current(kind: str, **params):
    """The current model called ``kind`` (one of :data:`CURRENT_TYPES`) built with ``params``."""
    try:
        cls = _TYPES[kind]
    except (KeyError, TypeError):
        raise ConfigError("current.type", f"unknown current type {kind!r}; known: {', '.join(CURRENT_TYPES)}") from None
    try:
        return cls(**params)
    except TypeError as exc:
        raise ConfigError("current", f"{kind}: {exc}") from None


def paper_current_deg(**kw) -> PaperCurrent:
    """Config-boundary helper: :class:`PaperCurrent` with ``betaVc0_deg``/``betaVc_after_deg`` in degrees."""
    for name in ("betaVc0", "betaVc_after"):
        if f"{name}_deg" in kw:
            kw[name] = math.radians(float(kw.pop(f"{name}_deg")))
    return PaperCurrent(**kw)
