"""``auvguide ros bringup``: the guidance node and the communication node as child processes, and a
bag recorder (in this process) for every topic.

Order: recorder (subscribed before anything is published), guidance node (until it reports ready),
communication node. The run ends when the communication node exits (mission completed, watchdog,
timeout): the guidance node is then stopped with SIGTERM, the recorder drains for a moment and the
bag is closed and moved into place. SIGINT/SIGTERM to bringup are passed to the communication node
first (which takes the mission's safe action, as ``auvguide backseat`` does), then to the guidance
node. Exit code: the communication node's (0 completed, 1 watchdog/timeout, 128 + N after signal N).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from auvguide.core.errors import AuvguideError, ConfigError

DISCOVERY_WAIT_S = 30.0
"""The communication node waits up to this long (wall) for the guidance node and the recorder."""
DRAIN_S = 0.5
"""Recording continues this long (wall) after the communication node exits."""


def child_env() -> dict:
    """The environment of a node process (an inherited ``_ROS_WHEELS_BOOTSTRAP_COMPLETE`` would break
    ``import rclpy`` there)."""
    return {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}


def _stop(proc: subprocess.Popen, sig=signal.SIGTERM, timeout: float = 20.0) -> int:
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


def main(args) -> int:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from auvguide.backseat.mission import load_mission
    from auvguide.ros.common import StopFlag, init_context
    from auvguide.ros.recorder import BagRecorder

    mission = load_mission(args.mission)  # bad input: exit 2 before anything starts
    mission.make_law(args.guidance)
    bag = Path(args.bag)
    log = Path(args.log) if args.log else bag.with_name(bag.name + "-backseat-log")
    if log.exists() and any(log.iterdir()):
        raise ConfigError("--log", f"{log} exists and is not empty")
    stop = StopFlag()
    previous = stop.install()
    ctx = init_context(None)
    rec = guidance = comms = relay = None
    py = [sys.executable, "-m", "auvguide", "ros"]
    try:
        rec = BagRecorder(bag, context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(rec)
        gargs = ["guidance", "--mission", str(args.mission)] + (["--guidance", args.guidance] if args.guidance else [])
        gargs += ["--ros-args", "-p", f"trigger:={args.trigger}"]
        guidance = subprocess.Popen(py + gargs, stdout=subprocess.PIPE, stderr=None, env=child_env(), text=True)
        ready = threading.Event()

        def _relay():  # the guidance node's output, passed on; "ready" noticed
            for line in guidance.stdout:
                sys.stdout.write(line)
                sys.stdout.flush()
                if line.startswith("ros guidance: ready"):
                    ready.set()

        relay = threading.Thread(target=_relay, name="guidance-output", daemon=True)
        relay.start()
        t_end = time.monotonic() + 120
        while not ready.is_set():
            ex.spin_once(timeout_sec=0.05)
            if guidance.poll() is not None:
                raise AuvguideError(f"the guidance node exited with {guidance.returncode} before it was ready")
            if stop.event.is_set():
                break
            if time.monotonic() > t_end:
                raise AuvguideError("the guidance node did not start within 120 s")
        if stop.event.is_set():  # a signal while starting: nothing commanded yet, stop here
            return 128 + stop.signum
        cargs = ["comms", "--port", args.port, "--baud", str(args.baud), "--mission", str(args.mission),
                 "--log", str(log), "--time-scale", repr(args.time_scale), "--reconnect-s", repr(args.reconnect_s)]
        cargs += (["--guidance", args.guidance] if args.guidance else []) + (["--mode", args.mode] if args.mode else [])
        cargs += (["--lockstep"] if args.lockstep else []) + (["--dry-run"] if args.dry_run else [])
        # the recorder must be matched on every topic before the first cycle, or its start is lost
        cargs += ["--ros-args", "-p", "expect_recorder:=true", "-p", f"discovery_wait_s:={DISCOVERY_WAIT_S!r}"]
        comms = subprocess.Popen(py + cargs, env=child_env())
        print(f"ros bringup: recording {len(rec.topics)} topics to {bag}; backseat log {log}; "
              f"guidance pid {guidance.pid}, comms pid {comms.pid}", flush=True)
        forwarded = False
        while comms.poll() is None:
            ex.spin_once(timeout_sec=0.05)
            if stop.event.is_set() and not forwarded:
                comms.send_signal(stop.signum)
                forwarded = True
        t_drain = time.monotonic() + DRAIN_S
        while time.monotonic() < t_drain:
            ex.spin_once(timeout_sec=0.02)
        rc = comms.returncode
    finally:
        for p in (comms, guidance):
            if p is not None:
                _stop(p)
        if relay is not None:
            relay.join(timeout=5)
        if rec is not None:
            path = rec.close()
            counts = ", ".join(f"{t} {n}" for t, n in rec.counts.items())
            print(f"ros bringup: bag {path}: {counts}", flush=True)
            rec.destroy_node()
        rclpy.shutdown(context=ctx)
        for s, h in previous.items():
            signal.signal(s, h)
    return rc
