"""Exit codes of ``auvguide sweep``: 0 only when every run of the spec is ok; 1 with one line (how
many failed, the first error) when any failed; 2 with one line naming the key for a parameter the
task does not have, from ``--dry-run`` too, before anything is written."""

from __future__ import annotations

import pytest

from auvguide.cli.main import main
from auvguide.sweep import load_results
from auvguide.sweep.spec import check_parameters, load_spec
from tests.sweep.conftest import cli, write_scenario, write_spec


def _error_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.startswith("auvguide:")]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def test_every_run_failed_is_exit_1_with_the_count_and_the_first_error(tmp_path):
    # 12 runs, every one raising: the sweep completes, writes the 12 failed rows, and exits 1.
    write_scenario(tmp_path / "scenario.toml", synthetic='fail_above = { "guidance.k1" = 0 }\n')
    spec = write_spec(tmp_path / "spec.toml", """
        laws = ["alos", "afxtlos"]
        seeds = 3
        [sweep.grid]
        "guidance.k1" = [1, 2]
        """)
    r = cli("sweep", str(spec), "--out", str(tmp_path / "out"), "--workers", "2", "--no-progress")
    assert r.returncode == 1, r.stderr
    assert r.stdout.startswith("12 runs: 0 ok, 12 failed, 0 skipped")
    line = _error_line(r.stderr)
    assert line.startswith("auvguide: error: 12 of 12 runs failed (first: RuntimeError: synthetic failure: "
                           "guidance.k1 = 1.0 > 0"), line
    assert "--resume --retry-failed" in line
    df = load_results(tmp_path / "out")
    assert len(df) == 12 and (df["status"] == "failed").all()


def test_one_failed_run_is_exit_1_and_resume_keeps_saying_so(tmp_path, capsys):
    write_scenario(tmp_path / "scenario.toml", synthetic='nan_above = { "guidance.k1" = 1.5 }\n')
    spec = write_spec(tmp_path / "spec.toml", """
        laws = ["alos"]
        seeds = [0]
        [sweep.grid]
        "guidance.k1" = [0.5, 1, 2]
        """)
    out = str(tmp_path / "out")
    assert main(["sweep", str(spec), "--out", out, "--workers", "0", "--no-progress"]) == 1
    captured = capsys.readouterr()
    assert captured.out.startswith("3 runs: 2 ok, 1 failed")
    assert _error_line(captured.err).startswith(
        "auvguide: error: 1 of 3 runs failed (first: non-finite metrics: rmse_cross_track_m)")
    # Nothing left to run, but the directory still holds a failed run of the spec: still exit 1.
    assert main(["sweep", str(spec), "--out", out, "--resume", "--workers", "0", "--no-progress"]) == 1
    captured = capsys.readouterr()
    assert captured.out.startswith("3 runs: 0 ok, 0 failed, 3 skipped (already done), 1 of the skipped failed")
    assert "1 of 3 runs failed (first: non-finite metrics" in captured.err


