"""Two real processes over a real socket: ``auvguide frontseat-sim`` and ``auvguide backseat``."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

from auvguide.backseat.mission import example_config

PY = [sys.executable, "-m", "auvguide"]


def write_mission(path: Path, *, law: str = "afxtlos", mode: str = "oms", fsync: bool = False, **driver_or_wd) -> Path:
    text = example_config(law, mode)
    if not fsync:
        text = text.replace("fsync = true", "fsync = false")
    for key, value in driver_or_wd.items():
        # simple line replacement of "key = ..." in the example file (keys are unique there)
        lines = text.splitlines()
        for i, line in enumerate(lines):
            if line.split("=")[0].strip() == key:
                lines[i] = f"{key} = {value}"
                break
        else:
            raise KeyError(key)
        text = "\n".join(lines) + "\n"
    tomllib.loads(text)
    path.write_text(text)
    return path


class Frontseat:
    """``auvguide frontseat-sim`` in its own process: on a free TCP port, or (``pty=True``) on a new
    pseudo-terminal whose slave device the backseat opens as its serial port."""

    def __init__(self, tmp: Path, *extra: str, pty: bool = False):
        self.dir = tmp
        self.port_file = tmp / f"port{id(self)}"
        self.log = tmp / f"fs{id(self)}"
        self.pty = pty
        self.out_path = tmp / f"fs{id(self)}.out"
        self.out = open(self.out_path, "w")
        where = ["--pty"] if pty else ["--listen", "127.0.0.1:0"]
        self.proc = subprocess.Popen(
            PY + ["frontseat-sim", *where, "--port-file", str(self.port_file), "--log", str(self.log), *extra],
            stdout=self.out, stderr=subprocess.STDOUT,
        )
        for _ in range(600):  # up to 60 s for the interpreter and numba cache to load
            if self.port_file.exists():
                break
            if self.proc.poll() is not None:
                raise RuntimeError(self.out_path.read_text())
            time.sleep(0.1)
        text = self.port_file.read_text().strip()
        self.device = text if pty else None
        self.port = None if pty else int(text)

    @property
    def url(self) -> str:
        return self.device if self.pty else f"socket://127.0.0.1:{self.port}"

    def events(self) -> list[dict]:
        path = self.log / "frontseat_events.jsonl"
        return [json.loads(l) for l in path.read_text().splitlines() if l.strip()] if path.exists() else []

    def stop(self) -> str:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.out.close()
        return self.out_path.read_text()


@pytest.fixture
def frontseat(tmp_path):
    started = []

    def start(*extra, pty=False):
        fs = Frontseat(tmp_path, *extra, pty=pty)
        started.append(fs)
        return fs

    yield start
    for fs in started:
        fs.stop()


def run_backseat(url: str, mission: Path, log: Path, *extra: str, timeout: float = 300,
                 prog: list[str] | None = None) -> subprocess.CompletedProcess:
    """``auvguide backseat`` as a user runs it (``prog``: another entry point with the same CLI)."""
    env = dict(os.environ)
    return subprocess.run((prog or PY) + ["backseat", "--port", url, "--mission", str(mission), "--log", str(log),
                                          *extra],
                          capture_output=True, text=True, timeout=timeout, env=env)


def raw_lines(log: Path) -> list[list[str]]:
    """``raw.log`` as ``[t_wall, tick, dir, line, (note)]`` rows."""
    return [r.split("\t") for r in (log / "raw.log").read_text().splitlines() if r.count("\t") >= 3]
