"""Sensors and the navigation filter inside the closed-loop simulator (``simulate(..., navigation=...)``).

Without navigation the simulator hands the guidance the true position. With a :class:`NavSimConfig`
the guidance flies on what a vehicle would know, computed inside the compiled loop at each guidance
tick (period ``dt``) by :func:`nav_tick_kernel`:

* **DVL** (bottom track): ``nu_m = nu (1 + scale) + offset + noise`` (per-run scale and offset drawn
  from :class:`~auvguide.navigation.sensors.DvlSpec`, white noise per sample); no bottom lock above
  ``max_altitude_m`` over a flat seabed at ``seabed_depth_m`` and during random losses.
* **AHRS**: ``(phi, theta, psi)_m = (phi, theta, psi + bias) + noise``.
* **Dead reckoning**: ``p_dr += dt v_m``, ``v_m`` the DVL velocity rotated to NED by the measured
  attitude (the last valid ``v_m`` while the DVL has no lock).
* **Depth**: ``z_m = z + noise`` (what the guidance gets as ``z``).
* **GPS**: a fix every ``gps_period_s`` while the true depth is above ``gps.surface_depth_m``:
  the true horizontal position plus noise (``gps.sigma_m`` per axis), delivered ``gps.delay_s`` later
  (rounded to guidance ticks); the first fix after a dive carries ``first_fix_jump_m`` (the
  degraded first fix after surfacing).
* **Estimate handed to the guidance**: with ``filter=None`` the raw dead reckoning, snapped to each
  fix as it arrives (a frontseat without a filter); with :class:`NavFilterParams` the filter of
  :mod:`auvguide.navigation.filter` (the same compiled kernels) predicting with ``v_m`` and gating
  each fix, its *blended output*, and its reliability flag for the law's fault-tolerant hold.

All noise is pre-drawn before the run from a :class:`~auvguide.navigation.sensors.SensorSuite`
seeded per run, so a seed fixes everything and the compiled loop stays free of random generators.
The filter starts at the true initial position (a launch at a surveyed point).

Record: channels :data:`NAV_CHANNELS`: ``x_nav, y_nav, z_nav`` (m, what the guidance saw),
``nav_reliable`` (1/0), ``nav_fix`` (1: a fix was accepted (or, without a filter, snapped to)
since the previous record row, -1: rejected, 0: none) and ``x_e_true, y_e_true, z_e_true`` (m, the
track errors of the *true* position from the segment the guidance flies; ``x_e, y_e, z_e`` are the
guidance's own, from the estimate; written by the loop).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from auvguide.core.errors import ConfigError, require_positive
from auvguide.core.jit import njit
from auvguide.navigation import kernels as K
from auvguide.navigation.filter import NavFilterParams
from auvguide.navigation.sensors import NOISE_N, NZ_ATT, NZ_DEPTH, NZ_DVL, NZ_GPS, NZ_LOST, SensorSpec, SensorSuite

NAV_CHANNELS = ("x_nav", "y_nav", "z_nav", "nav_reliable", "nav_fix", "x_e_true", "y_e_true", "z_e_true")
NAV_CH = len(NAV_CHANNELS)

# nav vector (per run: the per-run sensor constants are written by ``run_vector``)
NV_ON = 0
NV_FILTER = 1
NV_HOLD_UNREL = 2  # the law's freeze_unreliable
NV_HOLD_SAT = 3  # the law's freeze_saturated
NV_DR_LIM = 4  # rudder limit (rad)
NV_DS_LIM = 5  # stern-plane limit (rad)
NV_THETA_LIM = 6  # the law's pitch-command limit (rad)
NV_GPS_EVERY = 7  # guidance ticks between fixes
NV_GPS_DELAY = 8  # guidance ticks of receiver latency
NV_SURFACE = 9  # fixes while z < this (m)
NV_SEABED = 10  # seabed depth (m) for the DVL altitude; < 0: none (always in range)
NV_MAX_ALT = 11  # DVL bottom-lock altitude (m)
NV_JUMP = 12  # (2) first fix after a dive: added offset (m, NED)
NV_SCALE = 14  # DVL scale error (-)
NV_OFFSET = 15  # (3) DVL offset (m/s, body)
NV_BIAS = 18  # heading bias (rad)
NV_SIGMA = 19  # fix 1-sigma handed to the filter (m): the filter's sigma_gps
NV_PV = 20  # the filter's params vector (K.PV_N)
NV_RECOVER = NV_PV + K.PV_N  # the law's hold_recover_s (s; 0: no recovery ramp)
NV_N = NV_RECOVER + 1

# navigation state (per run) before the filter state
D_PN = 0  # raw dead reckoning (m)
D_VN = 2  # last valid measured NED velocity (m/s)
D_NEXT_GPS = 4  # first guidance tick of the next fix
D_PEND = 5  # guidance tick at which the pending fix arrives (-1: none)
D_FIX = 6  # (2) the pending fix (m)
D_DIVED = 8  # 1 after a dive below the surface threshold (the next fix carries the jump)
D_EVENT = 9  # latched fix event for the record
D_OUT = 10  # (3) x, y, z handed to the guidance
D_REL = 13  # 1 reliable
D_N_ACC = 14
D_N_REJ = 15
D_FOUT = 16  # (K.FIX_N) last fix result
D_F = D_FOUT + K.FIX_N  # the filter's state vector starts here


@dataclass(frozen=True)
class NavSimConfig:
    """Navigation in the closed-loop simulator (SI). See the module docstring.

    Attributes:
        sensors: the sensor models (:class:`SensorSpec`; defaults are typical datasheet values).
        filter: the navigation filter's params, or ``None``: raw dead reckoning snapped to each fix.
        gps_period_s: time between fixes at the surface (s), 1.0 (a 1 Hz receiver); an integer
            multiple of the guidance period.
        seabed_depth_m: flat seabed depth (m) for the DVL's altitude (inf: always in range).
        first_fix_jump_m: ``(n, e)`` (m) added to the first fix after each dive (the degraded first
            fix after surfacing), ``(0, 0)``.
        seed: sensor seed when the run has no generator (``run_plan(..., nav_seed=)`` overrides it;
            with a generator the seed is drawn from it after the current).
        dvl_scale, dvl_offset, heading_bias: fixed per-run constants (-, body ``(u, v, w)`` m/s, rad)
            instead of the drawn ones (None: drawn from the spec), for runs with a known error.
    """

    sensors: SensorSpec = field(default_factory=SensorSpec)
    filter: NavFilterParams | None = field(default_factory=NavFilterParams)
    gps_period_s: float = 1.0
    seabed_depth_m: float = math.inf
    first_fix_jump_m: tuple = (0.0, 0.0)
    seed: int = 0
    dvl_scale: float | None = None
    dvl_offset: tuple | None = None
    heading_bias: float | None = None

    def __post_init__(self):
        if not isinstance(self.sensors, SensorSpec):
            raise ConfigError("navigation.sensors", f"must be a SensorSpec, got {type(self.sensors).__name__}")
        if self.filter is not None and not isinstance(self.filter, NavFilterParams):
            raise ConfigError("navigation.filter", f"must be NavFilterParams or None, got {type(self.filter).__name__}")
        object.__setattr__(self, "gps_period_s", require_positive("navigation.gps_period_s", self.gps_period_s))
        try:
            sb = float(self.seabed_depth_m)
        except (TypeError, ValueError):
            raise ConfigError("navigation.seabed_depth_m", f"must be a number (m), got {self.seabed_depth_m!r}") from None
        if math.isnan(sb) or sb <= 0:
            raise ConfigError("navigation.seabed_depth_m", f"must be > 0 (inf allowed), got {self.seabed_depth_m!r}")
        object.__setattr__(self, "seabed_depth_m", sb)
        try:
            j = tuple(float(v) for v in self.first_fix_jump_m)
        except (TypeError, ValueError):
            raise ConfigError("navigation.first_fix_jump_m", f"must be (n, e) in m, got {self.first_fix_jump_m!r}") from None
        if len(j) != 2 or not all(math.isfinite(v) for v in j):
            raise ConfigError("navigation.first_fix_jump_m", f"must be a finite (n, e) in m, got {self.first_fix_jump_m!r}")
        object.__setattr__(self, "first_fix_jump_m", j)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ConfigError("navigation.seed", f"must be an integer >= 0, got {self.seed!r}")
        for name in ("dvl_scale", "heading_bias"):
            v = getattr(self, name)
            if v is not None:
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                    raise ConfigError(f"navigation.{name}", f"must be a finite number or None, got {v!r}")
                object.__setattr__(self, name, float(v))
        if self.dvl_offset is not None:
            try:
                o = tuple(float(v) for v in self.dvl_offset)
            except (TypeError, ValueError):
                raise ConfigError("navigation.dvl_offset", f"must be (u, v, w) in m/s, got {self.dvl_offset!r}") from None
            if len(o) != 3 or not all(math.isfinite(v) for v in o):
                raise ConfigError("navigation.dvl_offset", f"must be a finite (u, v, w) in m/s, got {self.dvl_offset!r}")
            object.__setattr__(self, "dvl_offset", o)
        if self.sensors.gps.delay_s > self.gps_period_s:
            raise ConfigError("navigation.sensors.gps.delay_s",
                              f"must be <= gps_period_s = {self.gps_period_s} s, got {self.sensors.gps.delay_s}")


def hold_vector(params, heading_delta_max: float, pitch_delta_max: float, theta_limit: float) -> np.ndarray:
    """The nav vector of a run without navigation: only the law's hold options and the limits."""
    nv = np.zeros(NV_N)
    nv[NV_HOLD_UNREL] = 1.0 if getattr(params, "freeze_unreliable", False) else 0.0
    nv[NV_HOLD_SAT] = 1.0 if getattr(params, "freeze_saturated", False) else 0.0
    nv[NV_RECOVER] = float(getattr(params, "hold_recover_s", 0.0))
    nv[NV_DR_LIM] = heading_delta_max
    nv[NV_DS_LIM] = pitch_delta_max
    nv[NV_THETA_LIM] = theta_limit
    return nv


