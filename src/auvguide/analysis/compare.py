"""Several runs against one plan, as in the paper's field section (``auvguide analyze LOG... --out DIR``).

Inputs (one loader dispatch, :func:`load_any`): backseat log directories (``cycles.csv``), simulated
traces (``SimulationResult`` ``.parquet``/``.csv`` files, e.g. ``reproduce``'s ``traces/``) and ROS 2
bags (when :mod:`auvguide.analysis.rosbag` is installed: ``is_bag(path)``/``load_bag(path)``). Each
becomes a :class:`~auvguide.analysis.backseat_logs.BackseatRun`.

Errors are recomputed from the logged positions against the *plan* (the mission file's waypoints,
else the first run's): for each sample, the path-frame errors of its position on the leg it was
following (``k_active``; the closest leg when a trace has none). Horizontal error = cross-track
``|y_e|``, vertical = vertical-track ``|z_e|`` (m). Per leg and for the whole mission: samples,
duration (s), mean and RMS of each. Only ``state == active`` samples count.

Shaded periods in the figures: *surfacing* (depth below ``surface_depth_m``, where GPS fixes correct
dead reckoning) and *switching* (``switch_window_s`` after each change of leg, the transient of a
waypoint switch).

Exports: the plan (waypoints and legs) and every track as GeoJSON (RFC 7946: ``[lon, lat]``
degrees, WGS-84; depth as a property and as a third coordinate of the negated depth, i.e. height)
and KML (``lon,lat,alt``), through the mission's local tangent-plane frame.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from auvguide.analysis.backseat_logs import BackseatRun, load_run
from auvguide.core.errors import ConfigError

SURFACE_DEPTH_M = 0.3
SWITCH_WINDOW_S = 10.0


# -- loading ----------------------------------------------------------------------------------------

def is_backseat_log(path: Path) -> bool:
    return path.is_dir() and (path / "cycles.csv").is_file()


def is_sim_trace(path: Path) -> bool:
    return path.is_file() and path.suffix.lower() in (".parquet", ".pq", ".csv")


def load_sim_trace(path: Path) -> BackseatRun:
    """A ``SimulationResult`` file as a run: every sample is ``active``; ``meta.waypoints_ned`` from the trace."""
    from auvguide.sim.result import SimulationResult

    try:
        r = SimulationResult.load(path)
    except Exception as exc:  # noqa: BLE001 -- a file that is not a trace: say so, one line
        raise ConfigError("log", f"{path}: not a simulated trace ({type(exc).__name__}: {exc})") from None
    df = r.to_dataframe()
    df["state"] = "active"
    meta = dict(r.meta)
    meta.setdefault("law", meta.get("law_name") or meta.get("guidance"))
    if "waypoints" in meta and "waypoints_ned" not in meta:
        meta["waypoints_ned"] = meta["waypoints"]
    return BackseatRun(Path(path), df, [], meta, False)


def _loaders() -> list[tuple[Callable[[Path], bool], Callable[[Path], BackseatRun]]]:
    """The dispatch table: first predicate that matches loads the path."""
    out = []
    try:  # ROS 2 bags (the ros extra); absent = not offered
        from auvguide.analysis.rosbag import is_bag, load_bag

        out.append((is_bag, load_bag))
    except ImportError:
        pass
    out += [(is_backseat_log, load_run), (is_sim_trace, load_sim_trace)]
    return out


def load_any(path: str | Path) -> BackseatRun:
    """Load a backseat log directory, a simulated trace or a ROS bag (ConfigError naming the path otherwise)."""
    p = Path(path)
    if not p.exists():
        raise ConfigError("log", f"{p}: no such file or directory")
    for pred, loader in _loaders():
        if pred(p):
            return loader(p)
    raise ConfigError("log", f"{p}: not a backseat log directory (cycles.csv), a simulated trace "
                      "(.parquet/.csv) or a ROS bag")


# -- errors against the plan -------------------------------------------------------------------------

def plan_errors(run: BackseatRun, waypoints) -> pd.DataFrame:
    """Active samples with ``t, leg, x, y, z, y_e, z_e`` recomputed against ``waypoints`` (N x 3, NED)."""
    from auvguide.paths.segment import Segment

    wp = np.asarray(waypoints, dtype=float)
    if wp.ndim != 2 or wp.shape[1] != 3 or len(wp) < 2:
        raise ConfigError("waypoints", f"need an N x 3 array with N >= 2, got shape {wp.shape}")
    a = run.active.dropna(subset=["x", "y", "z"])
    segs = [Segment(wp[k], wp[k + 1], index=k) for k in range(len(wp) - 1)]
    has_k = "k_active" in a and a["k_active"].notna().any()
    rows = []
    for rec in a.itertuples(index=False):
        pos = (rec.x, rec.y, rec.z)
        if has_k and rec.k_active == rec.k_active:
            k = min(int(rec.k_active), len(segs) - 1)
            _, ye, ze = segs[k].track_errors(pos)
        else:  # the closest leg
            errs = [s.track_errors(pos) for s in segs]
            k = int(np.argmin([math.hypot(e[1], e[2]) if 0 <= e[0] <= s.length else math.inf
                               for e, s in zip(errs, segs)] or [0]))
            _, ye, ze = errs[k]
        rows.append((rec.t, k, rec.x, rec.y, rec.z, ye, ze))
    return pd.DataFrame(rows, columns=["t", "leg", "x", "y", "z", "y_e", "z_e"])


def _stats_row(g: pd.DataFrame) -> dict:
    dt = float(np.median(np.diff(g["t"]))) if len(g) > 1 else math.nan
    def mean_abs(s):
        return float(s.abs().mean()) if len(s) else math.nan

    def rms(s):
        return float(np.sqrt((s.to_numpy() ** 2).mean())) if len(s) else math.nan
    return {"n": len(g), "duration_s": len(g) * dt if len(g) > 1 else 0.0,
            "mean_h_m": mean_abs(g["y_e"]), "rms_h_m": rms(g["y_e"]),
            "mean_v_m": mean_abs(g["z_e"]), "rms_v_m": rms(g["z_e"])}


def error_table(errs: pd.DataFrame) -> pd.DataFrame:
    """Per leg and ``all``: samples, duration, mean and RMS horizontal (``h``) and vertical (``v``) errors (m)."""
    rows = [{"leg": str(k), **_stats_row(g)} for k, g in errs.groupby("leg")]
    rows.append({"leg": "all", **_stats_row(errs)})
    return pd.DataFrame(rows).set_index("leg")


def periods(t, mask) -> list[tuple[float, float]]:
    """Contiguous ``[t_start, t_end]`` intervals where ``mask`` is true."""
    t = np.asarray(t, dtype=float)
    m = np.asarray(mask, dtype=bool)
    out = []
    i = 0
    while i < len(m):
        if m[i]:
            j = i
            while j + 1 < len(m) and m[j + 1]:
                j += 1
            out.append((float(t[i]), float(t[j])))
            i = j + 1
        else:
            i += 1
    return out


def surfacing_periods(errs: pd.DataFrame, surface_depth_m: float = SURFACE_DEPTH_M):
    return periods(errs["t"], errs["z"] < surface_depth_m)


def switching_periods(errs: pd.DataFrame, window_s: float = SWITCH_WINDOW_S):
    t = errs["t"].to_numpy()
    k = errs["leg"].to_numpy()
    return [(float(t[i]), float(t[i]) + window_s) for i in np.flatnonzero(np.diff(k) != 0) + 1]


# -- exports -----------------------------------------------------------------------------------------

def _lonlat(frame, x, y):
    lat, lon = frame.to_geodetic(float(x), float(y))
    return [round(lon, 8), round(lat, 8)]


def geojson(frame, waypoints, tracks: dict[str, pd.DataFrame], max_points: int = 5000) -> dict:
    """GeoJSON FeatureCollection: the plan's waypoints (Points), the plan (LineString) and one
    LineString per track (positions ``[lon, lat, -depth]``)."""
    wp = np.asarray(waypoints, dtype=float)
    feats = []
    for i, (x, y, z) in enumerate(wp):
        feats.append({"type": "Feature", "geometry": {"type": "Point", "coordinates": _lonlat(frame, x, y) + [-float(z)]},
                      "properties": {"kind": "waypoint", "index": i, "depth_m": float(z)}})
    feats.append({"type": "Feature",
                  "geometry": {"type": "LineString", "coordinates": [_lonlat(frame, x, y) + [-float(z)] for x, y, z in wp]},
                  "properties": {"kind": "plan", "name": "plan"}})
    for name, df in tracks.items():
        step = max(1, int(math.ceil(len(df) / max_points)))
        d = df.iloc[::step]
        coords = [_lonlat(frame, x, y) + [-float(z)] for x, y, z in d[["x", "y", "z"]].itertuples(index=False)]
        if len(coords) < 2:
            continue
        feats.append({"type": "Feature", "geometry": {"type": "LineString", "coordinates": coords},
                      "properties": {"kind": "track", "name": name, "t_start_s": float(d["t"].iloc[0]),
                                     "t_end_s": float(d["t"].iloc[-1]), "samples": len(coords)}})
    return {"type": "FeatureCollection", "features": feats}


def kml(doc: dict) -> str:
    """The same features as KML 2.2 (Google Earth): Placemarks with Point / LineString, ``lon,lat,alt``."""
    ns = "http://www.opengis.net/kml/2.2"
    root = ET.Element("kml", xmlns=ns)
    d = ET.SubElement(root, "Document")
    ET.SubElement(d, "name").text = "auvguide analyze"
    for f in doc["features"]:
        pm = ET.SubElement(d, "Placemark")
        pr = f["properties"]
        ET.SubElement(pm, "name").text = str(pr.get("name", f"waypoint {pr.get('index')}"))
        g = f["geometry"]
        el = ET.SubElement(pm, "Point" if g["type"] == "Point" else "LineString")
        ET.SubElement(el, "altitudeMode").text = "absolute"
        pts = [g["coordinates"]] if g["type"] == "Point" else g["coordinates"]
        ET.SubElement(el, "coordinates").text = " ".join(f"{c[0]:.8f},{c[1]:.8f},{c[2]:.3f}" for c in pts)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def validate_geojson(doc: dict) -> None:
    """Structural check of what :func:`geojson` writes (ValueError naming the first problem)."""
    if doc.get("type") != "FeatureCollection" or not isinstance(doc.get("features"), list):
        raise ValueError("not a FeatureCollection")
    for i, f in enumerate(doc["features"]):
        g = f.get("geometry") or {}
        if f.get("type") != "Feature" or g.get("type") not in ("Point", "LineString"):
            raise ValueError(f"feature {i}: not a Point/LineString Feature")
        pts = [g["coordinates"]] if g["type"] == "Point" else g["coordinates"]
        if g["type"] == "LineString" and len(pts) < 2:
            raise ValueError(f"feature {i}: a LineString needs >= 2 positions")
        for c in pts:
            if not (len(c) in (2, 3) and -180 <= c[0] <= 180 and -90 <= c[1] <= 90):
                raise ValueError(f"feature {i}: bad position {c!r}")


# -- the whole analysis ------------------------------------------------------------------------------

@dataclass(frozen=True)
class RunInput:
    name: str
    run: BackseatRun


def run_names(paths: Sequence[str | Path]) -> list[str]:
    """Short unique labels: the fewest trailing path parts (without a final ``backseat`` and a file
    suffix) that tell the runs apart, e.g. ``off/afxtlos/run0`` and ``on/afxtlos/run0``."""
    parts = []
    for p in paths:
        pp = list(Path(p).resolve().parts)
        if pp and pp[-1] == "backseat" and len(pp) > 1:
            pp = pp[:-1]
        pp[-1] = Path(pp[-1]).stem if Path(p).is_file() else pp[-1]
        parts.append(pp)
    for n in range(1, max(len(pp) for pp in parts) + 1):
        names = ["/".join(pp[-n:]) for pp in parts]
        if len(set(names)) == len(names):
            return names
    return [f"{nm}#{i}" for i, nm in enumerate(names)]


def analyze(paths: Sequence[str | Path], out_dir=None, *, mission=None, surface_depth_m: float = SURFACE_DEPTH_M,
            switch_window_s: float = SWITCH_WINDOW_S, figures: bool = True) -> dict:
    """Analyse ``paths`` against the plan of ``mission`` (a :class:`~auvguide.backseat.mission.MissionConfig`
    or a mission file path; default: the logged plan and origin of the first run that has one). With ``out_dir`` (a path,
    checked first as :func:`auvguide.scenarios.output.check_output_dir` does, or a checked ``OutputDir``): writes
    ``errors.csv``, ``summary.json``, ``summary.md``, ``plan_tracks.geojson``, ``plan_tracks.kml`` and the
    figures, all or nothing. Returns the summary document."""
    from auvguide.backseat.geodesy import LocalFrame

    if not paths:
        raise ConfigError("log", "at least one log")
    od = None
    if out_dir is not None:
        from auvguide.scenarios.output import OutputDir, check_output_dir

        od = out_dir if isinstance(out_dir, OutputDir) else check_output_dir(out_dir, "analyze")
    runs = [RunInput(n, load_any(p)) for n, p in zip(run_names(paths), paths)]
    if mission is not None and not hasattr(mission, "waypoints_ned"):
        from auvguide.backseat.mission import load_mission

        mission = load_mission(mission)
    if mission is not None:
        wp = np.asarray(mission.waypoints_ned(), dtype=float)
        frame = mission.frame
    else:
        planned = [ri for ri in runs if "waypoints_ned" in ri.run.meta]  # a ROS bag carries no plan
        if not planned:
            raise ConfigError("--mission", f"{runs[0].run.path}: the log has no plan; give the mission file")
        meta = planned[0].run.meta
        wp = np.asarray(meta["waypoints_ned"], dtype=float)
        org = meta.get("origin")
        frame = LocalFrame(float(org[0]), float(org[1]), projection=meta.get("geodesy", "flat-earth")) if org else None
    tables, errs_of, summary = [], {}, {"plan_ned": wp.tolist(), "runs": {}}
    for ri in runs:
        e = plan_errors(ri.run, wp)
        if e.empty:
            raise ConfigError("log", f"{ri.run.path}: no active samples with a position")
        errs_of[ri.name] = e
        tab = error_table(e)
        t = tab.reset_index()
        t.insert(0, "run", ri.name)
        tables.append(t)
        summary["runs"][ri.name] = {
            "path": str(ri.run.path), "law": ri.run.meta.get("law"),
            "legs": {leg: {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in row.items()}
                     for leg, row in tab.to_dict(orient="index").items()},
            "surfacing_periods_s": surfacing_periods(e, surface_depth_m),
            "switching_periods_s": switching_periods(e, switch_window_s),
        }
    table = pd.concat(tables, ignore_index=True)
    summary["table"] = table
    if od is None:
        return summary
    with od.staged() as tmp:
        table.to_csv(tmp / "errors.csv", index=False, float_format="%.6g")
        doc = {k: v for k, v in summary.items() if k != "table"}
        files = ["errors.csv", "summary.json", "summary.md"]
        if frame is not None:
            gj = geojson(frame, wp, {n: e for n, e in errs_of.items()})
            validate_geojson(gj)
            (tmp / "plan_tracks.geojson").write_text(json.dumps(gj) + "\n")
            (tmp / "plan_tracks.kml").write_text(kml(gj))
            files += ["plan_tracks.geojson", "plan_tracks.kml"]
        if figures:
            from auvguide.plotting.analysis import analysis_figures

            files += analysis_figures(tmp, wp, {ri.name: ri.run for ri in runs}, errs_of,
                                      {n: (s["surfacing_periods_s"], s["switching_periods_s"])
                                       for n, s in summary["runs"].items()})
        doc["files"] = files
        (tmp / "summary.json").write_text(json.dumps(doc, indent=2) + "\n")
        (tmp / "summary.md").write_text(_md(table, doc))
        summary["files"] = files
    return summary


def _md(table: pd.DataFrame, doc: dict) -> str:
    L = ["# auvguide analyze", "", "Errors of the logged positions against the plan, per leg and for the whole "
         "mission (active samples; m): horizontal = |cross-track y_e|, vertical = |vertical-track z_e|.", "",
         "| run | leg | samples | duration (s) | mean h | RMS h | mean v | RMS v |", "|---|---|---|---|---|---|---|---|"]
    for r in table.itertuples(index=False):
        L.append(f"| {r.run} | {r.leg} | {r.n} | {r.duration_s:.1f} | {r.mean_h_m:.3f} | {r.rms_h_m:.3f} | "
                 f"{r.mean_v_m:.3f} | {r.rms_v_m:.3f} |")
    L += ["", "Files: " + ", ".join(f"`{f}`" for f in doc.get("files", [])), ""]
    return "\n".join(L)
