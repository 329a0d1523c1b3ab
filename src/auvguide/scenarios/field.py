"""``auvguide reproduce field``: the paper's field comparison, as a *simulation of the field protocol*.

Not field data. Every (day, law, run) is one real ``auvguide frontseat-sim`` process (the simulated
Iver 3 frontseat: REMUS 100 stand-in with its own autopilots, a constant current and seeded
navigation/link faults) and one real ``auvguide backseat`` process (the driver, 5 Hz, the field
mission from ``auvguide backseat example-config`` with the paper's field-table gains), talking
Remote Helm NMEA over a TCP socket on a free port of 127.0.0.1 in lockstep (one 0.2 s period per
``$OSD``/``$ACK,8`` handshake, so a 230 s mission takes about 5 s and the result does not depend on
machine load). The backseat's logs are then read with :mod:`auvguide.analysis.backseat_logs`, as
``auvguide analyze`` does, and compared with the paper's field section.

The two days (:data:`DAYS`) are fault/disturbance profiles of the simulated frontseat; the numbers
and the reasons for them are in ``docs/field.md``. Seeds: run ``r`` of day ``d`` uses
``seed = 1 + 100 d + r`` for every law (common random numbers: the laws of one run face the same
dead-reckoning drift direction and the same drop/corruption sequence until the vehicle surfaces).

Metrics (per run, from ``cycles.csv`` rows with ``state == active``):

* ``mae_y_e_m``, ``mae_z_e_m``: the paper's "average tracking error", mean of ``|y_e|`` and ``|z_e|``
  over the *counted legs* of the day (Day 1: legs 0 and 1, the descent and the underwater leg; the
  surfacing leg 2 is excluded as the paper excluded it for its unreliable GPS; Day 2: all three legs).
  ``*_all_legs_m``: the same over every leg. ``rmse_*``: RMSE over the counted legs.
* ``true_mae_y_e_m``, ``true_mae_z_e_m``: the same, but of the simulator's *true* position
  (``frontseat.csv``) against the leg the backseat was following: what dead-reckoning drift hides
  from the vehicle. Not available in the field.
* crab angles over the counted legs: mean estimate ``alpha_hat``/``beta_hat``, mean DVL-derived angle
  (``alpha``/``beta``, moving average over ``CRAB_SMOOTH_S`` s, the paper compares the estimate with
  the low-frequency trend) and the RMSE of their difference (deg).
* relative reduction vs ALOS: ``100 (1 - law / alos)`` of the means over runs.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time
from auvguide._compat import tomllib
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from auvguide.core.errors import ConfigError

#: Label used on every output.
KIND = "simulation of the field protocol (not field data)"

#: Pacing shared by the two processes (lockstep; the factor only applies if the link drops).
TIME_SCALE = 20.0

#: Moving average (s) of the DVL-derived crab angles before they are compared with the estimates.
CRAB_SMOOTH_S = 5.0

#: Wall-clock limit (s) of one backseat process.
RUN_TIMEOUT_S = 600.0


@dataclass(frozen=True)
class DayProfile:
    """One field day as a simulated-frontseat profile (SI units; angles in degrees as CLI options).

    ``current_mps`` towards ``current_dir_deg`` (constant, the frontseat's ``--current``); faults as
    :class:`auvguide.backseat.frontseat.FaultSpec` keys; ``dr_dir_deg = None``: the dead-reckoning
    drift direction is drawn per run, uniformly, from the run's seed. ``legs``: the legs (index of the
    leg's start waypoint, ``k_active``) whose samples count in the averages.
    """

    name: str
    title: str
    current_mps: float
    current_dir_deg: float
    latency_s: float
    drop: float
    corrupt: float
    dr_drift_mps: float
    gps_jump_m: float
    gps_settle_s: float
    legs: tuple[int, ...]
    dr_dir_deg: float | None = None
    legs_note: str = ""

    def __post_init__(self):
        for f in ("current_mps", "latency_s", "dr_drift_mps", "gps_jump_m"):
            v = getattr(self, f)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"days.{self.name}.{f}", f"must be finite and >= 0, got {v!r}")
        if not self.legs:
            raise ConfigError(f"days.{self.name}.legs", "at least one leg must count")

    def fault_spec(self, seed: int) -> tuple[str, float]:
        """The frontseat's ``--faults`` string for ``seed`` and the drift direction used (deg)."""
        dr_dir = self.dr_dir_deg
        if dr_dir is None:
            dr_dir = float(np.random.default_rng(seed).uniform(0.0, 360.0))
        spec = {"latency": self.latency_s, "drop": self.drop, "corrupt": self.corrupt, "dr_drift": self.dr_drift_mps,
                "dr_dir_deg": round(dr_dir, 3), "gps_jump": self.gps_jump_m, "gps_settle_s": self.gps_settle_s,
                "seed": seed}
        return ",".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in spec.items()), dr_dir


#: The two field days (docs/field.md gives the reasons for each number).
DAYS: dict[str, DayProfile] = {
    "day1": DayProfile(
        name="day1", title="Day 1: moderate disturbances (gentle breeze, unreliable GPS on surfacing)",
        current_mps=0.2, current_dir_deg=150.0, latency_s=0.2, drop=0.02, corrupt=0.02, dr_drift_mps=0.03,
        gps_jump_m=8.0, gps_settle_s=10.0, legs=(0, 1),
        legs_note="legs 0-1 (descent, underwater leg); leg 2 (surfacing, GPS jump) excluded as in the paper",
    ),
    "day2": DayProfile(
        name="day2", title="Day 2: mild disturbances (light air, reliable GPS)",
        current_mps=0.05, current_dir_deg=150.0, latency_s=0.2, drop=0.005, corrupt=0.005, dr_drift_mps=0.0075,
        gps_jump_m=0.0, gps_settle_s=10.0, legs=(0, 1, 2),
        legs_note="all three legs (descent, underwater leg, surfacing)",
    ),
}

#: The paper's field numbers (average tracking errors, m; "-" where the paper gives none).
PAPER_FIELD = {
    "day1": {"alos": {"mae_y_e_m": 4.49, "mae_z_e_m": 0.29}, "afxtlos": {"mae_y_e_m": 1.96, "mae_z_e_m": 0.48},
             "tvld-afxtlos": {"mae_y_e_m": 2.68, "mae_z_e_m": 0.21}},
    "day2": {"alos": {"mae_y_e_m": 1.32, "mae_z_e_m": None}, "afxtlos": {"mae_y_e_m": 1.16, "mae_z_e_m": None},
             "tvld-afxtlos": {"mae_y_e_m": 1.25, "mae_z_e_m": None}},
}

