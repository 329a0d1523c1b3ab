"""The command line keeps its word: one test per finding of issue 12 (items 1-5, 7 and 9's trace size).

Each test runs the real command in a subprocess and checks the exit status, the one line on stderr, and
that nothing was written or deleted that should not be.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from tests.cli.helpers import (ENV, SHORT_SCENARIO, cli, markdown_tables, one_line, pipe_rows, snapshot,
                               strict_json)


@pytest.fixture(scope="module")
def rep(tmp_path_factory):
    """A real two-seed, two-law straight-path reproduction (shared by the read-only checks below)."""
    root = tmp_path_factory.mktemp("rep")
    out = root / "rep"
    r = cli("reproduce", "straight", "--seeds", "2", "--only", "--guidance", "afxtlos", "--guidance", "alos",
            "--no-progress", "--out", out, cwd=root)
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture
def short(tmp_path):
    f = tmp_path / "short.toml"
    f.write_text(SHORT_SCENARIO)
    return f


# ---------------------------------------------------------------- item 1: the README's example lines work

def test_example_config_readme_line_runs_as_written(tmp_path):
    r = cli("example-config", cwd=tmp_path)
    assert r.returncode == 0
    (tmp_path / "my.toml").write_text(r.stdout)
    r = cli("run", "my.toml", "--set", "guidance.k1=2", "--set", "switching.radius_m=6", "--out", "out/my",
            "--no-figures", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    m = strict_json(tmp_path / "out/my/metrics.json")
    assert m["law"] == "afxtlos" and m["status"] == "completed"
    assert m["overrides"] == {"guidance.k1": 2.0, "switching.radius_m": 6.0}


# ---------------------------------------------------------------- item 2: failed runs exit 1

def test_diverged_run_exits_1_with_one_line_and_no_fake_metrics(tmp_path):
    r = cli("run", "paper/straight-v1", "--set", "current.speed_m_s=50", "--no-figures", "--out", "o", cwd=tmp_path)
    line = one_line(r, 1, "run failed", "diverged")
    assert "RMSE" not in r.stdout + line  # no "RMSE y_e 0.000 m" for a run that never ran
    m = strict_json(tmp_path / "o/metrics.json")
    assert m["status"] == "diverged" and m["metrics"]["completed"] == 0.0


def test_timed_out_run_exits_1(tmp_path, short):
    r = cli("run", short, "--set", "sim.t_max_s=5", "--no-figures", "--no-traces", "--out", "o", cwd=tmp_path)
    one_line(r, 1, "did not complete the path by t = 5.0 s", "timeout")
    assert strict_json(tmp_path / "o/metrics.json")["status"] == "timeout"


def test_reproduce_with_failed_runs_exits_1(tmp_path):
    r = cli("reproduce", "straight", "--only", "--guidance", "afxtlos", "--set", "sim.t_max_s=20",
            "--no-figures", "--no-traces", "--no-progress", "--out", "o", cwd=tmp_path)
    one_line(r, 1, "1 run(s) did not complete the path", "afxtlos (seeds 0)")
    doc = strict_json(tmp_path / "o/results.json")
    assert doc["not_completed"] == {"afxtlos": [0]} and doc["runs"]["afxtlos"][0]["status"] == "timeout"


# ---------------------------------------------------------------- item 3: output directories

def test_run_into_a_reproduce_directory_is_refused_and_changes_nothing(rep):
    before = snapshot(rep)
    r = cli("run", "paper/straight-v1", "--out", rep, cwd=rep.parent)
    one_line(r, 2, "--out", "holds the output of `auvguide reproduce straight`", "--force")
    assert snapshot(rep) == before
    assert [p.name for p in rep.parent.iterdir() if p.name.startswith(".")] == []


def test_plot_never_overwrites_the_reproduced_figures(rep, tmp_path):
    before = {k: v for k, v in snapshot(rep).items() if "/" not in k}
    r = cli("plot", rep, "--seed", "1", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    after = snapshot(rep)
    assert {k: v for k, v in after.items() if "/" not in k and k != "figures-seed1"} == before
    assert (rep / "figures-seed1" / "straight_errors.png").stat().st_size > 10_000
    assert json.loads((rep / "figures-seed1" / "auvguide-manifest.json").read_text())["command"] == "plot"
    # a second plot of the same seed replaces its own figures; no seed 7 traces: exit 2, nothing written
    assert cli("plot", rep, "--seed", "1", cwd=tmp_path).returncode == 0
    r = cli("plot", rep, "--seed", "7", cwd=tmp_path)
    one_line(r, 2, "no traces for seed 7")
    assert not (rep / "figures-seed7").exists()


def test_rerun_replaces_its_own_output_whole_and_keeps_user_files(tmp_path, short):
    out = tmp_path / "o"
    assert cli("run", short, "--seed", "0", "--no-figures", "--out", out, cwd=tmp_path).returncode == 0
    assert (out / "traces" / "afxtlos_seed0.parquet").is_file()
    (out / "traces" / "mine.txt").write_text("my notes")
    (out / "notes.md").write_text("mine")
    r = cli("run", short, "--guidance", "los", "--seed", "1", "--no-traces", "--no-figures", "--out", out, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (out / "traces").iterdir()) == ["mine.txt"]  # the old trace is gone, mine kept
    assert (out / "notes.md").read_text() == "mine"
    m = strict_json(out / "metrics.json")
    assert m["law"] == "los" and m["seed"] == 1 and m["traces"] is False
    manifest = json.loads((out / "auvguide-manifest.json").read_text())
    assert manifest["command"] == "run" and "metrics.json" in manifest["files"]
    assert "notes.md" not in manifest["files"]


def test_non_empty_foreign_directory_needs_force(tmp_path, short):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    r = cli("run", short, "--no-figures", "--out", out, cwd=tmp_path)
    one_line(r, 2, "--out", "is not empty and was not made by `auvguide run`", "--force")
    assert snapshot(out) == {"thesis.tex": snapshot(out)["thesis.tex"]}
    r = cli("run", short, "--no-figures", "--force", "--out", out, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (out / "thesis.tex").read_text() == "precious" and (out / "metrics.json").is_file()


def test_out_naming_a_file_fails_before_the_run(tmp_path):
    f = tmp_path / "results.txt"
    f.write_text("keep")
    r = cli("run", "paper/straight-v1", "--out", f, cwd=tmp_path)
    one_line(r, 2, "--out", "exists and is not a directory")
    assert f.read_text() == "keep" and sorted(p.name for p in tmp_path.iterdir()) == ["results.txt"]
    r = cli("reproduce", "curved", "--seeds", "20", "--out", f, cwd=tmp_path)
    one_line(r, 2, "--out", "exists and is not a directory")


@pytest.mark.parametrize("cmd", [["run", "paper/straight-v1"], ["reproduce", "straight"]])
def test_impossible_output_paths_give_one_line(tmp_path, cmd):
    for bad in ("/proc/auvguide-test/out", str(tmp_path / "f.txt" / "sub")):
        (tmp_path / "f.txt").write_text("x")
        r = cli(*cmd, "--out", bad, cwd=tmp_path)
        one_line(r, 2, "--out", "cannot write")


# ---------------------------------------------------------------- item 4: formats

def test_results_are_strict_json_with_seeds_and_tables_render(rep):
    doc = strict_json(rep / "results.json")
    assert doc["seeds"] == 2 and doc["seed_values"] == [0, 1]
    for label in ("afxtlos", "alos"):
        assert [row["seed"] for row in doc["runs"][label]] == [0, 1]
        assert all(row["status"] == "completed" for row in doc["runs"][label])
    # AFxTLOS misses no waypoint: its t_first_miss_s is null (NaN in memory), never a bare NaN in the file;
    # ALOS misses waypoint 2 of the straight path: a number
    assert doc["runs"]["afxtlos"][0]["t_first_miss_s"] is None
    assert 20 < doc["runs"]["alos"][0]["t_first_miss_s"] < 40
    assert "NaN" not in (rep / "results.json").read_text()
    manifest = strict_json(rep / "auvguide-manifest.json")
    assert "traces/afxtlos_seed1.parquet" in manifest["files"]
    md = (rep / "results.md").read_text()
    tables = markdown_tables(md)
    rows = pipe_rows(md)
    assert len(tables) >= 2
    assert sum(1 + len(body) for _, body in tables) + len(tables) == len(rows)  # every '|' line is in a table
    for head, body in tables:
        assert all(len(row) == len(head) for row in body), head
    main_head = tables[0][0]
    assert r"max |y_e| (m)" in main_head and len(main_head) == 14
    assert [row[0] for row in tables[0][1]] == ["`afxtlos`", "`alos`"]


def test_metrics_json_is_strict(tmp_path, short):
    assert cli("run", short, "--no-figures", "--no-traces", "--out", "o", cwd=tmp_path).returncode == 0
    m = strict_json(tmp_path / "o/metrics.json")
    assert m["metrics"]["t_first_miss_s"] is None  # no miss: null, not NaN


def test_list_into_a_closed_pipe_has_no_traceback(tmp_path):
    p = subprocess.run(["bash", "-o", "pipefail", "-c", f"{sys.executable} -m auvguide list | head -1"],
                       cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=120)
    assert p.stdout == "guidance laws:\n"
    assert p.stderr == "" and p.returncode == 141


# ---------------------------------------------------------------- item 5: honest summaries

def test_one_seed_table_gives_n_and_no_zero_spread():
    from auvguide.scenarios.reproduce import results_markdown, summarise

    row = {"completed": 1.0, "n_missed_waypoints": 0.0, "rmse_cross_track_m": 0.36, "rmse_vertical_track_m": 0.52,
           "rmse_beta_deg": 3.4, "rmse_alpha_deg": 3.5, "t_first_miss_s": math.nan}
    one = summarise({"afxtlos": [row]})
    assert one["afxtlos"]["rmse_cross_track_m"]["n"] == 1 and math.isnan(one["afxtlos"]["rmse_cross_track_m"]["std"])
    md = results_markdown("straight", "paper/straight-v1", 1, one, 1.0, "auvguide reproduce straight")
    assert "±" not in markdown_tables(md)[0][1][0][3] and "0.36 (n = 1)" in md
    assert "n = 1" in md.splitlines()[3]
    two = summarise({"afxtlos": [row, {**row, "rmse_cross_track_m": 0.40}]})
    md2 = results_markdown("straight", "paper/straight-v1", 2, two, 1.0, "c")
    assert "0.38 ± 0.03" in md2 and "(n = 2)" not in md2


def test_missed_waypoint_is_said_not_completed_100(tmp_path):
    r = cli("run", "paper/straight-v1", "--guidance", "alos", "--no-figures", "--no-traces", "--out", "o", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "missed 1 waypoint(s), the first at t = 26" in r.stdout and "100 %" not in r.stdout


def test_reproduce_console_counts_runs_and_time_includes_everything(rep):
    md = (rep / "results.md").read_text()
    assert "(runs, traces and figures)" in md
    # the field shown in results.md is the whole command's work up to the files; here it must at least
    # cover the two laws' runs plus the six figures (each well above a millisecond)
    doc = strict_json(rep / "results.json")
    assert doc["wall_time_s"] > 0.05


def test_wall_time_counts_figures_and_traces(tmp_path):
    import time

    from auvguide.scenarios.reproduce import reproduce

    t0 = time.perf_counter()
    doc = reproduce("straight", tmp_path / "o", seeds=1, laws=["los"], progress=False)
    elapsed = time.perf_counter() - t0
    assert elapsed * 0.9 <= doc["wall_time_s"] <= elapsed


# ---------------------------------------------------------------- item 7: scenario details

@pytest.mark.parametrize("args,needles", [
    (["run", "paper/straight-v1", "--set", "autopilot.rate_hz=7"], ["autopilot.rate_hz", "whole number"]),
    (["run", "empty.toml"], ["path: missing"]),
    (["reproduce", "curved", "--only"], ["--only", "--guidance"]),
    (["reproduce", "straight", "--seeds", "0"], ["--seeds", ">= 1"]),
    (["reproduce", "straight", "--guidance", "nope"], ["--guidance", "unknown guidance law 'nope'"]),
    (["run", "paper/straight-v1", "--guidance", "nope"], ["unknown", "nope"]),
    (["run", "paper/straight-v1", "--set", "guidance.kk=2"], ["guidance.alos.kk", "unknown key"]),
    (["run", "paper/straight-v1", "--set", "noequals"], ["--set", "KEY=VALUE"]),
])
def test_bad_input_one_line_exit_2_nothing_written(tmp_path, args, needles):
    (tmp_path / "empty.toml").write_text("")
    r = cli(*args, "--out", "o", cwd=tmp_path)
    one_line(r, 2, *needles)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty.toml"]


def test_example_config_documents_the_speed_the_loop_holds(tmp_path):
    r = cli("example-config", cwd=tmp_path)
    line = [l for l in r.stdout.splitlines() if l.startswith("u_d_m_s")][0]
    assert "|[u v w]|" in line and "surge" in line  # says it is not the surge u alone


# ---------------------------------------------------------------- item 9: traces can be skipped

def test_no_traces_and_no_figures(tmp_path):
    r = cli("reproduce", "straight", "--only", "--guidance", "afxtlos", "--no-traces", "--no-figures",
            "--no-progress", "--out", "o", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in (tmp_path / "o").iterdir())
    assert names == ["auvguide-manifest.json", "results.json", "results.md", "waypoints.csv"]
    doc = strict_json(tmp_path / "o/results.json")
    assert doc["traces"] is False and doc["figures"] is False
