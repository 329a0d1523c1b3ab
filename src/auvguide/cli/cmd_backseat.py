"""``auvguide backseat``: the Iver 3 backseat driver (5 Hz, Remote Helm NMEA).

    auvguide backseat --port URL --mission FILE [--guidance NAME] [--mode oms|omp] [--dry-run] --log DIR
    auvguide backseat example-config        (or --example)   a complete mission file
    auvguide backseat --interface                            sentences read and written, with examples

Exit codes: 0 mission completed, 1 watchdog trip / timeout / no navigation, 2 bad input,
128 + N after signal N: 143 SIGTERM, 130 SIGINT (the driver stops commanding, takes the watchdog's
safe action, writes the ``end`` event and flushes its logs first).
"""

from __future__ import annotations

import signal
import sys
import threading

STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT)
"""Signals that end a run cleanly (exit code ``128 + signal number``)."""


def register(sub) -> None:
    p = sub.add_parser("backseat", help="run the Iver 3 backseat driver over Remote Helm NMEA",
                       description=__doc__.split("\n\n", 1)[0])
    p.add_argument("action", nargs="?", choices=("run", "example-config"), default="run",
                   help="run (default) or print an example mission file")
    p.add_argument("--port", help="pyserial URL: /dev/ttyUSB0, socket://127.0.0.1:4001, loop://")
    p.add_argument("--baud", type=int, default=19200, help="baud rate for a real serial port (default 19200, 8N1)")
    p.add_argument("--mission", help="mission file (TOML); see 'auvguide backseat example-config'")
    p.add_argument("--guidance", help="guidance law (overrides the mission file); see 'auvguide list'")
    p.add_argument("--mode", choices=("oms", "omp"), help="command mode (overrides the mission file)")
    p.add_argument("--dry-run", action="store_true", help="compute and log commands but send only $OSD requests")
    p.add_argument("--log", help="log directory (created)")
    p.add_argument("--time-scale", type=float, default=1.0,
                   help="run the schedule this many times faster than real time (simulated frontseat only)")
    p.add_argument("--lockstep", action="store_true",
                   help="simulation only: start each tick on the simulated frontseat's $ACK,8 (see --interface)")
    p.add_argument("--reconnect-s", type=float, default=1.0, help="wall seconds between reconnection attempts")
    p.add_argument("--example", action="store_true", help="print an example mission file and exit")
    p.add_argument("--interface", action="store_true", help="print the sentences read and written and exit")
    p.set_defaults(func=run)


def run(args) -> int:
    from auvguide.core.errors import ConfigError

    if args.interface:
        from auvguide.backseat.interface import interface_text

        print(interface_text())
        return 0
    if args.example or args.action == "example-config":
        from auvguide.backseat.mission import example_config

        print(example_config(), end="")
        return 0
    for name in ("port", "mission", "log"):
        if not getattr(args, name):
            raise ConfigError(f"--{name}", "is required (see auvguide backseat --help)")
    if not (args.time_scale > 0):
        raise ConfigError("--time-scale", "must be > 0")

    # SIGTERM/SIGINT: ask the driver to stop at its next tick (a flag: no I/O in the handler). A
    # signal before the driver exists is remembered and passed on as soon as it does.
    got: list[int] = []
    holder: dict = {}

    def _on_signal(signum, frame):
        if not got:
            got.append(signum)
        if "driver" in holder:
            holder["driver"].request_stop(signal.Signals(got[0]).name)

    # (handlers can only be installed from the main thread; called from another, the caller's own
    # signal handling stays in place)
    in_main = threading.current_thread() is threading.main_thread()
    previous = {sig: signal.signal(sig, _on_signal) for sig in STOP_SIGNALS} if in_main else {}
    try:
        return _run(args, got, holder)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _run(args, got: list, holder: dict) -> int:
    from auvguide.backseat.driver import BackseatDriver
    from auvguide.backseat.logs import RunLog
    from auvguide.backseat.mission import load_mission
    from auvguide.backseat.transport import Link

    mission = load_mission(args.mission)
    law, params = mission.make_law(args.guidance)
    meta = {
        "mission": mission.name, "mission_file": str(args.mission), "law": law.name, "params": repr(params),
        "mode": args.mode or mission.driver.mode, "port": args.port, "rate_hz": mission.driver.rate_hz,
        "origin": [mission.frame.lat0_deg, mission.frame.lon0_deg], "geodesy": mission.geodesy,
        "waypoints_ned": mission.waypoints_ned().tolist(), "time_scale": args.time_scale,
        "lockstep": args.lockstep, "dry_run": args.dry_run,
    }
    try:
        from auvguide import __version__

        meta["version"] = __version__
    except ImportError:  # pragma: no cover
        pass
    log = RunLog(args.log, fsync=mission.fsync, meta=meta)
    link = Link(args.port, baudrate=args.baud, reconnect_interval_s=args.reconnect_s)
    try:
        driver = BackseatDriver(mission, link, log, law=args.guidance, mode=args.mode, dry_run=args.dry_run,
                                time_scale=args.time_scale, lockstep=args.lockstep)
        holder["driver"] = driver
        if got:
            driver.request_stop(signal.Signals(got[0]).name)
        outcome = driver.run()
    finally:
        link.close()
        log.close()
    garbage = dict(driver.garbage)
    print(f"backseat: {outcome.status} ({outcome.reason}) after {outcome.ticks} cycles; "
          f"lines in {driver.counts['lines_in']}, out {driver.counts['lines_out']}, rejected {sum(garbage.values())}"
          f"{' ' + str(garbage) if garbage else ''}; log {args.log}")
    if outcome.status == "completed":
        return 0
    print(f"auvguide backseat: {outcome.status}: {outcome.reason}", file=sys.stderr)
    if outcome.status == "interrupted":
        return 128 + (got[0] if got else signal.SIGINT)
    return 1
