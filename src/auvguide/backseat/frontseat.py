"""A simulated Iver frontseat (UVC stand-in) serving Remote Helm NMEA over TCP.

The vehicle is the REMUS 100 model of :mod:`auvguide.vehicles.remus100` (MSS-equal, integrated by
:func:`auvguide.sim.integrators.rk4_step_kernel` at ``h = 0.05`` s) standing in for the Iver 3, with
the frontseat's own autopilots from :mod:`auvguide.control` (heading PID and pitch PID of the
paper's form, speed PI). The surface is a constraint ``z >= 0``.

Command handling (UVC behaviour as far as public sources show it; the expiry behaviour is this
simulator's choice; docs/backseat.md, "The protocol"):

* ``$OMS``: heading, depth, max pitch, speed for ``timeout`` s. The depth loop turns the depth error
  into a pitch reference ``theta_ref = sat(atan((z - z_cmd) / L), max_pitch)`` (``L`` =
  ``depth_lookahead``), then the pitch PID closes it; the heading PID closes the heading.
* ``$OMP``: fin bytes are applied directly (``omp_decode``) and the motor byte sets the rpm
  ``c_ff * speed``; for ``timeout`` s.
* When the command expires, the simulator falls back to its own mission: mode ``W``, return to the
  launch point at the surface at ``fallback_speed``; then park (mode ``P``, motor off).
* ``$OSD`` answers nothing by itself (sentences are emitted at their own rates); in **lockstep**
  mode each ``$OSD`` advances the simulation by one backseat period and is answered by
  ``$ACK,8,0,0`` after the data of that period (the clock handshake; faults never touch it).
  Simulated time starts with the first ``$OSD``; without an ``$OSD`` for ``lockstep_idle_s`` (wall)
  the simulator free-runs at ``time_scale``.
* Emitted at integer-step rates: ``$OSI``, ``$C``, ``$DVL`` (5 Hz), ``$GPRMC`` (1 Hz; status ``A`` at
  the surface, ``V`` below), ``$OPI`` (0.2 Hz).

Faults (``FaultSpec.parse("latency=0.4,drop=0.05,corrupt=0.1,gps_jump=8,dr_drift=0.03,cut_at=60,cut_for=30,seed=1")``):
latency (s of simulated time every outgoing line is held), dropped lines, corrupted lines (bad
checksum, truncation, a non-ASCII byte, an unknown id, an absurd value re-framed with a valid
checksum), dead-reckoning drift (m/s while submerged, direction ``dr_dir_deg``) corrected by the
first GPS fix at the surface, a GPS position jump (m, random direction, decaying over
``gps_settle_s``) at each surfacing (the directions come from their own generator of ``seed``: the
k-th surfacing of a seed jumps the same way whatever the backseat commanded before), a cut link (the client socket is closed and the port refuses
connections from ``cut_at`` for ``cut_for`` s of simulated time; on a pseudo-terminal: a dead line,
nothing sent, input discarded), one impossible fix (``bad_fix_at``: the ``$OSI`` at that time
is ``bad_fix_m`` ahead along the heading; ``zero_fix_at``: lat = lon = 0), a compass that falls silent (``compass_off_at``: no
``$C`` from then on), and an input stall (from ``stall_at`` for ``stall_for`` s, default
for good, the frontseat stops reading its input, as a hung UVC serial task or a line held by
RTS/CTS flow control: the backseat's commands are not obeyed, and on a serial device its writes
block once the kernel's few-kB buffer is full; over TCP the socket buffers absorb megabytes).

Transports: TCP (:meth:`FrontseatSim.serve`, the backseat's ``socket://`` URL) or a
pseudo-terminal (:meth:`FrontseatSim.serve_pty`, POSIX): the backseat opens the slave device
``/dev/pts/N`` exactly as the vehicle's serial port.
"""

from __future__ import annotations

import json
import math
import os
import select
import socket
import time
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from auvguide.backseat import iver
from auvguide.backseat.driver import omp_decode
from auvguide.backseat.geodesy import LocalFrame
from auvguide.backseat.iver import (
    ACK, DVL, GPRMC, KNOT, OMP, OMS, OMSTART, OMSTOP, OPI, OSD, OSI, Attitude, Garbage, IverConfig,
    compass_from_si, format_message, oms_to_si, osi_depth_wire, parse,
)
from auvguide.backseat.mission import OmpConfig
from auvguide.backseat.nmea import LineSplitter, frame_line
from auvguide.core.angles import wrap
from auvguide.core.errors import ConfigError

_FAULT_KEYS = {
    "latency": 0.0, "drop": 0.0, "corrupt": 0.0, "gps_jump": 0.0, "gps_settle_s": 10.0, "dr_drift": 0.0,
    "dr_dir_deg": 45.0, "cut_at": -1.0, "cut_for": 0.0, "stall_at": -1.0, "stall_for": math.inf, "seed": 0,
    "bad_fix_at": -1.0, "bad_fix_m": 150.0, "zero_fix_at": -1.0, "compass_off_at": -1.0,
}


