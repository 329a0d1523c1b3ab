"""Backseat driver timing: guidance cycle latency at 5 Hz and loop jitter.

Two real processes over a real socket (``auvguide frontseat-sim`` and ``auvguide backseat``), the
wall-clock pacer (not lockstep), the paper's field gains, a mission of 100 m legs long enough for
the requested simulated time:

* phase 1: ``--realtime-s`` seconds at true 5 Hz (time scale 1);
* phase 2: ``--sim-minutes`` of simulated-frontseat time at ``--time-scale`` (both processes share
  the factor), i.e. the loop runs at ``5 * time_scale`` Hz of wall time.

Printed: cycle latency (navigation in hand -> command written: guidance step, PID in omp mode,
formatting, the write; excludes the log flush), its median / p99 / worst; the wake-up lateness
against the integer-tick deadline (median / p99 / worst); the jitter of the cycle start intervals
(standard deviation and worst deviation from the nominal period, in wall ms and as a fraction of
the period); and the cost of the per-cycle log flush with fsync.

    python benchmarks/bench_backseat.py [--law afxtlos] [--mode oms] [--realtime-s 30] [--sim-minutes 10] [--time-scale 10]
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from auvguide.backseat.geodesy import LocalFrame
from auvguide.backseat.mission import example_config

PY = [sys.executable, "-m", "auvguide"]


def mission_text(law: str, mode: str, n_legs: int, fsync: bool) -> str:
    text = example_config(law, mode)
    fr = LocalFrame(40.4237, -86.9212)
    # a lawn-mower of 100 m legs at 2 m depth, 30 m apart: (0,0)->(100,0)->(100,30)->(0,30)->(0,60)...
    pts = [(0.0, 0.0, 0.0)]
    y = 0.0
    for i in range(n_legs):
        if i % 2 == 0:
            x = 100.0 if (i // 2) % 2 == 0 else 0.0
            pts.append((x, y, 2.0))
        else:
            y += 30.0
            pts.append((pts[-1][0], y, 2.0))
    rows = []
    for x, yy, z in pts:
        lat, lon = fr.to_geodetic(x, yy)
        rows.append(f"  {{ lat_deg = {lat:.7f}, lon_deg = {lon:.7f}, depth_m = {z:.1f} }},")
    start = text.index("waypoints = [")
    end = text.index("]", start)
    text = text[:start] + "waypoints = [\n" + "\n".join(rows) + "\n" + text[end:]
    text = text.replace("max_duration_s = 1800.0", "max_duration_s = 100000.0")
    if not fsync:
        text = text.replace("fsync = true", "fsync = false")
    return text


def run_phase(tmp: Path, law: str, mode: str, sim_seconds: float, time_scale: float, fsync: bool) -> pd.DataFrame:
    n_legs = 2 * int(math.ceil(sim_seconds * 2.0 / 65.0)) + 4  # generous: max_duration_s ends the run
    mfile = tmp / f"m_{time_scale:g}.toml"
    mfile.write_text(mission_text(law, mode, n_legs, fsync))
    port_file = tmp / f"port_{time_scale:g}"
    fs = subprocess.Popen(PY + ["frontseat-sim", "--listen", "127.0.0.1:0", "--port-file", str(port_file),
                                "--time-scale", str(time_scale), "--current", "0.1"],
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(600):
            if port_file.exists():
                break
            time.sleep(0.1)
        port = int(port_file.read_text())
        log = tmp / f"bs_{time_scale:g}"
        text = mfile.read_text().replace("max_duration_s = 100000.0", f"max_duration_s = {sim_seconds}")
        mfile.write_text(text)
        subprocess.run(PY + ["backseat", "--port", f"socket://127.0.0.1:{port}", "--mission", str(mfile), "--log",
                             str(log), "--time-scale", str(time_scale)], stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL, timeout=sim_seconds / time_scale + 120)
    finally:
        fs.terminate()
        fs.wait(timeout=20)
    c = pd.read_csv(log / "cycles.csv")
    import json

    ev = [json.loads(l) for l in (log / "events.jsonl").read_text().splitlines() if l.strip()]
    c.attrs["end"] = [e for e in ev if e["event"] == "end"][-1]
    c.attrs["watchdog"] = [(e["reason"], round(e["t"], 1)) for e in ev if e["event"] == "watchdog"]
    return c


def report(name: str, c: pd.DataFrame, period_wall: float) -> None:
    a = c[c["state"] == "active"]
    lat = a["cycle_latency"].to_numpy() * 1e3
    late = c["wake_late"].dropna().to_numpy()[1:] * 1e3
    tw = c["t_wall"].to_numpy()
    dt = np.diff(tw) * 1e3
    dev = dt - period_wall * 1e3
    print(f"{name}: {len(c)} cycles ({len(a)} guidance cycles), simulated {c['t'].iloc[-1]:.1f} s, "
          f"wall {tw[-1] - tw[0]:.1f} s, nominal period {period_wall * 1e3:.1f} ms wall")
    print(f"  cycle latency (ms)      median {np.median(lat):.3f}  p99 {np.percentile(lat, 99):.3f}  worst {lat.max():.3f}")
    print(f"  wake-up late (ms)       median {np.median(late):.3f}  p99 {np.percentile(late, 99):.3f}  worst {late.max():.3f}")
    print(f"  cycle-start interval    std {dev.std():.3f} ms  worst |dev| {np.abs(dev).max():.3f} ms  "
          f"(worst {np.abs(dev).max() / (period_wall * 1e3) * 100:.1f} % of the period)")
    print(f"  ticks missed/rebased    {int((dev > period_wall * 1e3).sum())} intervals longer than two periods")
    end = c.attrs.get("end", {})
    print(f"  run ended: {end.get('status')} ({end.get('reason')}); watchdog trips: {c.attrs.get('watchdog') or 'none'}")


def fsync_cost(tmp: Path, n: int = 200) -> None:
    from auvguide.backseat.logs import RunLog

    for fs in (False, True):
        log = RunLog(tmp / f"fsync_{fs}", fsync=fs)
        row = {"tick": 1, "t": 0.2, "x": 1.0, "y": 2.0, "z": 3.0, "psi_d": 0.1, "state": "active"}
        t0 = time.perf_counter()
        for k in range(n):
            log.raw(k, ">", b"$OMS,90.0,2.0,20.0,2.92,5*46\r\n")
            log.cycle(row)
        dt = (time.perf_counter() - t0) / n * 1e3
        log.close()
        print(f"log flush per cycle, fsync={fs}: {dt:.3f} ms")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--law", default="afxtlos")
    ap.add_argument("--mode", default="oms", choices=("oms", "omp"))
    ap.add_argument("--realtime-s", type=float, default=30.0)
    ap.add_argument("--sim-minutes", type=float, default=10.0)
    ap.add_argument("--time-scale", type=float, default=10.0)
    ap.add_argument("--no-fsync", action="store_true", help="driver logs without fsync")
    args = ap.parse_args()
    print(f"auvguide backseat benchmark: law {args.law}, mode {args.mode}, fsync {not args.no_fsync}, "
          f"{os.cpu_count()} CPUs, python {sys.version.split()[0]}")
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        fsync_cost(tmp)
        if args.realtime_s > 0:
            c = run_phase(tmp, args.law, args.mode, args.realtime_s, 1.0, not args.no_fsync)
            report("phase 1 (5 Hz, real time)", c, 0.2)
        if args.sim_minutes > 0:
            c = run_phase(tmp, args.law, args.mode, args.sim_minutes * 60.0, args.time_scale, not args.no_fsync)
            report(f"phase 2 ({args.sim_minutes:g} min simulated at {args.time_scale:g}x)", c, 0.2 / args.time_scale)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
