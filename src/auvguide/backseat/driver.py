"""The backseat driver: a fixed-rate loop (5 Hz by default) from frontseat navigation to commands.

Every tick ``k`` (``t = k / rate_hz``; deadlines are integer nanosecond multiples of the period,
never float time comparisons):

1. read every complete line from the link, log it raw, parse it (garbage is counted by reason and
   logged, never raised), keep the newest navigation (:class:`~auvguide.backseat.navigation.NavState`);
2. navigation -> local NED about the mission origin; the *setpoint source* gives
   :class:`~auvguide.backseat.setpoints.Setpoints` (``psi_d``, ``theta_d``, speed, optional depth
   target, active leg, completion, diagnostics). The default source,
   :class:`~auvguide.backseat.setpoints.GuidanceSource`, runs the
   :class:`~auvguide.guidance.runner.GuidanceRunner` (law + waypoint switching) in process;
3. the command: ``oms`` mode sends ``$OMS`` (heading, depth target ``z - L tan(theta_d)``, max pitch,
   speed, timeout); ``omp`` mode runs the backseat's heading and pitch PIDs
   (:mod:`auvguide.control`) and sends ``$OMP`` fin and motor bytes. Commands are re-sent every
   ``command_every`` ticks (at most a quarter of their timeout), ``$OSD`` every ``osd_every`` ticks;
4. the watchdog: position or attitude older than ``nav_timeout_s``, a loop below
   ``min_rate_fraction`` of its rate for ``rate_alarm_s`` (``cycle_rate``), the frontseat's
   ``$GPRMC`` clock running at another rate (``clock_mismatch``), a failed log write
   (``log_failed``), a guidance step that fails or returns a non-finite command, a setpoint
   source's ``SetpointFault``, or (monitor thread) a loop that has not completed a cycle for
   ``loop_timeout_s`` -> the safe action (``handback``: stop commanding, the frontseat resumes its
   mission when the last command expires; ``surface``: ``$OMS`` to depth 0; ``stop``:
   ``$OMSTOP``), logged with the reason. A trip is latched for the rest of the run, and the safe
   action is then the only motion sentence sent: re-sent every tick and at once on every
   reconnection until the driver exits, each send logged (``safe_action``, written or not);
5. one row in ``cycles.csv``, all logs written (a failed write cuts the file back to its last
   complete record and trips ``log_failed``).

Clocks: every age and limit is measured on the mission clock :meth:`BackseatDriver.now`
(``time.monotonic`` times ``time_scale``; in lockstep the tick time), never counted in ticks.
Every ``$OSI`` position passes the plausibility gate (:mod:`auvguide.backseat.gate`) first.

Setpoint sources: ``BackseatDriver(..., setpoint_source=src)`` replaces the in-process guidance by
any object with ``name: str``, ``needs_crab: bool`` and ``setpoints(sol, tick, dt) -> Setpoints``
(``sol`` a :class:`~auvguide.backseat.navigation.NavSolution`). Raising
:class:`~auvguide.backseat.setpoints.SetpointFault` ``(reason, detail)`` trips the watchdog with that
reason; any other exception or a non-finite setpoint trips it with ``guidance_failed``. The rest
(pacing, watchdog, safe actions, logs) is the same whatever the source.

Stopping: :meth:`BackseatDriver.request_stop` (the CLI calls it from its SIGTERM/SIGINT handlers;
it only sets a flag, so it is safe in a signal handler or another thread) ends the run at the start
of the next tick: no more guidance commands, the watchdog's safe action (``handback``: nothing
sent; ``surface``; ``stop``), a last ``cycles.csv`` row with state ``stopped``, the ``end`` event
with status ``interrupted`` and the reason, and every log flushed.

Pacing: :class:`RealTimePacer` (wall clock, optionally ``time_scale`` times faster, for the simulated
frontseat) or *lockstep* (simulation only): after each ``$OSD`` the simulated frontseat advances one
period and answers ``$ACK,8,0,0`` after its data; the driver's next tick starts when that
acknowledgement arrives (or after ``lockstep_timeout_s`` of wall time, or at once while the link is
down, then paced by the real-time pacer). Results then do not depend on the machine's load.
"""

from __future__ import annotations

import math
import threading
import time
from collections import Counter
from dataclasses import dataclass
from typing import NamedTuple

from auvguide.backseat import iver
from auvguide.backseat.iver import (
    ACK, GPRMC, OMP, OMSTOP, OSD, OSI, Garbage, ServoCommand, format_message, oms_from_si, parse,
)
from auvguide.backseat.gate import GateParams, NavGate
from auvguide.backseat.logs import LogWriteError, RunLog
from auvguide.backseat.mission import MissionConfig
from auvguide.backseat.navigation import NavSolution, NavState
from auvguide.backseat.setpoints import GuidanceSource, SetpointFault, Setpoints, SetpointSource
from auvguide.backseat.transport import Link
from auvguide.core.angles import wrap
from auvguide.core.errors import AuvguideError


