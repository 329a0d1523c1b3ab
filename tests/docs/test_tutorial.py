"""Every Python block of docs/tutorial.md runs as written (in a fresh interpreter, in a temp dir)."""

import os
import re
import subprocess
import sys
from pathlib import Path

DOC = Path(__file__).resolve().parents[2] / "docs" / "tutorial.md"


def blocks():
    return re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)


def test_tutorial_has_code():
    assert len(blocks()) >= 4


def test_tutorial_python_blocks_run(tmp_path):
    scripts = []
    for code in blocks():
        first = code.splitlines()[0]
        m = re.match(r"# file: (\S+)", first)
        if m:
            (tmp_path / m.group(1)).write_text(code)
        else:
            scripts.append(code)
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(tmp_path))
    for i, code in enumerate(scripts):
        f = tmp_path / f"block{i}.py"
        f.write_text(code)
        r = subprocess.run([sys.executable, str(f)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, f"block {i} failed:\n{code}\n{r.stderr}"
    assert (tmp_path / "afxtlos_run.parquet").stat().st_size > 1000
