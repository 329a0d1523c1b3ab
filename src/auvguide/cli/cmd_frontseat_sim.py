"""``auvguide frontseat-sim``: a simulated Iver frontseat (REMUS 100 stand-in) on a TCP port or a pseudo-terminal.

    auvguide frontseat-sim --listen 127.0.0.1:PORT [--faults SPEC] [--log DIR] [--lockstep] [--time-scale X]
    auvguide frontseat-sim --pty [--pty-link PATH] [...]

The backseat connects with ``--port socket://127.0.0.1:PORT``. Port 0 picks a free port; with
``--port-file`` the chosen port is written there once listening. With ``--pty`` the simulator
creates a pseudo-terminal and prints its slave device (``frontseat-sim: serial device /dev/pts/N``;
``--port-file`` receives the path, ``--pty-link`` makes a symlink to it); the backseat opens it as
the vehicle's serial port, ``--port /dev/pts/N``. Faults, e.g.
``--faults latency=0.4,drop=0.05,corrupt=0.1,gps_jump=8,dr_drift=0.03,cut_at=60,cut_for=30,seed=1``
(``stall_at=T[,stall_for=S]``: the frontseat stops reading its input).
"""

from __future__ import annotations

import math
import os
import signal
import socket
import sys


def register(sub) -> None:
    p = sub.add_parser("frontseat-sim",
                       help="simulated Iver frontseat serving Remote Helm NMEA over TCP or a pseudo-terminal",
                       description=__doc__.split("\n\n", 1)[0])
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--listen", help="HOST:PORT to listen on (127.0.0.1:0 = any free port)")
    where.add_argument("--pty", action="store_true",
                       help="serve on a new pseudo-terminal; its slave device path is printed (POSIX)")
    p.add_argument("--pty-link", help="with --pty: also create this symlink to the slave device (removed at exit)")
    p.add_argument("--port-file", help="write the listening port (with --pty: the device path) to this file")
    p.add_argument("--faults", default="", help="fault spec key=value,... (see module docs)")
    p.add_argument("--sensors", default="", help="sensor models: 'typical' (DVL, AHRS, depth, GPS noise and biases, "
                   "GPS latency; docs/navigation.md), optionally ',dvl.noise_std=0.02,...'; default none (exact sensors)")
    p.add_argument("--log", help="log directory for frontseat.csv and frontseat_events.jsonl")
    p.add_argument("--lockstep", action="store_true", help="advance one backseat period per $OSD, answer $ACK,8")
    p.add_argument("--time-scale", type=float, default=1.0, help="free-running speed-up over real time")
    p.add_argument("--duration", type=float, default=math.inf, help="stop after this many simulated seconds")
    p.add_argument("--origin", default="40.4237,-86.9212", help="launch point LAT,LON (deg)")
    p.add_argument("--heading-deg", type=float, default=0.0, help="initial heading (deg)")
    p.add_argument("--current", type=float, default=0.0, help="current speed (m/s)")
    p.add_argument("--current-dir-deg", type=float, default=150.0, help="direction the current flows towards (deg)")
    p.add_argument("--rate-hz", type=float, default=5.0, help="$OSI, compass and DVL rate (Hz)")
    p.add_argument("--gps-hz", type=float, default=1.0, help="$GPRMC rate (Hz)")
    p.add_argument("--backseat-hz", type=float, default=5.0, help="backseat rate (lockstep: period per $OSD)")
    p.add_argument("--remote-helm-major", type=int, default=5, help="Remote Helm major version (OMS depth unit)")
    p.set_defaults(func=run)


def run(args) -> int:
    from auvguide.backseat.frontseat import FaultSpec, FrontseatConfig, FrontseatSim, rate_to_steps
    from auvguide.backseat.iver import IverConfig
    from auvguide.core.errors import ConfigError

    if args.pty:
        if os.name != "posix":
            raise ConfigError("--pty", "pseudo-terminals need a POSIX system")
        host = port_s = ""
    else:
        if args.pty_link:
            raise ConfigError("--pty-link", "needs --pty")
        host, _, port_s = args.listen.rpartition(":")
        if host.startswith("[") and host.endswith("]"):
            host = host[1:-1]
        if not host or not port_s.isdigit():
            raise ConfigError("--listen", f"must be HOST:PORT or [IPv6]:PORT, got {args.listen!r}")
        if not 0 <= int(port_s) <= 65535:
            raise ConfigError("--listen", f"port {port_s} outside 0..65535")
        try:
            socket.getaddrinfo(host, int(port_s), type=socket.SOCK_STREAM)
        except (socket.gaierror, UnicodeError) as exc:
            raise ConfigError("--listen", f"host {host!r}: {exc}") from None
    try:
        lat0, lon0 = (float(v) for v in args.origin.split(","))
    except ValueError:
        raise ConfigError("--origin", f"must be LAT,LON, got {args.origin!r}") from None
    h = 0.05
    every = rate_to_steps(args.rate_hz, h, "--rate-hz")
    cfg = FrontseatConfig(
        origin=(lat0, lon0), psi0=math.radians(args.heading_deg), h=h, osi_every=every, compass_every=every,
        dvl_every=every, gps_every=rate_to_steps(args.gps_hz, h, "--gps-hz"), log_every=every,
        steps_per_osd=rate_to_steps(args.backseat_hz, h, "--backseat-hz"), time_scale=args.time_scale,
        lockstep=args.lockstep, current=args.current, current_dir=math.radians(args.current_dir_deg),
        iver=IverConfig(remote_helm_major=args.remote_helm_major), faults=FaultSpec.parse(args.faults),
        duration_s=args.duration, sensors=_sensors(args.sensors),
    )
    lsock = None
    if not args.pty:
        from auvguide.backseat.frontseat import _listen

        try:
            lsock = _listen(host, int(port_s))
        except OSError as exc:
            print(f"auvguide frontseat-sim: cannot listen on {args.listen}: {exc.strerror or exc}", file=sys.stderr)
            return 1
    sim = FrontseatSim(cfg, log_dir=args.log)

    def _term(signum, frame):  # SIGTERM ends the run like Ctrl-C (logs closed)
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _term)

    def _port_file(text: str) -> None:
        if args.port_file:
            tmp = args.port_file + ".tmp"
            with open(tmp, "w") as f:
                f.write(f"{text}\n")
            os.replace(tmp, args.port_file)

    def ready(port: int) -> None:
        print(f"frontseat-sim: listening on {f'[{host}]' if ':' in host else host}:{port}", flush=True)
        _port_file(str(port))

    def ready_pty(path: str) -> None:
        print(f"frontseat-sim: serial device {path}" + (f" (link {args.pty_link})" if args.pty_link else ""),
              flush=True)
        _port_file(path)

    if args.pty:
        counts = sim.serve_pty(ready=ready_pty, link=args.pty_link)
    else:
        counts = sim.serve(host, int(port_s), ready=ready, lsock=lsock)
    print(f"frontseat-sim: t = {sim.t:.1f} s, " + ", ".join(f"{k} {v}" for k, v in counts.items()), flush=True)
    return 0


def _sensors(spec: str):
    from auvguide.navigation.sensors import SensorSpec

    try:
        return SensorSpec.parse(spec)
    except Exception as exc:  # ConfigError names the key; re-raised as the option
        from auvguide.core.errors import ConfigError

        raise ConfigError("--sensors", str(exc)) from None
