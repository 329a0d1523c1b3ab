"""Seeded sensor models for simulation: DVL, heading/attitude (AHRS), depth, GPS.

Each is a frozen params dataclass (SI inside; the defaults are *typical datasheet values* for the
class of sensor an Iver 3 / REMUS 100 carries, cited from the manufacturers' published accuracy
classes, not from a particular sheet):

* :class:`DvlSpec`: a 600 kHz bottom-tracking DVL (e.g. Teledyne RDI Explorer/Pathfinder, Nortek DVL1000
  class): long-term accuracy about +-0.4 % of speed +-0.2 cm/s, single-ping noise about 1 cm/s at
  AUV speeds, bottom lock up to about 80 m altitude. Modelled as a constant scale error (drawn per run,
  1-sigma ``scale_std``), a constant offset (1-sigma ``offset_std`` per axis), white noise per ping
  (``noise_std``) and bottom-lock loss (above ``max_altitude_m``, and random losses at
  ``loss_rate_per_s`` lasting ``loss_s``).
* :class:`HeadingSpec`: a magnetic-compass AHRS (e.g. OceanServer OS5000 class, as on the Iver):
  heading accuracy about 0.5 deg RMS level, pitch/roll about 0.2 deg. A constant heading bias (drawn
  per run) plus white noise per sample.
* :class:`DepthSpec`: a strain-gauge pressure sensor, 0.1 % of a 100 m full scale: white noise
  ``noise_std`` = 0.02 m (typical datasheet resolution/noise; the 0.1 m accuracy is mostly a fixed
  offset that calibration at the surface removes).
* :class:`GpsSpec`: a consumer GNSS receiver (u-blox class, 2.5 m CEP): white noise per fix
  ``sigma_m`` per axis, latency ``delay_s``; fixes only at the surface (antenna above water). The
  degraded *first fix* after surfacing (the Day 1 jump) is the simulated frontseat's ``gps_jump``
  fault, not part of the receiver model.

:class:`SensorSuite` draws the per-run constants from its seed at construction and the noise from
the same generator afterwards, so a seed fixes everything.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from auvguide.core.errors import ConfigError, require_positive


def _nonneg(obj, *names):
    for n in names:
        object.__setattr__(obj, n, require_positive(n, getattr(obj, n), allow_zero=True))


@dataclass(frozen=True)
class DvlSpec:
    """DVL error model (see the module docstring). ``scale_std`` (-), ``offset_std``, ``noise_std`` (m/s),
    ``max_altitude_m`` (m), ``loss_rate_per_s`` (1/s), ``loss_s`` (s)."""

    scale_std: float = 0.004
    offset_std: float = 0.002
    noise_std: float = 0.01
    max_altitude_m: float = 80.0
    loss_rate_per_s: float = 0.0
    loss_s: float = 5.0

    def __post_init__(self):
        _nonneg(self, "scale_std", "offset_std", "noise_std", "loss_rate_per_s")
        for n in ("max_altitude_m", "loss_s"):
            object.__setattr__(self, n, require_positive(n, getattr(self, n)))


@dataclass(frozen=True)
class HeadingSpec:
    """AHRS error model: heading bias 1-sigma ``bias_std`` (rad, drawn per run), heading noise
    ``noise_std`` (rad), pitch and roll noise ``attitude_noise_std`` (rad)."""

    bias_std: float = math.radians(0.5)
    noise_std: float = math.radians(0.2)
    attitude_noise_std: float = math.radians(0.2)

    def __post_init__(self):
        _nonneg(self, "bias_std", "noise_std", "attitude_noise_std")


@dataclass(frozen=True)
class DepthSpec:
    """Pressure depth: white noise ``noise_std`` (m)."""

    noise_std: float = 0.02

    def __post_init__(self):
        _nonneg(self, "noise_std")


@dataclass(frozen=True)
class GpsSpec:
    """GNSS receiver: ``sigma_m`` (m, 1-sigma per axis per fix), ``delay_s`` (s, latency); fixes only
    while the antenna is out of the water (depth < ``surface_depth_m``)."""

    sigma_m: float = 2.5
    delay_s: float = 0.2
    surface_depth_m: float = 0.3

    def __post_init__(self):
        _nonneg(self, "sigma_m", "delay_s")
        object.__setattr__(self, "surface_depth_m", require_positive("surface_depth_m", self.surface_depth_m))


@dataclass(frozen=True)
class SensorSpec:
    """The four sensor models together."""

    dvl: DvlSpec = field(default_factory=DvlSpec)
    heading: HeadingSpec = field(default_factory=HeadingSpec)
    depth: DepthSpec = field(default_factory=DepthSpec)
    gps: GpsSpec = field(default_factory=GpsSpec)

    @classmethod
    def parse(cls, spec: str | None) -> "SensorSpec | None":
        """``"typical"`` (the defaults), ``"none"``/empty (None), or ``typical,dvl.noise_std=0.02,...``
        with keys ``<sensor>.<field>`` in SI (angles in rad)."""
        if spec is None or spec.strip() in ("", "none", "off"):
            return None
        items = [s.strip() for s in spec.split(",") if s.strip()]
        if items and items[0] == "typical":
            items = items[1:]
        parts = {"dvl": {}, "heading": {}, "depth": {}, "gps": {}}
        types = {"dvl": DvlSpec, "heading": HeadingSpec, "depth": DepthSpec, "gps": GpsSpec}
        for it in items:
            if "=" not in it or "." not in it.split("=", 1)[0]:
                raise ConfigError("sensors", f"{it!r} is not <sensor>.<field>=value (or 'typical')")
            k, v = (s.strip() for s in it.split("=", 1))
            sensor, name = k.split(".", 1)
            if sensor not in types:
                raise ConfigError(f"sensors.{sensor}", f"unknown sensor (known: {', '.join(types)})")
            known = types[sensor].__dataclass_fields__
            if name not in known:
                raise ConfigError(f"sensors.{k}", f"unknown field (known: {', '.join(known)})")
            try:
                parts[sensor][name] = float(v)
            except ValueError:
                raise ConfigError(f"sensors.{k}", f"must be a number, got {v!r}") from None
        try:
            return cls(**{s: types[s](**kw) for s, kw in parts.items()})
        except ConfigError as exc:
            raise ConfigError(f"sensors.{exc.field}", str(exc).split(": ", 1)[-1]) from None


class SensorSuite:
    """Seeded sensor outputs for one run. Per-run constants are drawn at construction."""

    def __init__(self, spec: SensorSpec, seed: int):
        self.spec = spec
        self.rng = np.random.default_rng([int(seed), 0x5E45])
        d, hd = spec.dvl, spec.heading
        self.dvl_scale = float(self.rng.normal(0.0, d.scale_std)) if d.scale_std > 0 else 0.0
        self.dvl_offset = self.rng.normal(0.0, d.offset_std, 3) if d.offset_std > 0 else np.zeros(3)
        self.heading_bias = float(self.rng.normal(0.0, hd.bias_std)) if hd.bias_std > 0 else 0.0
        self.loss_left = 0.0

    def dvl(self, nu_body, altitude: float, dt: float) -> tuple[float, float, float] | None:
        """Measured body velocity (m/s) over ground for the true ``nu_body``; None without bottom lock.
        ``dt``: time since the last ping (s), for the random losses."""
        d = self.spec.dvl
        if d.loss_rate_per_s > 0:
            if self.loss_left > 0:
                self.loss_left -= dt
            elif self.rng.random() < d.loss_rate_per_s * dt:
                self.loss_left = d.loss_s
        if self.loss_left > 0 or altitude > d.max_altitude_m:
            return None
        nu = np.asarray(nu_body, dtype=float)
        out = nu * (1.0 + self.dvl_scale) + self.dvl_offset
        if d.noise_std > 0:
            out = out + self.rng.normal(0.0, d.noise_std, 3)
        return float(out[0]), float(out[1]), float(out[2])

    def attitude(self, phi: float, theta: float, psi: float) -> tuple[float, float, float]:
        """Measured (phi, theta, psi) (rad); the heading is not wrapped here."""
        h = self.spec.heading
        n = self.rng.normal(0.0, 1.0, 3)
        return (phi + h.attitude_noise_std * n[0], theta + h.attitude_noise_std * n[1],
                psi + self.heading_bias + h.noise_std * n[2])

    def depth(self, z: float) -> float:
        s = self.spec.depth.noise_std
        return float(z + (self.rng.normal(0.0, s) if s > 0 else 0.0))

    def gps_noise(self) -> np.ndarray:
        s = self.spec.gps.sigma_m
        return self.rng.normal(0.0, s, 2) if s > 0 else np.zeros(2)

    # -- pre-drawn noise for the closed-loop simulator ------------------------------------------
    def draw_ticks(self, n: int, dt: float) -> np.ndarray:
        """Noise for ``n`` sensor samples ``dt`` (s) apart, drawn now from this suite's generator (after
        its per-run constants), as the ``(n, NOISE_N)`` block the closed-loop simulator reads (layout
        ``NZ_*``): DVL noise (3, m/s), attitude noise phi, theta, psi (3, rad), depth noise (m), GPS
        noise n, e (2, m), and 1.0 where a random bottom-lock loss is under way (the process of
        :meth:`dvl`: a loss starts with probability ``loss_rate_per_s dt`` per sample, lasts ``loss_s``)."""
        n = int(n)
        sp = self.spec
        out = np.zeros((n, NOISE_N))
        if n == 0:
            return out
        z = self.rng.standard_normal((n, 9))
        out[:, NZ_DVL:NZ_DVL + 3] = sp.dvl.noise_std * z[:, 0:3]
        out[:, NZ_ATT:NZ_ATT + 2] = sp.heading.attitude_noise_std * z[:, 3:5]
        out[:, NZ_ATT + 2] = sp.heading.noise_std * z[:, 5]
        out[:, NZ_DEPTH] = sp.depth.noise_std * z[:, 6]
        out[:, NZ_GPS:NZ_GPS + 2] = sp.gps.sigma_m * z[:, 7:9]
        d = sp.dvl
        if d.loss_rate_per_s > 0:
            u = self.rng.random(n)
            p = d.loss_rate_per_s * dt
            left = self.loss_left
            lost = out[:, NZ_LOST]
            for k in range(n):
                if left > 0:
                    left -= dt
                elif u[k] < p:
                    left = d.loss_s
                if left > 0:
                    lost[k] = 1.0
            self.loss_left = left
        return out


# layout of SensorSuite.draw_ticks (the simulator's pre-drawn noise block)
NZ_DVL = 0
NZ_ATT = 3
NZ_DEPTH = 6
NZ_GPS = 7
NZ_LOST = 9
NOISE_N = 10
