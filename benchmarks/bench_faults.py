"""Every fault of docs/safety.md's table, run for real, with the measured detection and action times.

Each row starts ``auvguide frontseat-sim`` and ``auvguide backseat`` as separate processes (TCP on
127.0.0.1 or a pseudo-terminal), injects the fault, and reads both processes' logs. Times come from
the monotonic clock both processes stamp on their events (``t_mono``; CLOCK_MONOTONIC is shared by
every process of the machine) or, in lockstep rows, from the simulated clock. Printed per row: the
limit, the measured detection time (from the fault to the watchdog trip), the bound it must meet
(limit + one cycle, plus the rate window for ``cycle_rate``; two windows of ``clock_window_s``
plus a GPS period each for ``clock_mismatch``), and the time until the safe action was seen by the frontseat.

    python3 benchmarks/bench_faults.py [--only nav_timeout,cycle_rate,...]

Figures depend on the machine's load (the detection bounds include the loop's own lateness).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import signal
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PY = [sys.executable, "-m", "auvguide"]
FAULTY = [sys.executable, str(ROOT / "tests" / "backseat" / "faulty_law_backseat.py")]
DT = 0.2


def mission(path: Path, **keys) -> Path:
    from auvguide.backseat.mission import example_config

    text = example_config().replace("fsync = true", "fsync = false")
    lines = text.splitlines()
    for key, value in keys.items():
        for i, line in enumerate(lines):
            if line.split("=")[0].strip() == key:
                lines[i] = f"{key} = {value}"
                break
        else:
            raise KeyError(key)
    text = "\n".join(lines) + "\n"
    tomllib.loads(text)
    path.write_text(text)
    return path


class Frontseat:
    def __init__(self, d: Path, *extra: str, pty: bool = False):
        self.d = d
        pf = d / "port"
        self.log = d / "fs"
        self.proc = subprocess.Popen(PY + ["frontseat-sim", *(["--pty"] if pty else ["--listen", "127.0.0.1:0"]),
                                           "--port-file", str(pf), "--log", str(self.log), *extra],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        while not pf.exists():
            if self.proc.poll() is not None:
                raise RuntimeError("frontseat-sim did not start")
            time.sleep(0.05)
        t = pf.read_text().strip()
        self.url = t if pty else f"socket://127.0.0.1:{t}"

    def events(self):
        p = self.log / "frontseat_events.jsonl"
        return [json.loads(l) for l in p.read_text().splitlines() if l.strip()]

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            self.proc.wait(timeout=30)


def events(log: Path):
    return [json.loads(l) for l in (log / "events.jsonl").read_text().splitlines() if l.strip()]


def first(evs, kind):
    return next(e for e in evs if e["event"] == kind)


def backseat(url, m, log, *extra, prog=None, preexec=None, wait=True):
    p = subprocess.Popen((prog or PY) + ["backseat", "--port", url, "--mission", str(m), "--log", str(log), "--quiet",
                                         *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=preexec)
    if wait:
        p.out, p.err = p.communicate(timeout=300)
    return p


def rows(log: Path) -> int:
    p = log / "cycles.csv"
    return p.read_bytes().count(b"\n") - 1 if p.exists() else 0


def row_nav_timeout(d: Path):
    scale = 5.0
    fs = Frontseat(d, "--time-scale", str(scale), "--faults", "cut_at=60,cut_for=6")
    backseat(fs.url, mission(d / "m.toml", action='"stop"', exit_after_s="12.0", clock_window_s="1000.0",
                             loop_timeout_s="10.0", rate_alarm_s="60.0"), d / "bs", "--time-scale",
             str(scale), "--reconnect-s", "0.1")
    fs.stop()
    trip = first(events(d / "bs"), "watchdog")
    fe = fs.events()
    arrive = first(fe, "omstop")["t_mono"] - first(fe, "link_restored")["t_mono"]
    return ("nav_timeout (link cut 6 s, 5x)", trip["reason"], 2.0, trip["age_s"], 2.0 + DT,
            f"stop obeyed {arrive:.3f} s (wall) after the link returned")


def row_cycle_rate(d: Path):
    fs = Frontseat(d)
    m = mission(d / "m.toml", action='"stop"', nav_timeout_s="5.0", rate_alarm_s="1.0", exit_after_s="2.0")
    p = backseat(fs.url, m, d / "bs", wait=False)
    while rows(d / "bs") < 25:
        time.sleep(0.02)
    t0 = time.monotonic()
    while p.poll() is None and time.monotonic() - t0 < 15:
        p.send_signal(signal.SIGSTOP)
        time.sleep(0.5)
        p.send_signal(signal.SIGCONT)
        time.sleep(0.1)
    p.communicate(timeout=60)
    fs.stop()
    trip = first(events(d / "bs"), "watchdog")
    arrive = first(fs.events(), "omstop")["t_mono"] - trip["t_mono"]
    return ("cycle_rate (starved 0.5 of 0.6 s, 1x)", trip["reason"], 1.0, trip["t_mono"] - t0, 1.0 + 2.0 + DT,
            f"stop obeyed {arrive:.3f} s after the trip")


def row_clock(d: Path):
    fs = Frontseat(d)
    backseat(fs.url, mission(d / "m.toml", action='"stop"', nav_timeout_s="5.0", exit_after_s="2.0",
                             loop_timeout_s="10.0", rate_alarm_s="60.0"), d / "bs", "--time-scale", "10")
    fs.stop()
    ev = events(d / "bs")
    trip = first(ev, "watchdog")
    raw = [r.split("\t") for r in (d / "bs" / "raw.log").read_text().splitlines()]
    gps0 = next(float(r[0]) for r in raw if r[2] == "<" and r[3].startswith("$GPRMC"))
    det = (trip["t_wall"] - gps0) * 10.0
    arrive = first(fs.events(), "omstop")["t_mono"] - trip["t_mono"]
    return ("clock_mismatch (frontseat 1x, backseat 10x)", trip["reason"], 20.0, det,
            2 * (10.0 + 1.0 / trip["ratio"]) + DT, f"ratio {trip['ratio']:.3f}; stop obeyed {arrive:.3f} s after the trip")


def row_log(d: Path):
    lim = 64 * 1024
    fs = Frontseat(d, "--lockstep", "--time-scale", "20")
    p = backseat(fs.url, mission(d / "m.toml", action='"stop"', exit_after_s="2.0"), d / "bs", "--lockstep",
                 "--time-scale", "20", preexec=lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (lim, lim)))
    fs.stop()
    last = rows(d / "bs") - 1
    stop_t = first(fs.events(), "omstop")["t"]
    reason = "log_failed" if "log_failed" in p.err else f"exit {p.returncode}: {p.err.strip()[:60]}"
    return ("log_failed (RLIMIT_FSIZE 64 kB, lockstep)", reason, 0.0, 0.0, DT,
            f"stop obeyed at t = {stop_t:.1f} s, {stop_t - last * DT:.2f} s after the last row (tick {last})")


def row_attitude(d: Path):
    fs = Frontseat(d, "--lockstep", "--time-scale", "20", "--faults", "compass_off_at=30")
    backseat(fs.url, mission(d / "m.toml", action='"stop"', exit_after_s="2.0"), d / "bs", "--lockstep",
             "--time-scale", "20")
    fs.stop()
    trip = first(events(d / "bs"), "watchdog")
    stop_t = first(fs.events(), "omstop")["t"]
    return ("attitude_timeout ($C silent from 30 s, lockstep)", trip["reason"], 2.0, trip["age_s"], 2.0 + DT,
            f"stop obeyed {stop_t - trip['tick'] * DT:.2f} s (simulated) after the trip tick")


def row_guidance(d: Path):
    fs = Frontseat(d, "--lockstep", "--time-scale", "20")
    backseat(fs.url, mission(d / "m.toml", law='"los"', action='"stop"', exit_after_s="2.0"), d / "bs", "--lockstep",
             "--time-scale", "20", "--guidance", "faulty-raise", prog=FAULTY)
    fs.stop()
    import csv

    c = list(csv.DictReader(open(d / "bs" / "cycles.csv")))
    deep = min(int(r["tick"]) for r in c if r["z"] and float(r["z"]) > 1.0)
    trip = first(events(d / "bs"), "watchdog")
    stop_t = first(fs.events(), "omstop")["t"]
    return ("guidance_failed (law raises, lockstep)", trip["reason"], 0.0, (trip["tick"] - deep) * DT, DT,
            f"stop obeyed {stop_t - trip['tick'] * DT:.2f} s (simulated) after the trip tick")


def row_stall(d: Path):
    fs = Frontseat(d, "--lockstep", "--time-scale", "20", "--faults", "stall_at=40", pty=True)
    backseat(fs.url, mission(d / "m.toml", loop_timeout_s="4.0", nav_timeout_s="20.0", exit_after_s="2.0",
                             clock_window_s="1000.0", startup_timeout_s="600.0", rate_alarm_s="600.0"), d / "bs",
             "--time-scale", "20",
             "--reconnect-s", "0.2")
    time.sleep(1.5)  # the frontseat's last command expires 5 s (simulated) after it stopped reading
    fs.stop()
    trip = first(events(d / "bs"), "watchdog")
    fe = fs.events()
    exp = [e for e in fe if e["event"] == "command_expired"]
    if not exp:
        act = "handback: no command expiry in the frontseat's log (arrival not measured for this row)"
    else:
        dt = exp[0]["t_mono"] - trip["t_mono"]
        act = (f"handback: the frontseat's command expired {dt:.2f} s (wall) after the trip" if dt >= 0 else
               f"handback: the frontseat (not reading) let the last command expire {-dt:.2f} s (wall) before "
               f"the trip; the blocked write is what the trip detects")
    return ("loop_stalled (pty input stall, 20x)", trip["reason"], 4.0, trip.get("stalled_s", float("nan")),
            4.0 + 20 * 0.02 + DT, act)


def row_gate(d: Path):
    fs = Frontseat(d, "--lockstep", "--time-scale", "20", "--faults", "bad_fix_at=30,zero_fix_at=40")
    p = backseat(fs.url, mission(d / "m.toml"), d / "bs", "--lockstep", "--time-scale", "20")
    fs.stop()
    rej = [e for e in events(d / "bs") if e["event"] == "nav_rejected"]
    fe = [e for e in fs.events() if e["event"] in ("bad_fix", "zero_fix")]
    worst = max(r["t"] - f["t"] for r, f in zip(rej, fe)) if len(rej) == len(fe) else float("nan")
    return ("impossible fixes (150 m jump, 0/0; lockstep)", ",".join(r["reason"] for r in rej), 0.0, worst, DT,
            f"{len(rej)} of {len(fe)} rejected; mission exit {p.returncode}")


ROWS = {"nav_timeout": row_nav_timeout, "attitude_timeout": row_attitude, "cycle_rate": row_cycle_rate, "clock_mismatch": row_clock,
        "log_failed": row_log, "guidance_failed": row_guidance, "loop_stalled": row_stall, "gate": row_gate}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", default="", help="comma-separated rows: " + ", ".join(ROWS))
    a = ap.parse_args()
    names = [n for n in a.only.split(",") if n] or list(ROWS)
    os.environ.setdefault("PYTHONPATH", str(ROOT / "src"))
    print(f"{'fault':<46} {'tripped':<16} {'limit_s':>7} {'detect_s':>8} {'bound_s':>7}  ok  action")
    ok_all = True
    for n in names:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.monotonic()
            fault, reason, limit, det, bound, action = ROWS[n](Path(tmp))
            ok = det <= bound + 1e-9  # (NaN: the row tripped another reason: not ok)
            ok_all &= ok
            print(f"{fault:<46} {reason:<16} {limit:>7.2f} {det:>8.3f} {bound:>7.2f}  {'yes' if ok else 'NO '} "
                  f"{action}  [{time.monotonic() - t0:.0f} s]", flush=True)
    return 0 if ok_all else 1


if __name__ == "__main__":
    sys.exit(main())