class RealTimePacer:
    """Deadlines ``t0 + k * period / time_scale`` in integer nanoseconds of ``time.monotonic_ns``.

    ``wait(k)`` sleeps until tick ``k``'s deadline and returns how late it woke (s, wall). A tick
    whose deadline passed more than one period ago is reported through ``late_ticks``; the driver
    then re-bases the schedule instead of bursting to catch up.
    """

    def __init__(self, period_s: float, time_scale: float = 1.0):
        if not (time_scale > 0 and math.isfinite(time_scale)):
            raise AuvguideError("time_scale must be finite and > 0")
        self.period_ns = max(1, int(round(period_s / time_scale * 1e9)))
        self.t0_ns = time.monotonic_ns()
        self.base_tick = 0
        self.rebases = 0

    def deadline_ns(self, k: int) -> int:
        return self.t0_ns + (k - self.base_tick) * self.period_ns

    def rebase(self, k: int) -> None:
        """Make tick ``k``'s deadline now (after a stall or a lockstep stretch)."""
        self.t0_ns = time.monotonic_ns()
        self.base_tick = k
        self.rebases += 1

    def wait(self, k: int) -> float:
        dl = self.deadline_ns(k)
        while True:
            now = time.monotonic_ns()
            if now >= dl:
                late = (now - dl) * 1e-9
                if now - dl > self.period_ns:
                    self.rebase(k)
                return late
            time.sleep(min((dl - now) * 1e-9, 0.05))


class Outcome(NamedTuple):
    """How a run ended: ``status`` in ``completed``, ``watchdog``, ``timeout``, ``no_navigation``,
    ``interrupted``; ``reason`` says more; ``ticks`` cycles were run."""

    status: str
    reason: str
    ticks: int


def utc_seconds(utc: str | None) -> float | None:
    """``hhmmss[.ss]`` -> seconds of the day, or None."""
    if not utc or len(utc) < 6 or not utc[:6].isdigit():
        return None
    try:
        h, m, sec = int(utc[0:2]), int(utc[2:4]), float(utc[4:])
    except ValueError:
        return None
    if h > 23 or m > 59 or not (0.0 <= sec < 61.0):
        return None
    return 3600.0 * h + 60.0 * m + sec


class ClockCheck:
    """Compares the frontseat's navigation clock (``$GPRMC`` UTC) with the backseat's clock.

    ``sample(t_fs, t_bs)`` with both in s; once ``window`` s of backseat time have passed since the
    anchor sample, returns the ratio (frontseat seconds per backseat second) and re-anchors; the
    caller trips when it is off 1 by more than the tolerance. A day roll-over is unwrapped; a gap
    of more than three windows (no GPS) re-anchors without a verdict."""

    def __init__(self, window: float):
        self.window = float(window)
        self.anchor: tuple[float, float] | None = None
        self.last_ratio = math.nan

    def sample(self, t_fs: float, t_bs: float) -> float | None:
        if self.anchor is None:
            self.anchor = (t_fs, t_bs)
            return None
        fs0, bs0 = self.anchor
        dbs = t_bs - bs0
        if dbs < self.window:
            return None
        dfs = (t_fs - fs0) % 86400.0
        self.anchor = (t_fs, t_bs)
        if dbs > 3 * self.window:
            return None
        self.last_ratio = dfs / dbs
        return self.last_ratio


@dataclass
class _Watch:
    tripped: bool = False
    reason: str = ""
    tick: int = -1
    t: float = math.nan
    detail: str = ""


ACCEPTING_MODES = ("N", "M", "mP", "A", "W")
"""``$OSI`` modes in which UVC accepts backseat commands (Goby3 mapping)."""


