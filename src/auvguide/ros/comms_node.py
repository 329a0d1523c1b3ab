"""The communication node: the Iver frontseat link on one side, ROS 2 topics on the other.

It *is* the backseat driver (:class:`~auvguide.backseat.driver.BackseatDriver`: transport, codec,
navigation, pacing, ``$OMS``/``$OMP`` commands, watchdog and safe actions, logs), with its setpoint
source replaced by :class:`RosSetpointSource`:

* every active tick the navigation solution (the backseat's conversion of ``$OSI``/``$C``/``$DVL``
  to NED) is published on ``odometry`` (``map`` ENU / ``base_link`` FLU), then the source waits up
  to ``reply_timeout_s`` (wall) for the guidance node's answer to *that* message (its diagnostics
  carry the odometry stamp) and the four ``guidance/*`` setpoints;
* no answer: the newest earlier setpoints are used while they are younger than
  ``guidance_timeout_s`` (mission time); older -> ``SetpointFault("guidance_stale")``: the driver's
  watchdog trips and takes the mission's safe action, exactly as for any backseat fault;
* a fault reported by the guidance node (``guidance_failed``, ``no_crab``, ...) trips the watchdog
  with that reason.

Navigation: each new ``$GPRMC`` goes out on ``gps/fix`` (``sensor_msgs/msg/NavSatFix``, WGS-84)
right before the cycle's odometry, with the same stamp. The navigation filter of a mission with
``[navigation] filter = true`` runs in the guidance node on these two topics, so the driver here
runs without it (it passes the frontseat's position on); the guidance node's filtered position and
quality come back in its diagnostics and go into the cycle row (``x``, ``y`` filtered, ``x_raw``,
``y_raw``, ``nav_*``, ``gps_fix``), as in the backseat's own log.

``frontseat/status`` (``diagnostic_msgs/msg/DiagnosticArray``) is published once per driver cycle
from the cycle's log row (state, watchdog, link, frontseat mode, navigation ages, the command sent);
``odometry`` is also published on cycles without guidance (tripped, completed) while navigation exists.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from pathlib import Path
from types import SimpleNamespace

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from sensor_msgs.msg import NavSatFix
from std_msgs.msg import Float64

from auvguide.backseat.logs import RunLog
from auvguide.backseat.setpoints import SetpointFault, Setpoints
from auvguide.core.errors import ConfigError
from auvguide.ros import frames
from auvguide.ros.common import (
    QOS, SETPOINT_TOPICS, TOPIC_DEPTH, TOPIC_DIAGNOSTICS, TOPIC_GPS_FIX, TOPIC_HEADING, TOPIC_ODOMETRY, TOPIC_PITCH,
    TOPIC_SPEED, TOPIC_STATUS, navsatfix_msg, odometry_msg,
)

DIAG_KEYS = ("x_e", "y_e", "z_e", "alpha_hat", "beta_hat", "Delta_h", "Delta_v", "aux")
NAV_KEYS = ("nav_reliable", "nav_reason", "nav_sigma", "nav_offset")
"""The guidance node's filter quality, carried into the cycle row (held setpoints keep them)."""
STEP_NAV_KEYS = ("x", "y", "x_raw", "y_raw", "gps_fix", "gps_nis")
"""The guidance node's filtered position and this step's fix: only in the row of the cycle it answered."""
STATUS_KEYS = ("tick", "t", "odom_stamp_ns", "state", "watchdog", "watchdog_reason", "link_up", "fs_mode", "lat", "lon", "x", "y", "z",
               "psi", "theta", "nav_age", "att_age", "k_active", "cmd_mode", "cmd_heading", "cmd_depth", "cmd_speed",
               "delta_r", "delta_s", "lines_in", "lines_out", "garbage",
               # the setpoints the driver used this cycle (fresh or held) and their diagnostics
               "psi_d", "theta_d", "x_e", "y_e", "z_e", "alpha_hat", "beta_hat", "Delta_h", "Delta_v", "aux",
               # the guidance node's navigation filter (when the mission's [navigation] filter = true)
               "x_raw", "y_raw", "nav_reliable", "nav_reason", "nav_sigma", "nav_offset", "gps_fix", "gps_nis",
               "sat_h", "sat_v")