#: The paper's aggregate reductions (%) and what they equal in its own numbers (docs/field.md).
PAPER_AGGREGATE = {
    "straight_pct": {"value": 56.35, "equals": ("day1", "afxtlos", "mae_y_e_m")},
    "curved_pct": {"value": 27.59, "equals": ("day1", "tvld-afxtlos", "mae_z_e_m")},
}

LAW_LABELS = {"alos": "ALOS", "afxtlos": "AFxTLOS", "tvld-afxtlos": "TVLD-AFxTLOS", "fxtlos": "FxTLOS",
              "los": "LOS", "ilos": "ILOS"}

#: Per-run metrics aggregated over runs (name -> unit for the tables).
METRICS = (
    "mae_y_e_m", "mae_z_e_m", "rmse_y_e_m", "rmse_z_e_m", "mae_y_e_all_legs_m", "mae_z_e_all_legs_m",
    "true_mae_y_e_m", "true_mae_z_e_m", "mean_alpha_hat_deg", "mean_alpha_deg", "rmse_alpha_hat_deg",
    "mean_beta_hat_deg", "mean_beta_deg", "rmse_beta_hat_deg", "t_complete_s", "gps_fix_dr_error_m",
    "gps_fix_jump_m", "lines_rejected", "lines_dropped",
)


def run_seed(day_index: int, run: int) -> int:
    """The seed of run ``run`` of the ``day_index``-th day (the same for every law)."""
    return 1 + 100 * day_index + run


# -- one mission: two processes ---------------------------------------------------------------------

def _python() -> list[str]:
    return [sys.executable, "-m", "auvguide"]


def _mission_text(nav_filter: bool = False, closing_leg: bool = False) -> str:
    """``auvguide backseat example-config`` (the paper's field mission and gains), fsync off (speed).

    ``nav_filter``: keep the field mission file's navigation filter and fault-tolerant hold (on in the
    file); False turns both off (the paper's setup). ``closing_leg``: add a fifth waypoint at the start
    point, a 100 m surface leg after the surfacing, so that the guidance runs on after the GPS jump."""
    from auvguide.backseat.mission import example_config

    text = example_config().replace("fsync = true", "fsync = false")
    if not nav_filter:
        text = (text.replace("filter = true ", "filter = false").replace("freeze_unreliable = true ", "freeze_unreliable = false")
                .replace("freeze_saturated = true ", "freeze_saturated = false")
                .replace("hold_recover_s = 20.0 ", "hold_recover_s = 0.0  "))
    if closing_leg:
        doc = tomllib.loads(text)
        w0 = doc["mission"]["waypoints"][0]
        i = text.index("waypoints = [")
        j = text.index("\n]", i)
        text = text[:j] + f"\n  {{ lat_deg = {w0['lat_deg']:.7f}, lon_deg = {w0['lon_deg']:.7f}, depth_m = 0.0 }}," + text[j:]
    doc = tomllib.loads(text)
    assert doc["navigation"]["filter"] is nav_filter
    for law in ("alos", "ilos", "afxtlos", "tvld-afxtlos"):
        g = doc["guidance"][law]
        assert g["freeze_unreliable"] is g["freeze_saturated"] is nav_filter and (g["hold_recover_s"] > 0) is nav_filter
    return text


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def run_mission(run_dir: Path, *, law: str, mode: str, profile: DayProfile, seed: int,
                mission_text: str | None = None, sensors: str | None = None) -> dict:
    """One mission: frontseat-sim on a free port of 127.0.0.1, the backseat against it, in lockstep.

    Writes ``run_dir/{mission.toml, backseat/, frontseat/, backseat.out, frontseat.out}`` and returns
    the run's record (status, return code, fault spec, timings)."""
    run_dir.mkdir(parents=True, exist_ok=True)
    text = mission_text or _mission_text()
    (run_dir / "mission.toml").write_text(text)
    wp0 = tomllib.loads(text)["mission"]["waypoints"][0]
    faults, dr_dir = profile.fault_spec(seed)
    port_file = run_dir / "port"
    fs_cmd = _python() + [
        "frontseat-sim", "--listen", "127.0.0.1:0", "--port-file", str(port_file), "--log", str(run_dir / "frontseat"),
        "--lockstep", "--time-scale", f"{TIME_SCALE:g}", "--origin", f"{wp0['lat_deg']},{wp0['lon_deg']}",
        "--current", f"{profile.current_mps:g}", "--current-dir-deg", f"{profile.current_dir_deg:g}", "--faults", faults,
    ] + (["--sensors", sensors] if sensors else [])
    record = {"law": law, "mode": mode, "day": profile.name, "seed": seed, "faults": faults, "dr_dir_deg": dr_dir,
              "frontseat_cmd": fs_cmd[2:], "log_dir": str(run_dir)}
    t0 = time.monotonic()
    with open(run_dir / "frontseat.out", "w") as fs_out:
        fs = subprocess.Popen(fs_cmd, stdout=fs_out, stderr=subprocess.STDOUT)
        try:
            deadline = time.monotonic() + 60.0  # interpreter start and numba cache load
            while not port_file.exists():
                if fs.poll() is not None or time.monotonic() > deadline:
                    record.update(status="frontseat_failed", returncode=fs.poll(),
                                  detail=(run_dir / "frontseat.out").read_text()[-2000:])
                    return record
                time.sleep(0.05)
            port = int(port_file.read_text())
            bs_cmd = _python() + [
                "backseat", "--port", f"socket://127.0.0.1:{port}", "--mission", str(run_dir / "mission.toml"),
                "--log", str(run_dir / "backseat"), "--guidance", law, "--mode", mode, "--lockstep",
                "--time-scale", f"{TIME_SCALE:g}",
            ]
            record["backseat_cmd"] = bs_cmd[2:]
            try:
                res = subprocess.run(bs_cmd, capture_output=True, text=True, timeout=RUN_TIMEOUT_S, check=False)
                (run_dir / "backseat.out").write_text(res.stdout + res.stderr)
                record["returncode"] = res.returncode
                record["status"] = "completed" if res.returncode == 0 else "failed"
                record["detail"] = (res.stdout + res.stderr).strip()[-2000:]
            except subprocess.TimeoutExpired:
                record.update(status="timeout", returncode=None, detail=f"backseat still running after {RUN_TIMEOUT_S} s")
            if fs.poll() not in (None, 0):  # the frontseat died under the backseat: say so, not "no navigation"
                record["status"] = "frontseat_failed"
                record["frontseat_returncode"] = fs.poll()
                record["detail"] = (run_dir / "frontseat.out").read_text()[-2000:]
        finally:
            _stop(fs)
    record["wall_s"] = time.monotonic() - t0
    return record