def test_all_ok_is_exit_0_and_says_nothing_on_stderr_but_the_start(tmp_path, capsys):
    write_scenario(tmp_path / "scenario.toml")
    spec = write_spec(tmp_path / "spec.toml", 'laws = ["alos"]\nseeds = 2\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--workers", "0", "--no-progress"]) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith("2 runs: 2 ok, 0 failed")
    assert captured.err.splitlines() == ["sweep: 2 runs to do (0 already done) on inline (this process)"]


MISSPELT = """
    laws = ["afxtlos"]
    seeds = 30
    [sweep.grid]
    "guidance.k1" = [0.5, 1, 2]
    [sweep.fixed]
    "guidance.Delta_hh" = 20
    """


@pytest.mark.parametrize("how", [["--dry-run"], ["--out", "OUT", "--workers", "0"]])
def test_misspelt_parameter_is_exit_2_naming_it_before_any_run(tmp_path, how):
    # The default task (run_case) and the real catalogue scenario: the scenario says which keys exist.
    spec = write_spec(tmp_path / "spec.toml", MISSPELT, scenario="paper/straight-v1",
                      task="auvguide.scenarios.runner:run_case")
    out = tmp_path / "out"
    r = cli("sweep", str(spec), *[str(out) if a == "OUT" else a for a in how])
    assert r.returncode == 2, r.stdout + r.stderr
    line = _error_line(r.stderr)
    assert line.startswith('auvguide: error: sweep.fixed["guidance.Delta_hh"]: not a parameter of law afxtlos'), line
    assert "did you mean 'Delta_h'?" in line
    assert r.stdout == "" and not out.exists()


@pytest.mark.parametrize("body, field, says", [
    ('[sweep.grid]\n"switching.radiuss_m" = [4, 6]\n', 'sweep.grid["switching.radiuss_m"]', "did you mean 'radius_m'"),
    ('[sweep.grid]\n"guidance.k1" = [1, -2]\n', 'sweep.grid["guidance.k1"][1]', "-2.0 is refused for law afxtlos"),
    ('[sweep.random]\n"guidance.mu" = {low = 0.5, high = 3, n = 4}\n', 'sweep.random["guidance.mu"].low',
     "0.5 is refused for law afxtlos"),
    ('[sweep.fixed]\n"guidance.nolaw.k1" = 1\n', 'sweep.fixed["guidance.nolaw.k1"]', "unknown guidance law 'nolaw'"),
    ('[sweep.fixed]\n"guidance.alos.k1" = 1\n', 'sweep.fixed["guidance.alos.k1"]', "not a parameter of law alos"),
    ('[sweep.fixed]\n"nosuchtable.x" = 1\n', 'sweep.fixed["nosuchtable.x"]', "unknown key"),
])
def test_parameter_checks_against_the_scenario(tmp_path, body, field, says):
    from auvguide.core.errors import ConfigError

    spec = load_spec(write_spec(tmp_path / "spec.toml", 'laws = ["afxtlos"]\n' + body,
                                scenario="paper/straight-v1", task="auvguide.scenarios.runner:run_case"))
    with pytest.raises(ConfigError) as info:
        check_parameters(spec)
    assert info.value.field == field and says in str(info.value), str(info.value)


def test_valid_parameters_pass_the_check(tmp_path, capsys):
    spec = write_spec(tmp_path / "spec.toml", """
        laws = ["alos", "afxtlos"]
        seeds = 2
        [sweep.grid]
        "guidance.Delta_h" = [10, 30]
        "guidance.afxtlos.mu" = [1.5, 3]
        [sweep.random]
        "guidance.gamma_h" = {low = 1e-4, high = 1e-2, n = 3, log = true}
        [sweep.fixed]
        "switching.radius_m" = 6
        """, scenario="paper/straight-v1", task="auvguide.scenarios.runner:run_case")
    # laws x values: Delta_h 2 x 2, gamma_h 2 ends x 2, radius 1 x 2, afxtlos.mu 2 x 1 (its own law only)
    assert check_parameters(load_spec(spec)) == 4 + 4 + 2 + 2
    assert main(["sweep", str(spec), "--dry-run"]) == 0
    assert capsys.readouterr().out.strip() == "48 runs = 2 laws x 12 parameter sets x 2 seeds"


def test_a_task_without_a_check_is_not_checked(tmp_path):
    # Only the task knows its parameters: one that offers no check_overrides gets none.
    write_scenario(tmp_path / "scenario.toml")
    spec = load_spec(write_spec(tmp_path / "spec.toml", 'laws = ["alos"]\n[sweep.fixed]\n"any.thing" = 1\n',
                                task="auvguide.sweep.testing:_sig"))
    assert check_parameters(spec) == 0


@pytest.mark.parametrize("extra, option", [
    (["--scheduler", "notaurl"], "scheduler"),
    (["--scheduler", "tcp://127.0.0.1:8786", "--workers", "2"], "workers"),
    (["--chunksize", "0"], "chunksize"),
    (["--flush-interval", "nan"], "flush-interval"),
    (["--out", "SPEC"], "out"),
])
def test_dry_run_checks_the_options_too(tmp_path, capsys, extra, option):
    write_scenario(tmp_path / "scenario.toml")
    spec = write_spec(tmp_path / "spec.toml", 'laws = ["alos"]\n')
    args = [str(spec) if a == "SPEC" else a for a in extra]
    assert main(["sweep", str(spec), "--dry-run", *args]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.startswith(f"auvguide: error: {option}: ")
    assert len(captured.err.splitlines()) == 1


def test_out_must_be_new_empty_or_a_sweeps(tmp_path, capsys):
    write_scenario(tmp_path / "scenario.toml")
    spec = write_spec(tmp_path / "spec.toml", 'laws = ["alos"]\n')
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("my own file")
    assert main(["sweep", str(spec), "--out", str(mine), "--workers", "0", "--no-progress"]) == 2
    assert "is not empty and holds no sweep" in capsys.readouterr().err
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]
    # Only the lock of a sweep killed before its manifest: that directory is the sweep's.
    killed = tmp_path / "killed"
    killed.mkdir()
    (killed / ".lock").write_text("")
    assert main(["sweep", str(spec), "--out", str(killed), "--resume", "--workers", "0", "--no-progress"]) == 0
    assert len(load_results(killed)) == 1


@pytest.mark.parametrize("where", ["under-a-file", "proc"])
def test_out_that_cannot_be_created_is_exit_2(tmp_path, capsys, where):
    write_scenario(tmp_path / "scenario.toml")
    spec = write_spec(tmp_path / "spec.toml", 'laws = ["alos"]\n')
    out = tmp_path / "spec.toml" / "out" if where == "under-a-file" else "/proc/auvguide-sweep-test/out"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "0", "--no-progress"]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("auvguide: error: out: ") and "Traceback" not in line
