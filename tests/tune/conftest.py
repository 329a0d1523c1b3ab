"""Helpers for the tune tests: small specs, the CLI as a user runs it."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")


def write_spec(path: Path, body: str = "", *, laws=("afxtlos",), scenarios=("paper/straight-v1",), seeds=1,
               trials=8, population=4, heldout=1) -> Path:
    head = textwrap.dedent(f"""\
        [tune]
        name = "test"
        laws = {list(laws)!r}
        scenarios = {list(scenarios)!r}
        seeds = {seeds}
        trials = {trials}
        population = {population}
        heldout_seeds = {heldout}
        """).replace("'", '"')
    path.write_text(head + textwrap.dedent(body), encoding="utf-8")
    return path


def cli(*args: str, timeout: float = 170, **kw) -> subprocess.CompletedProcess:
    """``python -m auvguide ARGS`` in a fresh interpreter (headless)."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "auvguide", *args], capture_output=True, text=True,
                          timeout=timeout, env=env, **kw)