class CommsNode(Node):
    """Publishers, subscriptions and the newest guidance answer (callbacks run on the spin thread)."""

    def __init__(self, mission, *, time_scale: float = 1.0, context=None, name: str = "auvguide_comms"):
        super().__init__(name, context=context)
        self.first_reply_timeout_s = 0.5 * mission.watchdog.loop_timeout_s / time_scale
        dyn = ParameterDescriptor(dynamic_typing=True)
        period = mission.driver.period
        self.reply_timeout_s = self._num(self.declare_parameter("reply_timeout_s", 0.5 * period / time_scale, dyn)
                                         .value, "reply_timeout_s", lo=0.0, hi=60.0)
        self.guidance_timeout_s = self._num(self.declare_parameter("guidance_timeout_s",
                                                                   mission.watchdog.nav_timeout_s, dyn).value,
                                            "guidance_timeout_s", lo=period, hi=3600.0)
        self.discovery_wait_s = self._num(self.declare_parameter("discovery_wait_s", 5.0, dyn).value,
                                          "discovery_wait_s", lo=0.0, hi=600.0)
        self.expect_recorder = self.declare_parameter("expect_recorder", False, dyn).value
        if not isinstance(self.expect_recorder, bool):
            raise ConfigError("expect_recorder", f"must be true or false, got {self.expect_recorder!r}")
        self.pub_odom = self.create_publisher(Odometry, TOPIC_ODOMETRY, QOS)
        self.pub_status = self.create_publisher(DiagnosticArray, TOPIC_STATUS, QOS)
        self.pub_fix = self.create_publisher(NavSatFix, TOPIC_GPS_FIX, QOS)
        self.nav_filter = bool(mission.navigation is not None and mission.navigation.filter)
        self.cond = threading.Condition()
        self.count = {t: 0 for t in (*SETPOINT_TOPICS, TOPIC_DIAGNOSTICS, "steps", "diag_any")}
        self.value = {t: math.nan for t in SETPOINT_TOPICS}
        self.diag: dict = {}
        for t in SETPOINT_TOPICS:
            self.create_subscription(Float64, t, lambda m, t=t: self._on_float(t, m), QOS)
        self.create_subscription(DiagnosticArray, TOPIC_DIAGNOSTICS, self._on_diag, QOS)

    def graph_ready(self) -> bool:
        """The guidance node subscribes ``odometry``, publishes the four setpoints, and its
        diagnostics have reached this node; with ``expect_recorder``, a recorder subscribes every topic too."""
        n_fix = 1 if self.nav_filter else 0  # the guidance node's filter takes the fixes
        ok = (self.pub_odom.get_subscription_count() > 0 and self.count["diag_any"] > 0
              and self.pub_fix.get_subscription_count() >= n_fix
              and all(self.count_publishers(t) > 0 for t in SETPOINT_TOPICS))
        if ok and self.expect_recorder:
            ok = (self.pub_odom.get_subscription_count() >= 2 and self.pub_status.get_subscription_count() >= 1
                  and self.pub_fix.get_subscription_count() >= n_fix + 1
                  and all(self.count_subscribers(t) >= 2 for t in (*SETPOINT_TOPICS, TOPIC_DIAGNOSTICS)))
        return ok

    @staticmethod
    def _num(v, name: str, lo: float, hi: float) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (lo <= float(v) <= hi):
            raise ConfigError(name, f"must be a number in [{lo:g}, {hi:g}], got {v!r}")
        return float(v)

    def _on_float(self, topic: str, msg: Float64) -> None:
        with self.cond:
            self.value[topic] = float(msg.data)
            self.count[topic] += 1
            self.cond.notify_all()

    def _on_diag(self, msg: DiagnosticArray) -> None:
        from auvguide.ros.guidance_node import diag_values

        if not msg.status:
            return
        d = diag_values(msg)
        with self.cond:
            self.diag = d
            self.count["diag_any"] += 1
            if "odom_stamp_ns" in d:  # the answer to an odometry message (a step or a fault)
                self.count[TOPIC_DIAGNOSTICS] += 1
            if "psi_d" in d:  # a step that published the four setpoints
                self.count["steps"] += 1
            self.cond.notify_all()

    def publish_status(self, row) -> None:
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        tripped = bool(row.get("watchdog"))
        st = DiagnosticStatus(level=DiagnosticStatus.ERROR if tripped else DiagnosticStatus.OK,
                              name="auvguide/frontseat", message=str(row.get("state", "")),
                              hardware_id="iver3")
        vals = []
        for k in STATUS_KEYS:
            v = row.get(k)
            if v is None:
                continue
            vals.append(KeyValue(key=k, value=repr(v) if isinstance(v, float) else str(v)))
        st.values = vals
        arr.status = [st]
        self.pub_status.publish(arr)