def plan_vector(nav: NavSimConfig, hold: np.ndarray, dt_g: float) -> np.ndarray:
    """The nav vector template of a plan (per-run constants still 0; see :func:`run_arrays`)."""
    nv = hold.copy()
    ge = nav.gps_period_s / dt_g
    if abs(ge - round(ge)) > 1e-9 * max(1.0, ge) or round(ge) < 1:
        raise ConfigError("navigation.gps_period_s",
                          f"{nav.gps_period_s:g} s is not an integer multiple of the guidance period {dt_g:g} s")
    g = nav.sensors.gps
    nv[NV_ON] = 1.0
    nv[NV_FILTER] = 1.0 if nav.filter is not None else 0.0
    nv[NV_GPS_EVERY] = round(ge)
    nv[NV_GPS_DELAY] = round(g.delay_s / dt_g)
    nv[NV_SURFACE] = g.surface_depth_m
    nv[NV_SEABED] = nav.seabed_depth_m if math.isfinite(nav.seabed_depth_m) else -1.0  # -1: no seabed in range
    nv[NV_MAX_ALT] = nav.sensors.dvl.max_altitude_m
    nv[NV_JUMP:NV_JUMP + 2] = nav.first_fix_jump_m
    fp = nav.filter if nav.filter is not None else NavFilterParams()
    nv[NV_SIGMA] = fp.sigma_gps
    nv[NV_PV:NV_PV + K.PV_N] = fp.to_kernel()
    return nv