@dataclass(frozen=True)
class FaultSpec:
    """Faults to inject (see the module docstring). All zero = a perfect frontseat."""

    latency: float = 0.0
    drop: float = 0.0
    corrupt: float = 0.0
    gps_jump: float = 0.0
    gps_settle_s: float = 10.0
    dr_drift: float = 0.0
    dr_dir_deg: float = 45.0
    cut_at: float = -1.0
    cut_for: float = 0.0
    stall_at: float = -1.0
    stall_for: float = math.inf
    seed: int = 0
    bad_fix_at: float = -1.0
    bad_fix_m: float = 150.0
    zero_fix_at: float = -1.0
    compass_off_at: float = -1.0

    def __post_init__(self):
        for f in ("drop", "corrupt"):
            v = getattr(self, f)
            if not (0.0 <= v <= 1.0):
                raise ConfigError(f"faults.{f}", f"must be a probability in [0, 1], got {v!r}")
        for f in ("latency", "gps_jump", "dr_drift", "cut_for"):
            if not (math.isfinite(getattr(self, f)) and getattr(self, f) >= 0.0):
                raise ConfigError(f"faults.{f}", f"must be finite and >= 0, got {getattr(self, f)!r}")
        if not (self.gps_settle_s > 0):
            raise ConfigError("faults.gps_settle_s", "must be > 0")
        if not (self.stall_for >= 0.0):  # inf (the default) = for good
            raise ConfigError("faults.stall_for", f"must be >= 0 (s, inf = for good), got {self.stall_for!r}")
        if not (math.isfinite(self.bad_fix_m) and self.bad_fix_m >= 0.0):
            raise ConfigError("faults.bad_fix_m", f"must be finite and >= 0, got {self.bad_fix_m!r}")
        for f in ("cut_at", "stall_at", "bad_fix_at", "zero_fix_at", "compass_off_at"):
            if math.isnan(getattr(self, f)) or math.isinf(getattr(self, f)):
                raise ConfigError(f"faults.{f}", f"must be finite (s; < 0 = never), got {getattr(self, f)!r}")

    @classmethod
    def parse(cls, spec: str | None) -> "FaultSpec":
        if not spec:
            return cls()
        kw = {}
        for item in spec.split(","):
            item = item.strip()
            if not item:
                continue
            if "=" not in item:
                raise ConfigError("faults", f"{item!r} is not key=value (keys: {', '.join(_FAULT_KEYS)})")
            k, v = (s.strip() for s in item.split("=", 1))
            if k not in _FAULT_KEYS:
                raise ConfigError(f"faults.{k}", f"unknown fault (known: {', '.join(_FAULT_KEYS)})")
            try:
                kw[k] = int(v) if k == "seed" else float(v)
            except ValueError:
                raise ConfigError(f"faults.{k}", f"must be a number, got {v!r}") from None
        return cls(**kw)


@dataclass(frozen=True)
class FrontseatConfig:
    """The simulated vehicle and its frontseat.

    ``origin``: lat/lon (deg) of the launch point (NED origin of the simulation); ``psi0`` (rad)
    initial heading; ``h`` (s) integration step; ``*_every``: emission periods in steps;
    ``steps_per_osd``: simulated steps per ``$OSD`` in lockstep (backseat period / h);
    ``current`` (m/s) towards ``current_dir`` (rad); ``depth_lookahead`` (m) of the depth loop;
    ``bottom_depth`` (m) for the DVL altitude.
    """

    origin: tuple[float, float] = (40.4237, -86.9212)
    psi0: float = 0.0
    h: float = 0.05
    osi_every: int = 4
    compass_every: int = 4
    dvl_every: int = 4
    gps_every: int = 20
    opi_every: int = 100
    log_every: int = 4
    steps_per_osd: int = 4
    time_scale: float = 1.0
    lockstep: bool = False
    lockstep_idle_s: float = 0.5
    current: float = 0.0
    current_dir: float = math.radians(150.0)
    depth_lookahead: float = 10.0
    fallback_speed: float = 1.0
    bottom_depth: float = 8.0
    mission_name: str = "sim.mis"
    iver: IverConfig = field(default_factory=IverConfig)
    omp: OmpConfig = field(default_factory=OmpConfig)
    faults: FaultSpec = field(default_factory=FaultSpec)
    duration_s: float = math.inf
    sensors: object = None  # auvguide.navigation.sensors.SensorSpec: sensor models (docs/navigation.md); None = exact

    def __post_init__(self):
        for f in ("osi_every", "compass_every", "dvl_every", "gps_every", "opi_every", "log_every", "steps_per_osd"):
            v = getattr(self, f)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ConfigError(f, f"must be an integer >= 1 (steps), got {v!r}")
        for f in ("h", "time_scale", "depth_lookahead", "lockstep_idle_s"):
            v = getattr(self, f)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f, f"must be finite and > 0, got {v!r}")
        if not (self.current >= 0 and math.isfinite(self.current)):
            raise ConfigError("current", "must be finite and >= 0 (m/s)")


def rate_to_steps(rate_hz: float, h: float, name: str) -> int:
    """Emission period in integer steps of ``h`` for a rate (Hz); the rate must divide 1/h."""
    n = 1.0 / (rate_hz * h)
    k = int(round(n))
    if k < 1 or abs(n - k) > 1e-9 * max(1.0, n):
        raise ConfigError(name, f"{rate_hz} Hz is not an integer number of {h} s steps")
    return k