class RosSetpointSource:
    """The driver's setpoint source backed by the guidance node (see the module docstring)."""

    def __init__(self, node: CommsNode, *, name: str, needs_crab: bool, speed_default: float):
        self.node = node
        self.name = name
        self.needs_crab = bool(needs_crab)
        self.speed_default = float(speed_default)
        self.last: Setpoints | None = None
        self.last_tick = -1
        self.published_tick = -1
        self._last_stamp = 0
        self.replies = 0
        self.missed = 0
        self.first_tick = -1  # the first request (a guidance node that never answers is stale from there)
        self.nav = None  # the driver's NavState (set by main): its newest $GPRMC goes out on gps/fix
        self._gps_tick = -1
        self.fixes_published = 0

    def _next_stamp(self) -> int:
        stamp = max(time.time_ns(), self._last_stamp + 1)
        self._last_stamp = stamp
        return stamp

    def publish_odometry(self, sol, tick: int, stamp: int | None = None) -> int:
        stamp = self._next_stamp() if stamp is None else stamp
        self.node.pub_odom.publish(odometry_msg(stamp, sol.x, sol.y, sol.z, sol.phi, sol.theta, sol.psi,
                                                sol.u, sol.v, sol.w))
        self.published_tick = tick
        return stamp

    def publish_fix(self, stamp: int) -> bool:
        """A ``$GPRMC`` that arrived since the last call goes out on ``gps/fix`` with ``stamp`` (the
        stamp of the odometry published right after it, so the guidance node uses it in that step);
        status ``V`` is sent as ``STATUS_NO_FIX``. True when one was published."""
        nav = self.nav
        if nav is None or nav.gps is None or nav.gps_tick <= self._gps_tick:
            return False
        self._gps_tick = nav.gps_tick
        g = nav.gps
        if g.lat_deg is None or g.lon_deg is None:
            return False
        self.node.pub_fix.publish(navsatfix_msg(stamp, g.lat_deg, g.lon_deg, g.status == "A"))
        self.fixes_published += 1
        return True

    def setpoints(self, sol, tick: int, dt: float) -> Setpoints:
        n = self.node
        with n.cond:
            before = dict(n.count)
        stamp = self._next_stamp()
        self.publish_fix(stamp)
        self.publish_odometry(sol, tick, stamp)

        def answered():
            d = n.diag
            if n.count[TOPIC_DIAGNOSTICS] == before[TOPIC_DIAGNOSTICS] or d.get("odom_stamp_ns") != stamp:
                return False
            if d.get("watchdog") != "ok":
                return True
            # each guidance step publishes the four setpoints, then its diagnostics: every setpoint topic
            # must have advanced as often as the diagnostics did since the odometry went out
            n_steps = n.count["steps"] - before["steps"]
            return all(n.count[t] - before[t] >= n_steps for t in SETPOINT_TOPICS)

        # the first answer may take longer (discovery, the guidance node's first step), but never long
        # enough to look like a stalled loop to the driver's monitor
        wait = n.reply_timeout_s if self.last is not None else max(n.reply_timeout_s, n.first_reply_timeout_s)
        with n.cond:
            got = n.cond.wait_for(answered, timeout=wait)
            d = dict(n.diag)
            values = dict(n.value)
        if self.first_tick < 0:
            self.first_tick = tick
        if got:
            if d.get("watchdog") != "ok":
                reason = str(d.get("watchdog"))
                raise SetpointFault(reason, f"guidance node: {d.get('_message', '')}")
            self.replies += 1
            diag = {k: float(d[k]) for k in DIAG_KEYS if isinstance(d.get(k), (int, float))}
            if d.get("nav_filter") == "on":
                # the row shows what the guidance used, as the backseat's: x, y filtered, x_raw, y_raw
                # the frontseat's; quality and fix of this step
                diag.update({k: d[k] for k in (*NAV_KEYS, *STEP_NAV_KEYS) if k in d})
            self.last = Setpoints(
                psi_d=frames.psi_ned_from_enu(values[TOPIC_HEADING]),
                theta_d=frames.theta_frd_from_flu(values[TOPIC_PITCH]),
                speed=values[TOPIC_SPEED], depth_d=values[TOPIC_DEPTH], k_active=int(d.get("k_active", 0)),
                completed=bool(d.get("completed") in (True, "True")), diagnostics=diag)
            self.last_tick = tick
            return self.last
        self.missed += 1
        if self.first_tick < 0:
            self.first_tick = tick
        age = (tick - (self.first_tick if self.last is None else self.last_tick)) * dt
        if self.last is None or age > n.guidance_timeout_s:
            raise SetpointFault("guidance_stale", "no setpoints from the guidance node " +
                                ("yet" if self.last is None else f"for {age:.2f} s") +
                                f" > {n.guidance_timeout_s:g} s")
        # held: the row keeps this cycle's own (frontseat) position, not the earlier filtered one
        self.last = self.last._replace(diagnostics={k: v for k, v in self.last.diagnostics.items()
                                                    if k not in STEP_NAV_KEYS})
        return self.last