def run_arrays(nav: NavSimConfig, template: np.ndarray, seed: int, n_g: int, dt_g: float, p0, n_rec: int):
    """Per-run arrays ``(nav vector, noise (n_g, NOISE_N), state, record (NAV_CH, n_rec))``: the
    sensor constants and noise drawn by ``SensorSuite(nav.sensors, seed)``, the filter at ``p0``."""
    suite = SensorSuite(nav.sensors, int(seed))
    nv = template.copy()
    nv[NV_SCALE] = suite.dvl_scale if nav.dvl_scale is None else nav.dvl_scale
    nv[NV_OFFSET:NV_OFFSET + 3] = suite.dvl_offset if nav.dvl_offset is None else nav.dvl_offset
    nv[NV_BIAS] = suite.heading_bias if nav.heading_bias is None else nav.heading_bias
    noise = np.ascontiguousarray(suite.draw_ticks(n_g, dt_g))
    fp = nav.filter if nav.filter is not None else NavFilterParams()
    if nav.filter is not None:
        n_ramp = int(math.ceil(fp.blend_s / nav.gps_period_s)) + 2
        n_hist = int(math.ceil((fp.history_s + 1e-9) / dt_g)) + 2
    else:
        n_ramp = n_hist = 1
    fst = K.new_state(fp.to_kernel(), float(p0[0]), float(p0[1]), 0.0, n_ramp, n_hist)
    st = np.zeros(D_F + fst.shape[0])
    st[D_F:] = fst
    st[D_PN] = p0[0]
    st[D_PN + 1] = p0[1]
    st[D_PEND] = -1.0
    st[D_OUT:D_OUT + 3] = p0
    st[D_REL] = 1.0
    return nv, noise, st, np.zeros((NAV_CH, n_rec))


@njit
def _deliver(nv, st, f, pv, gi, use_filter):
    """The pending fix, if due at tick ``gi``: to the filter (gated) or, without one, the DR set to it."""
    if st[D_PEND] < 0.0 or gi < st[D_PEND]:
        return
    st[D_PEND] = -1.0
    if use_filter:
        if K.nav_fix_kernel(f, pv, st[D_FIX], st[D_FIX + 1], nv[NV_SIGMA], st[D_FOUT:D_FOUT + K.FIX_N]):
            st[D_EVENT] = 1.0
            st[D_N_ACC] += 1.0
        else:
            st[D_EVENT] = -1.0
            st[D_N_REJ] += 1.0
    else:
        st[D_PN] = st[D_FIX]
        st[D_PN + 1] = st[D_FIX + 1]
        st[D_EVENT] = 1.0
        st[D_N_ACC] += 1.0


