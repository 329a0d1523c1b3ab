"""``auvguide backseat``: the Iver 3 backseat driver (5 Hz, Remote Helm NMEA).

    auvguide backseat --port URL --mission FILE --log DIR [--new-run] [--guidance NAME] [--mode oms|omp]
                      [--dry-run] [--quiet] [--status-every S]
    auvguide backseat check --port URL [--seconds N] [--expect-hz HZ]   pre-dive link check
    auvguide backseat example-config        (or --example)   a complete mission file
    auvguide backseat --interface                            sentences read and written, with examples

Exit codes: 0 mission completed (``check``: navigation arrives at the expected rate), 1 watchdog
trip / timeout / no navigation / refused start (``check``: it does not), 2 bad input (one line
naming the option or key, before anything is opened), 128 + N after signal N: 143 SIGTERM, 130
SIGINT (the driver stops commanding, takes the watchdog's safe action, writes the ``end`` event
and flushes its logs first).
"""

from __future__ import annotations

import math
import signal
import sys
import threading
from pathlib import Path

STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT)
"""Signals that end a run cleanly (exit code ``128 + signal number``)."""


def register(sub) -> None:
    p = sub.add_parser("backseat", help="run the Iver 3 backseat driver over Remote Helm NMEA",
                       description=__doc__.split("\n\n", 1)[0])
    p.add_argument("action", nargs="?", choices=("run", "check", "example-config"), default="run",
                   help="run (default), check a link before a dive, or print an example mission file")
    p.add_argument("--port", help="pyserial URL: /dev/ttyUSB0, socket://127.0.0.1:4001, loop://")
    p.add_argument("--baud", type=int, default=19200, help="baud rate for a real serial port (default 19200, 8N1)")
    p.add_argument("--mission", help="mission file (TOML); see 'auvguide backseat example-config'")
    p.add_argument("--guidance", help="guidance law (overrides the mission file); see 'auvguide list'")
    p.add_argument("--mode", choices=("oms", "omp"), help="command mode (overrides the mission file)")
    p.add_argument("--dry-run", action="store_true", help="compute and log commands but send only $OSD requests")
    p.add_argument("--log", help="log directory: new or empty (see --new-run)")
    p.add_argument("--new-run", action="store_true",
                   help="make a fresh run-YYYYmmddTHHMMSSZ subdirectory of --log for this run (--log may hold others)")
    p.add_argument("--time-scale", type=float, default=1.0,
                   help="run the schedule this many times faster than real time (simulated frontseat only; "
                        "give the frontseat-sim the same --time-scale)")
    p.add_argument("--lockstep", action="store_true",
                   help="simulation only: start each tick on the simulated frontseat's $ACK,8 (see --interface)")
    p.add_argument("--reconnect-s", type=float, default=1.0, help="wall seconds between reconnection attempts")
    p.add_argument("--quiet", action="store_true", help="no status line on stderr (errors are still printed)")
    p.add_argument("--status-every", type=float, default=5.0, help="wall seconds between status lines (default 5)")
    p.add_argument("--seconds", type=float, default=10.0, help="check: seconds to listen (default 10)")
    p.add_argument("--expect-hz", type=float, default=5.0, help="check: expected navigation ($OSI) rate (default 5)")
    p.add_argument("--example", action="store_true", help="print an example mission file and exit")
    p.add_argument("--interface", action="store_true", help="print the sentences read and written and exit")
    p.set_defaults(func=run)


def _positive(name: str, v: float) -> None:
    from auvguide.core.errors import ConfigError

    if not (math.isfinite(v) and v > 0):
        raise ConfigError(name, f"must be finite and > 0, got {v!r}")


def _check_port(url) -> str:
    from auvguide.backseat.transport import check_url
    from auvguide.core.errors import ConfigError

    if not url:
        raise ConfigError("--port", "is required (see auvguide backseat --help)")
    why = check_url(url)
    if why is not None:
        raise ConfigError("--port", why)
    return url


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
    if args.action == "check":
        _check_port(args.port)
        _positive("--seconds", args.seconds)
        _positive("--expect-hz", args.expect_hz)
        _positive("--reconnect-s", args.reconnect_s)
        if args.baud <= 0:
            raise ConfigError("--baud", f"must be > 0, got {args.baud}")
        from auvguide.backseat.check import link_check

        return link_check(args.port, seconds=args.seconds, expect_hz=args.expect_hz, baudrate=args.baud,
                          reconnect_s=args.reconnect_s)
    for name in ("port", "mission", "log"):
        if not getattr(args, name):
            raise ConfigError(f"--{name}", "is required (see auvguide backseat --help)")
    _check_port(args.port)
    _positive("--time-scale", args.time_scale)
    _positive("--reconnect-s", args.reconnect_s)
    _positive("--status-every", args.status_every)
    if args.baud <= 0:
        raise ConfigError("--baud", f"must be > 0, got {args.baud}")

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


