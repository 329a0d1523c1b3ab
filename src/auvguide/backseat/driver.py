"""The backseat driver: a fixed-rate loop (5 Hz by default) from frontseat navigation to commands.

Every tick ``k`` (``t = k / rate_hz``; deadlines are integer nanosecond multiples of the period,
never float time comparisons):

1. read every complete line from the link, log it raw, parse it (garbage is counted by reason and
   logged, never raised), keep the newest navigation (:class:`~auvguide.backseat.navigation.NavState`);
2. navigation -> local NED about the mission origin; the :class:`~auvguide.guidance.runner.GuidanceRunner`
   (law + waypoint switching) gives ``psi_d``, ``theta_d`` and the diagnostics;
3. the command: ``oms`` mode sends ``$OMS`` (heading, depth target ``z - L tan(theta_d)``, max pitch,
   speed, timeout); ``omp`` mode runs the backseat's heading and pitch PIDs
   (:mod:`auvguide.control`) and sends ``$OMP`` fin and motor bytes. Commands are re-sent every
   ``command_every`` ticks (at most a quarter of their timeout), ``$OSD`` every ``osd_every`` ticks;
4. the watchdog: position or attitude older than ``nav_timeout_s``, a guidance step that fails or
   returns a non-finite command, or (monitor thread) a loop that has not completed a cycle for
   ``loop_timeout_s`` -> the safe action (``handback``: stop commanding, the frontseat resumes its
   mission when the last command expires; ``surface``: ``$OMS`` to depth 0 every tick; ``stop``:
   ``$OMSTOP``), logged with the reason. A trip is latched for the rest of the run;
5. one row in ``cycles.csv``, all logs flushed.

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
from auvguide.backseat.iver import ACK, OMP, OMSTOP, OSD, Garbage, ServoCommand, format_message, oms_from_si, parse
from auvguide.backseat.logs import RunLog
from auvguide.backseat.mission import MissionConfig
from auvguide.backseat.navigation import NavSolution, NavState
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


@dataclass
class _Watch:
    tripped: bool = False
    reason: str = ""
    tick: int = -1


ACCEPTING_MODES = ("N", "M", "mP", "A", "W")
"""``$OSI`` modes in which UVC accepts backseat commands (Goby3 mapping)."""


class BackseatDriver:
    """One mission on one link. ``run()`` returns an :class:`Outcome`; the CLI turns it into an exit code."""

    def __init__(self, mission: MissionConfig, link: Link, log: RunLog, *, law: str | None = None,
                 mode: str | None = None, dry_run: bool = False, time_scale: float = 1.0,
                 lockstep: bool = False, lockstep_timeout_s: float = 2.0):
        from auvguide.guidance.runner import GuidanceRunner

        self.m = mission
        self.link = link
        self.log = log
        self.mode = mode or mission.driver.mode
        self.dry_run = bool(dry_run)
        self.time_scale = float(time_scale)
        self.lockstep = bool(lockstep)
        self.lockstep_timeout_s = float(lockstep_timeout_s)
        self.dt = mission.driver.period
        self.frame = mission.frame
        self.law, self.params = mission.make_law(law)
        self.runner = GuidanceRunner(self.law, mission.waypoints_ned(), mission.make_policy(), params=self.params)
        self.nav = NavState(mission.iver)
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

    def _send(self, msg, *, motion: bool = False, now: bool = False, guidance: bool = False) -> None:
        """Queue one sentence for this cycle's single write (``now``: write at once, monitor thread).

        ``guidance``: a command of the guidance loop; such a command still queued when the watchdog
        trips (the monitor thread can trip it while the cycle is computing) is not sent."""
        data = format_message(msg)
        if motion and self.dry_run:
            self.log.raw(self._tick, "d", data, "dry-run: not sent")
            return
        if not now:
            self._out.append((data, guidance))
            return
        with self._lock:
            ok = self.link.write(data)
            if ok:
                self.counts["lines_out"] += 1
        self.log.raw(self._tick, ">" if ok else "x", data, "" if ok else "write failed")

    def _flush_out(self) -> None:
        """Write the cycle's sentences in one write (one TCP segment on ``socket://``)."""
        if not self._out:
            return
        out, self._out = self._out, []
        if self.watch.tripped or self._stop_reason is not None:
            for data, guidance in out:
                if guidance:
                    self.log.raw(self._tick, "d", data, "not sent: watchdog tripped or stop requested")
            out = [e for e in out if not e[1]]
            if not out:
                return
        with self._lock:
            ok = self.link.write(b"".join(data for data, _ in out))
            if ok:
                self.counts["lines_out"] += len(out)
        for data, _ in out:
            self.log.raw(self._tick, ">" if ok else "x", data, "" if ok else "write failed")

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
            self.log.raw(self._tick, "<", item)
            if isinstance(msg, ACK) and msg.msg_type == 8:
                self._acked = True
            elif isinstance(msg, ACK) and msg.status != 0:
                self.log.event(self._tick, self._tick * self.dt, "frontseat_nack",
                               msg_type=iver.ACK_TYPES.get(msg.msg_type, msg.msg_type), error=msg.error)
            self.nav.update(msg, self._tick)

    def _read_phase(self, pacer: RealTimePacer) -> None:
        """Collect this tick's lines (lockstep: until the ACK of the previous ``$OSD``)."""
        self.link.poll()
        for kind, detail in self.link.pop_events():
            self.log.event(self._tick, self._tick * self.dt, kind, detail=detail)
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
        for kind, detail in self.link.pop_events():
            self.log.event(self._tick, self._tick * self.dt, kind, detail=detail)

    # ------------------------------------------------------------------------------------------
    # watchdog
    # ------------------------------------------------------------------------------------------

    def _trip(self, reason: str, detail: str = "", *, now: bool = False, **extra) -> bool:
        """Latch the watchdog (once), log the trip with its reason, take the safe action (queued for
        this cycle's write; ``now``: written at once, from the monitor thread). True if this call tripped it."""
        with self._trip_lock:
            if self.watch.tripped:
                return False
            self.watch = _Watch(True, reason, self._tick)
        self.log.event(self._tick, self._tick * self.dt, "watchdog", reason=reason, detail=detail,
                       action=self.m.watchdog.action, **extra)
        if now:
            self.log.flush()  # the loop may never come back to flush it
        self._safe_action(first=True, now=now)
        return True

    def _safe_action(self, first: bool = False, now: bool = False) -> None:
        act = self.m.watchdog.action
        if act == "surface":
            psi = self._last_psi if hasattr(self, "_last_psi") else 0.0
            self._send(oms_from_si(self.m.iver, ServoCommand(psi, 0.0, self.m.driver.max_pitch, 0.0,
                                                             self.m.driver.command_timeout_s)), motion=True, now=now)
        elif act == "stop" and first:
            self._send(OMSTOP(0), motion=True, now=now)
        # handback: nothing to send; the frontseat resumes its mission when the last command expires

    def _monitor(self) -> None:
        """Thread: trip the watchdog when no cycle completed for ``loop_timeout_s`` (scaled).

        Checks every ``min(50 ms, limit / 4)`` of wall time, so it trips at most that long after the
        limit. The trip is logged (and flushed) at once; the safe action is written at once too, but
        a loop stuck in a write holds the link, so on a blocked line it goes out (or fails) only when
        that write returns: ``handback`` then relies on the frontseat's command timeout."""
        limit_ns = int(self.m.watchdog.loop_timeout_s / self.time_scale * 1e9)
        while not self._stop_monitor.wait(min(0.05, limit_ns * 1e-9 / 4)):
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

    def _oms(self, sol: NavSolution, psi_d: float, theta_d: float) -> dict:
        d = self.m.driver
        depth = sol.z - d.oms_depth_lookahead * math.tan(theta_d)
        depth = min(max(depth, 0.0), d.max_depth)
        cmd = ServoCommand(psi_d, depth, d.max_pitch, self.m.speed, d.command_timeout_s)
        if self._tick % d.command_every == 0:
            self._send(oms_from_si(self.m.iver, cmd), motion=True, guidance=True)
        return {"cmd_mode": "oms", "cmd_heading": psi_d, "cmd_depth": depth, "cmd_max_pitch": d.max_pitch,
                "cmd_speed": self.m.speed, "cmd_timeout": d.command_timeout_s}

    def _omp(self, sol: NavSolution, psi_d: float, theta_d: float) -> dict:
        from auvguide.control import heading_pid_step, pitch_pid_step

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
        fins = omp_bytes(delta_r, delta_s, self.m.speed, o)
        if self._tick % d.command_every == 0:
            self._send(OMP(fins=fins, timeout_s=d.command_timeout_s), motion=True, guidance=True)
        return {"cmd_mode": "omp", "cmd_speed": self.m.speed, "cmd_timeout": d.command_timeout_s,
                "delta_r": delta_r, "delta_s": delta_s, "fins": "".join(f"{b:02X}" for b in fins)}

    # ------------------------------------------------------------------------------------------
    # the loop
    # ------------------------------------------------------------------------------------------

    def _warm_up(self) -> None:
        """Compile the law's kernel (numba) before the schedule starts."""
        import numpy as np

        wp = self.m.waypoints_ned()
        from auvguide.guidance.runner import GuidanceRunner

        r = GuidanceRunner(self.law, wp, self.m.make_policy(), params=self.params)
        r.update(wp[0] + np.array([1.0, 1.0, 0.5]), self.dt, crab=(0.0, 0.0) if self.law.needs_crab else None)
        if self.mode == "omp":
            from auvguide.control import heading_pid_step, pitch_pid_step

            heading_pid_step(self._hp, self._hs, 0.0, 0.1, 0.0, self.dt)
            pitch_pid_step(self._pp, self._ps, 0.0, 0.1, 0.0, self.dt)
        self._warmed = True

    def run(self) -> Outcome:
        if not self._warmed:
            self._warm_up()
        m, d = self.m, self.m.driver
        self.log.event(0, 0.0, "start", law=self.law.name, mode=self.mode, dry_run=self.dry_run,
                       lockstep=self.lockstep, time_scale=self.time_scale, url=self.link.url)
        self.link.open()
        pacer = RealTimePacer(self.dt, self.time_scale)
        monitor = None
        if not self.lockstep:
            self._last_cycle_ns = time.monotonic_ns()  # the warm-up and the link opening are no stall
            monitor = threading.Thread(target=self._monitor, name="backseat-watchdog", daemon=True)
            monitor.start()
        start_limit = int(math.ceil(d.startup_timeout_s / self.dt))
        max_ticks = int(math.ceil(d.max_duration_s / self.dt))
        exit_ticks = int(math.ceil(m.watchdog.exit_after_s / self.dt))
        complete_tick = -1
        outcome: Outcome | None = None
        state = "wait_nav"
        late = 0.0
        try:
            k = 0
            while outcome is None:
                self._tick = k
                self._read_phase(pacer)
                t_cycle0 = time.perf_counter()
                sol = self.nav.solution(self.frame, k, self.dt)
                row: dict = {"tick": k, "t": k * self.dt, "t_wall": time.time(), "wake_late": late,
                             "link_up": self.link.connected}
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
                    self._safe_action(first=not self.watch.tripped)
                    outcome = Outcome("interrupted", stop, k)
                else:
                    if state == "wait_nav":
                        if sol is not None:
                            state = "active"
                            self.log.event(k, k * self.dt, "navigation", detail="first fix", x=sol.x, y=sol.y, z=sol.z)
                        elif k >= start_limit:
                            outcome = Outcome("no_navigation", f"no navigation within {d.startup_timeout_s} s", k)
                    if state == "active" and not self.watch.tripped and sol is not None:
                        lim = m.watchdog.nav_timeout_s
                        if sol.nav_age > lim:
                            self._trip("nav_timeout", f"position {sol.nav_age:.2f} s old > {lim} s")
                        elif sol.att_age > lim:
                            self._trip("attitude_timeout", f"attitude {sol.att_age:.2f} s old > {lim} s")
                    if state == "active" and not self.watch.tripped:
                        row.update(self._guidance_cycle(sol))
                        if self.runner.completed and complete_tick < 0:
                            complete_tick = k
                            state = "completed"
                            self.log.event(k, k * self.dt, "completed", x=sol.x, y=sol.y, z=sol.z)
                            self._on_complete()
                    if self.watch.tripped:
                        if state != "tripped":
                            state = "tripped"
                        elif m.watchdog.action == "surface":
                            self._safe_action()
                        if k - self.watch.tick >= exit_ticks:
                            outcome = Outcome("watchdog", self.watch.reason, k)
                    if state == "completed" and k > complete_tick:
                        outcome = Outcome("completed",
                                          f"waypoint list completed at t = {complete_tick * self.dt:.1f} s", k)
                    if outcome is None and k >= max_ticks:
                        outcome = Outcome("timeout", f"mission time limit {d.max_duration_s} s", k)
                if k % d.osd_every == 0 and outcome is None:
                    self._send(OSD(d.osd_requests))
                self._flush_out()
                row.update({"state": state, "watchdog": int(self.watch.tripped), "watchdog_reason": self.watch.reason,
                            "lines_in": self.counts["lines_in"], "lines_out": self.counts["lines_out"],
                            "garbage": sum(self.garbage.values()),
                            "cycle_latency": time.perf_counter() - t_cycle0})
                self.log.cycle(row)
                self._last_cycle_ns = time.monotonic_ns()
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
            self._safe_action(first=not self.watch.tripped)
            self._flush_out()
        finally:
            self._stop_monitor.set()
            if monitor is not None:
                monitor.join(timeout=1.0)
            self.log.event(self._tick, self._tick * self.dt, "end", status=outcome.status if outcome else "error",
                           reason=outcome.reason if outcome else "exception", garbage=dict(self.garbage),
                           lines_in=self.counts["lines_in"], lines_out=self.counts["lines_out"],
                           disconnects=self.link.stats.disconnects, opens=self.link.stats.opens,
                           lockstep_timeouts=self.counts["lockstep_timeouts"], rebases=pacer.rebases,
                           **({"action": m.watchdog.action} if outcome and outcome.status == "interrupted" else {}))
            self.log.flush()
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
        crab = None
        if self.law.needs_crab:
            if not (math.isfinite(sol.alpha) and math.isfinite(sol.beta)):
                self._trip("no_crab", f"{self.law.name} needs DVL crab angles")
                return {}
            crab = (sol.alpha, sol.beta)
        try:
            out = self.runner.update(sol.p_ned, self.dt, crab=crab, nav_reliable=self._nav_reliable,
                                     saturated=self._sat)
        except Exception as exc:  # noqa: BLE001 - any failure of the law is a watchdog event
            self._trip("guidance_failed", f"{type(exc).__name__}: {exc}")
            return {}
        psi_d, theta_d = out.command.psi_d, out.command.theta_d
        if not (math.isfinite(psi_d) and math.isfinite(theta_d)):
            self._trip("guidance_failed", f"non-finite command psi_d={psi_d}, theta_d={theta_d}")
            return {}
        self._last_psi = psi_d
        row = {"k_active": out.k_active, "psi_d": psi_d, "theta_d": theta_d}
        row.update(out.diagnostics._asdict())
        if not self.runner.completed:
            row.update(self._oms(sol, psi_d, theta_d) if self.mode == "oms" else self._omp(sol, psi_d, theta_d))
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
