"""End to end: the CLI as a user runs it, asserting on the files it writes."""

import json
import math
import os
import subprocess
import sys

import pandas as pd
import pytest

ENV = dict(os.environ, MPLBACKEND="Agg")


def cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "auvguide", *args], cwd=cwd, env=ENV, capture_output=True, text=True, timeout=600)


@pytest.mark.slow
def test_reproduce_straight_two_seeds(tmp_path):
    out = tmp_path / "straight"
    r = cli("reproduce", "straight", "--seeds", "2", "--out", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    doc = json.loads((out / "results.json").read_text())
    assert doc["scenario"] == "paper/straight-v1" and doc["seeds"] == 2
    assert set(doc["laws"]) == {"alos", "afxtlos", "tvld-afxtlos"}
    for law, stats in doc["laws"].items():
        for key in ("rmse_cross_track_m", "rmse_vertical_track_m", "rmse_beta_deg", "rmse_alpha_deg"):
            assert set(stats[key]) >= {"mean", "std"}
            assert math.isfinite(stats[key]["mean"]) and stats[key]["mean"] > 0
            assert math.isfinite(stats[key]["std"]) and stats[key]["std"] >= 0
        assert stats["completed"]["mean"] == 1.0
        assert len(doc["runs"][law]) == 2
    # the two seeds differ (the disturbance is random) but only a little
    a, b = (run["rmse_cross_track_m"] for run in doc["runs"]["afxtlos"])
    assert a != b and abs(a - b) < 0.5
    md = (out / "results.md").read_text()
    assert "| `afxtlos` |" in md and "0.47" in md and "orderings" in md
    for panel in ("path3d", "planes", "errors", "crab", "commands", "lookahead"):
        png = out / f"straight_{panel}.png"
        assert png.stat().st_size > 10_000
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    traces = sorted(p.name for p in (out / "traces").iterdir())
    assert len(traces) == 6
    df = pd.read_parquet(out / "traces" / "afxtlos_seed1.parquet")
    assert {"t", "x", "y", "z", "y_e", "z_e", "alpha_hat", "beta"} <= set(df.columns) and len(df) > 1000
    # no temporary directories left behind
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []

    # `auvguide plot DIR` remakes the figures from the saved traces
    fig_dir = tmp_path / "figs"
    r = cli("plot", str(out), "--out", str(fig_dir), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (fig_dir / "straight_errors.png").stat().st_size > 10_000


def test_bad_scenario_file_one_line_exit_2_nothing_written(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('laws = ["alos"]\n[path]\nwaypoints_ned_m = [[0, 0, 0], [50, 0, 5]]\n[switching]\nradius_m = -4.0\n')
    out = tmp_path / "out"
    r = cli("run", str(bad), "--out", str(out), cwd=tmp_path)
    assert r.returncode == 2
    lines = [l for l in r.stderr.strip().splitlines() if l]
    assert len(lines) == 1 and "switching.radius_m" in lines[0]
    assert not out.exists()
    assert list(tmp_path.iterdir()) == [bad]


def test_unknown_key_and_too_few_waypoints(tmp_path):
    for text, field in (
        ('[path]\nwaypoints_ned_m = [[0, 0, 0]]\n', "path.waypoints_ned_m"),
        ('[sim]\nstep_s = 0.1\n', "sim.step_s"),
        ('[current]\nspeed_kn = 1.0\n', "current.speed_kn"),
    ):
        f = tmp_path / "s.toml"
        f.write_text(text)
        r = cli("run", str(f), "--out", str(tmp_path / "o"), cwd=tmp_path)
        assert r.returncode == 2 and field in r.stderr, (text, r.stderr)
        assert not (tmp_path / "o").exists()


def test_run_writes_trace_metrics_and_figures(tmp_path):
    out = tmp_path / "run"
    r = cli("run", "paper/straight-v1", "--guidance", "afxtlos", "--seed", "3", "--set", "sim.t_max_s=60", "--out", str(out), cwd=tmp_path)
    # a run that did not complete the path exits 1 with one line, and its files are written whole
    assert r.returncode == 1, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "did not complete the path by t = 60.0 s" in lines[0] and "timeout" in lines[0]
    m = json.loads((out / "metrics.json").read_text())
    assert m["law"] == "afxtlos" and m["seed"] == 3 and m["status"] == "timeout"
    assert m["metrics"]["completed"] == 0.0 and m["metrics"]["t_end_s"] == pytest.approx(60.0, abs=0.11)
    assert (out / "traces" / "afxtlos_seed3.parquet").is_file()
    assert (out / "run_planes.png").stat().st_size > 10_000


def test_example_config_and_list(tmp_path):
    r = cli("example-config", cwd=tmp_path)
    assert r.returncode == 0 and "[switching]" in r.stdout
    f = tmp_path / "ex.toml"
    f.write_text(r.stdout)
    r2 = cli("run", str(f), "--guidance", "los", "--set", "sim.t_max_s=20", "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r2.returncode == 1 and "status timeout" in r2.stderr, r2.stderr
    r3 = cli("list", cwd=tmp_path)
    names = {line.split()[0] for line in r3.stdout.splitlines() if line.startswith("  ")}
    assert {"los", "ilos", "alos", "fxtlos", "afxtlos", "tvld-afxtlos", "paper/straight-v1", "paper/curved-v1"} <= names