# -- metrics of one run ---------------------------------------------------------------------------

def _true_errors(run, legs: Sequence[int]) -> tuple[float, float]:
    """Mean |y_e|, |z_e| (m) of the simulator's true position against the leg the backseat followed."""
    from auvguide.paths.segment import Segment

    fs_csv = run.path.parent / "frontseat" / "frontseat.csv"
    if not fs_csv.exists():
        return math.nan, math.nan
    truth = pd.read_csv(fs_csv)[["t", "x", "y", "z"]].sort_values("t")
    a = run.active.dropna(subset=["k_active"])[["t", "k_active"]].sort_values("t")
    if a.empty or truth.empty:
        return math.nan, math.nan
    # the frontseat's clock starts at the first $OSD (backseat tick 0): same origin, 0.2 s resolution
    m = pd.merge_asof(truth, a, on="t", direction="nearest", tolerance=0.11).dropna(subset=["k_active"])
    m = m[(m["t"] >= a["t"].iloc[0]) & (m["t"] <= a["t"].iloc[-1])]
    m = m[m["k_active"].astype(int).isin(list(legs))]
    wp = np.asarray(run.meta["waypoints_ned"], dtype=float)
    segs = {k: Segment(wp[k], wp[k + 1], index=k) for k in range(len(wp) - 1)}
    ye, ze = [], []
    for x, y, z, k in m[["x", "y", "z", "k_active"]].itertuples(index=False):
        _, e_y, e_z = segs[int(k)].track_errors((x, y, z))
        ye.append(abs(e_y))
        ze.append(abs(e_z))
    return (float(np.mean(ye)), float(np.mean(ze))) if ye else (math.nan, math.nan)


def _frontseat_events(run_dir: Path) -> list[dict]:
    p = run_dir / "frontseat" / "frontseat_events.jsonl"
    if not p.exists():
        return []
    out = []
    for line in p.read_text().splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return out


def run_metrics(run_dir: Path, legs: Sequence[int]) -> dict:
    """The metrics of one finished run (see the module docstring) from its log directories."""
    from auvguide.analysis.backseat_logs import crab_comparison, leg_errors, load_run

    run = load_run(run_dir / "backseat")
    counted = run.cycles[run.cycles["k_active"].isin(list(legs))]
    sub = dataclasses.replace(run, cycles=counted)
    le_all = leg_errors(run)
    le = leg_errors(sub)
    cc = crab_comparison(sub, smooth_s=CRAB_SMOOTH_S)
    deg = math.degrees
    out = {
        "mae_y_e_m": float(le.loc["all", "mae_y_e"]), "mae_z_e_m": float(le.loc["all", "mae_z_e"]),
        "rmse_y_e_m": float(le.loc["all", "rmse_y_e"]), "rmse_z_e_m": float(le.loc["all", "rmse_z_e"]),
        "mae_y_e_all_legs_m": float(le_all.loc["all", "mae_y_e"]),
        "mae_z_e_all_legs_m": float(le_all.loc["all", "mae_z_e"]),
        "n_counted": int(le.loc["all", "n"]), "n_active": int(le_all.loc["all", "n"]),
        "legs_seen": sorted(int(k) for k in run.active["k_active"].dropna().unique()),
        "per_leg": {str(k): {c: float(v) for c, v in row.items()} for k, row in le_all.iterrows()},
    }
    for a in ("alpha", "beta"):
        out[f"mean_{a}_hat_deg"] = deg(cc.loc["all", f"mean_{a}_hat"])
        out[f"mean_{a}_deg"] = deg(cc.loc["all", f"mean_{a}"])
        out[f"rmse_{a}_hat_deg"] = deg(cc.loc["all", f"rmse_{a}_hat"])
    out["true_mae_y_e_m"], out["true_mae_z_e_m"] = _true_errors(run, legs)
    done = run.events_of("completed")
    out["t_complete_s"] = float(done[0]["t"]) if done else math.nan
    end = run.events_of("end")
    out["lines_rejected"] = float(sum((end[-1].get("garbage") or {}).values())) if end else math.nan
    out["watchdog_trips"] = len(run.events_of("watchdog"))
    fev = _frontseat_events(run_dir)
    fix = [e for e in fev if e.get("event") == "gps_fix"]
    out["gps_fix_t_s"] = float(fix[0]["t"]) if fix else math.nan
    out["gps_fix_dr_error_m"] = float(np.hypot(*fix[0]["dr_error"])) if fix else math.nan
    out["gps_fix_jump_m"] = float(np.hypot(*fix[0]["jump"])) if fix else math.nan
    fend = [e for e in fev if e.get("event") == "end"]
    out["lines_dropped"] = float(fend[-1].get("dropped", math.nan)) if fend else math.nan
    out["lines_corrupted"] = float(fend[-1].get("corrupted", math.nan)) if fend else math.nan
    return out


def _true_track(run_dir: Path, run) -> pd.DataFrame:
    """Active cycles with the simulator's true position and its errors against the active leg:
    columns ``t, k_active, beta_hat, y_e, true_y_e, true_z_e`` (m, rad)."""
    from auvguide.paths.segment import Segment

    fs_csv = run_dir / "frontseat" / "frontseat.csv"
    a = run.active.dropna(subset=["k_active"])[["t", "k_active", "beta_hat", "y_e"]].sort_values("t")
    if not fs_csv.exists() or a.empty:
        return pd.DataFrame(columns=["t", "k_active", "beta_hat", "y_e", "true_y_e", "true_z_e"])
    truth = pd.read_csv(fs_csv)[["t", "x", "y", "z"]].sort_values("t")
    m = pd.merge_asof(a, truth, on="t", direction="nearest", tolerance=0.11).dropna(subset=["x"])
    wp = np.asarray(run.meta["waypoints_ned"], dtype=float)
    segs = {k: Segment(wp[k], wp[k + 1], index=k) for k in range(len(wp) - 1)}
    ye, ze = [], []
    for x, y, z, k in m[["x", "y", "z", "k_active"]].itertuples(index=False):
        _, e_y, e_z = segs[min(int(k), len(wp) - 2)].track_errors((x, y, z))
        ye.append(e_y)
        ze.append(e_z)
    m["true_y_e"] = ye
    m["true_z_e"] = ze
    return m


#: Window (s) after the surfacing fix for ``error_after_jump_m``.
AFTER_JUMP_S = 30.0


