"""The guidance node: ``odometry`` in, ``guidance/*`` setpoints and diagnostics out.

One :class:`~auvguide.guidance.runner.GuidanceRunner` (the mission's law, gains, waypoints and
switching policy, exactly as the backseat builds them) steps once per odometry message
(``trigger = "odometry"``, default: the communication node publishes odometry at the mission rate)
or on a wall timer at ``rate_hz`` with the newest odometry (``trigger = "timer"``). The law's step
is always ``1 / rate_hz``. Frames are converted once, here: Odometry (``map`` ENU, ``base_link``
FLU) -> NED position, zyx Euler angles, FRD body velocities (-> crab angles, as the backseat's
navigation); the command back to ENU yaw and FLU pitch (positive nose down). See docs/ros2.md.

Navigation (the mission's ``[navigation]`` table, as in the backseat driver): with ``filter = true``
the position fed to the law is the output of :class:`~auvguide.navigation.aiding.NavAiding` (the
odometry's DVL body velocities and attitude for dead reckoning, the ``gps/fix`` fixes converted by
the mission's :class:`~auvguide.backseat.geodesy.LocalFrame`, chi-square gate, blended corrections),
and the law gets ``nav_reliable`` (the filter's quality) and ``saturated`` (the commanded pitch at
``max_pitch``, a fin at its limit in the newest ``frontseat/status`` of an ``omp`` run), so laws with
``freeze_unreliable`` / ``freeze_saturated`` hold their estimates as in the backseat. Without the
table (or ``filter = false``) the odometry position is used as it comes.

Watchdog status in the diagnostics: ``ok``; ``odometry_stale`` (no odometry for
``odometry_timeout_s``: no setpoints are published, the communication node's watchdog then takes
the safe action); ``no_crab`` (a law that needs crab angles and no DVL velocities);
``guidance_failed`` (the law raised or returned a non-finite command).
"""

from __future__ import annotations

import dataclasses
import math
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import NavSatFix
from std_msgs.msg import Float64

from auvguide.core.errors import ConfigError
from auvguide.ros import frames
from auvguide.ros.common import (
    QOS, TOPIC_DEPTH, TOPIC_DIAGNOSTICS, TOPIC_GPS_FIX, TOPIC_HEADING, TOPIC_ODOMETRY, TOPIC_PITCH, TOPIC_SPEED,
    TOPIC_STATUS, OdomNED, fix_usable, is_finite, ns_from_stamp, odom_ned, stamp_from_ns,
)

TRIGGERS = ("odometry", "timer")
READ_ONLY = ("mission", "guidance", "rate_hz", "trigger")


def crab_from_body(o: OdomNED) -> tuple[float, float]:
    """``(alpha, beta)`` of an odometry message (see :func:`auvguide.ros.frames.crab_from_body`)."""
    return frames.crab_from_body(o.u, o.v, o.w, o.phi, o.theta)


def oms_depth_target(z: float, theta_d: float, driver) -> float:
    """The depth set-point of a pitch command: ``z - L tan(theta_d)`` clamped to ``[0, max_depth]``
    (the backseat's ``$OMS`` rule, ``L = driver.oms_depth_lookahead``)."""
    return min(max(z - driver.oms_depth_lookahead * math.tan(theta_d), 0.0), driver.max_depth)


def _gain_value(name: str, v, default):
    if isinstance(default, bool):
        if not isinstance(v, bool):
            raise ConfigError(f"gains.{name}", f"must be a bool, got {v!r}")
        return v
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ConfigError(f"gains.{name}", f"must be a number, got {v!r}")
    return float(v)


