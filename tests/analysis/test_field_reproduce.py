"""``reproduce_field``: the field protocol in simulation, end to end (real frontseat-sim and backseat
processes over sockets on 127.0.0.1, lockstep), one day and the three laws of the paper."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from auvguide.analysis.backseat_logs import load_run
from auvguide.scenarios.field import (
    DAYS,
    KIND,
    PAPER_FIELD,
    reproduce_field,
    run_seed,
)
from auvguide.core.errors import ConfigError

LAWS = ("alos", "afxtlos", "tvld-afxtlos")


@pytest.fixture(scope="module")
def day1(tmp_path_factory):
    out = tmp_path_factory.mktemp("field") / "out"
    doc = reproduce_field(out, days=("day1",), runs=1, laws=LAWS, mode="omp", progress=False)
    return out, doc


@pytest.mark.slow
def test_every_mission_completes_and_the_files_are_written(day1):
    out, doc = day1
    assert doc["kind"] == KIND and doc["all_completed"] is True
    assert doc["n_missions"] == doc["n_completed"] == 3
    assert [(r["day"], r["law"], r["status"], r["returncode"]) for r in doc["runs_detail"]] == [
        ("day1", law, "completed", 0) for law in LAWS]
    assert json.loads((out / "field_results.json").read_text()) == doc
    md = (out / "field_results.md").read_text()
    assert "simulation of the field protocol" in md and "not field data" in md
    assert "4.49" in md and "1.96" in md and "2.68" in md  # the paper's Day 1 numbers beside ours
    for name in ("horizontal", "depth", "crab_alpha", "crab_beta"):
        png = out / f"field_day1_{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    assert sorted(doc["figures"]) == sorted(f"field_day1_{n}.png" for n in ("horizontal", "depth", "crab_alpha", "crab_beta"))
    assert not list(out.parent.glob(".out.tmp-*"))  # staged output moved into place


@pytest.mark.slow
def test_logs_are_kept_and_each_mission_is_the_field_mission(day1):
    out, doc = day1
    for law in LAWS:
        d = out / "logs" / "day1" / law / "run0"
        run = load_run(d / "backseat")
        assert run.meta["law"] == law and run.meta["mode"] == "omp" and run.meta["lockstep"] is True
        assert run.events_of("completed") and not run.events_of("watchdog")
        assert set(run.active["k_active"].astype(int)) == {0, 1, 2}
        assert run.active["z"].max() > 1.8  # went to the 2 m waypoints
        assert (d / "frontseat" / "frontseat.csv").exists()
        ev = [json.loads(l) for l in (d / "frontseat" / "frontseat_events.jsonl").read_text().splitlines()]
        port = int((d / "port").read_text())  # a free port picked by the frontseat (127.0.0.1:0)
        assert port > 0 and run.meta["port"] == f"socket://127.0.0.1:{port}"
        # Day 1 faults reached the frontseat with the run's seed: drift removed and a jump at the surfacing fix
        rec = next(r for r in doc["runs_detail"] if r["law"] == law)
        assert rec["seed"] == run_seed(0, 0) and f"seed={rec['seed']}" in rec["faults"]
        fix = next(e for e in ev if e["event"] == "gps_fix")
        assert np.hypot(*fix["dr_error"]) > 1.0
        assert np.hypot(*fix["jump"]) == pytest.approx(DAYS["day1"].gps_jump_m)
        assert rec["metrics"]["lines_rejected"] > 0 and rec["metrics"]["lines_dropped"] > 0


@pytest.mark.slow
def test_numbers_are_finite_and_consistent(day1):
    _, doc = day1
    s = doc["summary"]["day1"]
    for law in LAWS:
        assert s[law]["completed"] == s[law]["runs"] == 1
        for m in ("mae_y_e_m", "mae_z_e_m", "rmse_y_e_m", "rmse_z_e_m", "mae_y_e_all_legs_m", "true_mae_y_e_m",
                  "true_mae_z_e_m", "mean_alpha_hat_deg", "mean_alpha_deg", "rmse_alpha_hat_deg",
                  "mean_beta_hat_deg", "mean_beta_deg", "rmse_beta_hat_deg", "t_complete_s"):
            v = s[law][m]["mean"]
            assert v is not None and math.isfinite(v), (law, m)
        assert 0 < s[law]["mae_y_e_m"]["mean"] <= s[law]["rmse_y_e_m"]["mean"]
        assert 0 <= s[law]["mae_z_e_m"]["mean"] <= s[law]["rmse_z_e_m"]["mean"]
        rec = next(r for r in doc["runs_detail"] if r["law"] == law)["metrics"]
        # Day 1 counts legs 0 and 1 only (the surfacing leg is excluded, as in the paper)
        n01 = rec["per_leg"]["0"]["n"] + rec["per_leg"]["1"]["n"]
        assert rec["n_counted"] == n01 < rec["n_active"]
        w = np.array([rec["per_leg"][k]["n"] for k in "01"])
        mae = np.array([rec["per_leg"][k]["mae_y_e"] for k in "01"])
        assert rec["mae_y_e_m"] == pytest.approx(float((w * mae).sum() / w.sum()))
    for law in ("afxtlos", "tvld-afxtlos"):
        red = doc["reductions_vs_alos"]["day1"][law]["mae_y_e_m"]
        assert red == pytest.approx(100 * (1 - s[law]["mae_y_e_m"]["mean"] / s["alos"]["mae_y_e_m"]["mean"]))
    # the paper's aggregate 56.35 % is its own Day 1 horizontal AFxTLOS vs ALOS
    assert doc["paper_reductions_vs_alos"]["day1"]["afxtlos"]["mae_y_e_m"] == pytest.approx(56.35, abs=0.01)
    assert doc["paper_reductions_vs_alos"]["day1"]["tvld-afxtlos"]["mae_z_e_m"] == pytest.approx(27.59, abs=0.01)
    assert doc["paper"]["day1"]["alos"]["mae_y_e_m"] == PAPER_FIELD["day1"]["alos"]["mae_y_e_m"]


def test_bad_arguments_are_rejected_before_anything_runs(tmp_path):
    with pytest.raises(ConfigError):
        reproduce_field(tmp_path / "a", days=("day3",))
    with pytest.raises(ConfigError):
        reproduce_field(tmp_path / "b", runs=0)
    with pytest.raises(ConfigError):
        reproduce_field(tmp_path / "c", mode="xyz")
    with pytest.raises(ConfigError, match="no-such-law"):
        reproduce_field(tmp_path / "d", laws=("no-such-law",))
    assert not any(tmp_path.iterdir())


def test_day_profiles_fault_specs_are_seeded():
    spec, dr_dir = DAYS["day1"].fault_spec(7)
    assert "seed=7" in spec and "gps_jump=8" in spec and 0 <= dr_dir < 360
    assert DAYS["day1"].fault_spec(7) == (spec, dr_dir)  # same seed, same faults
    assert DAYS["day1"].fault_spec(8)[1] != dr_dir
    assert "gps_jump=0" in DAYS["day2"].fault_spec(7)[0]
    assert DAYS["day1"].legs == (0, 1) and DAYS["day2"].legs == (0, 1, 2)
    assert DAYS["day1"].current_mps > DAYS["day2"].current_mps