def nav_metrics(run_dir: Path) -> dict:
    """Metrics of one mission of the navigation-filter comparison (docs/field.md, "Navigation filter").

    ``t_jump``: the frontseat's surfacing fix (its ``gps_fix`` event). ``beta_hat_excursion_deg``: peak
    ``|beta_hat(t) - beta_hat(t_jump)|`` over the active cycles after it; ``error_after_jump_m``: mean
    true ``|y_e|`` over ``AFTER_JUMP_S`` s after it; ``mean_cross_track_m``: mean true ``|y_e|`` over
    the whole mission. "True": the simulator's position against the leg being followed (the
    navigation solution's own errors are reported alongside, ``nav_*``)."""
    from auvguide.analysis.backseat_logs import load_run

    run = load_run(run_dir / "backseat")
    fix = [e for e in _frontseat_events(run_dir) if e.get("event") == "gps_fix"]
    m = _true_track(run_dir, run)
    out = {"t_jump_s": float(fix[0]["t"]) if fix else math.nan,
           "dr_error_at_fix_m": float(np.hypot(*fix[0]["dr_error"])) if fix else math.nan,
           "jump_m": float(np.hypot(*fix[0]["jump"])) if fix else math.nan}
    out["mean_cross_track_m"] = float(m["true_y_e"].abs().mean()) if len(m) else math.nan
    out["nav_mean_cross_track_m"] = float(m["y_e"].abs().mean()) if len(m) else math.nan
    if fix and len(m):
        t0 = out["t_jump_s"]
        after = m[m["t"] >= t0]
        win = after[after["t"] <= t0 + AFTER_JUMP_S]
        b0 = float(after["beta_hat"].iloc[0]) if len(after) else math.nan
        out["beta_hat_excursion_deg"] = math.degrees(float((after["beta_hat"] - b0).abs().max())) if len(after) else math.nan
        out["error_after_jump_m"] = float(win["true_y_e"].abs().mean()) if len(win) else math.nan
        out["nav_error_after_jump_m"] = float(win["y_e"].abs().mean()) if len(win) else math.nan
        same_leg = after["k_active"].diff() == 0  # a leg switch changes y_e by definition: not a step
        steps = after["y_e"].diff().abs()[same_leg]
        out["peak_nav_y_e_step_m"] = float(steps.max()) if len(steps) else math.nan
        out["after_jump_s"] = float(after["t"].iloc[-1] - t0) if len(after) else 0.0
        # where the excursion is made (docs/field.md, "Where the excursion comes from"): when the peak is,
        # when the guidance turned onto the next leg, how much of the window the rudder was at its limit,
        # and when the position was last flagged unreliable
        dev = (after["beta_hat"] - b0).abs().reset_index(drop=True)
        out["t_peak_excursion_s"] = float(after["t"].iloc[int(dev.idxmax())] - t0) if len(after) else math.nan
        k_next = after[after["k_active"] > after["k_active"].iloc[0]] if len(after) else after
        out["t_next_leg_s"] = float(k_next["t"].iloc[0] - t0) if len(k_next) else math.nan
        cyc = run.cycles.set_index("t")
        if "sat_h" in cyc and len(win):
            out["rudder_limit_fraction_after_jump"] = float((cyc["sat_h"].reindex(win["t"]) == 1).mean())
        if "nav_reliable" in cyc and len(after):
            unrel = after["t"][(cyc["nav_reliable"].reindex(after["t"]) == 0).to_numpy()]
            out["t_hold_end_s"] = float(unrel.iloc[-1] - t0) if len(unrel) else math.nan
    else:
        for k in ("beta_hat_excursion_deg", "error_after_jump_m", "nav_error_after_jump_m", "peak_nav_y_e_step_m"):
            out[k] = math.nan
        out["after_jump_s"] = 0.0
    if "nav_reliable" in run.cycles:
        act = run.active
        out["unreliable_fraction"] = float((act["nav_reliable"] == 0).mean()) if len(act) else math.nan
        out["gps_rejected"] = int((run.cycles.get("gps_fix") == "rejected").sum())
    return out


NAV_KEYS = ("beta_hat_excursion_deg", "error_after_jump_m", "mean_cross_track_m")
NAV_DETAIL_KEYS = NAV_KEYS + ("nav_error_after_jump_m", "nav_mean_cross_track_m", "peak_nav_y_e_step_m",
                              "dr_error_at_fix_m", "jump_m", "after_jump_s", "unreliable_fraction", "gps_rejected",
                              "t_peak_excursion_s", "t_next_leg_s", "rudder_limit_fraction_after_jump", "t_hold_end_s")

#: Sensor models of the comparison (frontseat-sim ``--sensors``).
NAV_SENSORS = "typical"


def nav_filter_study(tmp: Path, *, laws: Sequence[str], runs: int, mode: str, jobs: int, bar=None) -> tuple[dict, dict, list]:
    """Day 1 with the sensor models and the closing surface leg, each law with the navigation filter
    and the hold off and on, ``runs`` seeds (the same seeds for both settings). Returns
    ``(nav_filter, detail, records)``: ``nav_filter[law][key] = {"off": mean, "on": mean}``."""
    prof = DAYS["day1"]
    texts = {s: _mission_text(nav_filter=(s == "on"), closing_leg=True) for s in ("off", "on")}
    specs = [(law, s, r) for r in range(runs) for law in laws for s in ("off", "on")]

    def one(spec):
        law, setting, r = spec
        rel = Path("logs") / "nav_filter" / setting / law / f"run{r}"
        seed = run_seed(0, r)
        rec = run_mission(tmp / rel, law=law, mode=mode, profile=prof, seed=seed, mission_text=texts[setting],
                          sensors=NAV_SENSORS)
        rec.update(run=r, setting=setting, log_rel=str(rel))
        if (tmp / rel / "backseat" / "cycles.csv").exists():
            try:
                rec["nav_metrics"] = nav_metrics(tmp / rel)
            except Exception as exc:  # noqa: BLE001 -- reported, not hidden
                rec["metrics_error"] = f"{type(exc).__name__}: {exc}"
        return rec

    records = []
    with ThreadPoolExecutor(max_workers=max(1, min(jobs, len(specs)))) as pool:
        for rec in pool.map(one, specs):
            records.append(rec)
            if bar:
                bar.update(1)
    nav, detail = {}, {}
    for law in laws:
        nav[law], detail[law] = {}, {}
        for key in NAV_DETAIL_KEYS:
            st = {}
            for setting in ("off", "on"):
                ok = [r for r in records if r["law"] == law and r["setting"] == setting and r["status"] == "completed"
                      and "nav_metrics" in r]
                st[setting] = _stats([r["nav_metrics"].get(key) for r in ok])
            detail[law][key] = st
            if key in NAV_KEYS:
                nav[law][key] = {s: st[s]["mean"] for s in ("off", "on")}
        detail[law]["completed"] = {s: sum(r["law"] == law and r["setting"] == s and r["status"] == "completed"
                                           for r in records) for s in ("off", "on")}
    return nav, detail, records