class BackseatDriver:
    """One mission on one link. ``run()`` returns an :class:`Outcome`; the CLI turns it into an exit code."""

    def __init__(self, mission: MissionConfig, link: Link, log: RunLog, *, law: str | None = None,
                 mode: str | None = None, dry_run: bool = False, time_scale: float = 1.0,
                 lockstep: bool = False, lockstep_timeout_s: float = 2.0, setpoint_source=None,
                 say=None, status_every_s: float = 0.0):
        self.m = mission
        self.say = say or (lambda text: None)
        self.status_every_s = float(status_every_s)
        self.link = link
        self.log = log
        self.mode = mode or mission.driver.mode
        self.dry_run = bool(dry_run)
        self.time_scale = float(time_scale)
        self.lockstep = bool(lockstep)
        self.lockstep_timeout_s = float(lockstep_timeout_s)
        self.dt = mission.driver.period
        self.frame = mission.frame
        if setpoint_source is None:
            self.law, self.params = mission.make_law(law)
            setpoint_source = GuidanceSource(self.law, self.params, mission.waypoints_ned(), mission.make_policy(),
                                             mission.speed)
            self.runner = setpoint_source.runner
        else:
            self.law = self.params = self.runner = None
        self.source = setpoint_source
        self._completed = False
        self.nav = NavState(mission.iver)
        self.gate = NavGate(GateParams(mission.gate.max_speed, mission.gate.jump_allowance, mission.area_radius))
        self.clock_check = ClockCheck(mission.watchdog.clock_window_s)
        self._clock_off: list[float] = []
        self._t0_ns = time.monotonic_ns()
        self._starts: list[float] = []
        self._slow_since: float | None = None
        self.cycle_rate = math.nan
        self._last_error = ""
        self.garbage = Counter()
        self.counts = Counter()
        self.watch = _Watch()
        self._lock = threading.Lock()  # the link: the loop's write and the monitor's safe action
        self._trip_lock = threading.Lock()  # one trip, whether the loop or the monitor sees it first
        self._stop_reason: str | None = None
        self._last_cycle_ns = time.monotonic_ns()
        self._stop_monitor = threading.Event()
        self._prev_att: tuple[float, float] | None = None
        self._prev_ref: tuple[float, float] | None = None
        self._tick = 0
        self._out: list[bytes] = []
        self._acked = False
        self._warmed = False
        # navigation filter hook (docs/navigation.md): on when the mission's [navigation] filter = true
        nc = getattr(mission, "navigation", None)
        self.aiding = None
        if nc is not None and nc.filter:
            from auvguide.navigation.aiding import NavAiding

            self.aiding = NavAiding(nc.params, self.dt)
        self._gps_tick = -1
        self._nav_reliable = True
        self._sat = (False, False)
        if self.mode == "omp":
            from auvguide.control import HeadingPIDParams, HeadingState, PitchPIDParams, PitchPIDState

            o = mission.omp
            self._hp = HeadingPIDParams(Kp=o.heading_Kp, Kd=o.heading_Kd, Ki=o.heading_Ki, delta_max=o.fin_max,
                                        derivative="paper")
            self._pp = PitchPIDParams(Kp=o.pitch_Kp, Kd=o.pitch_Kd, Ki=o.pitch_Ki, K_w=0.0, delta_max=o.fin_max,
                                      derivative="paper")
            self._hs, self._ps = HeadingState(), PitchPIDState()

    # ------------------------------------------------------------------------------------------
    # wire helpers
    # ------------------------------------------------------------------------------------------

    def now(self) -> float:
        """The mission clock (s): ``time.monotonic`` since the start times the time scale; in
        lockstep (simulation) the tick time, which is the simulated frontseat's clock."""
        if self.lockstep:
            return self._tick * self.dt
        return (time.monotonic_ns() - self._t0_ns) * 1e-9 * self.time_scale

    def _send(self, msg, *, motion: bool = False, now: bool = False, guidance: bool = False,
              safe: str = "") -> None:
        """Queue one sentence for this cycle's single write (``now``: write at once, monitor thread).

        ``guidance``: a command of the guidance loop; such a command still queued when the watchdog
        trips (the monitor thread can trip it while the cycle is computing) is not sent.
        ``safe``: a safe-action send (its name); each is logged as a ``safe_action`` event with
        whether it was written."""
        data = format_message(msg)
        if motion and self.dry_run:
            self.log.raw(self._tick, "d", data, "dry-run: not sent")
            return
        if not now:
            self._out.append((data, guidance, safe))
            return
        with self._lock:
            ok = self.link.write(data)
            if ok:
                self.counts["lines_out"] += 1
        self.log.raw(self._tick, ">" if ok else "x", data, "" if ok else "write failed")
        if safe:
            self._safe_logged(safe, data, ok)

    def _safe_logged(self, why: str, data: bytes, ok: bool) -> None:
        self.counts["safe_sent" if ok else "safe_failed"] += 1
        self.log.event(self._tick, self._tick * self.dt, "safe_action", action=self.m.watchdog.action, why=why,
                       sentence=data.decode("ascii").rstrip(), written=ok,
                       **({} if ok else {"error": self.link.stats.last_error or "link down"}))

    def _flush_out(self) -> None:
        """Write the cycle's sentences in one write (one TCP segment on ``socket://``)."""
        if not self._out:
            return
        out, self._out = self._out, []
        if self.watch.tripped or self._stop_reason is not None:
            for data, guidance, _ in out:
                if guidance:
                    self.log.raw(self._tick, "d", data, "not sent: watchdog tripped or stop requested")
            out = [e for e in out if not e[1]]
            if not out:
                return
        with self._lock:
            ok = self.link.write(b"".join(data for data, _, _ in out))
            if ok:
                self.counts["lines_out"] += len(out)
        for data, _, safe in out:
            self.log.raw(self._tick, ">" if ok else "x", data, "" if ok else "write failed")
            if safe:
                self._safe_logged(safe, data, ok)

    def _ingest(self, lines) -> None:
        for item in lines:
            if isinstance(item, Garbage):
                msg = item
            else:
                msg = parse(item, require_checksum=self.m.iver.require_checksum)
            if isinstance(msg, Garbage):
                self.garbage[msg.reason] += 1
                self.log.raw(self._tick, "!", msg.line, f"{msg.reason}: {msg.detail}")
                continue
            self.counts["lines_in"] += 1
            t = self.now()
            if isinstance(msg, OSI) and msg.lat_deg is not None and msg.lon_deg is not None:
                x, y = self.frame.to_ne(msg.lat_deg, msg.lon_deg)
                v = self.gate.check(t, msg.lat_deg, msg.lon_deg, x, y)
                if not v.accepted:
                    self.counts["nav_rejected"] += 1
                    self.log.raw(self._tick, "<", item, f"rejected: {v.reason}: {v.detail}")
                    self.log.event(self._tick, self._tick * self.dt, "nav_rejected", reason=v.reason, detail=v.detail,
                                   lat=msg.lat_deg, lon=msg.lon_deg, x=x, y=y)
                    continue
            self.log.raw(self._tick, "<", item)
            if isinstance(msg, GPRMC):
                self._clock_sample(msg, t)
            if isinstance(msg, ACK) and msg.msg_type == 8:
                self._acked = True
            elif isinstance(msg, ACK) and msg.status != 0:
                self.log.event(self._tick, self._tick * self.dt, "frontseat_nack",
                               msg_type=iver.ACK_TYPES.get(msg.msg_type, msg.msg_type), error=msg.error)
            self.nav.update(msg, self._tick, t)

    def _clock_sample(self, msg: GPRMC, t: float) -> None:
        fs = utc_seconds(msg.utc)
        if fs is None or self.watch.tripped or self.lockstep:  # lockstep: one clock by construction
            return
        ratio = self.clock_check.sample(fs, t)
        if ratio is None:
            return
        # a verdict needs two consecutive windows off on the same side: a frontseat that lagged
        # (a loaded machine, a slow start) and then catches up is off in one window only
        tol = self.m.watchdog.clock_tolerance
        off = self._clock_off
        if abs(ratio - 1.0) > tol and (not off or (off[-1] > 1.0) == (ratio > 1.0)):
            off.append(ratio)
        else:
            off[:] = [ratio] if abs(ratio - 1.0) > tol else []
        if len(off) >= 2:
            r = sum(off[-2:]) / 2
            self._trip("clock_mismatch",
                       f"the frontseat's navigation clock runs at {r:.2f} x the backseat's (two windows of "
                       f"{self.m.watchdog.clock_window_s:g} s; tolerance {tol:g}): different --time-scale on the "
                       f"two sides?", ratio=r)

    def _link_events(self) -> None:
        for kind, detail, t_mono in self.link.pop_events():
            self.log.event(self._tick, self._tick * self.dt, kind, detail=detail, t_event=t_mono)
            if kind == "link_open_failed":
                if detail != self._last_error:
                    self.say(f"auvguide backseat: cannot open {self.link.url}: {detail} (retrying every "
                             f"{self.link.reconnect_interval_s:g} s)")
                self._last_error = detail
            elif kind == "link_lost":
                self.say(f"auvguide backseat: link lost: {detail}")
                self._last_error = ""
            elif kind == "link_open":
                if self._last_error or self.link.stats.opens > 1:
                    self.say(f"auvguide backseat: link open: {detail}")
                self._last_error = ""
                if self.watch.tripped:  # a safe action, once decided, goes out on every reconnect
                    self._safe_action(now=True, why="reconnect")

    def _read_phase(self, pacer: RealTimePacer) -> None:
        """Collect this tick's lines (lockstep: until the ACK of the previous ``$OSD``)."""
        self.link.poll()
        self._link_events()
        if not (self.lockstep and self.link.connected and self._tick > 0):
            self._ingest(self.link.read_lines())
            return
        self._acked = False
        t_end = time.monotonic() + self.lockstep_timeout_s
        while True:
            self._ingest(self.link.read_lines())
            if self._acked or not self.link.connected or self._stop_reason is not None:
                break
            left = t_end - time.monotonic()
            if left <= 0:
                self.counts["lockstep_timeouts"] += 1
                break
            self.link.wait_readable(min(left, 0.05))
        self._link_events()

    # ------------------------------------------------------------------------------------------
    # watchdog
    # ------------------------------------------------------------------------------------------

    def _trip(self, reason: str, detail: str = "", *, now: bool = False, **extra) -> bool:
        """Latch the watchdog (once), log the trip with its reason, take the safe action (queued for
        this cycle's write; ``now``: written at once, from the monitor thread). True if this call tripped it."""
        with self._trip_lock:
            if self.watch.tripped:
                return False
            self.watch = _Watch(True, reason, self._tick, self.now(), detail)
        self.log.event(self._tick, self._tick * self.dt, "watchdog", reason=reason, detail=detail,
                       action=self.m.watchdog.action, t_trip=self.now(), **extra)
        if self.status_every_s > 0:
            self.say(f"auvguide backseat: watchdog: {reason}: {detail} -> {self.m.watchdog.action}")
        if now:
            try:
                self.log.flush()  # the loop may never come back to flush it
            except LogWriteError:
                pass  # the loop sees the failed log at its next row
        self._safe_action(now=now, why="trip")
        return True

    def _safe_action(self, now: bool = False, why: str = "cycle") -> None:
        """Send the watchdog's safe action (queued for this cycle's write; ``now``: at once).

        Once tripped the driver calls it every cycle and on every reconnect until it exits, so a
        ``stop`` or ``surface`` decided while the link is down still reaches the frontseat."""
        act = self.m.watchdog.action
        if act == "surface":
            psi = self._last_psi if hasattr(self, "_last_psi") else 0.0
            self._send(oms_from_si(self.m.iver, ServoCommand(psi, 0.0, self.m.driver.max_pitch, 0.0,
                                                             self.m.driver.command_timeout_s)), motion=True, now=now,
                       safe=why)
        elif act == "stop":
            self._send(OMSTOP(0), motion=True, now=now, safe=why)
        # handback: nothing to send; the frontseat resumes its mission when the last command expires

    def _monitor(self) -> None:
        """Thread: trip the watchdog when no cycle completed for ``loop_timeout_s`` (scaled).

        Checks every ``min(50 ms, limit / 4)`` of wall time, so it trips at most that long after the
        limit. The trip is logged (and flushed) at once; the safe action is written at once too, but
        a loop stuck in a write holds the link, so on a blocked line it goes out (or fails) only when
        that write returns: ``handback`` then relies on the frontseat's command timeout."""
        limit_ns = int(self.m.watchdog.loop_timeout_s / self.time_scale * 1e9)
        while not self._stop_monitor.wait(min(0.02, limit_ns * 1e-9 / 4)):
            if self.watch.tripped:
                continue
            stalled_ns = time.monotonic_ns() - self._last_cycle_ns
            if stalled_ns > limit_ns:
                stalled_s = stalled_ns * 1e-9 * self.time_scale
                self._trip("loop_stalled", f"no cycle for {stalled_s:.2f} s > {self.m.watchdog.loop_timeout_s} s "
                           f"(tick {self._tick} in progress)", now=True, stalled_s=stalled_s)

    # ------------------------------------------------------------------------------------------
    # commands
    # ------------------------------------------------------------------------------------------

    def _oms(self, sol: NavSolution, sp: Setpoints) -> dict:
        d = self.m.driver
        psi_d, theta_d = sp.psi_d, sp.theta_d
        if math.isfinite(sp.depth_d):
            depth = sp.depth_d
        else:
            depth = sol.z - d.oms_depth_lookahead * math.tan(theta_d)
        depth = min(max(depth, 0.0), d.max_depth)
        cmd = ServoCommand(psi_d, depth, d.max_pitch, sp.speed, d.command_timeout_s)
        if self._tick % d.command_every == 0:
            self._send(oms_from_si(self.m.iver, cmd), motion=True, guidance=True)
        return {"cmd_mode": "oms", "cmd_heading": psi_d, "cmd_depth": depth, "cmd_max_pitch": d.max_pitch,
                "cmd_speed": sp.speed, "cmd_timeout": d.command_timeout_s}

    def _omp(self, sol: NavSolution, sp: Setpoints) -> dict:
        from auvguide.control import heading_pid_step, pitch_pid_step

        psi_d, theta_d = sp.psi_d, sp.theta_d
        o, d, dt = self.m.omp, self.m.driver, self.dt
        if self._prev_att is None:
            psi_dot = theta_dot = 0.0
        else:
            psi_dot = wrap(sol.psi - self._prev_att[0]) / dt
            theta_dot = (sol.theta - self._prev_att[1]) / dt
        if self._prev_ref is None:
            psi_d_dot = theta_d_dot = 0.0
        else:
            psi_d_dot = wrap(psi_d - self._prev_ref[0]) / dt
            theta_d_dot = (theta_d - self._prev_ref[1]) / dt
        self._prev_att, self._prev_ref = (sol.psi, sol.theta), (psi_d, theta_d)
        delta_r, self._hs = heading_pid_step(self._hp, self._hs, sol.psi, psi_d, psi_dot, dt, psi_dot=psi_dot,
                                             psi_d_dot=psi_d_dot)
        delta_s, self._ps = pitch_pid_step(self._pp, self._ps, sol.theta, theta_d, theta_dot, dt,
                                           theta_dot=theta_dot, theta_d_dot=theta_d_dot)
        fins = omp_bytes(delta_r, delta_s, sp.speed, o)
        if self._tick % d.command_every == 0:
            self._send(OMP(fins=fins, timeout_s=d.command_timeout_s), motion=True, guidance=True)
        return {"cmd_mode": "omp", "cmd_speed": sp.speed, "cmd_timeout": d.command_timeout_s,
                "delta_r": delta_r, "delta_s": delta_s, "fins": "".join(f"{b:02X}" for b in fins)}

    # ------------------------------------------------------------------------------------------
    # the loop
    # ------------------------------------------------------------------------------------------

    def warm_up(self) -> None:
        """Compile the source's kernels (numba) before the schedule starts (``run`` calls it if
        nobody did; the CLI calls it before it opens the link)."""
        warm = getattr(self.source, "warm_up", None)
        if warm is not None:
            warm(self.dt)
        # every other kernel a cycle may call: the navigation filter's and the crab angles' (a cold
        # compile in the middle of a mission would trip loop_stalled)
        if self.aiding is not None:
            self.aiding.warm_up()
        from auvguide.vehicles.crab import crab_angles

        crab_angles(1.0, 0.1, 0.05, 0.01, 0.02)
        if self.mode == "omp":
            from auvguide.control import heading_pid_step, pitch_pid_step

            heading_pid_step(self._hp, self._hs, 0.0, 0.1, 0.0, self.dt)
            pitch_pid_step(self._pp, self._ps, 0.0, 0.1, 0.0, self.dt)
        self._warmed = True

    def _rate_alarm(self) -> None:
        """The cycle-rate alarm: the loop below ``min_rate_fraction`` of ``rate_hz`` (measured over
        the last ``max(2 s, 10 periods)`` of the mission clock) for longer than ``rate_alarm_s``."""
        wd = self.m.watchdog
        t = self.now()
        self._starts.append(t)
        window = max(2.0, 10 * self.dt)
        while self._starts and self._starts[0] < t - window:
            self._starts.pop(0)
        if t < window:
            return
        n = len(self._starts)
        span = self._starts[-1] - self._starts[0]
        rate = (n - 1) / span if n >= 2 and span > 0 else 1.0 / max(window, 1e-9)
        self.cycle_rate = rate
        if self.lockstep or self.watch.tripped:
            return
        if rate < wd.min_rate_fraction * self.m.driver.rate_hz:
            if self._slow_since is None:
                self._slow_since = t
            elif t - self._slow_since >= wd.rate_alarm_s:
                self._trip("cycle_rate", f"loop at {rate:.2f} Hz < {wd.min_rate_fraction:g} x {self.m.driver.rate_hz:g} Hz "
                                         f"for {t - self._slow_since:.2f} s >= {wd.rate_alarm_s:g} s",
                           rate_hz=rate, slow_for_s=t - self._slow_since)
        else:
            self._slow_since = None

    def _status(self, row: dict, state: str) -> None:
        def f(key, fmt):
            v = row.get(key)
            return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)

        self.say(f"backseat: t {self._tick * self.dt:7.1f} s  {state:<9} leg {f('k_active', 'd')}  "
                 f"y_e {f('y_e', '+.2f')} m  z_e {f('z_e', '+.2f')} m  nav age {f('nav_age', '.2f')} s  "
                 f"rate {f('cycle_rate', '.1f')} Hz  link {'up' if self.link.connected else 'DOWN'}"
                 f"{'  watchdog ' + self.watch.reason if self.watch.tripped else ''}")

    def run(self) -> Outcome:
        if not self._warmed:
            self.warm_up()
        m, d = self.m, self.m.driver
        self.log.event(0, 0.0, "start", law=self.source.name, mode=self.mode, dry_run=self.dry_run,
                       lockstep=self.lockstep, time_scale=self.time_scale, url=self.link.url)
        self._t0_ns = time.monotonic_ns()
        self.link.poll()  # opens now, unless a first attempt just failed (then at its retry time)
        pacer = RealTimePacer(self.dt, self.time_scale)
        monitor = None
        if not self.lockstep:
            self._last_cycle_ns = time.monotonic_ns()  # the warm-up and the link opening are no stall
            monitor = threading.Thread(target=self._monitor, name="backseat-watchdog", daemon=True)
            monitor.start()
        exit_s = m.watchdog.exit_after_s
        complete_tick = -1
        outcome: Outcome | None = None
        state = "wait_nav"
        late = 0.0
        next_status = time.monotonic() + self.status_every_s
        wp0 = m.waypoints_ned()[0]
        try:
            k = 0
            while outcome is None:
                self._tick = k
                self._read_phase(pacer)
                t_cycle0 = time.perf_counter()
                self._rate_alarm()
                t_now = self.now()
                sol = self.nav.solution(self.frame, k, self.dt, t_now)
                row: dict = {"tick": k, "t": k * self.dt, "t_wall": time.time(), "t_mono": time.monotonic(),
                             "wake_late": late, "link_up": self.link.connected, "cycle_rate": self.cycle_rate}
                if sol is not None and self.aiding is not None:
                    sol = self._aid(sol, row)
                if sol is not None:
                    row.update({f: getattr(sol, f) for f in ("lat", "lon", "x", "y", "z", "phi", "theta", "psi", "U",
                                                             "u", "v", "w", "alpha", "beta", "nav_age", "att_age",
                                                             "fs_mode")})
                stop = self._stop_reason
                if stop is not None:
                    # stop commanding, take the safe action (handback: nothing to send), end the run
                    state = "stopped"
                    self._safe_action(why="stop")
                    outcome = Outcome("interrupted", stop, k)
                else:
                    if state == "wait_nav" and not self.watch.tripped:
                        if sol is not None:
                            dist = math.hypot(sol.x - wp0[0], sol.y - wp0[1])
                            if dist > m.max_start_distance:
                                outcome = Outcome("start_refused",
                                                  f"first fix is {dist:.0f} m from the first waypoint, more than "
                                                  f"mission.max_start_distance_m = {m.max_start_distance:g} m", k)
                                self.log.event(k, k * self.dt, "start_refused", detail=outcome.reason, x=sol.x,
                                               y=sol.y)
                            else:
                                state = "active"
                                self.log.event(k, k * self.dt, "navigation", detail="first fix", x=sol.x, y=sol.y,
                                               z=sol.z)
                        elif t_now >= d.startup_timeout_s - 1e-9:
                            why = f"; last link error: {self.link.stats.last_error}" if self.link.stats.last_error else ""
                            outcome = Outcome("no_navigation", f"no navigation within {d.startup_timeout_s} s{why}", k)
                    if state == "active" and not self.watch.tripped and sol is not None:
                        lim = m.watchdog.nav_timeout_s
                        if sol.nav_age > lim:
                            self._trip("nav_timeout", f"position {sol.nav_age:.2f} s old > {lim} s",
                                       age_s=sol.nav_age)
                        elif sol.att_age > lim:
                            self._trip("attitude_timeout", f"attitude {sol.att_age:.2f} s old > {lim} s",
                                       age_s=sol.att_age)
                    if state == "active" and not self.watch.tripped:
                        row.update(self._guidance_cycle(sol))
                        if self._completed and complete_tick < 0:
                            complete_tick = k
                            state = "completed"
                            self.log.event(k, k * self.dt, "completed", x=sol.x, y=sol.y, z=sol.z)
                            self._on_complete()
                    if self.watch.tripped:
                        if state != "tripped":
                            state = "tripped"
                            if self.watch.tick != k:  # tripped between cycles (monitor): no send queued yet
                                self._safe_action()
                        elif not any(e[2] for e in self._out):
                            self._safe_action()  # the safe action, re-sent every cycle until exit
                        if t_now - self.watch.t >= exit_s - 1e-9:
                            outcome = Outcome("watchdog", self.watch.reason, k)
                    if state == "completed" and k > complete_tick:
                        outcome = Outcome("completed",
                                          f"waypoint list completed at t = {complete_tick * self.dt:.1f} s", k)
                    if outcome is None and t_now >= d.max_duration_s - 1e-9:
                        outcome = Outcome("timeout", f"mission time limit {d.max_duration_s} s", k)
                if k % d.osd_every == 0 and outcome is None:
                    self._send(OSD(d.osd_requests))
                self._flush_out()
                row.update({"state": state, "watchdog": int(self.watch.tripped), "watchdog_reason": self.watch.reason,
                            "lines_in": self.counts["lines_in"], "lines_out": self.counts["lines_out"],
                            "garbage": sum(self.garbage.values()), "nav_rejected": self.counts["nav_rejected"],
                            "cycle_latency": time.perf_counter() - t_cycle0})
                try:
                    self.log.cycle(row)
                except LogWriteError as exc:
                    self.counts["log_failures"] += 1
                    if not self.watch.tripped:
                        self._trip("log_failed", f"log write failed: {exc.strerror or exc}")
                        state = "tripped"
                        self._flush_out()
                    else:
                        self.say(f"auvguide backseat: log write failed: {exc.strerror or exc}")
                self._last_cycle_ns = time.monotonic_ns()
                if self.status_every_s > 0 and time.monotonic() >= next_status:
                    next_status = time.monotonic() + self.status_every_s
                    self._status(row, state)
                k += 1
                if outcome is None:
                    if self.lockstep and self.link.connected:
                        pacer.rebase(k)
                        late = math.nan
                    else:
                        late = pacer.wait(k)
        except KeyboardInterrupt:  # no handler installed (library use): best effort safe action
            outcome = Outcome("interrupted", "KeyboardInterrupt", self._tick)
            self._out = []
            self._stop_reason = outcome.reason
            self._safe_action(why="stop")
            self._flush_out()
        finally:
            self._stop_monitor.set()
            if monitor is not None:
                monitor.join(timeout=1.0)
            self.log.event(self._tick, self._tick * self.dt, "end", status=outcome.status if outcome else "error",
                           reason=outcome.reason if outcome else "exception", garbage=dict(self.garbage),
                           lines_in=self.counts["lines_in"], lines_out=self.counts["lines_out"],
                           nav_rejected=dict((r, n) for r, n in self.gate.by_reason.items() if n),
                           safe_sent=self.counts["safe_sent"], safe_failed=self.counts["safe_failed"],
                           disconnects=self.link.stats.disconnects, opens=self.link.stats.opens,
                           open_failures=self.link.stats.open_failures,
                           lockstep_timeouts=self.counts["lockstep_timeouts"], rebases=pacer.rebases,
                           **({"action": m.watchdog.action} if outcome and outcome.status == "interrupted" else {}))
            try:
                self.log.flush()
            except LogWriteError:
                pass
        return outcome

    def request_stop(self, reason: str = "stop requested") -> None:
        """Ask the loop to end at the start of its next tick (safe action, ``end`` event, logs flushed).

        Only sets a flag: safe to call from a signal handler or another thread. ``run()`` then
        returns ``Outcome("interrupted", reason, tick)``. The first request's reason is kept."""
        if self._stop_reason is None:
            self._stop_reason = str(reason)

    def _on_complete(self) -> None:
        act = self.m.on_complete
        if act == "surface":
            self._send(oms_from_si(self.m.iver, ServoCommand(getattr(self, "_last_psi", 0.0), 0.0,
                                                             self.m.driver.max_pitch, 0.0,
                                                             self.m.driver.command_timeout_s)), motion=True)
        elif act == "stop":
            self._send(OMSTOP(0), motion=True)

    def _aid(self, sol: NavSolution, row: dict) -> NavSolution:
        """The navigation filter hook: the position through :class:`auvguide.navigation.aiding.NavAiding`."""
        import dataclasses

        g, gps = self.nav.gps, None
        if g is not None and self.nav.gps_tick > self._gps_tick and g.status == "A" and g.lat_deg is not None:
            self._gps_tick = self.nav.gps_tick
            gps = self.frame.to_ne(g.lat_deg, g.lon_deg)
        a = self.aiding.step((sol.x, sol.y), (sol.u, sol.v, sol.w), (sol.phi, sol.theta, sol.psi), gps)
        self._nav_reliable = a.quality.reliable
        row.update({"x_raw": sol.x, "y_raw": sol.y, "nav_reliable": int(a.quality.reliable),
                    "nav_reason": a.quality.reason, "nav_sigma": a.quality.sigma_m, "nav_offset": a.quality.offset_m})
        if a.fix is not None:
            row.update({"gps_fix": "accepted" if a.fix.accepted else "rejected", "gps_nis": a.fix.nis})
            if not a.fix.accepted:
                self.log.event(self._tick, self._tick * self.dt, "gps_rejected", nis=a.fix.nis,
                               innovation=list(a.fix.innovation))
        return dataclasses.replace(sol, x=a.x, y=a.y)

    def _guidance_cycle(self, sol: NavSolution) -> dict:
        src = self.source
        if src.needs_crab and not (math.isfinite(sol.alpha) and math.isfinite(sol.beta)):
            self._trip("no_crab", f"{src.name} needs DVL crab angles")
            return {}
        try:
            if hasattr(src, "nav_reliable"):  # the fault-tolerant hold inputs of the in-process guidance
                src.nav_reliable, src.saturated = self._nav_reliable, self._sat
            sp = src.setpoints(sol, self._tick, self.dt)
        except SetpointFault as exc:
            self._trip(exc.reason, exc.detail)
            return {}
        except Exception as exc:  # noqa: BLE001 - any failure of the law is a watchdog event
            self._trip("guidance_failed", f"{type(exc).__name__}: {exc}")
            return {}
        try:
            psi_d, theta_d, speed = float(sp.psi_d), float(sp.theta_d), float(sp.speed)
            depth_d = float(sp.depth_d)
        except (TypeError, ValueError, AttributeError) as exc:
            self._trip("guidance_failed", f"bad setpoints {sp!r}: {exc}")
            return {}
        if not (math.isfinite(psi_d) and math.isfinite(theta_d) and math.isfinite(speed) and speed >= 0.0
                and not math.isinf(depth_d)):
            self._trip("guidance_failed", f"non-finite command psi_d={psi_d}, theta_d={theta_d}, speed={speed}, "
                                          f"depth_d={depth_d}")
            return {}
        sp = Setpoints(psi_d, theta_d, speed, depth_d, int(sp.k_active), bool(sp.completed), dict(sp.diagnostics))
        self._last_psi = psi_d
        self._completed = sp.completed
        row = {"k_active": sp.k_active, "psi_d": psi_d, "theta_d": theta_d}
        row.update(sp.diagnostics)
        if not sp.completed:
            row.update(self._oms(sol, sp) if self.mode == "oms" else self._omp(sol, sp))
        # actuator limits seen this cycle: the next adaptation step holds in that plane (freeze_saturated)
        lim = self.m.omp.fin_max * (1.0 - 1e-9)
        sat_h = self.mode == "omp" and abs(row.get("delta_r", 0.0)) >= lim
        sat_v = abs(theta_d) >= self.m.driver.max_pitch or (self.mode == "omp" and abs(row.get("delta_s", 0.0)) >= lim)
        self._sat = (bool(sat_h), bool(sat_v))
        row.update({"sat_h": int(sat_h), "sat_v": int(sat_v)})
        return row


def omp_bytes(delta_r: float, delta_s: float, speed: float, o) -> tuple[int, int, int, int, int]:
    """Fin and motor bytes of ``$OMP`` (see :class:`~auvguide.backseat.mission.OmpConfig`)."""

    def fin(delta: float, sign: int) -> int:
        return int(min(255, max(1, 128 + round(sign * 127.0 * delta / o.fin_max))))

    r = fin(delta_r, o.rudder_sign)
    s = fin(delta_s, o.stern_sign)
    motor = int(min(255, max(0, 128 + round(o.motor_byte_per_mps * speed))))
    return (r, r, s, s, motor)


def omp_decode(fins, o) -> tuple[float, float, float]:
    """Inverse of :func:`omp_bytes`: ``(delta_r, delta_s, speed)`` (the simulated frontseat uses it)."""
    dr = o.rudder_sign * (0.5 * (fins[0] + fins[1]) - 128.0) / 127.0 * o.fin_max
    ds = o.stern_sign * (0.5 * (fins[2] + fins[3]) - 128.0) / 127.0 * o.fin_max
    return dr, ds, (fins[4] - 128.0) / o.motor_byte_per_mps