class FrontseatSim:
    """The simulator; ``serve(host, port)`` runs it until ``duration_s`` or an interrupt."""

    def __init__(self, cfg: FrontseatConfig, log_dir: str | Path | None = None):
        from auvguide.control import HeadingPIDParams, PitchPIDParams, SpeedPIParams
        from auvguide.vehicles.remus100 import Remus100Params

        self.cfg = cfg
        self.frame = LocalFrame(*cfg.origin, projection="ltp")
        self.P = Remus100Params().to_kernel()
        self.x = np.zeros(12)
        self.x[11] = cfg.psi0
        self.x_next = np.zeros(12)
        from auvguide.sim.integrators import WORK_N

        self.work = np.zeros(WORK_N)
        self.ui = np.zeros(3)
        self.hp = HeadingPIDParams.reproduction().to_kernel()
        self.pp = PitchPIDParams(Kp=5.0, Kd=2.0, Ki=0.3, derivative="paper").to_kernel()
        self.prop = SpeedPIParams(U_d=0.0).to_kernel()
        self.n_rpm = 0.0
        self.n_int = 0.0
        self.psi_int = 0.0
        self.theta_int = 0.0
        self.prev_psi_ref = None
        self.prev_theta_ref = None
        self.step_n = 0
        self.mode = "N"
        self.source = "idle"
        self.cmd = None
        self.cmd_expiry_step = -1
        self.rng = np.random.default_rng(cfg.faults.seed)
        # the jump directions have their own stream: the k-th surfacing of a seed jumps the same way whatever
        # the backseat did before (lines dropped, commands sent), so runs of one seed are paired comparisons
        self._jump_rng = np.random.default_rng([cfg.faults.seed, 0x6A756D70])
        self.e_dr = np.zeros(2)
        self.jump = np.zeros(2)
        self.jump_age = 0.0
        self.submerged = False
        self.queue: list[tuple[int, bytes, bool]] = []
        self.counts = {"lines_out": 0, "dropped": 0, "corrupted": 0, "lines_in": 0, "garbage_in": 0, "osd": 0,
                       "oms": 0, "omp": 0, "expired": 0, "cuts": 0}
        self.log_dir = Path(log_dir) if log_dir else None
        self._csv = self._ev = None
        if self.log_dir:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            self._csv = open(self.log_dir / "frontseat.csv", "w", encoding="ascii")
            self._csv.write("step,t,x,y,z,psi,theta,phi,u,v,w,U,mode,source,delta_r,delta_s,n_rpm,e_dr_x,e_dr_y\n")
            self._ev = open(self.log_dir / "frontseat_events.jsonl", "w", encoding="utf-8")
        self.delta_r = 0.0
        self.delta_s = 0.0
        self._init_sensors()

    # -- sensor models (auvguide.navigation.sensors; only with cfg.sensors) ---------------------
    def _init_sensors(self) -> None:
        """Sensor models on: $DVL/$C/$OSI depth carry the modelled errors, the frontseat's own dead
        reckoning integrates the *measured* velocities (so its drift is what the sensors make it, plus
        the ``dr_drift`` fault, which enters as a velocity error the DVL reports too), and $GPRMC at
        the surface carries GPS noise and latency."""
        from collections import deque

        self.sens = None
        if self.cfg.sensors is None:
            return
        from auvguide.navigation.sensors import SensorSuite

        self.sens = SensorSuite(self.cfg.sensors, self.cfg.faults.seed)
        self.meas_att = (0.0, 0.0, self.cfg.psi0)
        self.meas_nu = (0.0, 0.0, 0.0)
        self.meas_depth = 0.0
        self.gps_noise = np.zeros(2)
        self._p_prev = np.zeros(2)
        self._gps_hist: deque = deque(maxlen=max(1, int(round(self.cfg.sensors.gps.delay_s / self.cfg.h))) + 1)

    def _sense(self) -> None:
        """Sample the sensors (every DVL period) and integrate the frontseat's dead reckoning (every step)."""
        from auvguide.navigation.filter import rzyx as Rzyx

        c, x, f = self.cfg, self.x, self.cfg.faults
        if self.step_n % c.dvl_every == 0:
            a = math.radians(f.dr_dir_deg)
            drift = f.dr_drift * np.array([math.cos(a), math.sin(a), 0.0])
            nu_seen = x[0:3] + Rzyx(x[9], x[10], x[11]).T @ drift
            m = self.sens.dvl(nu_seen, c.bottom_depth - x[8], c.dvl_every * c.h)
            self.meas_nu = m  # None: no bottom lock (the frontseat holds its last velocity)
            if m is not None:
                self._nu_last = m
            self.meas_att = self.sens.attitude(x[9], x[10], x[11])
            self.meas_depth = self.sens.depth(x[8])
        if self.step_n % c.gps_every == 0:
            self.gps_noise = self.sens.gps_noise()
        p = x[6:8].copy()
        v_true = (p - self._p_prev) / c.h
        self._p_prev = p
        if x[8] > 0.5:
            nu = getattr(self, "_nu_last", (0.0, 0.0, 0.0))
            v_meas = Rzyx(*self.meas_att) @ np.asarray(nu)
            self.e_dr += c.h * (v_meas[0:2] - v_true)

    # ------------------------------------------------------------------------------------------
    @property
    def t(self) -> float:
        return self.step_n * self.cfg.h

    def event(self, kind: str, **kw) -> None:
        if self._ev:
            self._ev.write(json.dumps({"t": self.t, "step": self.step_n, "t_mono": time.monotonic(), "event": kind,
                                       **kw}) + "\n")
            self._ev.flush()

    # -- commands -------------------------------------------------------------------------------
    def handle(self, msg) -> None:
        c = self.cfg
        if isinstance(msg, OMS):
            self.counts["oms"] += 1
            if self.mode != "S":
                self.cmd = ("oms", oms_to_si(c.iver, msg))
                self.cmd_expiry_step = self.step_n + int(round(msg.timeout_s / c.h))
                if self.mode != "A":
                    self.event("servo_mode", source="oms")
                self.mode, self.source = "A", "oms"
        elif isinstance(msg, OMP):
            self.counts["omp"] += 1
            if self.mode != "S":
                self.cmd = ("omp", omp_decode(msg.fins, c.omp))
                self.cmd_expiry_step = self.step_n + int(round(msg.timeout_s / c.h))
                if self.mode != "A":
                    self.event("servo_mode", source="omp")
                self.mode, self.source = "A", "omp"
        elif isinstance(msg, OMSTOP):
            self.cmd = None
            self.mode, self.source = "S", "stopped"
            self.event("omstop")
        elif isinstance(msg, OMSTART):
            self.mode, self.source = "W", "own"
            self.event("omstart", mission=msg.mission_name)

    def _expire(self) -> None:
        if self.cmd is not None and self.step_n >= self.cmd_expiry_step:
            self.counts["expired"] += 1
            self.event("command_expired", source=self.cmd[0])
            self.cmd = None
            self.mode, self.source = "W", "own"

    # -- physics --------------------------------------------------------------------------------
    def _autopilot(self, psi_ref: float, z_ref: float, max_pitch: float, U_d: float) -> None:
        from auvguide.control.heading import heading_kernel
        from auvguide.control.pitch import pitch_pid_kernel
        from auvguide.control.propeller import propeller_kernel

        h = self.cfg.h
        x = self.x
        u, w, q, r, phi, theta, psi, z = x[0], x[2], x[4], x[5], x[9], x[10], x[11], x[8]
        theta_ref = math.atan((z - z_ref) / self.cfg.depth_lookahead)
        theta_ref = max(-max_pitch, min(max_pitch, theta_ref))
        psi_d_dot = 0.0 if self.prev_psi_ref is None else wrap(psi_ref - self.prev_psi_ref) / h
        theta_d_dot = 0.0 if self.prev_theta_ref is None else (theta_ref - self.prev_theta_ref) / h
        self.prev_psi_ref, self.prev_theta_ref = psi_ref, theta_ref
        cth = math.cos(theta)
        psi_dot = (x[4] * math.sin(phi) + r * math.cos(phi)) / cth
        theta_dot = q * math.cos(phi) - r * math.sin(phi)
        self.delta_r = float(heading_kernel(self.hp, psi, psi_ref, r, psi_dot, psi_d_dot, 0.0, self.psi_int))
        self.delta_s = float(pitch_pid_kernel(self.pp, theta, theta_ref, q, theta_dot, theta_d_dot, w, self.theta_int))
        self.psi_int += h * wrap(psi - psi_ref)
        self.theta_int += h * wrap(theta - theta_ref)
        # anti-windup of the frontseat's integrators (a real autopilot has one; MSS does not)
        self.psi_int = max(-0.5, min(0.5, self.psi_int))
        self.theta_int = max(-0.5, min(0.5, self.theta_int))
        if U_d <= 0.0:
            self.n_rpm, self.n_int = max(0.0, self.n_rpm - 200.0 * h), 0.0
        else:
            self.prop[1] = U_d
            U = math.sqrt(u * u + x[1] * x[1] + w * w)
            n, ni = propeller_kernel(self.prop, self.n_rpm, self.n_int, u, U, h)
            self.n_rpm, self.n_int = float(n), float(ni)

    def _own_mission(self) -> None:
        x, y = self.x[6], self.x[7]
        d = math.hypot(x, y)
        if self.mode == "W" and d < 10.0:
            self.mode, self.source = "P", "park"
            self.event("parked")
        if self.mode == "W":
            self._autopilot(math.atan2(-y, -x), 0.0, math.radians(20), self.cfg.fallback_speed)
        else:
            self._autopilot(self.x[11], 0.0, math.radians(20), 0.0)

    def step(self) -> None:
        from auvguide.sim.integrators import rk4_step_kernel

        c = self.cfg
        self._expire()
        if self.cmd is None:
            self._own_mission()
        elif self.cmd[0] == "oms":
            cmd = self.cmd[1]
            self._autopilot(cmd.psi, cmd.depth, cmd.max_pitch, cmd.speed)
        else:
            dr, ds, spd = self.cmd[1]
            self.delta_r, self.delta_s = dr, ds
            self.n_rpm = max(0.0, min(1525.0, 600.0 * spd))
        self.ui[0] = self.delta_r
        self.ui[1] = -self.delta_s  # controller sign (> 0 nose down) -> model sign, as MSS
        self.ui[2] = self.n_rpm
        rk4_step_kernel(self.x, self.ui, c.current, c.current_dir, 0.0, self.P, c.h, self.x_next, self.work)
        self.x, self.x_next = self.x_next, self.x
        if self.x[8] < 0.0:  # the surface
            self.x[8] = 0.0
            if self.x[10] > math.radians(10):
                self.x[10] = math.radians(10)
        self.step_n += 1
        self._navigation_errors()

    def _navigation_errors(self) -> None:
        f, h = self.cfg.faults, self.cfg.h
        z = self.x[8]
        if self.sens is not None:
            self._sense()
        if z > 0.5:
            if not self.submerged:
                self.submerged = True
            if f.dr_drift > 0 and self.sens is None:
                a = math.radians(f.dr_dir_deg)
                self.e_dr += h * f.dr_drift * np.array([math.cos(a), math.sin(a)])
        elif z < 0.3 and self.submerged:
            self.submerged = False
            old = self.e_dr.copy()
            self.e_dr[:] = 0.0
            if f.gps_jump > 0:
                a = self._jump_rng.uniform(0, 2 * math.pi)
                self.jump = f.gps_jump * np.array([math.cos(a), math.sin(a)])
                self.jump_age = 0.0
            self.event("gps_fix", dr_error=old.tolist(), jump=self.jump.tolist())
        if f.gps_jump > 0 and not self.submerged:
            self.jump_age += h
        self._jump_now = self.jump * math.exp(-self.jump_age / f.gps_settle_s) if f.gps_jump > 0 else np.zeros(2)

    # -- sentences ------------------------------------------------------------------------------
    def reported_ne(self) -> tuple[float, float]:
        j = getattr(self, "_jump_now", np.zeros(2))
        if self.sens is not None and not self.submerged:  # at the surface the frontseat uses its GPS
            j = j + self.gps_noise
        return self.x[6] + self.e_dr[0] + j[0], self.x[7] + self.e_dr[1] + j[1]

    def _gps_ne(self) -> tuple[tuple[float, float], bool]:
        """The GPS receiver's position and whether it has a fix (antenna out of the water), ``delay_s`` late."""
        if self.sens is None:
            return self.reported_ne(), self.x[8] < 0.3
        j = getattr(self, "_jump_now", np.zeros(2)) + self.gps_noise
        self._gps_hist.append(((self.x[6] + j[0], self.x[7] + j[1]), self.x[8] < self.cfg.sensors.gps.surface_depth_m))
        return self._gps_hist[0]

    def sentences(self) -> list:
        c, x, n = self.cfg, self.x, self.step_n
        out = []
        sens = self.sens is not None
        off = c.faults.compass_off_at
        if off >= 0 and n == int(round(off / c.h)):
            self.event("compass_off")
        if n % c.compass_every == 0 and not (off >= 0 and n >= int(round(off / c.h))):
            if sens:
                phi_m, th_m, psi_m = self.meas_att
                out.append(compass_from_si(c.iver, Attitude(wrap(psi_m), th_m, phi_m, max(0.0, self.meas_depth), 15.0)))
            else:
                out.append(compass_from_si(c.iver, Attitude(x[11], x[10], x[9], x[8], 15.0)))
        if n % c.osi_every == 0:
            xn, ye = self.reported_ne()
            lat, lon = self.frame.to_geodetic(xn, ye)
            f = c.faults
            if f.bad_fix_at >= 0 and n == int(round(f.bad_fix_at / c.h)) // c.osi_every * c.osi_every:
                # one impossible fix, bad_fix_m ahead along the heading (valid checksum)
                xb, yb = xn + f.bad_fix_m * math.cos(x[11]), ye + f.bad_fix_m * math.sin(x[11])
                lat, lon = self.frame.to_geodetic(xb, yb)
                self.event("bad_fix", x=xb, y=yb, true_x=float(x[6]), true_y=float(x[7]))
            if f.zero_fix_at >= 0 and n == int(round(f.zero_fix_at / c.h)) // c.osi_every * c.osi_every:
                lat = lon = 0.0
                self.event("zero_fix")
            U = math.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2)
            fins = (128 + round(127 * self.delta_r / c.omp.fin_max),) * 2 + (128 + round(127 * self.delta_s / c.omp.fin_max),) * 2
            fins = tuple(int(min(255, max(0, b))) for b in fins) + (int(min(255, max(0, 128 + round(self.n_rpm / 12.0)))),)
            out.append(OSI(fins=fins, mode=self.mode, next_wp=1, lat_deg=round(lat, 8), lon_deg=round(lon, 8),
                           speed_kn=round(min(U / KNOT, 20.0), 2), dist_to_next=round(math.hypot(x[6], x[7]), 2),
                           error_state="N", altimeter_ft=round(max(c.bottom_depth - x[8], 0.0) / iver.FOOT, 2),
                           park_time="P0", mag_decl_deg=0.0, mission_name=c.mission_name, remaining_time=0.0,
                           true_heading_deg=iver.heading_deg_from_rad(wrap(self.meas_att[2]) if sens else x[11], 2),
                           depth_dfs=osi_depth_wire(c.iver, max(0.0, self.meas_depth) if sens else x[8])))
        if n % c.dvl_every == 0:
            nu = self.meas_nu if sens else (x[0], x[1], x[2])
            if nu is None:  # no bottom lock: velocity fields empty
                out.append(DVL(vx_mps=None, vy_mps=None, vz_mps=None, x_dist_m=0.0, y_dist_m=0.0, dfs_m=round(x[8], 2),
                               altitude_m=round(max(c.bottom_depth - x[8], 0.0), 2)))
            else:
                out.append(DVL(vx_mps=round(nu[0], 3), vy_mps=round(nu[1], 3), vz_mps=round(nu[2], 3), x_dist_m=0.0,
                               y_dist_m=0.0, dfs_m=round(x[8], 2), altitude_m=round(max(c.bottom_depth - x[8], 0.0), 2)))
        if sens:
            gps_ne, gps_ok = self._gps_ne()
        if n % c.gps_every == 0:
            if sens:
                (xn, ye), status = gps_ne, ("A" if gps_ok else "V")
            else:
                xn, ye = self.reported_ne()
                status = "A" if x[8] < 0.3 else "V"
            lat, lon = self.frame.to_geodetic(xn, ye)
            U = math.hypot(x[0], x[1])
            secs = self.t % 86400.0
            utc = f"{int(secs // 3600):02d}{int(secs % 3600 // 60):02d}{secs % 60:05.2f}"
            out.append(GPRMC.from_degrees(lat, lon, utc=utc, speed_kn=min(U / KNOT, 500.0),
                                          course_deg=iver.heading_deg_from_rad(x[11], 2), date="010125",
                                          status=status))
        if n % c.opi_every == 0:
            out.append(OPI(percent=80.0, remaining_wh=400.0, power_w=60.0, volts=28.5, current_a=-2.1,
                           time_min=400.0, battery_state="D", leak=0))
        return out

    def corrupt(self, data: bytes) -> bytes:
        """One of five corruptions of a framed line."""
        kind = int(self.rng.integers(0, 5))
        body = data.rstrip(b"\r\n")
        if kind == 0:  # wrong checksum
            hh = int(body[-2:], 16) ^ int(self.rng.integers(1, 256))
            return body[:-2] + f"{hh:02X}".encode() + b"\r\n"
        if kind == 1:  # truncated
            cut = int(self.rng.integers(1, max(2, len(body) - 1)))
            return body[:cut] + b"\r\n"
        if kind == 2:  # a non-ASCII byte
            i = int(self.rng.integers(1, len(body)))
            return body[:i] + bytes([int(self.rng.integers(0x80, 0x100))]) + body[i + 1 :] + b"\r\n"
        if kind == 3:  # unknown id, valid checksum
            return frame_line("XQZ" + body[body.index(b",") :].split(b"*")[0].decode() if b"," in body else "XQZ")
        # absurd value with a valid checksum: the first numeric field becomes 1e9
        text = body[1:].split(b"*")[0].decode()
        if text.startswith("C"):
            return frame_line("C999.9" + text[text.index("P") :])
        parts = text.split(",")
        for i in range(1, len(parts)):
            try:
                float(parts[i])
            except ValueError:
                continue
            parts[i] = "1e9"
            break
        return frame_line(",".join(parts))

    def emit(self, msg) -> None:
        """Queue one sentence (after the fault filter); released ``latency`` s later."""
        f = self.cfg.faults
        data = format_message(msg)
        if f.drop > 0 and self.rng.random() < f.drop:
            self.counts["dropped"] += 1
            return
        bad = False
        if f.corrupt > 0 and self.rng.random() < f.corrupt:
            data = self.corrupt(data)
            bad = True
        release = self.step_n + int(round(f.latency / self.cfg.h))
        self.queue.append((release, data, bad))

    def log_row(self) -> None:
        if self._csv and self.step_n % self.cfg.log_every == 0:
            x = self.x
            U = math.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2)
            vals = [self.step_n, self.t, *x[6:9], x[11], x[10], x[9], x[0], x[1], x[2], U]
            self._csv.write(",".join(repr(float(v)) if not isinstance(v, int) else str(v) for v in vals)
                            + f",{self.mode},{self.source},{self.delta_r!r},{self.delta_s!r},{self.n_rpm!r},"
                              f"{self.e_dr[0]!r},{self.e_dr[1]!r}\n")
            self._csv.flush()

    # -- server ---------------------------------------------------------------------------------
    def serve(self, host: str, port: int, *, ready=None, lsock: socket.socket | None = None) -> dict:
        """Listen on TCP ``host:port`` (or on the listening socket ``lsock``) and run. ``ready(port)``
        is called once listening (port 0 = any)."""
        p = _TcpPort(host, port, lsock)
        return self._serve(p, (lambda: ready(p.port)) if ready else None)

    def serve_pty(self, *, ready=None, link: str | Path | None = None) -> dict:
        """Serve on a new pseudo-terminal and run: the backseat opens its slave device as a serial
        port (``--port /dev/pts/N``). ``ready(path)`` is called with the device path once it exists;
        ``link``: also make this symlink to it (removed at the end)."""
        p = _PtyPort(link)
        return self._serve(p, (lambda: ready(p.path)) if ready else None)

    def _serve(self, port: "_TcpPort | _PtyPort", ready) -> dict:
        c = self.cfg
        f = c.faults
        if ready:
            ready()
        splitter = LineSplitter()
        n_target = 0
        anchor_wall = time.monotonic_ns()
        anchor_n = 0
        last_osd_wall = -1e18
        pending_ack = False
        cut_start = int(round(f.cut_at / c.h)) if f.cut_at >= 0 else -1
        cut_end = cut_start + int(round(f.cut_for / c.h))
        cutting = False
        stall_start = int(round(f.stall_at / c.h)) if f.stall_at >= 0 else -1
        stall_end = stall_start + int(round(f.stall_for / c.h)) if math.isfinite(f.stall_for) else math.inf
        stalling = False
        max_steps = math.inf if not math.isfinite(c.duration_s) else int(round(c.duration_s / c.h))
        step_ns = c.h / c.time_scale * 1e9
        self.event("listen", port=port.name, transport=port.kind, lockstep=c.lockstep, time_scale=c.time_scale)
        try:
            while self.step_n < max_steps:
                now = time.monotonic_ns()
                # the cut link
                if cut_start >= 0 and not cutting and cut_start <= self.step_n < cut_end:
                    cutting = True
                    self.counts["cuts"] += 1
                    self.event("link_cut")
                    port.cut()
                if cutting and self.step_n >= cut_end:
                    cutting = False
                    port.restore()
                    self.event("link_restored")
                # the input stall: the frontseat stops reading (its input backs up to the backseat)
                if stall_start >= 0 and not stalling and stall_start <= self.step_n < stall_end:
                    stalling = True
                    self.event("input_stall")
                if stalling and self.step_n >= stall_end:
                    stalling = False
                    self.event("input_resumed")
                # input
                data = port.poll(read=not stalling)
                for kind, detail in port.pop_events():
                    if kind == "client":
                        splitter.reset()
                    self.event(kind, **({"addr": detail} if kind == "client" else {"detail": detail}))
                for line in splitter.feed(data):
                    msg = line if isinstance(line, Garbage) else parse(line, require_checksum=c.iver.require_checksum)
                    if isinstance(msg, Garbage):
                        self.counts["garbage_in"] += 1
                        continue
                    self.counts["lines_in"] += 1
                    if isinstance(msg, OSD):
                        self.counts["osd"] += 1
                        if c.lockstep:
                            if now - last_osd_wall > c.lockstep_idle_s * 1e9:
                                n_target = self.step_n
                            n_target += c.steps_per_osd
                            last_osd_wall = now
                            pending_ack = True
                    else:
                        self.handle(msg)
                lock_active = c.lockstep and port.connected and (now - last_osd_wall) < c.lockstep_idle_s * 1e9
                if c.lockstep and last_osd_wall < 0:
                    # lockstep: simulated time starts with the backseat's first $OSD
                    anchor_wall, anchor_n = now, self.step_n
                    target = self.step_n
                elif lock_active:
                    target = n_target
                    anchor_wall, anchor_n = now, self.step_n
                else:
                    target = anchor_n + int((now - anchor_wall) / step_ns)
                    pending_ack = False
                while self.step_n < target and self.step_n < max_steps:
                    self.step()
                    for msg in self.sentences():
                        self.emit(msg)
                    self.log_row()
                # release due lines, then the lockstep acknowledgement
                due = [(d, bad) for (rel, d, bad) in self.queue if rel <= self.step_n]
                self.queue = [(rel, d, bad) for (rel, d, bad) in self.queue if rel > self.step_n]
                if lock_active and pending_ack and self.step_n >= target:
                    due.append((format_message(ACK(msg_type=8, status=0, error=0)), False))
                    pending_ack = False
                if due:
                    if port.send(b"".join(d for d, _ in due)):
                        self.counts["lines_out"] += len(due)
                        self.counts["corrupted"] += sum(bad for _, bad in due)
                    else:
                        self.counts["unsent"] = self.counts.get("unsent", 0) + len(due)
                    for kind, detail in port.pop_events():
                        self.event(kind, detail=detail)
                # wait for input or the next step
                if lock_active:
                    timeout = 0.05
                else:
                    next_ns = anchor_wall + (self.step_n - anchor_n + 1) * step_ns
                    timeout = max(0.0, (next_ns - time.monotonic_ns()) * 1e-9)
                port.wait(min(timeout, 0.05), read=not stalling)
        except KeyboardInterrupt:
            pass
        finally:
            self.event("end", **self.counts)
            port.close()
            for fh in (self._csv, self._ev):
                if fh:
                    fh.close()
        return dict(self.counts)

    @staticmethod
    def _listen(host: str, port: int) -> socket.socket:
        return _listen(host, port)