def _nav_md(doc: dict) -> list[str]:
    nav, det = doc.get("nav_filter"), doc.get("nav_filter_detail", {})
    if not nav:
        return []
    L = ["## Navigation filter and fault-tolerant hold (Day 1, sensor models, closing surface leg)", "",
         (f"Means over {doc['nav_filter_runs']} seeds; off = the frontseat's position as sent, estimates always "
          "adapting (the paper); on = the backseat's navigation filter (DVL/compass dead reckoning + GPS, chi-square "
          "gate, corrections spread over 20 s) and the hold (freeze while the position is unreliable or an actuator "
          "is at its limit, then a 20 s ramp of the adaptation gain). Errors of the simulator's true position against "
          "the leg followed."), "",
         "| law | peak beta_hat excursion after the jump (deg) off / on | true error in the 30 s after (m) off / on "
         "| mission mean true cross-track (m) off / on | excursion ratio on/off | completed off / on |",
         "|---|---|---|---|---|---|"]
    for law, v in nav.items():
        e, a, m = v["beta_hat_excursion_deg"], v["error_after_jump_m"], v["mean_cross_track_m"]
        ratio = e["on"] / e["off"] if e["off"] and math.isfinite(e["off"]) and e["off"] > 0 else math.nan
        c = det.get(law, {}).get("completed", {})
        L.append(f"| {LAW_LABELS.get(law, law)} | {_fmt(e['off'])} / {_fmt(e['on'])} | {_fmt(a['off'])} / {_fmt(a['on'])} "
                 f"| {_fmt(m['off'])} / {_fmt(m['on'])} | {_fmt(ratio)} | {c.get('off', '-')} / {c.get('on', '-')} |")
    L += ["", "Navigation-solution view (what the guidance saw): mean |y_e| in the 30 s after the jump and the largest "
          "one-cycle step of y_e after it on one leg (m), off / on:", "",
          "| law | nav error after jump off / on | largest y_e step off / on | position flagged unreliable (fraction, on) |",
          "|---|---|---|---|"]
    for law in nav:
        d = det[law]
        L.append(f"| {LAW_LABELS.get(law, law)} | {_fmt(d['nav_error_after_jump_m']['off']['mean'])} / "
                 f"{_fmt(d['nav_error_after_jump_m']['on']['mean'])} | {_fmt(d['peak_nav_y_e_step_m']['off']['mean'])} / "
                 f"{_fmt(d['peak_nav_y_e_step_m']['on']['mean'])} | {_fmt(d['unreliable_fraction']['on']['mean'])} |")
    L.append("")
    return L


# -- aggregation, tables ----------------------------------------------------------------------------

def _stats(values) -> dict:
    arr = np.asarray([v for v in values if v is not None], dtype=float)
    fin = arr[np.isfinite(arr)]
    if not len(fin):
        return {"mean": math.nan, "std": math.nan, "min": math.nan, "max": math.nan, "n": 0}
    return {"mean": float(fin.mean()), "std": float(fin.std(ddof=1)) if len(fin) > 1 else 0.0,
            "min": float(fin.min()), "max": float(fin.max()), "n": len(fin)}


def _reduction(value: float | None, ref: float | None) -> float:
    if value is None or ref is None or not (math.isfinite(value) and math.isfinite(ref)) or ref == 0:
        return math.nan
    return 100.0 * (1.0 - value / ref)


def _json_safe(obj):
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, (np.floating, np.integer)):
        return _json_safe(obj.item())
    return obj


def _fmt(v, nd=2, pct=False) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:+.{nd}f} %" if pct else f"{v:.{nd}f}"


