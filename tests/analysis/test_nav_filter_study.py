"""The navigation-filter comparison end to end (real frontseat-sim with sensor models and real backseat
processes over 127.0.0.1, lockstep): one law, one seed, off and on; the key layout of field_results.json."""

from __future__ import annotations

import json
import math

import pytest

from auvguide.analysis.backseat_logs import load_run
from auvguide.scenarios.field import NAV_KEYS, nav_filter_study, reproduce_field
from auvguide.core.errors import ConfigError


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("navstudy")
    nav, detail, records = nav_filter_study(tmp, laws=("afxtlos",), runs=1, mode="omp", jobs=2)
    return tmp, nav, detail, records


@pytest.mark.slow
def test_layout_and_both_settings_fly(study):
    tmp, nav, detail, records = study
    assert set(nav) == {"afxtlos"}
    assert set(nav["afxtlos"]) == set(NAV_KEYS)
    for key in NAV_KEYS:
        assert set(nav["afxtlos"][key]) == {"off", "on"}
        assert all(math.isfinite(v) for v in nav["afxtlos"][key].values())
    assert sorted((r["setting"], r["status"]) for r in records) == [("off", "completed"), ("on", "completed")]
    assert detail["afxtlos"]["completed"] == {"off": 1, "on": 1}


@pytest.mark.slow
def test_the_settings_are_what_they_say(study):
    tmp, nav, detail, records = study
    on = load_run(tmp / "logs" / "nav_filter" / "on" / "afxtlos" / "run0" / "backseat")
    off = load_run(tmp / "logs" / "nav_filter" / "off" / "afxtlos" / "run0" / "backseat")
    # on: the filter ran (its columns are filled, fixes accepted at the surface) and held the estimate at times
    a = on.active
    assert a["nav_reliable"].notna().all() and (a["nav_reliable"] == 0).any() and (a["nav_reliable"] == 1).any()
    assert (on.cycles["gps_fix"] == "accepted").sum() > 10
    held = a[(a["nav_reliable"].shift(1) == 0)]
    prev = a["beta_hat"].shift(1)
    assert len(held) > 50 and (a.loc[held.index, "beta_hat"] == prev.loc[held.index]).all()  # held exactly
    # the guidance saw the filtered position, not the frontseat's
    assert (a["x"] - a["x_raw"]).abs().max() > 0.5
    # off: no filter columns; the closing surface leg (5 waypoints) in both
    assert off.active["nav_reliable"].isna().all()
    assert len(on.meta["waypoints_ned"]) == len(off.meta["waypoints_ned"]) == 5
    # both faced the Day 1 surfacing jump with the sensor models
    for r in records:
        assert "--sensors" in r["frontseat_cmd"] and r["nav_metrics"]["jump_m"] == pytest.approx(8.0)
        assert r["nav_metrics"]["after_jump_s"] > 30.0


def test_reproduce_field_checks_nav_filter_first(tmp_path):
    with pytest.raises(ConfigError, match="nav_filter"):
        reproduce_field(tmp_path / "o", days=("day1",), nav_filter="maybe")
    with pytest.raises(ConfigError, match="nav_runs"):
        reproduce_field(tmp_path / "o", days=("day1",), nav_filter="on", nav_runs=0)
    assert not (tmp_path / "o").exists()
