"""A tune killed with SIGKILL resumes from its study storage without repeating finished trials."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from tests.tune.conftest import cli, write_spec

pytest.importorskip("optuna")


def _finished(journal):
    """Told trials of the journal: {trial: (params, state, values)} (a torn last line is skipped)."""
    out = {}
    if not journal.exists():
        return out
    for line in journal.read_bytes().split(b"\n"):
        try:
            r = json.loads(line)
        except ValueError:
            continue
        if r.get("event") == "tell":
            out[r["trial"]] = (r["params"], r["state"], r["values"])
    return out


def test_sigkill_then_resume_keeps_finished_trials(tmp_path):
    # N trials of 4 runs each: a trial costs about 40 ms of CPU, so the N - 4 trials left after the
    # first 4 finish need over a second on 2 cores, far longer than the 20 ms poll and the kill
    # (with 1-run trials the whole tune could finish between a poll and the kill)
    n = 60
    spec = write_spec(tmp_path / "s.toml", trials=n, population=4, heldout=1, seeds=4)
    out = tmp_path / "out"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen([sys.executable, "-m", "auvguide", "tune", str(spec), "--out", str(out), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, start_new_session=True)
    try:
        deadline = time.monotonic() + 150
        while len(_finished(out / "trials.jsonl")) < 4:
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline, "no trial finished in time"
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGKILL)  # the CLI and its pool processes, no clean-up
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == -signal.SIGKILL
    before = _finished(out / "trials.jsonl")
    assert 4 <= len(before) < n
    # outputs are written whole at the end only: none after the kill
    assert not (out / "pareto.csv").exists() and not (out / "report.md").exists()

    r = cli("tune", str(spec), "--out", str(out), "--resume", "--no-figures")
    assert r.returncode == 0, r.stderr
    after = _finished(out / "trials.jsonl")
    assert len(after) == n
    for number, rec in before.items():  # finished trials untouched and told once: same params and values
        assert after[number] == rec
    tells = [json.loads(x) for x in (out / "trials.jsonl").read_text().splitlines()]
    tells = [r["trial"] for r in tells if r["event"] == "tell"]
    assert len(tells) == len(set(tells)) == n
    line = next(x for x in r.stdout.splitlines() if x.startswith("afxtlos:"))
    assert f"({n - len(before)} evaluated now" in line, line
    rows = list(csv.DictReader((out / "trials.csv").open()))
    finished_rows = [x for x in rows if not x["reason"].startswith(("left running", "the tune was stopped"))]
    assert len(finished_rows) == n
    # a trial the kill left running is marked, never counted
    interrupted = [x for x in rows if x["reason"].startswith("left running")]
    assert len(rows) == n + len(interrupted)
    assert (out / "pareto.csv").is_file() and (out / "heldout.csv").is_file()
