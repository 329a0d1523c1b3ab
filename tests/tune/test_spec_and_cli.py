"""Tune spec validation, the pure pieces (Pareto helpers, objectives) and the CLI's word: exit codes,
one-line errors before any work, refusal of directories it did not make, the example that runs as it is."""

from __future__ import annotations

import csv
import math

import pytest

from auvguide.core.errors import ConfigError
from auvguide.tune.report import dominates, non_dominated
from auvguide.tune.spec import EXAMPLE_SPEC, TuneSpec, load_spec, parse_spec
from auvguide.tune.worker import aggregate, objective_values
from tests.tune.conftest import cli, write_spec


def test_example_spec_parses_with_the_documented_budget(tmp_path):
    p = tmp_path / "ex.toml"
    p.write_text(EXAMPLE_SPEC)
    spec = load_spec(p)
    assert isinstance(spec, TuneSpec)
    assert spec.laws == ("afxtlos",) and spec.runs_per_trial == 20 and spec.trials == 200
    assert {"paper/straight-v1", "paper/curved-v1", "tune/lawnmower-v1"} <= set(spec.scenarios)
    assert [d.name for d in spec.space["afxtlos"]] == ["Delta_h,Delta_v", "gamma_h,gamma_v", "k1", "k2", "mu"]
    assert spec.identity() == load_spec(p).identity()


@pytest.mark.parametrize("body,key", [
    ('[tune]\nlaws = ["nope"]\nscenarios = ["paper/straight-v1"]\n', "tune.laws"),
    ('[tune]\nlaws = ["alos"]\nscenarios = ["no/such-v1"]\n', "tune.scenarios"),
    ('[tune]\nlaws = ["alos"]\nscenarios = ["paper/straight-v1"]\nseeds = 0\n', "tune.seeds"),
    ('[tune]\nlaws = ["alos"]\nscenarios = ["paper/straight-v1"]\nbogus = 1\n', "tune.bogus"),
    ('[tune]\nlaws = ["alos"]\nscenarios = ["paper/straight-v1"]\nobjectives = ["fin_activity_rad", "track_rmse_m"]\n',
     "tune.objectives"),
    ('[tune]\nlaws = ["alos"]\nscenarios = ["paper/straight-v1"]\nsampler = "grid"\n', "tune.sampler"),
    ('[tune]\nlaws = ["alos"]\nscenarios = ["paper/straight-v1"]\n[tune.space.alos]\nk1 = {low = 1, high = 2}\n',
     "tune.space.alos.k1"),
    ('[tune]\nlaws = ["alos"]\nscenarios = ["paper/straight-v1"]\n[tune.space.alos]\nDelta_h = {low = 2, high = 1}\n',
     "tune.space.alos.Delta_h"),
    ('[tune]\nlaws = ["alos"]\nscenarios = ["paper/straight-v1"]\n[tune.space.alos]\nDelta_h = {low = -5, high = 10}\n',
     "tune.space.alos"),
    ('[tune]\nlaws = ["alos"]\nscenarios = ["paper/straight-v1"]\n[tune.space.ilos]\nDelta_h = {low = 1, high = 10}\n',
     "tune.space.ilos"),
])
def test_bad_specs_name_the_key(tmp_path, body, key):
    import tomllib

    with pytest.raises(ConfigError) as e:
        parse_spec(tomllib.loads(body), tmp_path)
    assert e.value.field == key or str(e.value).startswith(key)


def test_pareto_helpers():
    assert dominates((1, 1), (1, 2)) and not dominates((1, 2), (1, 2)) and not dominates((0, 3), (1, 2))
    pts = [(1, 5), (2, 2), (5, 1), (3, 3), (2, 2.5)]
    assert non_dominated(pts) == [0, 1, 2]


