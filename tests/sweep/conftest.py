"""Helpers for the sweep tests: scenario and spec files for the synthetic task, the CLI as a user runs it."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

TASK = "auvguide.sweep.testing:synthetic_case"


def write_scenario(path: Path, synthetic: str = "") -> Path:
    path.write_text(textwrap.dedent(f"""\
        laws = ["alos", "afxtlos"]
        [synthetic]
        steps = 60
        {synthetic}
        """), encoding="utf-8")
    return path


def write_spec(path: Path, body: str, scenario: str = "scenario.toml", task: str = TASK) -> Path:
    head = f'[sweep]\nscenario = "{scenario}"\ntask = "{task}"\n'
    path.write_text(head + textwrap.dedent(body), encoding="utf-8")
    return path


def cli(*args: str, timeout: float = 120, env_extra: dict | None = None, **kw) -> subprocess.CompletedProcess:
    """``python -m auvguide ARGS`` in a fresh interpreter (headless, no progress bar noise)."""
    env = {**os.environ, "MPLBACKEND": "Agg", **(env_extra or {})}
    return subprocess.run([sys.executable, "-m", "auvguide", *args], capture_output=True, text=True,
                          timeout=timeout, env=env, **kw)


@pytest.fixture
def sweep_files(tmp_path):
    """(scenario path, spec writer) in a fresh directory."""
    scenario = write_scenario(tmp_path / "scenario.toml")

    def spec(body: str, name: str = "spec.toml", **kw) -> Path:
        return write_spec(tmp_path / name, body, **kw)

    return scenario, spec