def _results_md(doc: dict) -> str:
    L = [f"# Field comparison: {KIND}", "",
         ("**This is a simulation of the paper's field protocol, not field data.** Each mission is a real "
          "`auvguide frontseat-sim` process (simulated Iver 3 frontseat, REMUS 100 stand-in) and a real "
          "`auvguide backseat` process over a socket on 127.0.0.1 in lockstep; the day profiles are "
          "assumptions (docs/field.md). The paper's numbers are from its Iver 3 field tests."), "",
         f"Command: `{doc['command']}`  ", (f"Mode: `{doc['mode']}`; runs per (day, law): {doc['runs']}; "
         f"missions completed: {doc['n_completed']}/{doc['n_missions']}; wall time {doc['wall_time_s']:.0f} s."), ""]
    L += ["## Average tracking errors (mean over runs; ± standard deviation over runs)", "",
          ("| day | law | completed | mean abs y_e (m) ours / paper | vs ALOS ours / paper | mean abs z_e (m) ours / paper "
           "| vs ALOS ours / paper | all legs y_e / z_e (m) | true position y_e / z_e (m) |"),
          "|---|---|---|---|---|---|---|---|---|"]
    for day, laws in doc["summary"].items():
        for law, s in laws.items():
            p = PAPER_FIELD.get(day, {}).get(law, {})
            red = doc["reductions_vs_alos"].get(day, {}).get(law, {})
            pred = doc["paper_reductions_vs_alos"].get(day, {}).get(law, {})
            y, z = s["mae_y_e_m"], s["mae_z_e_m"]
            L.append(
                f"| {day} | {LAW_LABELS.get(law, law)} | {s['completed']}/{s['runs']} "
                f"| {_fmt(y['mean'])} ± {_fmt(y['std'])} / {_fmt(p.get('mae_y_e_m'))} "
                f"| {_fmt(red.get('mae_y_e_m'), 1, True)} / {_fmt(pred.get('mae_y_e_m'), 1, True)} "
                f"| {_fmt(z['mean'])} ± {_fmt(z['std'])} / {_fmt(p.get('mae_z_e_m'))} "
                f"| {_fmt(red.get('mae_z_e_m'), 1, True)} / {_fmt(pred.get('mae_z_e_m'), 1, True)} "
                f"| {_fmt(s['mae_y_e_all_legs_m']['mean'])} / {_fmt(s['mae_z_e_all_legs_m']['mean'])} "
                f"| {_fmt(s['true_mae_y_e_m']['mean'])} / {_fmt(s['true_mae_z_e_m']['mean'])} |")
    L += ["", "Reduction = 100 (1 - law / ALOS); negative = worse than ALOS. Counted legs: "
          + "; ".join(f"{d}: {doc['days'][d]['legs_note']}" for d in doc["summary"])
          + (". 'all legs' includes the surfacing leg; 'true position' is the simulator's true position against "
             "the same legs (what dead-reckoning drift hides from the vehicle; not available in the field)."), ""]
    L += ["## The paper's aggregate reductions", "",
          ("The paper's 56.35 % ('straight-path evaluation') equals its Day 1 horizontal AFxTLOS vs ALOS "
           "(1 - 1.96/4.49) and its 27.59 % ('curved-path evaluation') equals its Day 1 vertical TVLD-AFxTLOS vs "
           "ALOS (1 - 0.21/0.29). The same quantities here:"), "",
          "| paper figure | paper | ours |", "|---|---|---|"]
    for a in doc["aggregate"].values():
        L.append(f"| {a['paper_label']} | {a['paper']:.2f} % | {_fmt(a['ours'], 1, True)} |")
    L += ["", "## Crab angles: estimates vs DVL-derived (counted legs; deg)", "",
          f"DVL angles smoothed by a {CRAB_SMOOTH_S:g} s moving average before the comparison.", "",
          "| day | law | mean alpha_hat / alpha | RMSE alpha_hat - alpha | mean beta_hat / beta | RMSE beta_hat - beta |",
          "|---|---|---|---|---|---|"]
    for day, laws in doc["summary"].items():
        for law, s in laws.items():
            L.append(f"| {day} | {LAW_LABELS.get(law, law)} | {_fmt(s['mean_alpha_hat_deg']['mean'])} / "
                     f"{_fmt(s['mean_alpha_deg']['mean'])} | {_fmt(s['rmse_alpha_hat_deg']['mean'])} | "
                     f"{_fmt(s['mean_beta_hat_deg']['mean'])} / {_fmt(s['mean_beta_deg']['mean'])} | "
                     f"{_fmt(s['rmse_beta_hat_deg']['mean'])} |")
    L += ["", "## Day profiles (simulated frontseat)", "",
          ("| day | current (m/s, towards deg) | latency (s) | drop / corrupt | DR drift (m/s, direction per run) "
           "| GPS jump on surfacing (m, settles over s) | counted legs |"), "|---|---|---|---|---|---|---|"]
    for d, p in doc["days"].items():
        L.append(f"| {d} | {p['current_mps']:g} towards {p['current_dir_deg']:g} | {p['latency_s']:g} | "
                 f"{p['drop']:g} / {p['corrupt']:g} | {p['dr_drift_mps']:g} | {p['gps_jump_m']:g} / {p['gps_settle_s']:g} "
                 f"| {', '.join(str(k) for k in p['legs'])} |")
    L += ["", "## Runs", "", ("| day | law | run | seed | status | t complete (s) | DR error removed at the fix (m) "
                              "| GPS jump (m) | rejected / dropped lines | log |"), "|---|---|---|---|---|---|---|---|---|---|"]
    for r in doc["runs_detail"]:
        m = r.get("metrics", {})
        L.append(f"| {r['day']} | {LAW_LABELS.get(r['law'], r['law'])} | {r['run']} | {r['seed']} | {r['status']} | "
                 f"{_fmt(m.get('t_complete_s'), 1)} | {_fmt(m.get('gps_fix_dr_error_m'))} | {_fmt(m.get('gps_fix_jump_m'))} "
                 f"| {_fmt(m.get('lines_rejected'), 0)} / {_fmt(m.get('lines_dropped'), 0)} | `{r['log_rel']}` |")
    L += [""] + _nav_md(doc)
    L += ["", "Figures (run 0 of each law; positions are the vehicle's navigation solution, as in the field): "
          + ", ".join(f"`{f}`" for f in doc["figures"]), ""]
    return "\n".join(L)


# -- figures ----------------------------------------------------------------------------------------

