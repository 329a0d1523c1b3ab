"""``auvguide.scenarios.field.nav_metrics`` on a hand-made mission log with known answers: the three
metrics of the navigation-filter table (docs/field.md) and the diagnostics of where the excursion is
made (time of the peak, of the next leg, of the end of the hold; rudder-limit fraction)."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from auvguide.scenarios.field import NAV_DETAIL_KEYS, nav_metrics

DT = 0.2
T = np.round(np.arange(0, 501) * DT, 1)  # 0 .. 100 s
T_JUMP, T_SWITCH = 40.0, 60.0


def _write_run(d):
    leg = np.where(T < T_SWITCH, 0, 1)
    # beta_hat: 0.1 rad, then after the jump a triangle of -0.25 rad peaking at t = 70 s
    beta = 0.1 - 0.25 * np.maximum(0.0, 1.0 - np.abs(T - 70.0) / 10.0) * (T >= T_JUMP)
    y_nav = np.where(leg == 0, np.where(T < 50.0, 1.0, 4.0), 2.0)  # a 3 m step at 50 s on leg 0
    unrel = (T >= T_JUMP) & (T < 55.0)
    sat = (T >= 45.0) & (T < 57.0)
    cyc = pd.DataFrame({"tick": np.arange(len(T)), "t": T, "state": "active", "k_active": leg, "beta_hat": beta,
                        "y_e": y_nav, "z_e": 0.0, "nav_reliable": (~unrel).astype(int), "sat_h": sat.astype(int),
                        "gps_fix": ""})
    b = d / "backseat"
    b.mkdir(parents=True)
    cyc.to_csv(b / "cycles.csv", index=False)
    # legs: north from (0, 0) to (100, 0), then west to (100, -100)
    (b / "meta.json").write_text(json.dumps({"waypoints_ned": [[0, 0, 0], [100, 0, 0], [100, -100, 0]]}))
    (b / "events.jsonl").write_text("")
    # truth: 2 m right of leg 0 (y = 2), 3 m off leg 1 (x = 103: y_e = x - 100 on a westward leg)
    x = np.where(leg == 0, 1.5 * T, 103.0)
    y = np.where(leg == 0, 2.0, -1.5 * (T - T_SWITCH))
    f = d / "frontseat"
    f.mkdir()
    pd.DataFrame({"t": T, "x": x, "y": y, "z": 0.5}).to_csv(f / "frontseat.csv", index=False)
    (f / "frontseat_events.jsonl").write_text(
        json.dumps({"t": T_JUMP, "event": "gps_fix", "dr_error": [3.0, 4.0], "jump": [0.0, 8.0]}) + "\n")


def test_nav_metrics_known_answers(tmp_path):
    _write_run(tmp_path)
    m = nav_metrics(tmp_path)
    assert set(NAV_DETAIL_KEYS) <= set(m)
    assert m["t_jump_s"] == T_JUMP and m["dr_error_at_fix_m"] == 5.0 and m["jump_m"] == 8.0
    # peak |beta_hat - beta_hat(t_jump)| = 0.25 rad, 30 s after the jump
    assert m["beta_hat_excursion_deg"] == pytest.approx(math.degrees(0.25), abs=1e-12)
    assert m["t_peak_excursion_s"] == pytest.approx(30.0, abs=1e-9)
    # window [40, 70] s: 100 samples 2 m off leg 0, 51 samples 3 m off leg 1 (true); nav 1, 4, 2 m
    assert m["error_after_jump_m"] == pytest.approx((100 * 2.0 + 51 * 3.0) / 151, abs=1e-12)
    assert m["nav_error_after_jump_m"] == pytest.approx((50 * 1.0 + 50 * 4.0 + 51 * 2.0) / 151, abs=1e-12)
    # whole mission: 300 samples on leg 0 (2 m), 201 on leg 1 (3 m)
    assert m["mean_cross_track_m"] == pytest.approx((300 * 2.0 + 201 * 3.0) / 501, abs=1e-12)
    # the 3 m step of y_e on leg 0 counts, the change at the switch of legs does not
    assert m["peak_nav_y_e_step_m"] == pytest.approx(3.0, abs=1e-12)
    assert m["t_next_leg_s"] == pytest.approx(20.0, abs=1e-9)
    assert m["t_hold_end_s"] == pytest.approx(54.8 - T_JUMP, abs=1e-9)
    assert m["rudder_limit_fraction_after_jump"] == pytest.approx(60 / 151, abs=1e-12)
    assert m["unreliable_fraction"] == pytest.approx(75 / 501, abs=1e-12)
    assert m["after_jump_s"] == pytest.approx(60.0, abs=1e-9)


def test_nav_metrics_without_a_jump_are_nan(tmp_path):
    _write_run(tmp_path)
    (tmp_path / "frontseat" / "frontseat_events.jsonl").write_text("")
    m = nav_metrics(tmp_path)
    assert math.isnan(m["beta_hat_excursion_deg"]) and math.isnan(m["error_after_jump_m"])
    assert m["mean_cross_track_m"] == pytest.approx((300 * 2.0 + 201 * 3.0) / 501, abs=1e-12)