def test_objectives_and_validity():
    run = {"completed": 1.0, "diverged": 0.0, "n_missed_waypoints": 0.0, "rmse_cross_track_m": 3.0,
           "rmse_vertical_track_m": 4.0, "fin_activity_delta_r_rad": 1.5, "fin_activity_delta_s_rad": 0.5,
           "rms_rate_psi_d_rad_s": 0.3, "rms_rate_theta_d_rad_s": 0.4, "t_saturated_delta_r_s": 2.0,
           "t_saturated_delta_s_s": 1.0, "energy_shaft_J": 100.0, "energy_propulsive_J": 50.0}
    v = objective_values(run)
    assert v["track_rmse_m"] == 5.0 and v["fin_activity_rad"] == 2.0 and v["command_rate_rms_rad_s"] == pytest.approx(0.5)
    assert v["t_saturated_s"] == 3.0
    other = {**run, "rmse_cross_track_m": 6.0, "rmse_vertical_track_m": 8.0, "energy_shaft_J": 300.0}
    means, reason = aggregate([run, other], ("track_rmse_m", "energy_shaft_J"))
    assert reason is None and means == [7.5, 200.0]
    means, reason = aggregate([run, {**other, "completed": 0.0}], ("track_rmse_m", "energy_shaft_J"))
    assert means == [7.5, 200.0] and "1 did not complete" in reason
    means, reason = aggregate([run, {"error": "ConfigError: x"}], ("track_rmse_m", "energy_shaft_J"))
    assert means is None and "1 of 2 runs failed" in reason


def test_cli_errors_are_one_line_exit_2_before_any_work(tmp_path):
    spec = write_spec(tmp_path / "s.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text('[tune]\nlaws = ["alos"]\nscenarios = ["paper/straight-v1"]\nseeds = -1\n')
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "keep.txt").write_text("not a tune")
    cases = [
        (["tune", str(bad), "--out", str(tmp_path / "o1")], "tune.seeds"),
        (["tune", str(spec)], "out"),
        (["tune", str(spec), "--out", str(tmp_path / "o2"), "--trials", "0"], "trials"),
        (["tune", str(spec), "--out", str(foreign)], "out"),
        (["tune", str(spec), "--out", str(tmp_path / "o3"), "--resume"], "resume"),
        (["tune", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o4")], "spec"),
    ]
    for args, key in cases:
        r = cli(*args, timeout=120)
        assert r.returncode == 2, (args, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and key in lines[0] and "Traceback" not in r.stderr, (args, r.stderr)
    assert sorted(p.name for p in foreign.iterdir()) == ["keep.txt"]
    for d in ("o1", "o2", "o3", "o4"):
        assert not (tmp_path / d).exists(), d


def test_example_runs_as_printed(tmp_path):
    """``auvguide tune --example`` is a complete spec: run unchanged (with a two-trial budget)."""
    r = cli("tune", "--example")
    assert r.returncode == 0 and r.stdout == EXAMPLE_SPEC
    ex = tmp_path / "example.toml"
    ex.write_text(r.stdout)
    out = tmp_path / "out"
    r = cli("tune", str(ex), "--out", str(out), "--trials", "2", "--quiet")
    assert r.returncode == 0, r.stderr
    for name in ("pareto.csv", "trials.csv", "paper.csv", "compromise.csv", "heldout.csv", "report.md",
                 "front_fin_activity_rad.png", "front_energy_shaft_J.png", "trials.jsonl", "tune.json"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    rows = list(csv.DictReader((out / "trials.csv").open()))
    assert len(rows) == 2 and {r["law"] for r in rows} == {"afxtlos"}
    pareto = list(csv.DictReader((out / "pareto.csv").open()))
    assert 1 <= len(pareto) <= 2
    assert list(pareto[0])[:2] == ["law", "trial"]
    assert {"Delta_h", "Delta_v", "gamma_h", "gamma_v", "k1", "k2", "mu", "track_rmse_m", "fin_activity_rad",
            "energy_shaft_J"} <= set(pareto[0])
    for row in pareto:  # shared gains take one value
        assert row["Delta_h"] == row["Delta_v"] and row["gamma_h"] == row["gamma_v"]
        assert all(math.isfinite(float(row[o])) and float(row[o]) > 0 for o in ("track_rmse_m", "energy_shaft_J"))
    paper = list(csv.DictReader((out / "paper.csv").open()))
    assert float(paper[0]["k1"]) == 1.0 and float(paper[0]["Delta_h"]) == 20.0 and paper[0]["valid"] == "True"
    # the same directory again without --resume is refused; with --resume and the same budget nothing is re-run
    r = cli("tune", str(ex), "--out", str(out), "--trials", "2")
    assert r.returncode == 2 and "--resume" in r.stderr
    r = cli("tune", str(ex), "--out", str(out), "--trials", "2", "--resume", "--no-figures")
    assert r.returncode == 0 and "afxtlos: 2 trials finished (0 evaluated now" in r.stdout, r.stdout + r.stderr