@njit
def nav_tick_kernel(nv, noise, st, gi, x, u, v, w, phi, theta, psi, dt, pos):
    """One guidance tick ``gi`` (period ``dt``): sensors, dead reckoning, GPS, filter (module
    docstring). Writes the position for the guidance into ``pos`` and returns True when it is reliable."""
    f = st[D_F:]
    pv = nv[NV_PV:NV_PV + K.PV_N]
    use_filter = nv[NV_FILTER] != 0.0
    z_true = x[8]
    # DVL + AHRS -> measured NED velocity (NaN without bottom lock)
    lost = noise[gi, NZ_LOST] != 0.0 or (nv[NV_SEABED] >= 0.0 and nv[NV_SEABED] - z_true > nv[NV_MAX_ALT])
    if lost:
        vn = math.nan
        ve = math.nan
    else:
        sc = 1.0 + nv[NV_SCALE]
        um = u * sc + nv[NV_OFFSET] + noise[gi, NZ_DVL]
        vm = v * sc + nv[NV_OFFSET + 1] + noise[gi, NZ_DVL + 1]
        wm = w * sc + nv[NV_OFFSET + 2] + noise[gi, NZ_DVL + 2]
        vn, ve = K.body_to_ned_kernel(um, vm, wm, phi + noise[gi, NZ_ATT], theta + noise[gi, NZ_ATT + 1],
                                      psi + nv[NV_BIAS] + noise[gi, NZ_ATT + 2])
    if gi > 0:
        if not lost:
            st[D_VN] = vn
            st[D_VN + 1] = ve
        st[D_PN] += dt * st[D_VN]
        st[D_PN + 1] += dt * st[D_VN + 1]
        if use_filter:
            K.nav_predict_kernel(f, pv, dt, vn, ve)
    # GPS: a pending fix that is due arrives (before a new one is sampled, so a delay of a whole
    # period loses nothing), a new fix is sampled at the surface, and a fix without delay arrives at once
    _deliver(nv, st, f, pv, gi, use_filter)
    if z_true < nv[NV_SURFACE]:
        if gi >= st[D_NEXT_GPS]:
            fn = x[6] + noise[gi, NZ_GPS]
            fe = x[7] + noise[gi, NZ_GPS + 1]
            if st[D_DIVED] != 0.0:
                fn += nv[NV_JUMP]
                fe += nv[NV_JUMP + 1]
                st[D_DIVED] = 0.0
            st[D_FIX] = fn
            st[D_FIX + 1] = fe
            st[D_PEND] = gi + nv[NV_GPS_DELAY]
            st[D_NEXT_GPS] = gi + nv[NV_GPS_EVERY]
    else:
        st[D_DIVED] = 1.0
    _deliver(nv, st, f, pv, gi, use_filter)
    if use_filter:
        pos[0] = f[K.S_X] + f[K.S_O]
        pos[1] = f[K.S_X + 1] + f[K.S_O + 1]
        code, _, _ = K.nav_quality_kernel(f, pv)
        reliable = code == K.Q_OK
    else:
        pos[0] = st[D_PN]
        pos[1] = st[D_PN + 1]
        reliable = True
    pos[2] = z_true + noise[gi, NZ_DEPTH]
    st[D_OUT] = pos[0]
    st[D_OUT + 1] = pos[1]
    st[D_OUT + 2] = pos[2]
    st[D_REL] = 1.0 if reliable else 0.0
    return reliable


@njit
def nav_record_kernel(st, nav_rec, j):
    """Record row ``j``: the position the guidance saw, its reliability, the latched fix event (the
    true track errors, rows 5-7, are the loop's)."""
    nav_rec[0, j] = st[D_OUT]
    nav_rec[1, j] = st[D_OUT + 1]
    nav_rec[2, j] = st[D_OUT + 2]
    nav_rec[3, j] = st[D_REL]
    nav_rec[4, j] = st[D_EVENT]
    st[D_EVENT] = 0.0


def n_guidance_ticks(n_ticks: int, g_every: int) -> int:
    """Guidance ticks of a run of ``n_ticks`` base ticks."""
    return (int(n_ticks) - 1) // int(g_every) + 1


__all__ = ["NavSimConfig", "NAV_CHANNELS", "NOISE_N", "nav_tick_kernel"]