def resolve_log_dir(path: str, new_run: bool) -> tuple[Path, bool]:
    """The run's log directory and whether this call created it. Refuses (ConfigError on
    ``--log``) a path that is not a directory, a non-empty directory without ``new_run``, or one
    that cannot be created. With ``new_run`` a fresh ``run-<UTC time>[-N]`` subdirectory is made."""
    import time

    from auvguide.core.errors import ConfigError

    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ConfigError("--log", f"{p} exists and is not a directory")
    if new_run:
        stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
        base = p / f"run-{stamp}"
        cand, n = base, 1
        while cand.exists():
            n += 1
            cand = Path(f"{base}-{n}")
        p = cand
    elif p.is_dir():
        try:
            busy = any(p.iterdir())
        except OSError as exc:
            raise ConfigError("--log", f"cannot read {p}: {exc.strerror or exc}") from None
        if busy:
            raise ConfigError("--log", f"{p} is not empty (another run's logs?): give a new or empty directory, "
                                       f"or add --new-run for a fresh subdirectory")
    created = not p.exists()
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError("--log", f"cannot create {p}: {exc.strerror or exc}") from None
    return p, created


def _say(text: str) -> None:
    try:
        print(text, file=sys.stderr, flush=True)
    except (OSError, ValueError):  # stderr closed (a detached service): the logs still hold it
        pass


def _run(args, got: list, holder: dict) -> int:
    import shutil

    from auvguide.backseat.driver import BackseatDriver
    from auvguide.backseat.logs import LogBusyError, RunLog
    from auvguide.backseat.mission import load_mission
    from auvguide.backseat.transport import Link
    from auvguide.core.errors import ConfigError

    mission = load_mission(args.mission)
    law, params = mission.make_law(args.guidance)
    log_dir, created = resolve_log_dir(args.log, args.new_run)
    meta = {
        "mission": mission.name, "mission_file": str(args.mission), "law": law.name, "params": repr(params),
        "mode": args.mode or mission.driver.mode, "port": args.port, "rate_hz": mission.driver.rate_hz,
        "origin": [mission.frame.lat0_deg, mission.frame.lon0_deg], "geodesy": mission.geodesy,
        "waypoints_ned": mission.waypoints_ned().tolist(), "time_scale": args.time_scale,
        "lockstep": args.lockstep, "dry_run": args.dry_run, "log_dir": str(log_dir),
    }
    try:
        from auvguide import __version__

        meta["version"] = __version__
    except ImportError:  # pragma: no cover
        pass
    try:
        log = RunLog(log_dir, fsync=mission.fsync, meta=meta)
    except LogBusyError as exc:
        raise ConfigError("--log", str(exc).split("] ", 1)[-1]) from None
    except FileExistsError as exc:
        raise ConfigError("--log", f"{log_dir} already holds a run ({Path(exc.filename).name})") from None
    except OSError as exc:
        if created:
            shutil.rmtree(log_dir, ignore_errors=True)
        raise ConfigError("--log", f"cannot write in {log_dir}: {exc.strerror or exc}") from None
    link = Link(args.port, baudrate=args.baud, reconnect_interval_s=args.reconnect_s)
    driver = None
    try:
        driver = BackseatDriver(mission, link, log, law=args.guidance, mode=args.mode, dry_run=args.dry_run,
                                time_scale=args.time_scale, lockstep=args.lockstep, say=_say,
                                status_every_s=0.0 if args.quiet else args.status_every)
        holder["driver"] = driver
        driver.warm_up()  # compile first, so that the link opens just before the loop starts
        # a serial device held by another process: refused before anything is sent
        if "://" not in args.port and not link.open() and "exclusively lock" in link.stats.last_error:
            link.close()
            log.close()
            if created:
                shutil.rmtree(log_dir, ignore_errors=True)
            raise ConfigError("--port", f"{args.port} is in use by another process (exclusive lock held)")
        if args.new_run:
            _say(f"auvguide backseat: logging to {log_dir}")
        if got:
            driver.request_stop(signal.Signals(got[0]).name)
        outcome = driver.run()
    finally:
        link.close()
        log.close()
    garbage = dict(driver.garbage)
    print(f"backseat: {outcome.status} ({outcome.reason}) after {outcome.ticks} cycles; "
          f"lines in {driver.counts['lines_in']}, out {driver.counts['lines_out']}, rejected {sum(garbage.values())}"
          f"{' ' + str(garbage) if garbage else ''}, fixes rejected {driver.counts['nav_rejected']}; log {log_dir}")
    if outcome.status == "completed":
        return 0
    detail = f": {driver.watch.detail}" if outcome.status == "watchdog" and driver.watch.detail else ""
    _say(f"auvguide backseat: {outcome.status}: {outcome.reason}{detail}")
    if outcome.status == "interrupted":
        return 128 + (got[0] if got else signal.SIGINT)
    return 1