def _listen(host: str, port: int) -> socket.socket:
    """A non-blocking listening TCP socket (IPv6 when ``host`` holds a ':'); raises OSError."""
    s = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM)
    try:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind((host, port))
        s.listen(1)
        s.setblocking(False)
    except BaseException:
        s.close()
        raise
    return s


class _TcpPort:
    """The simulator's end of a TCP link: one client at a time. A cut closes the client and the
    listening socket (connections are refused) until :meth:`restore`."""

    kind = "tcp"

    def __init__(self, host: str, port: int, lsock: socket.socket | None = None):
        self.host = host
        self.lsock: socket.socket | None = lsock if lsock is not None else _listen(host, port)
        self.port = self.lsock.getsockname()[1]
        self.name = f"{host}:{self.port}"
        self.client: socket.socket | None = None
        self._events: list[tuple[str, str]] = []

    @property
    def connected(self) -> bool:
        return self.client is not None

    def pop_events(self) -> list[tuple[str, str]]:
        ev, self._events = self._events, []
        return ev

    def _drop(self, detail: str) -> None:
        self._events.append(("client_lost", detail))
        if self.client is not None:
            self.client.close()
        self.client = None

    def poll(self, read: bool = True) -> bytes:
        """Accept a waiting client; return the bytes available now (``read=False``: leave them)."""
        if self.client is None and self.lsock is not None:
            r, _, _ = select.select([self.lsock], [], [], 0)
            if r:
                self.client, addr = self.lsock.accept()
                self.client.setblocking(False)
                self.client.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                self._events.append(("client", str(addr)))
        if self.client is None or not read:
            return b""
        try:
            data = self.client.recv(65536)
            if data == b"":
                raise ConnectionResetError("peer closed")
        except BlockingIOError:
            return b""
        except OSError as exc:
            self._drop(str(exc))
            return b""
        return data

    def send(self, data: bytes) -> bool:
        if self.client is None:
            return False
        try:
            self.client.sendall(data)
        except OSError as exc:
            self._drop(str(exc))
            return False
        return True

    def wait(self, timeout: float, read: bool = True) -> None:
        rl = [s for s in ((self.client if read else None), (self.lsock if self.client is None else None))
              if s is not None]
        if rl:
            select.select(rl, [], [], timeout)
        else:
            time.sleep(timeout)

    def cut(self) -> None:
        if self.client is not None:
            self.client.close()
            self.client = None
        if self.lsock is not None:
            self.lsock.close()
            self.lsock = None

    def restore(self) -> None:
        self.lsock = _listen(self.host, self.port)

    def close(self) -> None:
        self.cut()