class PublishingRunLog(RunLog):
    """The backseat's RunLog that also publishes ``frontseat/status`` (and ``odometry`` on cycles
    without guidance) from each cycle row."""

    def __init__(self, *a, node: CommsNode, source: RosSetpointSource, **kw):
        super().__init__(*a, **kw)
        self.node, self.source = node, source

    def cycle(self, row) -> None:
        super().cycle(row)
        try:
            tick = int(row.get("tick", -1))
            if self.source.published_tick != tick and row.get("x") is not None and all(
                    isinstance(row.get(k), float) and math.isfinite(row[k]) for k in ("x", "y", "z", "psi")):
                # the row carries the NavSolution fields
                s = SimpleNamespace(**{k: math.nan if row.get(k) is None else float(row[k])
                                       for k in ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w")})
                self.source.publish_odometry(s, tick)
            row = dict(row)
            if self.source.published_tick == tick:
                row["odom_stamp_ns"] = self.source._last_stamp
            self.node.publish_status(row)
        except Exception as exc:  # noqa: BLE001 - publishing must never break the driver's cycle
            self.node.get_logger().warning(f"status not published: {exc}")


def main(args) -> int:
    """``auvguide ros comms``: exit codes as ``auvguide backseat``."""
    import signal

    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from auvguide.backseat.driver import BackseatDriver
    from auvguide.backseat.mission import load_mission
    from auvguide.backseat.transport import Link
    from auvguide.ros.common import StopFlag, init_context

    mission = load_mission(args.mission)
    law, params = mission.make_law(args.guidance)
    stop = StopFlag()
    holder: dict = {}
    previous = {}

    def _on_signal(signum, frame):
        if stop.signum is None:
            stop.signum = signum
        stop.event.set()
        if "driver" in holder:
            holder["driver"].request_stop(signal.Signals(stop.signum).name)

    if threading.current_thread() is threading.main_thread():
        previous = {s: signal.signal(s, _on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    ctx = init_context(getattr(args, "ros_args", None))
    node = ex = spin = log = link = None
    try:
        node = CommsNode(mission, time_scale=args.time_scale, context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        spinning = threading.Event()
        spinning.set()

        def _spin():
            while spinning.is_set() and ctx.ok():
                ex.spin_once(timeout_sec=0.02)

        spin = threading.Thread(target=_spin, name="comms-spin", daemon=True)
        spin.start()
        source = RosSetpointSource(node, name=f"ros:{law.name}", needs_crab=law.needs_crab,
                                   speed_default=mission.speed)
        meta = {"mission": mission.name, "mission_file": str(args.mission), "law": law.name, "params": repr(params),
                "mode": args.mode or mission.driver.mode, "port": args.port, "rate_hz": mission.driver.rate_hz,
                "origin": [mission.frame.lat0_deg, mission.frame.lon0_deg], "geodesy": mission.geodesy,
                "waypoints_ned": mission.waypoints_ned().tolist(), "time_scale": args.time_scale,
                "lockstep": args.lockstep, "dry_run": args.dry_run, "setpoint_source": "ros",
                "reply_timeout_s": node.reply_timeout_s, "guidance_timeout_s": node.guidance_timeout_s,
                "nav_filter": "guidance_node" if mission.navigation is not None and mission.navigation.filter
                else "off"}
        from auvguide.backseat.logs import LogBusyError

        try:
            log = PublishingRunLog(args.log, fsync=mission.fsync, meta=meta, node=node, source=source)
        except LogBusyError as exc:
            raise ConfigError("--log", str(exc).split("] ", 1)[-1]) from None
        except FileExistsError as exc:
            raise ConfigError("--log", f"{args.log} already holds a run ({Path(exc.filename).name})") from None
        except OSError as exc:
            raise ConfigError("--log", f"cannot write in {args.log}: {exc.strerror or exc}") from None
        link = Link(args.port, baudrate=args.baud, reconnect_interval_s=args.reconnect_s)
        # the navigation filter of a [navigation] filter = true mission runs in the guidance node (on
        # the odometry and gps/fix published here), so the driver here passes the frontseat's position on
        driver = BackseatDriver(dataclasses.replace(mission, navigation=None), link, log, mode=args.mode,
                                dry_run=args.dry_run, time_scale=args.time_scale, lockstep=args.lockstep,
                                setpoint_source=source)
        source.nav = driver.nav
        holder["driver"] = driver
        t_end = time.monotonic() + node.discovery_wait_s
        while not node.graph_ready() and time.monotonic() < t_end and not stop.event.is_set():
            time.sleep(0.02)  # the guidance node is up both ways (the watchdog covers one that never comes)
        if not node.graph_ready():
            node.get_logger().warning(f"graph not complete after {node.discovery_wait_s:g} s: starting anyway")
        if stop.signum is not None:
            driver.request_stop(signal.Signals(stop.signum).name)
        print(f"ros comms: ready ({args.port}, {mission.driver.rate_hz:g} Hz, reply timeout "
              f"{node.reply_timeout_s:g} s, guidance timeout {node.guidance_timeout_s:g} s)", flush=True)
        outcome = driver.run()
        spinning.clear()
    finally:
        if link is not None:
            link.close()
        if log is not None:
            log.close()
        if spin is not None:
            spin.join(timeout=2)
        if node is not None:
            node.destroy_node()
        rclpy.shutdown(context=ctx)
        for s, h in previous.items():
            signal.signal(s, h)
    print(f"ros comms: {outcome.status} ({outcome.reason}) after {outcome.ticks} cycles; guidance replies "
          f"{source.replies}, missed {source.missed}; gps fixes {source.fixes_published}; lines in {driver.counts['lines_in']}, out "
          f"{driver.counts['lines_out']}; log {args.log}", flush=True)
    if outcome.status == "completed":
        return 0
    import sys

    print(f"auvguide ros comms: {outcome.status}: {outcome.reason}", file=sys.stderr)
    if outcome.status == "interrupted":
        return 128 + (stop.signum or signal.SIGINT)
    return 1
