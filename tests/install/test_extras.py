"""Which extra a missing module belongs to, and the one line a command prints for it."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from auvguide.extras import missing_extra


@pytest.mark.parametrize("module, command, says", [
    ("pandas", "sweep", "auvguide sweep needs the 'sweep' extra (no module named 'pandas'): "
                        "pip install 'auvguide[sweep]'"),
    ("distributed.security", "sweep", "auvguide sweep needs the 'sweep' extra"),
    ("matplotlib.figure", "run", "auvguide run needs the 'sim' and 'plot' extras (no module named 'matplotlib'): "
                                 "pip install 'auvguide[sim,plot]'"),
    ("pandas", "analyze", "auvguide analyze needs the 'sim' extra"),
    ("matplotlib", "sweep-report", "auvguide sweep-report needs the 'sim' and 'plot' extras"),
    ("optuna", "tune", "auvguide tune needs the 'tune' extra"),
])
def test_missing_extra_names_the_extra(module, command, says):
    assert missing_extra(ModuleNotFoundError(f"No module named {module!r}", name=module), command).startswith(says)


def test_modules_of_the_core_or_unknown_are_not_an_extra():
    for name in ("numpy", "numba", "serial", "auvguide.nothing", None):
        assert missing_extra(ModuleNotFoundError("x", name=name), "run") is None
    assert missing_extra(ValueError("pandas"), "run") is None


def test_the_cli_says_it_in_one_line_with_exit_2(tmp_path):
    # The real CLI in a fresh interpreter in which pandas and matplotlib cannot be imported.
    script = textwrap.dedent("""
        import importlib.abc, sys
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path, target=None):
                if name.split(".")[0] in ("pandas", "matplotlib", "pyarrow"):
                    raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        sys.meta_path.insert(0, Block())
        from auvguide.cli.main import main
        raise SystemExit(main(sys.argv[1:]))
        """)
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-c", script, "run", "paper/straight-v1", "--out", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stderr.splitlines() == ["auvguide: error: auvguide run needs the 'sim' and 'plot' extras "
                                     "(no module named 'matplotlib'): pip install 'auvguide[sim,plot]'"]
    assert not out.exists()
