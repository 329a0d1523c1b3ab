"""The numba cache is keyed on every source of the package, so a kernel never outlives an edit of a
kernel it calls in another file (numba alone keys a cache on the function's own file)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from auvguide.core import jit

ROOT = Path(__file__).resolve().parents[2]


def test_fingerprint_covers_every_source_file(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "a.py").write_text("x = 1\n")
    (pkg / "sub" / "b.py").write_text("y = 2\n")
    f0 = jit.source_fingerprint(str(pkg))
    (pkg / "sub" / "b.py").write_text("y = 3\n")
    f1 = jit.source_fingerprint(str(pkg))
    (pkg / "sub" / "__pycache__").mkdir()
    (pkg / "sub" / "__pycache__" / "junk.py").write_text("z\n")  # caches do not count
    (pkg / "notes.txt").write_text("not python\n")
    assert f0 != f1 and jit.source_fingerprint(str(pkg)) == f1
    assert len(f1) == 40


@pytest.mark.skipif(not jit.HAVE_NUMBA, reason="needs numba")
def test_editing_a_called_kernel_in_another_file_recompiles_its_caller(tmp_path):
    # a copy of the package; the ALOS kernel (guidance/alos.py) calls wrap_scalar (core/angles.py),
    # which we edit: numba alone would keep the cached ALOS kernel with the old wrap
    src = tmp_path / "src"
    shutil.copytree(ROOT / "src" / "auvguide", src / "auvguide", ignore=shutil.ignore_patterns("__pycache__"))
    script = textwrap.dedent("""
        from auvguide.core import jit
        from auvguide.guidance import get_law
        from auvguide.paths.waypoints import Waypoints
        law = get_law("alos")
        p = law.default_params()
        cmd, _, _ = law.step(p, law.initial_state(p), Waypoints([[0, 0, 0], [0, 100, 0]]).segment(0),
                             (10.0, 5.0, 0.0), 0.1)
        print(jit.cache_dir(), repr(cmd.psi_d))
    """)
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env.pop("AUVGUIDE_NO_JIT", None)

    def run():
        out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=600)
        assert out.returncode == 0, out.stderr[-2000:]
        d, psi = out.stdout.split()
        return d, float(psi)

    d0, psi0 = run()
    assert Path(d0).is_dir() and Path(d0).parent == tmp_path / "cache" and any(Path(d0).rglob("*.nbi"))
    assert run() == (d0, psi0)  # unchanged sources: the same directory, loaded from it
    angles = src / "auvguide" / "core" / "angles.py"
    text = angles.read_text()
    old = "        return t - math.pi\n"
    assert text.count(old) == 1
    angles.write_text(text.replace(old, "        return t - math.pi + 0.25\n"))
    d1, psi1 = run()
    assert d1 != d0  # a new fingerprint, a new cache directory
    assert abs(psi1 - psi0) > 0.1  # the cached ALOS kernel did not outlive the edit of wrap_scalar
