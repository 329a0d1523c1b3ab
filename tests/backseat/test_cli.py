"""The backseat CLI as a user runs it: example config, interface text, bad input, no plotting imports."""

from __future__ import annotations

import subprocess
import sys
import tomllib

from auvguide.backseat.iver import Garbage, parse
from auvguide.backseat.mission import mission_from_dict

PY = [sys.executable, "-m", "auvguide"]


def test_example_config_is_a_complete_mission_with_the_field_gains():
    out = subprocess.run(PY + ["backseat", "example-config"], capture_output=True, text=True, check=True).stdout
    assert out == subprocess.run(PY + ["backseat", "--example"], capture_output=True, text=True, check=True).stdout
    cfg = mission_from_dict(tomllib.loads(out))
    wp = cfg.waypoints_ned()
    assert [w.depth for w in cfg.waypoints] == [0.0, 2.0, 2.0, 0.0]
    legs = [((wp[i + 1, :2] - wp[i, :2]) ** 2).sum() ** 0.5 for i in range(3)]
    assert all(99.0 < l < 101.0 for l in legs)
    _, p = cfg.make_law("afxtlos")
    assert (p.Delta_h, p.Delta_v, p.gamma_h, p.gamma_v, p.k1, p.k2, p.mu) == (30, 30, 0.002, 0.002, 1, 1, 2)
    _, t = cfg.make_law("tvld-afxtlos")
    assert (t.Delta_h_max, t.Delta_h_min, t.Delta_v_max, t.Delta_v_min) == (50, 30, 50, 30)
    _, a = cfg.make_law("alos")
    assert (a.Delta_h, a.gamma_h) == (30, 0.002)
    assert cfg.driver.rate_hz == 5.0


def test_interface_examples_parse():
    out = subprocess.run(PY + ["backseat", "--interface"], capture_output=True, text=True, check=True).stdout
    examples = [l.split("e.g. ", 1)[1] for l in out.splitlines() if "e.g. " in l]
    assert len(examples) == 12
    for ex in examples:
        assert not isinstance(parse(ex.encode()), Garbage), ex


def test_bad_mission_key_exits_2_and_names_it(tmp_path):
    m = tmp_path / "m.toml"
    text = subprocess.run(PY + ["backseat", "example-config"], capture_output=True, text=True, check=True).stdout
    m.write_text(text.replace("command_every = 1 ", "command_every = 30 "))
    r = subprocess.run(PY + ["backseat", "--port", "loop://", "--mission", str(m), "--log", str(tmp_path / "l")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "driver.command_every" in r.stderr
    m.write_text(text.replace("mu = 2.0", "mu = 0.5", 1))
    r = subprocess.run(PY + ["backseat", "--port", "loop://", "--mission", str(m), "--log", str(tmp_path / "l")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "guidance.afxtlos.mu" in r.stderr


def test_backseat_process_imports_no_plotting():
    code = ("import sys, io, contextlib\n"
            "from auvguide.cli.main import main\n"
            "with contextlib.redirect_stdout(io.StringIO()): main(['backseat', '--interface'])\n"
            "import auvguide.backseat.driver, auvguide.backseat.frontseat, auvguide.guidance.runner\n"
            "bad = [m for m in sys.modules if m.startswith('matplotlib') or m.startswith('auvguide.plotting')]\n"
            "print(bad)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
