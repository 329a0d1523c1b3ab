"""Shared pieces of the ROS 2 nodes: QoS, topic names, Odometry <-> library values, node start-up.

Imports rclpy and the message packages (the ``ros`` extra)."""

from __future__ import annotations

import math
import signal
import threading
from typing import NamedTuple

import rclpy
from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import NavSatFix, NavSatStatus

from auvguide.core.errors import ConfigError
from auvguide.ros import frames

TOPIC_ODOMETRY = "odometry"
TOPIC_HEADING = "guidance/heading"
TOPIC_PITCH = "guidance/pitch"
TOPIC_DEPTH = "guidance/depth"
TOPIC_SPEED = "guidance/speed"
TOPIC_DIAGNOSTICS = "guidance/diagnostics"
TOPIC_STATUS = "frontseat/status"
TOPIC_GPS_FIX = "gps/fix"
SETPOINT_TOPICS = (TOPIC_HEADING, TOPIC_PITCH, TOPIC_DEPTH, TOPIC_SPEED)

TOPIC_TYPES = {
    TOPIC_ODOMETRY: "nav_msgs/msg/Odometry",
    TOPIC_HEADING: "std_msgs/msg/Float64",
    TOPIC_PITCH: "std_msgs/msg/Float64",
    TOPIC_DEPTH: "std_msgs/msg/Float64",
    TOPIC_SPEED: "std_msgs/msg/Float64",
    TOPIC_DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray",
    TOPIC_STATUS: "diagnostic_msgs/msg/DiagnosticArray",
    TOPIC_GPS_FIX: "sensor_msgs/msg/NavSatFix",
}
"""Every topic of the graph and its type (what bringup records)."""

QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50, reliability=ReliabilityPolicy.RELIABLE,
                 durability=DurabilityPolicy.VOLATILE)
"""All topics: reliable, volatile, keep last 50 (nothing is lost on loopback at 5 Hz)."""

MAP_FRAME = "map"
BASE_FRAME = "base_link"


def stamp_from_ns(ns: int) -> Time:
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def ns_from_stamp(t) -> int:
    return int(t.sec) * 1_000_000_000 + int(t.nanosec)


class OdomNED(NamedTuple):
    """An Odometry message in the library's frames: NED position (m), zyx Euler angles (rad), FRD
    body velocities (m/s, NaN when not measured) and the header stamp (ns)."""

    x: float
    y: float
    z: float
    phi: float
    theta: float
    psi: float
    u: float
    v: float
    w: float
    stamp_ns: int

    @property
    def p_ned(self) -> tuple[float, float, float]:
        return (self.x, self.y, self.z)


def odometry_msg(stamp_ns: int, x: float, y: float, z: float, phi: float, theta: float, psi: float,
                 u: float, v: float, w: float) -> Odometry:
    """Odometry in ``map`` (ENU) / ``base_link`` (FLU) from NED position, NED Euler angles and FRD
    body velocities (angular velocity: not measured by the frontseat, sent as 0)."""
    m = Odometry()
    m.header.stamp = stamp_from_ns(stamp_ns)
    m.header.frame_id = MAP_FRAME
    m.child_frame_id = BASE_FRAME
    e = frames.enu_from_ned(x, y, z)
    m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z = e
    q = frames.quat_enu_flu_from_ned_euler(phi, theta, psi)
    o = m.pose.pose.orientation
    o.x, o.y, o.z, o.w = q
    b = frames.flu_from_frd(u, v, w)
    m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.linear.z = b
    return m


def odom_ned(m: Odometry) -> OdomNED:
    """The inverse of :func:`odometry_msg` (the node-boundary conversion of the guidance node)."""
    p = m.pose.pose.position
    x, y, z = frames.ned_from_enu(p.x, p.y, p.z)
    o = m.pose.pose.orientation
    phi, theta, psi = frames.ned_euler_from_quat_enu_flu(o.x, o.y, o.z, o.w)
    t = m.twist.twist.linear
    u, v, w = frames.frd_from_flu(t.x, t.y, t.z)
    return OdomNED(x, y, z, phi, theta, psi, u, v, w, ns_from_stamp(m.header.stamp))


GPS_FRAME = "gps"


def navsatfix_msg(stamp_ns: int, lat_deg: float, lon_deg: float, valid: bool) -> NavSatFix:
    """A GPS fix as ``sensor_msgs/msg/NavSatFix`` (WGS-84 degrees; altitude unknown: NaN, covariance
    unknown). ``valid`` False (``$GPRMC`` status ``V``) -> ``status.status = STATUS_NO_FIX``."""
    m = NavSatFix()
    m.header.stamp = stamp_from_ns(stamp_ns)
    m.header.frame_id = GPS_FRAME
    m.status.status = NavSatStatus.STATUS_FIX if valid else NavSatStatus.STATUS_NO_FIX
    m.status.service = NavSatStatus.SERVICE_GPS
    m.latitude, m.longitude, m.altitude = float(lat_deg), float(lon_deg), math.nan
    m.position_covariance_type = NavSatFix.COVARIANCE_TYPE_UNKNOWN
    return m


def fix_usable(m: NavSatFix) -> bool:
    """A fix the navigation filter may use: ``status >= STATUS_FIX`` and finite latitude/longitude."""
    return int(m.status.status) >= NavSatStatus.STATUS_FIX and is_finite(m.latitude, m.longitude)


def is_finite(*vals: float) -> bool:
    return all(math.isfinite(v) for v in vals)


class StopFlag:
    """SIGINT/SIGTERM handlers that only set a flag (rclpy's own handlers are disabled)."""

    def __init__(self):
        self.signum: int | None = None
        self.event = threading.Event()

    def install(self) -> dict:
        def _on(signum, frame):
            if self.signum is None:
                self.signum = signum
            self.event.set()

        if threading.current_thread() is not threading.main_thread():
            return {}
        return {s: signal.signal(s, _on) for s in (signal.SIGINT, signal.SIGTERM)}


def init_context(ros_args: list[str] | None):
    """``rclpy.init`` with ``--ros-args ...`` and no rclpy signal handlers; a bad argument is a ConfigError."""
    from rclpy.signals import SignalHandlerOptions

    args = ["auvguide"] + (["--ros-args", *ros_args] if ros_args else [])
    ctx = rclpy.context.Context()
    try:
        rclpy.init(args=args, context=ctx, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: BLE001 - rcl reports bad arguments as RCLError with its own text
        raise ConfigError("--ros-args", f"rejected by rclpy: {str(exc).splitlines()[0]}") from None
    return ctx
