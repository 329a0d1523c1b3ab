"""The scenario key ``[navigation]``: parsed strictly, off by default, and `auvguide run` flies on it."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from auvguide.core.errors import ConfigError
from auvguide.navigation.simnav import NavSimConfig
from auvguide.scenarios.runner import case_metrics, prepare_case, scenario_to_doc, simulate_prepared
from auvguide.scenarios.schema import example_toml, parse_scenario
from auvguide.sim.result import SimulationResult
from tests.cli.helpers import SHORT_SCENARIO, cli, one_line

from auvguide._compat import tomllib

NAV_TABLE = """
[navigation]
enabled = true
sensors = "typical,gps.delay_s=0.3"
filter_params = "blend_s=10,sigma_gps=2.0"
gps_period_s = 0.5
first_fix_jump_m = [5.0, -3.0]
"""


def _doc(extra=""):
    return tomllib.loads(SHORT_SCENARIO + extra)


def test_navigation_table_builds_the_simulator_config():
    s = parse_scenario(_doc(NAV_TABLE))
    nav = s.navigation.to_config()
    assert isinstance(nav, NavSimConfig) and s.navigation.enabled
    assert nav.sensors.gps.delay_s == 0.3 and nav.filter.blend_s == 10.0 and nav.filter.sigma_gps == 2.0
    assert nav.gps_period_s == 0.5 and nav.first_fix_jump_m == (5.0, -3.0) and math.isinf(nav.seabed_depth_m)
    case = prepare_case(s, "los")
    assert case.plan.navigation == nav
    # round trip through the TOML-shaped dict; off by default (no [navigation] table)
    assert parse_scenario(scenario_to_doc(s)) == s
    off = prepare_case(parse_scenario(_doc()), "los")
    assert off.plan.navigation is None and not parse_scenario(_doc()).navigation.enabled
    # the generated example lists the table, disabled, and parses back
    text = example_toml()
    assert "[navigation]" in text and not parse_scenario(tomllib.loads(text)).navigation.enabled


@pytest.mark.parametrize("line, key", [
    ('sensors = "typical,dvl.noise_sd=0.1"', "navigation.sensors.dvl.noise_sd"),
    ('filter_params = "sigma_gpz=2"', "navigation.filter_params.sigma_gpz"),
    ('filter_params = "blend_s=-1"', "navigation.filter_params.blend_s"),
    ("gps_period_s = 0.0", "navigation.gps_period_s"),
    ("seabed_depth_m = -5.0", "navigation.seabed_depth_m"),
    ("first_fix_jump_m = [1.0]", "navigation.first_fix_jump_m"),
    ("filtre = true", "navigation.filtre"),
])
def test_bad_navigation_keys_are_named(line, key):
    with pytest.raises(ConfigError) as exc:
        parse_scenario(_doc("\n[navigation]\nenabled = true\n" + line + "\n"))
    assert exc.value.field == key, str(exc.value)


def test_seeded_runs_and_true_errors_in_the_metrics():
    case = prepare_case(parse_scenario(_doc(NAV_TABLE)), "afxtlos")
    a, b, c = (simulate_prepared(case, s) for s in (4, 4, 5))
    assert a == b and not np.array_equal(a["x_nav"], c["x_nav"])
    assert a.meta["navigation"]["sensor_seed"] == 4
    m = case_metrics(case, a)
    # the metrics are those of the true track: the same as computing them on the true errors
    ch = {k: a[k] for k in a.channels}
    for e in ("x_e", "y_e", "z_e"):
        ch[e] = a[e + "_true"]
    from auvguide.metrics import compute_metrics

    ref = compute_metrics(SimulationResult(ch, meta=a.meta, status=a.status, t_complete=a.t_complete),
                          n_waypoints=len(case.waypoints), waypoints=case.waypoints,
                          acceptance_radius=case.switching.R,
                          fin_limit=min(case.autopilot.heading.delta_max, case.autopilot.pitch.delta_max),
                          vehicle=case.vehicle)
    for k, v in ref.items():
        assert m[k] == v or (isinstance(v, float) and math.isnan(v) and math.isnan(m[k])), k
    d = np.hypot(a["x_nav"] - a["x"], a["y_nav"] - a["y"])
    assert m["nav_horizontal_error_mean_m"] == pytest.approx(d.mean()) and m["nav_fixes_accepted"] > 10


def test_auvguide_run_with_navigation(tmp_path):
    f = tmp_path / "nav.toml"
    f.write_text(SHORT_SCENARIO + NAV_TABLE)
    r = cli("run", f, "--seed", "2", "--no-figures", "--out", "o", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())
    text = json.dumps(m)
    assert "nav_horizontal_error_mean_m" in text and "nav_fixes_accepted" in text
    traces = list((tmp_path / "o" / "traces").glob("*.parquet"))
    assert len(traces) == 1
    tr = SimulationResult.load(traces[0])
    assert "x_nav" in tr and "y_e_true" in tr and tr.meta["navigation"]["sensor_seed"] == 2
    # a bad key: exit 2, one line naming it, nothing written
    g = tmp_path / "bad.toml"
    g.write_text(SHORT_SCENARIO + "\n[navigation]\nenabled = true\ngps_period_s = 0.25\n")
    r = cli("run", g, "--no-figures", "--out", "p", cwd=tmp_path)
    one_line(r, 2, "navigation.gps_period_s")
    assert not (tmp_path / "p").exists()