class _PtyPort:
    """The simulator's end of a pseudo-terminal (POSIX). The backseat opens the slave device
    (``path``, ``/dev/pts/N``) as a serial port; the simulator reads and writes the master.

    Like a serial device: the backseat may open and close it at any time (connected = the slave is
    open, seen as the master's reads not failing with ``EIO``); the kernel buffers a few kB each
    way, so when the simulator stops reading (the ``stall_at`` fault) the backseat's writes block
    once that buffer is full. A cut is a dead line, as a pulled cable: nothing is written, input
    is read and discarded, the device stays. Output the backseat is not reading is kept up to
    ``out_limit`` bytes (whole sentences), then dropped."""

    kind = "pty"
    out_limit = 65536

    def __init__(self, link: str | Path | None = None):
        import errno
        import tty

        self._eio = errno.EIO
        master, slave = os.openpty()
        tty.setraw(slave)  # no echo, no CR/LF translation until the backseat configures the port
        self.path = os.ttyname(slave)
        os.close(slave)
        os.set_blocking(master, False)
        self.fd = master
        self.name = self.path
        self.link = None
        if link:
            link = Path(link)
            tmp = link.with_name(link.name + ".tmp")
            if tmp.is_symlink() or tmp.exists():
                tmp.unlink()
            os.symlink(self.path, tmp)
            os.replace(tmp, link)
            self.link = link
        self._connected = False
        self._dead = False
        self._out = b""
        self._events: list[tuple[str, str]] = []

    @property
    def connected(self) -> bool:
        return self._connected

    def pop_events(self) -> list[tuple[str, str]]:
        ev, self._events = self._events, []
        return ev

    def _state(self, up: bool) -> None:
        if up and not self._connected:
            self._events.append(("client", self.path))
        elif not up and self._connected:
            self._events.append(("client_lost", f"{self.path} closed"))
            self._out = b""
        self._connected = up

    def poll(self, read: bool = True) -> bytes:
        """Bytes the backseat wrote (``read=False``: leave them in the kernel buffer)."""
        if self.fd < 0:
            return b""
        if not read:
            self._flush()
            return b""
        chunks = []
        try:
            for _ in range(16):
                d = os.read(self.fd, 65536)
                if not d:
                    break
                chunks.append(d)
        except BlockingIOError:  # the slave is open, nothing to read
            self._state(True)
        except OSError as exc:
            if exc.errno != self._eio:
                raise
            self._state(False)  # nobody has the slave open
        if chunks:
            self._state(True)
        self._flush()
        return b"" if self._dead else b"".join(chunks)

    def _flush(self) -> None:
        if not self._out or self.fd < 0:
            return
        try:
            n = os.write(self.fd, self._out)
        except BlockingIOError:
            return
        except OSError as exc:
            if exc.errno != self._eio:
                raise
            self._state(False)
            return
        self._out = self._out[n:]

    def send(self, data: bytes) -> bool:
        if self._dead or not self._connected or len(self._out) >= self.out_limit:
            return False
        self._out += data
        self._flush()
        return True

    def wait(self, timeout: float, read: bool = True) -> None:
        if self.fd >= 0 and read and self._connected:
            # a slave closed meanwhile makes the master readable (EIO): the next poll sees it
            select.select([self.fd], [], [], timeout)
        else:
            time.sleep(timeout)

    def cut(self) -> None:
        self._dead = True
        self._out = b""

    def restore(self) -> None:
        self._dead = False

    def close(self) -> None:
        if self.link is not None:
            try:
                if self.link.is_symlink():
                    self.link.unlink()
            except OSError:
                pass
            self.link = None
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1


def config_from_kwargs(**kw) -> FrontseatConfig:
    known = {f.name for f in fields(FrontseatConfig)}
    bad = sorted(set(kw) - known)
    if bad:
        raise ConfigError(bad[0], "unknown frontseat-sim option")
    return FrontseatConfig(**kw)
