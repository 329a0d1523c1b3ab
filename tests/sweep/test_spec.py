"""Sweep specs: expansion into runs, stable run ids, seeded random draws, strict validation."""

from __future__ import annotations

import numpy as np
import pytest

from auvguide.cli.main import main
from auvguide.core.errors import ConfigError
from auvguide.sweep import RandomRange, SweepSpec, load_spec, parse_spec, run_id
from tests.sweep.conftest import TASK


def test_grid_times_laws_times_seeds(sweep_files):
    _, spec = sweep_files
    s = load_spec(spec("""
        laws = ["alos", "afxtlos"]
        seeds = 3
        [sweep.grid]
        "guidance.k1" = [0.5, 1, 2]
        "guidance.Delta_h" = [10, 20]
        [sweep.fixed]
        "guidance.gamma_h" = 0.004
        """))
    runs = s.runs()
    assert len(runs) == 2 * 3 * 2 * 3
    assert len({r.run_id for r in runs}) == len(runs)
    assert s.seeds == (0, 1, 2)
    assert s.varied == ("guidance.k1", "guidance.Delta_h")
    first = runs[0]
    assert (first.law, dict(first.params), first.seed) == (
        "alos", {"guidance.k1": 0.5, "guidance.Delta_h": 10.0, "guidance.gamma_h": 0.004}, 0)
    assert isinstance(s.scenario, dict) and s.scenario["synthetic"]["steps"] == 60


def test_run_id_depends_on_law_params_seed_only():
    a = run_id("afxtlos", {"guidance.k1": 1, "guidance.mu": 2.5}, 3)
    assert a == run_id("afxtlos", {"guidance.mu": 2.5, "guidance.k1": 1.0}, 3)  # order and int/float
    assert len(a) == 16 and int(a, 16) >= 0
    assert a != run_id("alos", {"guidance.k1": 1, "guidance.mu": 2.5}, 3)
    assert a != run_id("afxtlos", {"guidance.k1": 1, "guidance.mu": 2.5}, 4)
    assert a != run_id("afxtlos", {"guidance.k1": 1 + 1e-15, "guidance.mu": 2.5}, 3)


def test_random_draws_are_seeded_joint_and_in_range(sweep_files):
    _, spec = sweep_files
    body = """
        laws = ["afxtlos"]
        seeds = [4, 9]
        draw_seed = {seed}
        [sweep.grid]
        "guidance.k1" = [1, 2]
        [sweep.random]
        "guidance.mu" = {{low = 1.5, high = 3, n = 20}}
        "guidance.gamma_h" = {{low = 1e-4, high = 1e-2, n = 20, log = true}}
        """
    s = load_spec(spec(body.format(seed=7)))
    sets = s.parameter_sets()
    assert len(sets) == 2 * 20 and len(s.runs()) == 80
    mu = np.array([p["guidance.mu"] for p in sets])
    gam = np.array([p["guidance.gamma_h"] for p in sets])
    assert np.all((mu >= 1.5) & (mu < 3.0)) and np.all((gam >= 1e-4) & (gam < 1e-2))
    # The same draws for both grid points (grid x draws), and exactly the Generator's numbers.
    assert np.array_equal(mu[:20], mu[20:])
    rng = np.random.default_rng(7)
    expected_gamma = np.exp(rng.uniform(np.log(1e-4), np.log(1e-2), size=20))  # sorted name order
    expected_mu = rng.uniform(1.5, 3.0, size=20)
    assert np.array_equal(gam[:20], expected_gamma) and np.array_equal(mu[:20], expected_mu)
    assert [r.run_id for r in load_spec(spec(body.format(seed=7), name="again.toml")).runs()] == \
        [r.run_id for r in s.runs()]
    other = load_spec(spec(body.format(seed=8), name="other.toml")).parameter_sets()
    assert other[0]["guidance.mu"] != sets[0]["guidance.mu"]


def test_laws_default_to_the_scenario_files_list(sweep_files):
    _, spec = sweep_files
    assert load_spec(spec("seeds = 1\n")).laws == ("alos", "afxtlos")


def test_no_parameters_is_one_set():
    s = SweepSpec(scenario="paper/straight-v1", laws=("alos",), seeds=(0, 1), task=TASK)
    assert s.parameter_sets() == [{}] and len(s.runs()) == 2


