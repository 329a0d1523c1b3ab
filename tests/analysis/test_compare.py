"""auvguide analyze: a straight run with a constant offset gives exact per-leg numbers; GeoJSON and KML
parse back to the plan; several runs and a simulated trace at once; exit codes of the command."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from auvguide.analysis.compare import analyze, load_any, periods, validate_geojson
from auvguide.backseat.geodesy import LocalFrame
from auvguide.backseat.logs import RunLog
from auvguide.core.errors import ConfigError

ORIGIN = (40.4237, -86.9212)
WP = [[0.0, 0.0, 0.0], [100.0, 0.0, 2.0], [100.0, 100.0, 2.0]]


def _write_log(d, *, dy0=2.0, dx1=-3.0, dz=0.5, law="alos"):
    """Leg 0 north at y = dy0 (cross-track |dy0|), depth dz below the plan; leg 1 east at x = 100 + dx1."""
    log = RunLog(d, fsync=False, meta={"law": law, "waypoints_ned": WP, "origin": list(ORIGIN), "geodesy": "flat-earth"})
    t = 0.0
    rows = 0
    for i in range(101):  # leg 0: 101 samples
        s = float(i)
        log.cycle({"tick": rows, "t": t, "state": "active", "k_active": 0, "x": s, "y": dy0,
                   "z": 2.0 * s / 100.0 + dz, "alpha": 0.01, "beta": 0.02, "alpha_hat": 0.0, "beta_hat": 0.03})
        t += 0.2
        rows += 1
    for i in range(51):  # leg 1: 51 samples
        s = 2.0 * i
        log.cycle({"tick": rows, "t": t, "state": "active", "k_active": 1, "x": 100.0 + dx1, "y": s, "z": 2.0 + dz,
                   "alpha": 0.01, "beta": 0.02, "alpha_hat": 0.0, "beta_hat": 0.03})
        t += 0.2
        rows += 1
    log.cycle({"tick": rows, "t": t, "state": "completed", "k_active": 2, "x": 0.0, "y": 0.0, "z": 0.0})
    log.close()
    return d


def test_constant_offset_gives_exact_per_leg_numbers(tmp_path):
    log = _write_log(tmp_path / "run1")
    s = analyze([log])
    legs = s["runs"]["run1"]["legs"]
    assert legs["0"]["n"] == 101 and legs["1"]["n"] == 51 and legs["all"]["n"] == 152
    assert legs["0"]["mean_h_m"] == pytest.approx(2.0, abs=1e-9) and legs["0"]["rms_h_m"] == pytest.approx(2.0, abs=1e-9)
    assert legs["1"]["mean_h_m"] == pytest.approx(3.0, abs=1e-9) and legs["1"]["rms_h_m"] == pytest.approx(3.0, abs=1e-9)
    # leg 0 descends 2 m over 100 m: a depth offset of 0.5 m is 0.5 cos(pi_v) in the path frame
    cv = math.cos(math.atan2(2.0, 100.0))
    assert legs["0"]["mean_v_m"] == pytest.approx(0.5 * cv, abs=1e-9)
    assert legs["1"]["mean_v_m"] == pytest.approx(0.5, abs=1e-9)
    assert legs["all"]["mean_h_m"] == pytest.approx((2.0 * 101 + 3.0 * 51) / 152, abs=1e-9)
    assert legs["all"]["rms_h_m"] == pytest.approx(math.sqrt((4.0 * 101 + 9.0 * 51) / 152), abs=1e-9)
    assert legs["0"]["duration_s"] == pytest.approx(101 * 0.2)
    # the completed row does not count; one switch at the first leg-1 sample
    assert s["runs"]["run1"]["switching_periods_s"] == [(pytest.approx(101 * 0.2), pytest.approx(101 * 0.2 + 10.0))]
    assert s["runs"]["run1"]["surfacing_periods_s"] == []  # always 0.5 m below a plan starting at 0 m


def test_several_runs_a_trace_and_the_exports(tmp_path):
    from auvguide.sim.result import CHANNELS, SimulationResult

    a = _write_log(tmp_path / "a" / "alos" / "backseat")
    b = _write_log(tmp_path / "b" / "afxtlos" / "backseat", dy0=-1.0, dx1=1.0, dz=0.0, law="afxtlos")
    n = 50
    ch = {c: np.zeros(n) for c in CHANNELS}
    ch["t"] = np.arange(n) * 0.5
    ch["x"] = np.linspace(0.0, 98.0, n)
    ch["y"] = np.full(n, 0.5)
    ch["z"] = ch["x"] * 0.02
    trace = tmp_path / "sim.parquet"
    SimulationResult(ch, meta={"law": "ilos", "waypoints": WP}).save(trace)
    assert load_any(trace).meta["waypoints_ned"] == WP
    out = tmp_path / "out"
    s = analyze([a, b, trace], out)
    assert set(s["runs"]) == {"alos", "afxtlos", "sim"}
    assert s["runs"]["afxtlos"]["legs"]["0"]["mean_h_m"] == pytest.approx(1.0)
    assert s["runs"]["afxtlos"]["surfacing_periods_s"] == [(0.0, pytest.approx(14 * 0.2))]  # z < 0.3 m
    assert s["runs"]["sim"]["legs"]["0"]["mean_h_m"] == pytest.approx(0.5)  # closest leg (no k_active)
    assert s["runs"]["sim"]["legs"]["0"]["mean_v_m"] == pytest.approx(0.0, abs=1e-9)
    # GeoJSON parsed back: waypoints and tracks map back to NED through the same frame
    gj = json.loads((out / "plan_tracks.geojson").read_text())
    validate_geojson(gj)
    fr = LocalFrame(*ORIGIN)
    pts = [f for f in gj["features"] if f["properties"]["kind"] == "waypoint"]
    assert len(pts) == 3
    for f, w in zip(pts, WP):
        lon, lat, alt = f["geometry"]["coordinates"]
        assert fr.to_ne(lat, lon) == pytest.approx((w[0], w[1]), abs=2e-3) and alt == -w[2]
    tracks = {f["properties"]["name"]: f for f in gj["features"] if f["properties"]["kind"] == "track"}
    assert set(tracks) == set(s["runs"])
    lon, lat, _ = tracks["alos"]["geometry"]["coordinates"][0]
    assert fr.to_ne(lat, lon) == pytest.approx((0.0, 2.0), abs=2e-3)
    # KML parsed back: same placemarks, same coordinates
    root = ET.fromstring((out / "plan_tracks.kml").read_text().split("\n", 1)[1])
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    marks = root.findall(".//k:Placemark", ns)
    assert len(marks) == len(gj["features"])
    c = marks[1].find(".//k:coordinates", ns).text.split()[0].split(",")
    assert [float(v) for v in c[:2]] == pytest.approx(pts[1]["geometry"]["coordinates"][:2], abs=1e-8)
    # tables and figures, written whole
    assert (out / "errors.csv").read_text().count("\n") == 1 + 3 + 3 + 2  # header, legs 0, 1, all of two logs; leg 0, all of the trace
    for f in ("analyze_tracks.png", "analyze_depth.png", "analyze_crab.png"):
        assert (out / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads((out / "summary.json").read_text())["files"]
    assert not list(tmp_path.glob(".out.tmp-*"))


def test_validate_geojson_rejects_bad_documents():
    with pytest.raises(ValueError):
        validate_geojson({"type": "Feature"})
    with pytest.raises(ValueError, match="position"):
        validate_geojson({"type": "FeatureCollection", "features": [
            {"type": "Feature", "geometry": {"type": "Point", "coordinates": [200.0, 0.0]}, "properties": {}}]})


def test_periods():
    assert periods([0, 1, 2, 3, 4], [True, True, False, True, False]) == [(0.0, 1.0), (3.0, 3.0)]


def test_unknown_input_is_a_config_error(tmp_path):
    (tmp_path / "x.txt").write_text("hello")
    with pytest.raises(ConfigError, match="not a backseat log"):
        load_any(tmp_path / "x.txt")


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "auvguide", "analyze", *map(str, args)], capture_output=True,
                          text=True, timeout=300, cwd=cwd)


def test_cli_exit_codes_and_outputs(tmp_path):
    log = _write_log(tmp_path / "run1")
    r = _cli(log, "--out", tmp_path / "out", "--no-figures")
    assert r.returncode == 0, r.stderr
    assert "2.000" in r.stdout and (tmp_path / "out" / "plan_tracks.geojson").exists()
    r = _cli(tmp_path / "missing")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "LOG" in r.stderr
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "keep.txt").write_text("not ours")
    r = _cli(log, "--out", foreign)
    assert r.returncode == 2 and "--out" in r.stderr and (foreign / "keep.txt").read_text() == "not ours"
    assert sorted(p.name for p in foreign.iterdir()) == ["keep.txt"]
    r = _cli(log, "--mission", tmp_path / "nope.toml")
    assert r.returncode == 2 and "--mission" in r.stderr


def test_run_names_are_the_shortest_unique_suffixes(tmp_path):
    from auvguide.analysis.compare import run_names

    a = tmp_path / "off" / "afxtlos" / "run0" / "backseat"
    b = tmp_path / "on" / "afxtlos" / "run0" / "backseat"
    assert run_names([a, b]) == ["off/afxtlos/run0", "on/afxtlos/run0"]
    assert run_names([a]) == ["run0"]
