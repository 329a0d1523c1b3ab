"""The vehicle install: a fresh virtual environment with the project and its core dependencies only
(numpy, numba, pyserial; tomli on Python 3.10), no simulation, plotting or sweep packages. The
backseat driver flies a real mission there against the simulated frontseat (two processes over a
loopback socket), and the commands that need an extra say which, in one line (exit 2).

The venv gets the same versions of numpy, numba, llvmlite and pyserial as the interpreter running
the tests, through pip as configured on the machine (its cache, local wheels or the package index),
so the install is quick and needs nothing the test run does not already have.
"""

from __future__ import annotations

import importlib.metadata as md
import os
import re
import shutil
import subprocess
import sys
import time
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
NOT_IN_CORE = ("pandas", "scipy", "matplotlib", "pyarrow", "tqdm", "dask", "distributed", "optuna")
CORE = ("numpy", "numba", "llvmlite", "pyserial")

pytestmark = pytest.mark.slow


def _env() -> dict[str, str]:
    # Nothing of the test interpreter's: no PYTHONPATH (it points at the source tree), no user site.
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env.update(PYTHONNOUSERSITE="1", MPLBACKEND="Agg", PIP_DISABLE_PIP_VERSION_CHECK="1")
    return env


def _run(cmd, timeout=300, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=timeout, env=_env(), **kw)


@pytest.fixture(scope="module")
def vehicle_env(tmp_path_factory):
    """(bin directory of the venv, scratch directory): auvguide installed --no-deps, then the core."""
    tmp = tmp_path_factory.mktemp("vehicle")
    src = tmp / "auvguide-src"  # a copy, so that building the wheel writes nothing into the tree
    shutil.copytree(ROOT / "src", src / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    env_dir = tmp / "venv"
    venv.EnvBuilder(with_pip=False, clear=True).create(env_dir)  # this interpreter's pip installs into it
    bin_dir = env_dir / "bin"
    # The project without its dependencies, then exactly the core: numba needs llvmlite and numpy.
    pins = [f"{name}=={md.version(name)}" for name in CORE]
    if sys.version_info < (3, 11):  # pragma: no cover - Python 3.10
        pins.append(f"tomli=={md.version('tomli')}")
    r = _run([sys.executable, "-m", "pip", "--python", bin_dir / "python", "install", "--quiet", "--no-deps",
              src, *pins])
    assert r.returncode == 0, r.stdout + r.stderr
    return bin_dir, tmp


def test_core_install_has_only_the_core(vehicle_env):
    bin_dir, _ = vehicle_env
    py = bin_dir / "python"
    r = _run([py, "-c", "import auvguide, sys; print(auvguide.__file__)"])
    assert r.returncode == 0 and str(bin_dir.parent) in r.stdout, r.stdout + r.stderr  # the venv's copy
    for name in NOT_IN_CORE:
        r = _run([py, "-c", f"import {name}"])
        assert r.returncode != 0 and "ModuleNotFoundError" in r.stderr, f"{name} is importable in the core install"
    # What pip says the project requires, without extras: exactly the core.
    r = _run([py, "-c", "import importlib.metadata as m; print('\\n'.join(m.requires('auvguide')))"])
    core = [line for line in r.stdout.splitlines() if "extra ==" not in line]
    assert sorted(re.split(r"[<>=!~;,\[ ]", line)[0] for line in core) == ["numba", "numpy", "pyserial", "tomli"]


def test_backseat_mission_in_the_core_install(vehicle_env):
    bin_dir, tmp = vehicle_env
    exe = bin_dir / "auvguide"
    work = tmp / "mission"
    work.mkdir()
    for args in (["--help"], ["list"], ["backseat", "--help"], ["frontseat-sim", "--help"]):
        r = _run([exe, *args])
        assert r.returncode == 0, (args, r.stderr)
    r = _run([exe, "backseat", "--example"])
    assert r.returncode == 0, r.stderr
    mission = work / "mission.toml"
    mission.write_text(r.stdout.replace("fsync = true", "fsync = false"), encoding="utf-8")
    port_file = work / "port"
    fs_out = open(work / "fs.out", "w")
    fs = subprocess.Popen([str(exe), "frontseat-sim", "--listen", "127.0.0.1:0", "--port-file", str(port_file),
                           "--log", str(work / "fs"), "--lockstep", "--time-scale", "20", "--current", "0.1"],
                          stdout=fs_out, stderr=subprocess.STDOUT, env=_env())
    try:
        deadline = time.monotonic() + 120  # first start compiles the numba kernels in this venv
        while not (port_file.exists() and port_file.read_text().strip()):
            assert fs.poll() is None, (work / "fs.out").read_text()
            assert time.monotonic() < deadline, "frontseat-sim did not start"
            time.sleep(0.1)
        port = int(port_file.read_text())
        r = _run([exe, "backseat", "--port", f"socket://127.0.0.1:{port}", "--mission", mission,
                  "--log", work / "bs", "--lockstep", "--time-scale", "20"], timeout=240)
    finally:
        if fs.poll() is None:
            fs.terminate()
            try:
                fs.wait(timeout=20)
            except subprocess.TimeoutExpired:
                fs.kill()
                fs.wait()
        fs_out.close()
    assert r.returncode == 0, r.stdout + r.stderr
    assert "backseat: completed (waypoint list completed" in r.stdout, r.stdout
    # The frontseat obeyed: it logged the backseat's speed/depth/heading commands.
    fs_text = (work / "fs.out").read_text()
    assert int(fs_text.split(" oms ")[1].split(",")[0]) > 100, fs_text
    cycles = (work / "bs" / "cycles.csv").read_text().splitlines()
    assert len(cycles) > 100


def test_commands_that_need_an_extra_say_which(vehicle_env):
    bin_dir, tmp = vehicle_env
    exe = bin_dir / "auvguide"
    work = tmp / "extras"
    work.mkdir()
    (work / "spec.toml").write_text('[sweep]\nscenario = "paper/straight-v1"\nlaws = ["afxtlos"]\nseeds = 2\n',
                                    encoding="utf-8")
    cases = [
        (["run", "paper/straight-v1", "--out", work / "run"], "auvguide run needs the 'sim' and 'plot' extras",
         "pip install 'auvguide[sim,plot]'"),
        (["sweep", work / "spec.toml", "--out", work / "sweep", "--no-progress"],
         "auvguide sweep needs the 'sweep' extra", "pip install 'auvguide[sweep]'"),
    ]
    for args, says, how in cases:
        r = _run([exe, *args])
        assert r.returncode == 2, (args, r.stdout, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"auvguide: error: {says}") and how in lines[0], r.stderr
        assert not (work / "run").exists() and not (work / "sweep").exists()