class GuidanceNode(Node):
    """See the module docstring. ``mission_path``/``law`` are the CLI defaults of the ``mission`` and
    ``guidance`` parameters (``--ros-args -p`` overrides both, and every ``gains.<name>``)."""

    def __init__(self, mission_path: str, law: str | None = None, *, context=None, name: str = "auvguide_guidance"):
        from auvguide.backseat.mission import load_mission
        from auvguide.guidance.runner import GuidanceRunner

        super().__init__(name, context=context)
        dyn = ParameterDescriptor(dynamic_typing=True)
        mission_path = self._declare("mission", mission_path or "", "string")
        if not mission_path:
            raise ConfigError("mission", "is required (--mission FILE or -p mission:=FILE)")
        self.mission = load_mission(mission_path)
        law_name = self._declare("guidance", law or self.mission.law, "string")
        self.law, base = self.mission.make_law(law_name)
        self.rate_hz = self._declare("rate_hz", self.mission.driver.rate_hz, "number")
        if not (math.isfinite(self.rate_hz) and 0 < self.rate_hz <= 100):
            raise ConfigError("rate_hz", f"must be in (0, 100] Hz, got {self.rate_hz!r}")
        self.trigger = self._declare("trigger", "odometry", "string")
        if self.trigger not in TRIGGERS:
            raise ConfigError("trigger", f"must be one of {', '.join(TRIGGERS)}, got {self.trigger!r}")
        self.odometry_timeout_s = self._declare("odometry_timeout_s", self.mission.watchdog.nav_timeout_s, "number")
        if not (math.isfinite(self.odometry_timeout_s) and self.odometry_timeout_s > 0):
            raise ConfigError("odometry_timeout_s", f"must be > 0, got {self.odometry_timeout_s!r}")
        changes = {}
        for f in dataclasses.fields(base):
            default = getattr(base, f.name)
            v = self.declare_parameter(f"gains.{f.name}", default, dyn).value
            changes[f.name] = _gain_value(f.name, v, default)
        try:
            self.params = dataclasses.replace(base, **changes)
        except ConfigError as exc:
            raise ConfigError(f"gains.{exc.field}", str(exc).split(": ", 1)[-1]) from None
        self.dt = 1.0 / self.rate_hz
        self.runner = GuidanceRunner(self.law, self.mission.waypoints_ned(), self.mission.make_policy(),
                                     params=self.params)
        # navigation: the mission's [navigation] table, as the backseat driver uses it (docs/ros2.md)
        self.frame = self.mission.frame  # the backseat's LocalFrame (mission.geodesy, exact LTP by default)
        nc = self.mission.navigation
        self.aiding = None
        if nc is not None and nc.filter:
            from auvguide.navigation.aiding import NavAiding

            self.aiding = NavAiding(nc.params, self.dt)
        self.pending_fix: tuple[int, float, float] | None = None  # (stamp_ns, north, east) of the newest fix
        self.pending_waited = False  # a step passed the pending fix by (its stamp was after that odometry's)
        self.fix_counts = {"received": 0, "ignored": 0, "accepted": 0, "rejected": 0}
        self.sat = (False, False)  # actuator limits seen at the previous step (freeze_saturated)
        self.fs_status: dict | None = None  # newest frontseat/status (its fin angles in omp mode)
        self._warm_up()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.pub = {t: self.create_publisher(Float64, t, QOS) for t in (TOPIC_HEADING, TOPIC_PITCH, TOPIC_DEPTH,
                                                                            TOPIC_SPEED)}
        self.pub_diag = self.create_publisher(DiagnosticArray, TOPIC_DIAGNOSTICS, QOS)
        # created before the odometry subscription, so a fix and the odometry that follows it, both
        # ready in one wait, are normally taken in that order; a fix that comes after the odometry
        # it was stamped for is used by the next step (see _navigate)
        self.sub_fix = self.create_subscription(NavSatFix, TOPIC_GPS_FIX, self._on_fix, QOS)
        self.sub_status = self.create_subscription(DiagnosticArray, TOPIC_STATUS, self._on_status, QOS)
        self.sub = self.create_subscription(Odometry, TOPIC_ODOMETRY, self._on_odometry, QOS)
        self.timer = self.create_timer(self.dt, self._on_timer)
        self.latest: Odometry | None = None
        self.latest_ns = 0  # monotonic receive time
        self.used_stamp_ns = None
        self.steps = 0
        self.state = "wait_odometry"
        self.watchdog = "ok"
        self.last_step_mono_ns = time.monotonic_ns()
        self.step_latency_s: list[float] = []

    # -- parameters ----------------------------------------------------------------------------

    def _declare(self, name: str, default, kind: str):
        v = self.declare_parameter(name, default, ParameterDescriptor(dynamic_typing=True)).value
        if kind == "string" and not isinstance(v, str):
            raise ConfigError(name, f"must be a string, got {v!r}")
        if kind == "number":
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ConfigError(name, f"must be a number, got {v!r}")
            v = float(v)
        return v

    def _on_set_parameters(self, params) -> SetParametersResult:
        changes = {}
        for p in params:
            if p.name in READ_ONLY or p.name == "odometry_timeout_s":
                if p.name == "odometry_timeout_s" and isinstance(p.value, (int, float)) and not isinstance(p.value, bool) \
                        and math.isfinite(p.value) and p.value > 0:
                    continue
                return SetParametersResult(successful=False,
                                           reason=f"{p.name}: read-only while running (restart the node)"
                                           if p.name in READ_ONLY else f"{p.name}: must be > 0, got {p.value!r}")
            if not p.name.startswith("gains."):
                return SetParametersResult(successful=False, reason=f"{p.name}: unknown parameter")
            key = p.name[len("gains."):]
            if not hasattr(self.params, key):
                return SetParametersResult(successful=False, reason=f"{p.name}: unknown gain of {self.law.name}")
            try:
                changes[key] = _gain_value(key, p.value, getattr(self.params, key))
            except ConfigError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        if changes:
            try:
                new = dataclasses.replace(self.params, **changes)
            except ConfigError as exc:
                return SetParametersResult(successful=False, reason=f"gains.{exc}")
            self.params = new
            self.runner.params = new
        for p in params:
            if p.name == "odometry_timeout_s":
                self.odometry_timeout_s = float(p.value)
        return SetParametersResult(successful=True)

    # -- loop ----------------------------------------------------------------------------------

    def _warm_up(self) -> None:
        """Compile the law's kernel before the first odometry (a throw-away runner)."""
        import numpy as np

        from auvguide.guidance.runner import GuidanceRunner

        wp = self.mission.waypoints_ned()
        r = GuidanceRunner(self.law, wp, self.mission.make_policy(), params=self.params)
        r.update(wp[0] + np.array([1.0, 1.0, 0.5]), self.dt, crab=(0.0, 0.0) if self.law.needs_crab else None)
        if self.aiding is not None:  # and the filter's (on a throw-away filter)
            self.aiding.warm_up()

    def _on_fix(self, msg: NavSatFix) -> None:
        """A GPS fix: kept (north, east through the mission's frame) until the next step uses it."""
        self.fix_counts["received"] += 1
        if self.aiding is None:
            return
        if not fix_usable(msg):
            self.fix_counts["ignored"] += 1
            return
        n, e = self.frame.to_ne(float(msg.latitude), float(msg.longitude))
        self.pending_fix = (ns_from_stamp(msg.header.stamp), n, e)
        self.pending_waited = False

    def _on_status(self, msg: DiagnosticArray) -> None:
        if msg.status:
            self.fs_status = diag_values(msg)

    def _navigate(self, o: OdomNED):
        """The position fed to the guidance and the hold inputs: ``(p_ned, nav_reliable, kv)``.

        Without the filter: the odometry position, reliable. With it: the odometry's DVL body
        velocities and attitude (and a GPS fix whose stamp is not after the odometry's) through
        :class:`~auvguide.navigation.aiding.NavAiding`, the object the backseat driver uses."""
        if self.aiding is None:
            return o.p_ned, True, {"nav_filter": "off"}
        gps, fix_stamp = None, None
        if self.pending_fix is not None:
            # the fix of this odometry (stamp not after it), or one a step has already passed by (a
            # source whose stamps run ahead of the odometry's: one step later, never held longer)
            if self.pending_fix[0] <= o.stamp_ns or self.pending_waited:
                fix_stamp, n, e = self.pending_fix
                self.pending_fix = None
                gps = (n, e)
            else:
                self.pending_waited = True
        a = self.aiding.step((o.x, o.y), (o.u, o.v, o.w), (o.phi, o.theta, o.psi), gps)
        q = a.quality
        kv = {"nav_filter": "on", "x": a.x, "y": a.y, "x_raw": o.x, "y_raw": o.y, "nav_reliable": int(q.reliable),
              "nav_reason": q.reason, "nav_sigma": float(q.sigma_m), "nav_offset": float(q.offset_m)}
        if gps is not None:
            kv.update({"gps_stamp_ns": fix_stamp, "gps_north": gps[0], "gps_east": gps[1]})
        if gps is not None and a.fix is None:  # the first step: the filter starts at the fix
            kv["gps_fix"] = "start"
        elif a.fix is not None:
            self.fix_counts["accepted" if a.fix.accepted else "rejected"] += 1
            kv.update({"gps_fix": "accepted" if a.fix.accepted else "rejected", "gps_nis": float(a.fix.nis)})
            if not a.fix.accepted:
                self.get_logger().warning(f"GPS fix rejected (NIS {a.fix.nis:.1f} > {self.aiding.params.gate_chi2:g})")
        return (a.x, a.y, o.z), bool(q.reliable), kv

    def _saturation(self, theta_d: float) -> tuple[bool, bool]:
        """The backseat's rule: the commanded pitch at ``max_pitch``; in ``omp`` mode (the newest
        ``frontseat/status``) a fin at ``fin_max``. Used by the next step (``freeze_saturated``)."""
        lim = self.mission.omp.fin_max * (1.0 - 1e-9)
        st = self.fs_status or {}
        omp = st.get("cmd_mode") == "omp"
        dr, ds = st.get("delta_r"), st.get("delta_s")
        sat_h = omp and isinstance(dr, float) and abs(dr) >= lim
        sat_v = abs(theta_d) >= self.mission.driver.max_pitch or (omp and isinstance(ds, float) and abs(ds) >= lim)
        return bool(sat_h), bool(sat_v)

    def _on_odometry(self, msg: Odometry) -> None:
        self.latest, self.latest_ns = msg, time.monotonic_ns()
        if self.trigger == "odometry":
            self._step(msg)

    def _on_timer(self) -> None:
        age = (time.monotonic_ns() - self.latest_ns) * 1e-9 if self.latest is not None else math.inf
        if age > self.odometry_timeout_s:
            if self.state != "wait_odometry" or self.latest is not None:
                self.watchdog = "odometry_stale"
            self._publish_diag(None, None, level=DiagnosticStatus.ERROR if self.watchdog != "ok" else DiagnosticStatus.WARN,
                               message=f"no odometry for {age:.2f} s" if self.latest is not None else "waiting for odometry")
            return
        if self.trigger == "timer":
            self._step(self.latest)

    def _step(self, msg: Odometry) -> None:
        t0 = time.perf_counter()
        o = odom_ned(msg)
        self.watchdog = "ok"
        if not is_finite(*o.p_ned, o.phi, o.theta, o.psi):
            self._fault("bad_odometry", f"non-finite pose in odometry at stamp {o.stamp_ns}", o)
            return
        crab = None
        if self.law.needs_crab:
            crab = crab_from_body(o)
            if not is_finite(*crab):
                self._fault("no_crab", f"{self.law.name} needs the body velocities (crab angles)", o)
                return
        try:
            p, reliable, nav_kv = self._navigate(o)
            sat = self.sat
            out = self.runner.update(p, self.dt, crab=crab, nav_reliable=reliable, saturated=sat)
        except Exception as exc:  # noqa: BLE001 - any failure of the law is a watchdog event
            self._fault("guidance_failed", f"{type(exc).__name__}: {exc}", o)
            return
        psi_d, theta_d = out.command.psi_d, out.command.theta_d
        if not is_finite(psi_d, theta_d):
            self._fault("guidance_failed", f"non-finite command psi_d={psi_d}, theta_d={theta_d}", o)
            return
        self.steps += 1
        self.state = "completed" if out.completed else "active"
        self.sat = self._saturation(theta_d)
        depth = oms_depth_target(o.z, theta_d, self.mission.driver)
        self.pub[TOPIC_HEADING].publish(Float64(data=frames.yaw_enu_from_ned(psi_d)))
        self.pub[TOPIC_PITCH].publish(Float64(data=frames.pitch_flu_from_frd(theta_d)))
        self.pub[TOPIC_DEPTH].publish(Float64(data=depth))
        self.pub[TOPIC_SPEED].publish(Float64(data=self.mission.speed))
        self.step_latency_s.append(time.perf_counter() - t0)
        extra = {"psi_d": psi_d, "theta_d": theta_d, "depth_d": depth, "speed": self.mission.speed,
                 "sat_h": int(sat[0]), "sat_v": int(sat[1])}
        extra.update(nav_kv)
        level, message = DiagnosticStatus.OK, self.state
        if not reliable:
            level, message = DiagnosticStatus.WARN, f"{self.state}; position unreliable ({nav_kv['nav_reason']})"
        self._publish_diag(o, out, level=level, message=message, extra=extra)
        self.last_step_mono_ns = time.monotonic_ns()

    def _fault(self, reason: str, detail: str, o: OdomNED) -> None:
        self.watchdog = reason
        self.get_logger().error(f"{reason}: {detail}")
        self._publish_diag(o, None, level=DiagnosticStatus.ERROR, message=detail)

    def _publish_diag(self, o: OdomNED | None, out, *, level, message: str, extra: dict | None = None) -> None:
        arr = DiagnosticArray()
        arr.header.stamp = stamp_from_ns(o.stamp_ns) if o is not None else self.get_clock().now().to_msg()
        st = DiagnosticStatus(level=level, name="auvguide/guidance", message=message,
                              hardware_id=self.mission.name)
        kv = {"state": self.state, "watchdog": self.watchdog, "law": self.law.name, "step": self.steps,
              "trigger": self.trigger}
        if self.aiding is not None:  # in every status, so a missing GPS shows before the first step too
            kv.update({f"fixes_{k}": v for k, v in self.fix_counts.items()})
        if o is not None:
            kv["odom_stamp_ns"] = o.stamp_ns
        if out is not None:
            kv.update(out.diagnostics._asdict())
            kv["k_active"] = out.k_active
            kv["active_waypoint"] = out.k_active + 1
            kv["completed"] = bool(out.completed)
        kv.update(extra or {})
        st.values = [KeyValue(key=k, value=repr(v) if isinstance(v, float) else str(v)) for k, v in kv.items()]
        arr.status = [st]
        self.pub_diag.publish(arr)


