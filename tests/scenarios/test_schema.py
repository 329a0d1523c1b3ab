"""Scenario files: strict validation with one clear error naming the field."""

import math
import tomllib

import pytest

from auvguide.core.errors import ConfigError
from auvguide.scenarios.catalogue import catalogue_document, load_scenario, scenario_ids
from auvguide.scenarios.runner import apply_overrides, prepare_case, scenario_to_doc
from auvguide.scenarios.schema import example_toml, parse_scenario


def doc(**sections):
    d = {"laws": ["alos"], "path": {"waypoints_ned_m": [[0, 0, 0], [50, 0, 5], [100, 20, 5]]}}
    d.update(sections)
    return d


def test_catalogue_has_the_paper_scenarios():
    assert {"paper/straight-v1", "paper/curved-v1"} <= set(scenario_ids())
    s = load_scenario("paper/straight-v1")
    assert s.path.waypoints_ned_m[1] == (-5.0, 50.0, 2.5) and len(s.path.waypoints_ned_m) == 7
    assert s.switching.radius_m == 4.0 and s.sim.guidance_rate_hz == 10.0
    assert s.laws == ("alos", "afxtlos", "tvld-afxtlos")


@pytest.mark.parametrize(
    "bad, field",
    [
        ({"switching": {"radius": 4}}, "switching.radius"),
        ({"switching": {"radius_ft": 4}}, "switching.radius_ft"),
        ({"switching": {"radius_m": -1}}, "switching.radius_m"),
        ({"path": {"waypoints_ned_m": [[0, 0, 0]]}}, "path.waypoints_ned_m"),
        ({"path": {"waypoints_ned_m": [[0, 0], [1, 1]]}}, "path.waypoints_ned_m[0]"),
        ({"autopilot": {"pitch": {"kp": "fast"}}}, "autopilot.pitch.kp"),
        ({"current": {"kind": "tsunami"}}, "current.kind"),
        ({"sim": {"h_s": 0.0}}, "sim.h_s"),
        ({"sim": {"guidance_rate_hz": 3.0}}, "sim.guidance_rate_hz"),
        ({"colour": "red"}, "colour"),
        ({"laws": ["alos", "nope"]}, "laws"),
        ({"guidance": {"nope": {}}}, "guidance.nope"),
    ],
)
def test_bad_scenarios_name_the_field(bad, field):
    with pytest.raises(ConfigError) as exc:
        parse_scenario(doc(**bad))
    assert exc.value.field == field


def test_wrong_unit_gets_a_hint():
    with pytest.raises(ConfigError, match="wrong unit; use 'radius_m'"):
        parse_scenario(doc(switching={"radius_ft": 4}))


def test_unknown_law_parameter_is_rejected_at_prepare():
    with pytest.raises(ConfigError) as exc:
        prepare_case(doc(guidance={"alos": {"k1": 2.0}}), "alos")
    assert exc.value.field == "guidance.alos.k1"


def test_law_parameters_in_degrees_are_converted():
    case = prepare_case(doc(guidance={"alos": {"M_theta_deg": 10.0}}), "alos")
    assert case.law_params.M_theta == pytest.approx(math.radians(10.0))


def test_example_config_is_complete_and_valid():
    text = example_toml()
    data = tomllib.loads(text)
    s = parse_scenario(data)
    assert s.id == "custom/example-v1"
    # every section of the schema appears with its documented keys
    for key in ("radius_m", "h_s", "guidance_rate_hz", "direction_deg", "fin_limit_deg", "initial_heading"):
        assert f"{key} =" in text
    assert prepare_case(data, "afxtlos").law_params.k1 == 1.0


def test_overrides_are_dotted_keys_and_guidance_means_the_run_law():
    base = scenario_to_doc(load_scenario("paper/straight-v1"))
    d = apply_overrides(base, "afxtlos", {"switching.radius_m": 8.0, "guidance.k1": 2.5, "autopilot.heading.kp": 3.0})
    s = parse_scenario(d)
    assert s.switching.radius_m == 8.0 and s.autopilot.heading.kp == 3.0
    assert s.guidance["afxtlos"]["k1"] == 2.5
    assert base["switching"]["radius_m"] == 4.0  # the input is not modified
    with pytest.raises(ConfigError):
        prepare_case("paper/straight-v1", "afxtlos", {"switching.radius_m": -3.0})


def test_scenario_round_trips_through_its_document():
    for sid in scenario_ids():
        s = load_scenario(sid)
        assert parse_scenario(scenario_to_doc(s)) == s
        assert parse_scenario(catalogue_document(sid)) == s


def test_curved_scenario_is_a_dubins_path_to_100_m():
    case = prepare_case("paper/curved-v1", "afxtlos")
    wp = case.waypoints
    assert wp[0].tolist() == [0.0, 0.0, 0.0]
    assert wp[-1] == pytest.approx([0.0, 0.0, 100.0], abs=1e-9)
    spacing = ((wp[1:] - wp[:-1]) ** 2).sum(axis=1) ** 0.5
    assert spacing.min() > 8.0  # above the R = 8 m of the ALOS rerun
