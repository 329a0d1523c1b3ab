"""Backseat (field) logs: load a run directory, per-leg track errors, crab-angle comparison.

As in the paper's field section: per mission leg (the active segment ``k_active``), the cross-track
error ``y_e`` and the vertical-track error ``z_e`` as mean absolute value ("average tracking error")
and RMSE; and the crab-angle estimates ``alpha_hat``, ``beta_hat`` of the adaptive laws against the
angles derived from the DVL body velocities (``alpha``, ``beta``, paper definitions), optionally
after a moving average of ``smooth_s`` seconds on the DVL angles (the paper compares the estimate with
the low-frequency trend of the measured angle).

Only ``state == "active"`` rows count (the guidance loop commanding); rows after a watchdog trip
or after completion are excluded. A trailing partial line (power cut mid-write) is dropped.
"""

from __future__ import annotations

import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd


@dataclass(frozen=True)
class BackseatRun:
    """One run directory: ``cycles`` (DataFrame), ``events`` (list of dicts), ``meta`` (dict)."""

    path: Path
    cycles: pd.DataFrame
    events: list
    meta: dict
    dropped_partial_line: bool

    @property
    def active(self) -> pd.DataFrame:
        return self.cycles[self.cycles["state"] == "active"]

    def events_of(self, kind: str) -> list:
        return [e for e in self.events if e.get("event") == kind]


def _complete_lines(text: str) -> tuple[str, bool]:
    if text and not text.endswith("\n"):
        return text[: text.rfind("\n") + 1], True
    return text, False


def load_run(path: str | Path) -> BackseatRun:
    """Read ``cycles.csv``, ``events.jsonl`` and ``meta.json`` of a backseat log directory."""
    p = Path(path)
    text, partial = _complete_lines((p / "cycles.csv").read_text(encoding="ascii", errors="replace"))
    cycles = pd.read_csv(io.StringIO(text), keep_default_na=True)
    events = []
    ev = p / "events.jsonl"
    if ev.exists():
        for line in ev.read_text(encoding="utf-8").splitlines():
            try:
                events.append(json.loads(line))
            except json.JSONDecodeError:
                continue  # a partial last line
    meta = json.loads((p / "meta.json").read_text()) if (p / "meta.json").exists() else {}
    return BackseatRun(p, cycles, events, meta, partial)


def _mae(s: pd.Series) -> float:
    s = s.dropna()
    return float(s.abs().mean()) if len(s) else math.nan


def _rmse(s: pd.Series) -> float:
    s = s.dropna()
    return float(np.sqrt((s.to_numpy() ** 2).mean())) if len(s) else math.nan


def leg_errors(run: BackseatRun) -> pd.DataFrame:
    """Per leg (``k_active``): samples, duration (s), mean |y_e|, RMSE y_e, mean |z_e|, RMSE z_e (m);
    plus an ``all`` row over every active cycle."""
    a = run.active.dropna(subset=["k_active"])
    rows = []
    for k, g in a.groupby(a["k_active"].astype(int)):
        rows.append(_err_row(str(k), g))
    rows.append(_err_row("all", a))
    return pd.DataFrame(rows).set_index("leg")


def _err_row(name: str, g: pd.DataFrame) -> dict:
    dt = float(np.median(np.diff(g["t"]))) if len(g) > 1 else math.nan
    return {"leg": name, "n": len(g), "duration_s": len(g) * dt, "mae_y_e": _mae(g["y_e"]), "rmse_y_e": _rmse(g["y_e"]),
            "mae_z_e": _mae(g["z_e"]), "rmse_z_e": _rmse(g["z_e"]),
            "max_abs_y_e": float(g["y_e"].abs().max()) if len(g) else math.nan}


def crab_comparison(run: BackseatRun, smooth_s: float = 0.0) -> pd.DataFrame:
    """Per leg: mean estimate and mean DVL-derived angle (rad), RMSE of ``alpha_hat - alpha`` and
    ``beta_hat - beta`` (rad), with the DVL angles smoothed by a centred moving average of
    ``smooth_s`` s (0 = raw)."""
    a = run.active.dropna(subset=["k_active"]).copy()
    if smooth_s > 0 and len(a) > 1:
        dt = float(np.median(np.diff(a["t"])))
        w = max(1, int(round(smooth_s / dt)))
        for c in ("alpha", "beta"):
            a[c] = a[c].rolling(w, center=True, min_periods=1).mean()
    rows = []
    groups = [(str(int(k)), g) for k, g in a.groupby(a["k_active"].astype(int))] + [("all", a)]
    for name, g in groups:
        r = {"leg": name, "n": len(g)}
        for est, meas in (("alpha_hat", "alpha"), ("beta_hat", "beta")):
            both = g[[est, meas]].dropna()
            r[f"mean_{est}"] = float(both[est].mean()) if len(both) else math.nan
            r[f"mean_{meas}"] = float(both[meas].mean()) if len(both) else math.nan
            r[f"rmse_{est}"] = _rmse(both[est] - both[meas]) if len(both) else math.nan
        rows.append(r)
    return pd.DataFrame(rows).set_index("leg")


def summary(run: BackseatRun) -> dict:
    """Outcome, counts and the whole-mission errors of one run."""
    end = run.events_of("end")
    end = end[-1] if end else {}
    trips = run.events_of("watchdog")
    le = leg_errors(run)
    return {
        "path": str(run.path), "law": run.meta.get("law"), "mode": run.meta.get("mode"),
        "status": end.get("status", "unknown (no end event: the run was cut)"),
        "cycles": int(len(run.cycles)), "active_cycles": int(len(run.active)),
        "garbage": end.get("garbage", {}), "disconnects": end.get("disconnects"),
        "watchdog": [(t.get("reason"), t.get("t")) for t in trips],
        "mae_y_e": le.loc["all", "mae_y_e"], "rmse_y_e": le.loc["all", "rmse_y_e"],
        "mae_z_e": le.loc["all", "mae_z_e"], "rmse_z_e": le.loc["all", "rmse_z_e"],
    }