def diag_values(arr: DiagnosticArray) -> dict:
    """KeyValues of the first status as a dict (numbers parsed; floats round-trip exactly)."""
    out = {}
    st = arr.status[0]
    for kv in st.values:
        v = kv.value
        try:
            out[kv.key] = int(v)
        except ValueError:
            try:
                out[kv.key] = float(v)
            except ValueError:
                out[kv.key] = v
    out["_level"] = int.from_bytes(st.level, "little") if isinstance(st.level, bytes) else int(st.level)
    out["_message"] = st.message
    return out


def main(mission: str, law: str | None, ros_args: list[str] | None) -> int:
    """Run the node until SIGINT/SIGTERM (exit 0); bad input -> ConfigError (exit 2)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from auvguide.ros.common import StopFlag, init_context

    stop = StopFlag()
    previous = stop.install()
    ctx = init_context(ros_args)
    node = None
    try:
        node = GuidanceNode(mission, law, context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        node.get_logger().info(f"guidance {node.law.name} on {node.mission.name}: {node.rate_hz:g} Hz, "
                               f"trigger {node.trigger}")
        print(f"ros guidance: ready ({node.law.name}, {node.rate_hz:g} Hz, trigger {node.trigger})", flush=True)
        while not stop.event.is_set():
            ex.spin_once(timeout_sec=0.05)
        print(f"ros guidance: stopped by signal {stop.signum} after {node.steps} steps", flush=True)
        return 0
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.shutdown(context=ctx)
        import signal as _s

        for sig, h in previous.items():
            _s.signal(sig, h)