def _figures(out: Path, day: str, profile: DayProfile, runs: dict[str, Path]) -> list[str]:
    """Horizontal trajectories, depth profiles and crab angles of one day (run 0 of each law)."""
    # matplotlib lives behind auvguide.plotting (which selects the Agg backend); this module owns its
    # own field figures (kept next to the study they belong to).
    import matplotlib.pyplot as plt

    from auvguide.analysis.backseat_logs import load_run
    from auvguide.plotting.figures import style_for

    loaded = {law: load_run(p) for law, p in runs.items()}
    if not loaded:
        return []
    wp = np.asarray(next(iter(loaded.values())).meta["waypoints_ned"], dtype=float)
    seg_len = np.linalg.norm(np.diff(wp, axis=0), axis=1)
    s0 = np.concatenate([[0.0], np.cumsum(seg_len)])
    excluded = [k for k in range(len(wp) - 1) if k not in profile.legs]
    tag = f"{day}, simulation of the field protocol, not field data"
    files = []

    # horizontal trajectories
    fig, ax = plt.subplots(figsize=(6.5, 6.0), constrained_layout=True)
    ax.plot(wp[:, 1], wp[:, 0], "k--", lw=1.0, label="path")
    ax.scatter(wp[:, 1], wp[:, 0], c="k", s=12, zorder=3)
    for i, (law, r) in enumerate(loaded.items()):
        c = r.cycles.dropna(subset=["x", "y"])
        ax.plot(c["y"], c["x"], lw=1.3, label=LAW_LABELS.get(law, law), **style_for(law, i))
    ax.set_xlabel("East (m, navigation solution)")
    ax.set_ylabel("North (m, navigation solution)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=8)
    ax.set_title(f"Horizontal trajectories, {tag}", fontsize=9)
    files.append(_save(fig, out / f"field_{day}_horizontal.png"))

    # depth profiles: depth against along-path distance, and against time
    fig, (axs, axt) = plt.subplots(2, 1, figsize=(8.0, 6.0), constrained_layout=True)
    axs.plot(s0, wp[:, 2], "k--", lw=1.0, label="path")
    for i, (law, r) in enumerate(loaded.items()):
        a = r.active.dropna(subset=["k_active", "x_e", "z"])
        k = a["k_active"].astype(int).to_numpy()
        s = s0[k] + a["x_e"].to_numpy()
        st = style_for(law, i)
        axs.plot(s, a["z"], lw=1.2, label=LAW_LABELS.get(law, law), **st)
        axt.plot(a["t"], a["z"], lw=1.2, label=LAW_LABELS.get(law, law), **st)
    for ax in (axs, axt):
        ax.invert_yaxis()
        ax.set_ylabel("depth (m)")
        ax.grid(alpha=0.3)
    for k in excluded:
        axs.axvspan(s0[k], s0[k + 1], color="0.85", zorder=0, label="not counted" if k == excluded[0] else None)
    axs.set_xlabel("along-path distance (m)")
    axt.set_xlabel("t (s)")
    axs.legend(fontsize=8, ncol=5)
    axs.set_title(f"Depth profiles, {tag}", fontsize=9)
    files.append(_save(fig, out / f"field_{day}_depth.png"))

    # crab angles: alpha vs alpha_hat, beta vs beta_hat, one row per law
    for ang, name in (("alpha", "vertical"), ("beta", "horizontal")):
        n = len(loaded)
        fig, axes = plt.subplots(n, 1, figsize=(8.0, 2.2 * n + 0.6), sharex=True, squeeze=False, constrained_layout=True)
        for ax, (law, r) in zip(axes[:, 0], loaded.items()):
            a = r.active.dropna(subset=["k_active"])
            dt = float(np.median(np.diff(a["t"]))) if len(a) > 1 else 0.2
            w = max(1, round(CRAB_SMOOTH_S / dt))
            meas = np.degrees(a[ang])
            ax.plot(a["t"], meas, color="0.7", lw=0.6, label=f"{ang} (DVL)")
            ax.plot(a["t"], meas.rolling(w, center=True, min_periods=1).mean(), "g--", lw=1.2,
                    label=f"{ang} (DVL, {CRAB_SMOOTH_S:g} s mean)")
            ax.plot(a["t"], np.degrees(a[f"{ang}_hat"]), color="tab:blue", lw=1.3, label=f"{ang}_hat")
            kk = a["k_active"].astype(int).to_numpy()
            t = a["t"].to_numpy()
            for j in np.flatnonzero(np.diff(kk)) + 1:
                ax.axvline(t[j], color="k", lw=0.6, ls=":")
            for k in excluded:
                tk = t[kk == k]
                if len(tk):
                    ax.axvspan(tk[0], tk[-1], color="tab:blue", alpha=0.08, zorder=0)
            ax.set_ylabel(f"{LAW_LABELS.get(law, law)}\n(deg)")
            ax.grid(alpha=0.3)
        axes[0, 0].legend(fontsize=7, ncol=3)
        axes[-1, 0].set_xlabel("t (s)  (dotted: waypoint switches; shaded: leg not counted)")
        axes[0, 0].set_title(f"{name.capitalize()} crab angle {ang} vs {ang}_hat, {tag}", fontsize=9)
        files.append(_save(fig, out / f"field_{day}_crab_{ang}.png"))
    return files


def _nav_figure(out: Path, laws: Sequence[str]) -> list[str]:
    """beta_hat and the navigation y_e around the surfacing jump, off vs on (run 0 of each law)."""
    import matplotlib.pyplot as plt

    from auvguide.analysis.backseat_logs import load_run

    rows = [law for law in laws if all((out / "logs" / "nav_filter" / s / law / "run0" / "backseat" / "cycles.csv").exists()
                                       for s in ("off", "on"))]
    if not rows:
        return []
    fig, axes = plt.subplots(len(rows), 2, figsize=(10.0, 2.3 * len(rows) + 0.8), sharex=True, squeeze=False,
                             constrained_layout=True)
    for i, law in enumerate(rows):
        for s, color in (("off", "tab:red"), ("on", "tab:blue")):
            d = out / "logs" / "nav_filter" / s / law / "run0"
            run = load_run(d / "backseat")
            fix = [e for e in _frontseat_events(d) if e.get("event") == "gps_fix"]
            t0 = float(fix[0]["t"]) if fix else 0.0
            a = run.active
            axes[i, 0].plot(a["t"] - t0, np.degrees(a["beta_hat"]), color=color, lw=1.1, label=f"nav filter + hold {s}")
            axes[i, 1].plot(a["t"] - t0, a["y_e"], color=color, lw=1.1, label=f"{s}")
        for ax in axes[i]:
            ax.axvline(0.0, color="k", lw=0.7, ls=":")
            ax.axvspan(0.0, AFTER_JUMP_S, color="0.85", zorder=0)
            ax.grid(alpha=0.3)
        axes[i, 0].set_ylabel(f"{LAW_LABELS.get(law, law)}\nbeta_hat (deg)")
        axes[i, 1].set_ylabel("y_e seen (m)")
    axes[0, 0].legend(fontsize=7)
    axes[0, 0].set_title("beta_hat around the surfacing fix (t = 0), Day 1 run 0, simulation", fontsize=9)
    axes[0, 1].set_title("cross-track error the guidance saw (navigation solution)", fontsize=9)
    for ax in axes[-1]:
        ax.set_xlabel("t - t_fix (s)  (shaded: the 30 s window)")
    return [_save(fig, out / "field_nav_filter.png")]


def _save(fig, path: Path) -> str:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path.name


# -- the study --------------------------------------------------------------------------------------

def reproduce_field(
    out_dir,
    *,
    days: Sequence[str] = ("day1", "day2"),
    runs: int = 1,
    laws: Sequence[str] = ("alos", "afxtlos", "tvld-afxtlos"),
    mode: str = "omp",
    progress: bool = True,
    jobs: int | None = None,
    command: str | None = None,
    nav_filter: str | None = None,
    nav_runs: int = 8,
) -> dict:
    """The paper's field comparison as a simulation of the field protocol (module docstring).

    ``days``: keys of :data:`DAYS`; ``runs``: missions per (day, law) (the paper flew four per day);
    ``mode``: the backseat's command mode (``omp``: fins and thrust, as the paper; or ``oms``);
    ``jobs``: missions run at the same time (default: the CPU count; each mission is two processes in
    lockstep, about one core). Writes ``out_dir/field_results.json``, ``field_results.md``, PNG
    figures and ``logs/<day>/<law>/run<k>/`` (backseat and frontseat logs of every mission); the
    output appears only when everything is written. Returns the ``field_results.json`` document.
    Missions that do not complete are recorded (``status``), not raised.

    ``nav_filter``: None (default) flies the paper's setup and nothing else; ``"off"`` or ``"on"``
    selects how the main study flies (without / with the navigation filter and the hold) *and* runs
    the navigation-filter comparison (:func:`nav_filter_study`, Day 1, ``max(nav_runs, runs)`` seeds,
    each law off and on), written under ``"nav_filter"`` (means) and ``"nav_filter_detail"``.
    """
    from auvguide.guidance import get_law
    from auvguide.scenarios.output import staged_output

    days = list(days)
    laws = list(laws)
    for d in days:
        if d not in DAYS:
            raise ConfigError("days", f"unknown day {d!r} (known: {', '.join(DAYS)})")
    if not laws:
        raise ConfigError("laws", "at least one law")
    for law in laws:
        get_law(law)  # raises on an unknown name
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise ConfigError("runs", f"must be an integer >= 1, got {runs!r}")
    if mode not in ("oms", "omp"):
        raise ConfigError("mode", f"must be 'oms' or 'omp', got {mode!r}")
    if nav_filter not in (None, "on", "off"):
        raise ConfigError("nav_filter", f"must be 'on' or 'off', got {nav_filter!r}")
    if isinstance(nav_runs, bool) or not isinstance(nav_runs, int) or nav_runs < 1:
        raise ConfigError("nav_runs", f"must be an integer >= 1, got {nav_runs!r}")
    nav_runs = max(nav_runs, runs)
    jobs = max(1, int(jobs or os.cpu_count() or 1))
    command = command or (f"auvguide reproduce field --runs {runs} --out {out_dir}"
                          + ("" if days == ["day1", "day2"] else f"  (days {', '.join(days)})"))
    mission_text = _mission_text(nav_filter=(nav_filter == "on"))
    t0 = time.monotonic()
    day_index = {d: i for i, d in enumerate(DAYS)}
    specs = [(d, law, r) for d in days for r in range(runs) for law in laws]

    with staged_output(out_dir) as tmp:
        def one(spec):
            d, law, r = spec
            rel = Path("logs") / d / law / f"run{r}"
            seed = run_seed(day_index[d], r)
            rec = run_mission(tmp / rel, law=law, mode=mode, profile=DAYS[d], seed=seed, mission_text=mission_text)
            rec.update(run=r, log_rel=str(rel))
            if rec["status"] == "completed" or (tmp / rel / "backseat" / "cycles.csv").exists():
                try:
                    rec["metrics"] = run_metrics(tmp / rel, DAYS[d].legs)
                except Exception as exc:  # noqa: BLE001 -- a log that cannot be analysed is reported, not hidden
                    rec["metrics_error"] = f"{type(exc).__name__}: {exc}"
            return rec

        bar = None
        if progress:
            from tqdm import tqdm

            n_nav = 0 if nav_filter is None else 2 * nav_runs * len(laws)
            bar = tqdm(total=len(specs) + n_nav, desc="reproduce field (simulated)", unit="mission", leave=False)
        records = []
        with ThreadPoolExecutor(max_workers=min(jobs, len(specs))) as pool:
            for rec in pool.map(one, specs):
                records.append(rec)
                if bar:
                    bar.update(1)
        nav = nav_detail = None
        nav_records: list = []
        if nav_filter is not None:
            nav, nav_detail, nav_records = nav_filter_study(tmp, laws=laws, runs=nav_runs, mode=mode, jobs=jobs, bar=bar)
        if bar:
            bar.close()

        summary: dict = {}
        for d in days:
            summary[d] = {}
            for law in laws:
                recs = [r for r in records if r["day"] == d and r["law"] == law]
                ok = [r for r in recs if r["status"] == "completed" and "metrics" in r]
                s = {m: _stats([r["metrics"].get(m) for r in ok]) for m in METRICS}
                s["runs"] = len(recs)
                s["completed"] = sum(r["status"] == "completed" for r in recs)
                summary[d][law] = s
        reductions, paper_red = {}, {}
        for d in days:
            reductions[d], paper_red[d] = {}, {}
            for law in laws:
                if law == "alos" or "alos" not in laws:
                    continue
                reductions[d][law] = {m: _reduction(summary[d][law][m]["mean"], summary[d]["alos"][m]["mean"])
                                      for m in ("mae_y_e_m", "mae_z_e_m", "true_mae_y_e_m", "true_mae_z_e_m")}
                p = PAPER_FIELD.get(d, {})
                paper_red[d][law] = {m: _reduction(p.get(law, {}).get(m), p.get("alos", {}).get(m))
                                     for m in ("mae_y_e_m", "mae_z_e_m")}
        aggregate = {}
        for key, a in PAPER_AGGREGATE.items():
            d, law, m = a["equals"]
            ours = reductions.get(d, {}).get(law, {}).get(m, math.nan)
            plane = "horizontal" if m == "mae_y_e_m" else "vertical"
            aggregate[key] = {"paper": a["value"], "ours": ours, "day": d, "law": law, "metric": m,
                              "paper_label": f"{a['value']:.2f} % = {d} {plane} {LAW_LABELS[law]} vs ALOS"}

        figures = []
        for d in days:
            first = {law: tmp / "logs" / d / law / "run0" / "backseat" for law in laws
                     if (tmp / "logs" / d / law / "run0" / "backseat" / "cycles.csv").exists()}
            figures += _figures(tmp, d, DAYS[d], first)

        n_completed = sum(r["status"] == "completed" for r in records + nav_records)
        records_all = records + nav_records
        doc = {
            "kind": KIND, "command": command, "mode": mode, "runs": runs, "laws": laws,
            "days": {d: dataclasses.asdict(DAYS[d]) for d in days},
            "crab_smooth_s": CRAB_SMOOTH_S, "time_scale": TIME_SCALE,
            "mission": tomllib.loads(mission_text)["mission"],
            "n_missions": len(records_all), "n_completed": n_completed, "all_completed": n_completed == len(records_all),
            "nav_filter_setting": nav_filter,
            "summary": summary, "reductions_vs_alos": reductions, "paper": PAPER_FIELD,
            "paper_reductions_vs_alos": paper_red, "aggregate": aggregate, "figures": figures,
            "runs_detail": [{k: v for k, v in r.items() if k != "log_dir"} for r in records],
            "wall_time_s": time.monotonic() - t0,
        }
        if nav is not None:
            doc["figures"] = figures + _nav_figure(tmp, laws)
            doc.update({"nav_filter": nav, "nav_filter_detail": nav_detail, "nav_filter_runs": nav_runs,
                        "nav_filter_sensors": NAV_SENSORS, "nav_filter_after_jump_s": AFTER_JUMP_S,
                        "nav_filter_runs_detail": [{k: v for k, v in r.items() if k != "log_dir"} for r in nav_records]})
        # the records name the staging directory; name the final one instead
        doc = json.loads(json.dumps(_json_safe(doc)).replace(str(tmp), str(Path(out_dir))))
        (tmp / "field_results.json").write_text(json.dumps(doc, indent=2) + "\n")
        (tmp / "field_results.md").write_text(_results_md(_restore_nan(doc)))
    return doc


def _restore_nan(obj):
    """JSON ``null`` back to NaN for the Markdown formatter (numbers only)."""
    if obj is None:
        return math.nan
    if isinstance(obj, dict):
        return {k: _restore_nan(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_restore_nan(v) for v in obj]
    return obj
