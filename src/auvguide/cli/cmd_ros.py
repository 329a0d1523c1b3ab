"""``auvguide ros``: the ROS 2 guidance and communication nodes and their bringup (needs ``auvguide[ros]``).

    auvguide ros guidance --mission FILE [--guidance NAME] [--ros-args ...]
    auvguide ros comms --port URL --mission FILE --log DIR [--guidance NAME] [--mode oms|omp] [--ros-args ...]
    auvguide ros bringup --mission FILE --port URL --bag DIR [--log DIR] [--guidance NAME] [...]

Exit codes: guidance: 0 when stopped by SIGINT/SIGTERM; comms and bringup: as ``auvguide backseat``
(0 mission completed, 1 watchdog / timeout / no navigation, 128 + N after signal N); 2 bad input
(also when the ``ros`` extra is not installed). See docs/ros2.md.
"""

from __future__ import annotations

import argparse

from auvguide.core.errors import ConfigError


def register(sub) -> None:
    p = sub.add_parser("ros", help="ROS 2 guidance and communication nodes (needs auvguide[ros])",
                       description=__doc__.split("\n\n", 1)[0])
    rs = p.add_subparsers(dest="ros_command", metavar="NODE")

    g = rs.add_parser("guidance", help="guidance node: odometry -> guidance/* setpoints at the mission rate")
    g.add_argument("--mission", help="mission file (TOML, as auvguide backseat)")
    g.add_argument("--guidance", help="guidance law (overrides the mission file)")
    g.add_argument("--ros-args", dest="ros_args", nargs=argparse.REMAINDER, default=[],
                   help="ROS arguments, e.g. --ros-args -p gains.Delta_h:=40.0 (must come last)")
    g.set_defaults(func=run_guidance)

    c = rs.add_parser("comms", help="communication node: frontseat link <-> odometry, frontseat/status, commands")
    _comms_args(c)
    c.add_argument("--ros-args", dest="ros_args", nargs=argparse.REMAINDER, default=[],
                   help="ROS arguments, e.g. --ros-args -p guidance_timeout_s:=1.0 (must come last)")
    c.set_defaults(func=run_comms)

    b = rs.add_parser("bringup", help="guidance + comms as child processes, every topic recorded to an mcap bag")
    _comms_args(b, log_required=False)
    b.add_argument("--bag", help="ROS 2 bag directory to write (must not exist)")
    b.add_argument("--trigger", choices=("odometry", "timer"), default="odometry",
                   help="guidance node trigger (default odometry)")
    b.set_defaults(func=run_bringup)
    p.set_defaults(func=lambda args: _usage(p))


def _comms_args(c, log_required: bool = True) -> None:
    c.add_argument("--port", help="pyserial URL of the frontseat: /dev/ttyUSB0, socket://127.0.0.1:4001")
    c.add_argument("--baud", type=int, default=19200, help="baud rate of a real serial port (default 19200)")
    c.add_argument("--mission", help="mission file (TOML)")
    c.add_argument("--guidance", help="guidance law (overrides the mission file)")
    c.add_argument("--mode", choices=("oms", "omp"), help="command mode (overrides the mission file)")
    c.add_argument("--log", help="backseat log directory (created)" + ("" if log_required else
                                                                       "; default BAG/backseat-log"))
    c.add_argument("--time-scale", type=float, default=1.0, help="simulated frontseat only: faster than real time")
    c.add_argument("--lockstep", action="store_true", help="simulated frontseat only (see auvguide backseat)")
    c.add_argument("--reconnect-s", type=float, default=1.0, help="wall seconds between reconnection attempts")
    c.add_argument("--dry-run", action="store_true", help="compute and log commands but send only $OSD")


def _usage(p) -> int:
    p.print_help()
    return 2


def require_ros() -> None:
    """ConfigError (exit 2, one line) when rclpy cannot be imported."""
    from auvguide.ros import INSTALL_HINT, rclpy_available

    if not rclpy_available():
        raise ConfigError("ros", INSTALL_HINT)


def run_guidance(args) -> int:
    if not args.mission:
        raise ConfigError("--mission", "is required (see auvguide ros guidance --help)")
    require_ros()
    from auvguide.ros.guidance_node import main

    return main(args.mission, args.guidance, args.ros_args)


def _check_comms(args, need_log: bool = True) -> None:
    names = ("port", "mission", "log") if need_log else ("port", "mission")
    for name in names:
        if not getattr(args, name):
            raise ConfigError(f"--{name}", "is required (see auvguide ros --help)")
    import math

    from auvguide.backseat.transport import check_url

    why = check_url(args.port)
    if why is not None:
        raise ConfigError("--port", why)
    for name in ("time_scale", "reconnect_s"):
        v = getattr(args, name)
        if not (math.isfinite(v) and v > 0):
            raise ConfigError(f"--{name.replace('_', '-')}", f"must be finite and > 0, got {v!r}")
    from auvguide.backseat.mission import load_mission

    load_mission(args.mission).make_law(args.guidance)  # a bad mission or law: exit 2 before anything starts


def run_comms(args) -> int:
    _check_comms(args)
    require_ros()
    from auvguide.ros.comms_node import main

    return main(args)


def run_bringup(args) -> int:
    _check_comms(args, need_log=False)
    if not args.bag:
        raise ConfigError("--bag", "is required (a new directory for the mcap bag)")
    require_ros()
    from auvguide.ros.bringup import main

    return main(args)