@pytest.mark.parametrize(
    "body, field",
    [
        ('laws = ["alos"]\nspeed = 3\n', "sweep.speed"),
        ('laws = "alos"\n', "sweep.laws"),
        ('laws = ["alos", "alos"]\n', "sweep.laws"),
        ('laws = ["alos", 3]\n', "sweep.laws[1]"),
        ('laws = ["alos"]\nseeds = 0\n', "sweep.seeds"),
        ('laws = ["alos"]\nseeds = 2.5\n', "sweep.seeds"),
        ('laws = ["alos"]\nseeds = [1, -1]\n', "sweep.seeds[1]"),
        ('laws = ["alos"]\n[sweep.grid]\n"guidance.k1" = [1, "two"]\n', 'sweep.grid["guidance.k1"][1]'),
        ('laws = ["alos"]\n[sweep.grid]\n"guidance.k1" = [1, true]\n', 'sweep.grid["guidance.k1"][1]'),
        ('laws = ["alos"]\n[sweep.grid]\n"guidance.k1" = 1\n', 'sweep.grid["guidance.k1"]'),
        ('laws = ["alos"]\n[sweep.grid]\n"guidance.k1" = [1, 1.0]\n', 'sweep.grid["guidance.k1"]'),
        ('laws = ["alos"]\n[sweep.grid]\n"guidance.k1" = []\n', 'sweep.grid["guidance.k1"]'),
        ('laws = ["alos"]\n[sweep.grid]\n"guidance k1" = [1]\n', 'sweep.grid["guidance k1"]'),
        ('laws = ["alos"]\n[sweep.random]\n"guidance.mu" = {low = 3, high = 1.5, n = 5}\n',
         'sweep.random["guidance.mu"].high'),
        ('laws = ["alos"]\n[sweep.random]\n"guidance.mu" = {low = 1, high = 2, n = 5, step = 1}\n',
         'sweep.random["guidance.mu"].step'),
        ('laws = ["alos"]\n[sweep.random]\n"guidance.mu" = {low = 1, high = 2}\n', 'sweep.random["guidance.mu"].n'),
        ('laws = ["alos"]\n[sweep.random]\n"guidance.mu" = {low = 0, high = 2, n = 3, log = true}\n',
         'sweep.random["guidance.mu"].low'),
        ('laws = ["alos"]\n[sweep.random]\n"guidance.mu" = {low = 1, high = 2, n = 3}\n'
         '"guidance.k1" = {low = 1, high = 2, n = 4}\n', "sweep.random"),
        ('laws = ["alos"]\n[sweep.grid]\n"guidance.k1" = [1]\n[sweep.fixed]\n"guidance.k1" = 2\n',
         'sweep.fixed["guidance.k1"]'),
        ('laws = ["alos"]\nnan_ok = "t_complete_s"\n', "sweep.nan_ok"),
        ('laws = ["alos"]\nrun_timeout_s = 0\n', "sweep.run_timeout_s"),
        ('laws = ["alos"]\nrun_timeout_s = -5\n', "sweep.run_timeout_s"),
        ('laws = ["alos"]\nrun_timeout_s = "1 h"\n', "sweep.run_timeout_s"),
        ('laws = ["alos"]\nrun_timeout_s = inf\n', "sweep.run_timeout_s"),
    ],
)
def test_validation_names_the_field(sweep_files, body, field):
    _, spec = sweep_files
    with pytest.raises(ConfigError) as info:
        load_spec(spec(body))
    assert info.value.field == field


def test_task_and_scenario_errors(tmp_path, sweep_files):
    _, spec = sweep_files
    with pytest.raises(ConfigError) as info:
        load_spec(spec('laws = ["alos"]\n', task="auvguide.sweep.testing:nope"))
    assert info.value.field == "sweep.task" and "nope" in str(info.value)
    with pytest.raises(ConfigError) as info:
        load_spec(spec('laws = ["alos"]\n', task="no_such_module_xyz:f"))
    assert info.value.field == "sweep.task"
    with pytest.raises(ConfigError) as info:
        load_spec(spec('laws = ["alos"]\n', task="not a path"))
    assert info.value.field == "sweep.task"
    with pytest.raises(ConfigError) as info:
        load_spec(spec('laws = ["alos"]\n', scenario="missing.toml"))
    assert info.value.field == "sweep.scenario" and "missing.toml" in str(info.value)
    with pytest.raises(ConfigError) as info:
        load_spec(spec('laws = ["alos"]\n', scenario="paper/no-such-scenario-v9"))
    assert info.value.field == "sweep.scenario"
    (tmp_path / "top.toml").write_text('[sweep]\nscenario = "scenario.toml"\n[extra]\na = 1\n')
    with pytest.raises(ConfigError) as info:
        load_spec(tmp_path / "top.toml")
    assert info.value.field == "extra"
    with pytest.raises(ConfigError) as info:
        parse_spec({})
    assert info.value.field == "sweep"
    with pytest.raises(ConfigError) as info:
        RandomRange(1.0, 2.0, 0)
    assert info.value.field == "n"


def test_catalogue_id_is_passed_as_the_id(sweep_files):
    _, spec = sweep_files
    s = load_spec(spec('laws = ["alos"]\n', scenario="paper/straight-v1"))
    assert s.scenario == "paper/straight-v1"
    assert load_spec(spec('seeds = 1\n', scenario="paper/straight-v1", name="b.toml")).laws == \
        ("alos", "afxtlos", "tvld-afxtlos")  # the catalogue document's laws


def test_cli_reports_one_error_line_and_exit_code_2(sweep_files, capsys, tmp_path):
    _, spec = sweep_files
    path = spec('laws = ["alos"]\n[sweep.grid]\n"guidance.k1" = [1, "x"]\n')
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ['auvguide: error: sweep.grid["guidance.k1"][1]: must be a number, got \'x\'']
    assert not (tmp_path / "out").exists()
    assert main(["sweep", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "out")]) == 2
    assert main(["sweep", str(spec('laws = ["a"]\nseeds = 2\n[sweep.grid]\n"guidance.k1" = [1, 2, 3]\n', name="ok.toml")),
                 "--dry-run"]) == 0
    assert capsys.readouterr().out.strip() == "6 runs = 1 laws x 3 parameter sets x 2 seeds"
    assert main(["sweep", "--example"]) == 0
    example = tmp_path / "example.toml"
    example.write_text(capsys.readouterr().out)
    assert "[sweep.grid]" in example.read_text()
