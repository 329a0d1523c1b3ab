"""Every ``auvguide ...`` usage line of the README and docs/*.md runs as written.

The lines are taken from the ``bash``/``sh``/``shell``/``console`` code blocks of README.md and
docs/*.md, in document order (README first), and run one after another with bash in one temporary
directory, so that a line finds what earlier lines made (``auvguide plot out/curved`` after
``auvguide reproduce curved ... --out out/curved``). A line that appears twice runs once. Every line
must exit 0. The lines run in three lanes at once, which share no file: the backseat walk-through
(:data:`BACKSEAT_LANE`), the multi-process commands (:data:`POOL_LANE`) and the rest, each lane in
document order.

A line runs exactly as written unless one of the RULES below covers it. A rule says what is done
instead and why; a rule that covers no line fails the test (so the table cannot go stale), and there is
no rule that skips a line without running something.

To add usage lines: write them in a bash block of the README or a doc; they are picked up. Only a line
that needs a background peer, a remote host or a long run needs a rule here.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))
LANGS = {"bash", "sh", "shell", "console"}
SRC = ROOT / "src"


@dataclass(frozen=True)
class Rule:
    pattern: str  # regex searched in the line
    kind: str  # "rewrite" (run the rewritten line), "peer" (start in the background, stop at the end),
    #            "elsewhere" (run by the named test, whose file must contain `needle`)
    why: str
    sub: tuple[tuple[str, str], ...] = ()  # (regex, replacement) applied for "rewrite"
    test: str = ""  # for "elsewhere": a test file that runs this command
    needle: str = ""


RULES = (
    Rule(r"^pip install -e '\.\[test(,ros)?\]' && ", "rewrite",
         "installing would change the test environment (the package is installed); the command after && runs",
         sub=((r"^pip install -e '\.\[test(,ros)?\]' && ", ""),)),
    Rule(r"^auvguide frontseat-sim --listen 127\.0\.0\.1:\d+( [^&]*)? &", "peer",
         "the simulated frontseat is a server: started in the background, stopped after the last line"),
    Rule(r"auvguide reproduce field --runs 4 ", "rewrite",
         "a long run (4 missions per day and law, about two minutes): run with the default, one mission per "
         "day and law (the README's `auvguide reproduce field --out out/field`)",
         sub=((r"--runs 4 ", ""),)),
    Rule(r"--scheduler tcp://127\.0\.0\.1:8786", "elsewhere",
         "needs a Dask scheduler listening on 127.0.0.1:8786; the same command against a real local scheduler and "
         "workers is run by", test="tests/sweep/test_dask.py", needle="--scheduler"),
    Rule(r"--scheduler tls://SCHEDULER_HOST:8786", "elsewhere",
         "a template (SCHEDULER_HOST is the user's host); the same command against a real TLS scheduler on "
         "127.0.0.1 is run by", test="tests/sweep/test_scheduler.py", needle="--tls-cert"),
    Rule(r"--scheduler tls://scheduler\.example\.org:8786", "elsewhere",
         "names a remote TLS cluster; the same command against a real TLS scheduler and worker on 127.0.0.1, with "
         "certificates made by the test, is run by", test="tests/sweep/test_scheduler.py", needle="--tls-ca-file"),
)

#: The frontseat port of the docs (4001) is replaced by a free port in every line (tests may run in parallel).
DOC_PORT = "127.0.0.1:4001"


def usage_lines() -> list[tuple[str, int, str]]:
    """``(doc, line number, line)`` of every auvguide usage line, in document order."""
    out = []
    for doc in DOCS:
        text = doc.read_text(encoding="utf-8")
        for m in re.finditer(r"^```(\w*)[^\n]*\n(.*?)^```", text, flags=re.S | re.M):
            if m.group(1) not in LANGS:
                continue
            first = text[: m.start(2)].count("\n") + 1
            for i, raw in enumerate(m.group(2).splitlines()):
                line = raw.strip()
                if line.startswith("$ "):
                    line = line[2:]
                if re.search(r"(^|&&\s*|\|\s*)auvguide\b", line):
                    out.append((str(doc.relative_to(ROOT)), first + i, line))
    return out


def rule_for(line: str) -> Rule | None:
    hits = [r for r in RULES if re.search(r.pattern, line)]
    assert len(hits) <= 1, f"several rules cover {line!r}"
    return hits[0] if hits else None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_port(port: int, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if proc.poll() is not None:
            raise AssertionError(f"background peer exited with {proc.returncode}: {proc.stderr.read()}")
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    raise AssertionError(f"nothing listening on 127.0.0.1:{port} after {timeout} s")


def test_usage_lines_are_found():
    lines = usage_lines()
    docs = {d for d, _, _ in lines}
    assert "README.md" in docs and len(lines) >= 20
    assert any("reproduce straight" in l for _, _, l in lines)


def test_every_rule_covers_a_line():
    lines = [l for _, _, l in usage_lines()]
    for r in RULES:
        assert any(re.search(r.pattern, l) for l in lines), f"stale rule (covers no usage line): {r.pattern}"
        if r.kind == "elsewhere":
            assert r.needle in (ROOT / r.test).read_text(), (r.test, r.needle)


#: Lines of the backseat walk-through (a simulated frontseat in the background, the backseat against it at
#: 5x real time, the analysis of its log). They share no file with the other lines, and the backseat mostly
#: waits on its 5 Hz clock, so they run in a lane of their own beside the others (the suite's longest test).
BACKSEAT_LANE = r"\bauvguide (frontseat-sim|backseat)\b|\bauvguide analyze logs/"
#: Lines of the multi-process commands (the field protocol and its analysis, sweeps, tuning). They share
#: no file with the single-process reproductions and runs of the main lane, and run in a third lane.
POOL_LANE = r"\bauvguide (sweep|sweep-report|tune)\b|\bauvguide (reproduce field|analyze out/field)\b"


def plan_lanes() -> dict[str, list[tuple[str, str, Rule | None]]]:
    """``{lane: [(where, command, rule), ...]}``: every usage line to run, rewritten by its rule, once, in
    document order within its lane (see :data:`BACKSEAT_LANE`)."""
    lanes: dict[str, list] = {"main": [], "backseat": [], "pools": []}
    seen: set[str] = set()
    for doc, lineno, line in usage_lines():
        cmd = line
        rule = rule_for(line)
        if rule is not None and rule.kind == "elsewhere":
            continue  # checked by test_every_rule_covers_a_line: the named test runs it
        if rule is not None and rule.kind == "rewrite":
            for pat, rep in rule.sub:
                cmd = re.sub(pat, rep, cmd)
        # each command of a `a && b` chain runs once: one that ran already (in this directory) is left out
        body = re.sub(r"\s+#.*$", "", cmd)  # without its comment
        parts = [p for p in re.split(r"\s*&&\s*", body.strip()) if p]
        todo = [p for p in parts if " ".join(p.split()) not in seen]
        if not todo:
            continue
        seen.update(" ".join(p.split()) for p in todo)
        if rule is None or rule.kind != "peer":
            cmd = " && ".join(todo)
        lane = "backseat" if re.search(BACKSEAT_LANE, cmd) else "pools" if re.search(POOL_LANE, cmd) else "main"
        lanes[lane].append((f"{doc}:{lineno}", cmd, rule))
    return lanes


def _files_named(cmd: str) -> set[str]:
    """The files and directories a usage line names: redirections, --log/--mission/--out, the
    spec or scenario file of a command, and the directories it reads."""
    names = set(re.findall(r"(?:> |--(?:log|mission|out) )(\S+)", cmd))
    names |= set(re.findall(r"\bauvguide (?:analyze|plot|sweep-report|run|sweep|tune) ([\w./-]+\.toml|out/\S+|logs/\S+)", cmd))
    names |= {w for w in re.findall(r"(?<![\w/])((?:out|logs)/[\w.-]+)", cmd)}
    return {n.rstrip("/") for n in names}


def test_the_lanes_share_no_file():
    lanes = plan_lanes()
    assert all(lanes.values()), {k: len(v) for k, v in lanes.items()}
    named = {lane: set().union(*(_files_named(cmd) for _, cmd, _ in lines)) for lane, lines in lanes.items()}
    assert {"mission.toml", "logs/sim1"} <= named["backseat"], named["backseat"]
    assert {"k1.toml", "out/k1", "out/field", "tune.toml"} <= named["pools"], named["pools"]
    assert {"my.toml", "out/curved", "out/straight"} <= named["main"], named["main"]
    lane_names = list(lanes)
    for i, a in enumerate(lane_names):
        for b in lane_names[i + 1:]:
            for n in named[a]:
                for m in named[b]:
                    # the same file, or one inside the other's directory
                    assert not (n == m or n.startswith(m + "/") or m.startswith(n + "/")), (a, n, b, m)


def _run_lane(lane, tmp_path, env, prelude, port, peers, failures, times):
    for where, cmd, rule in lane:
        cmd = cmd.replace(DOC_PORT, f"127.0.0.1:{port}")
        if rule is not None and rule.kind == "peer":
            body = re.sub(r"&\s*(#.*)?$", "", cmd)
            proc = subprocess.Popen(["bash", "-c", prelude + "exec " + body.replace("auvguide ", '"$AUVGUIDE_PY" -m auvguide ', 1)],
                                    cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                    text=True, start_new_session=True)
            peers.append(proc)
            _wait_port(port, proc)
            continue
        t0 = time.monotonic()
        r = subprocess.run(["bash", "-c", prelude + cmd], cwd=tmp_path, env=env, capture_output=True,
                           text=True, timeout=900)
        times.append((time.monotonic() - t0, where))
        if r.returncode != 0:
            failures.append(f"{where}: exit {r.returncode} after {time.monotonic() - t0:.0f} s: {cmd}\n"
                            f"    {r.stderr.strip()[-500:]}")


@pytest.mark.slow
@pytest.mark.timeout(1500)
def test_every_usage_line_runs_as_written(tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    port = _free_port()
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", ""),
               AUVGUIDE_PY=sys.executable)
    prelude = 'auvguide() { "$AUVGUIDE_PY" -m auvguide "$@"; }; export -f auvguide; set -o pipefail; '
    peers: list[subprocess.Popen] = []
    failures: list[str] = []
    times: list[tuple[float, str]] = []
    try:
        with ThreadPoolExecutor(3) as pool:
            futs = [pool.submit(_run_lane, lane, tmp_path, env, prelude, port, peers, failures, times)
                    for lane in plan_lanes().values()]
            for f in futs:
                f.result()
    finally:
        for proc in peers:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
                try:
                    proc.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    os.killpg(proc.pid, signal.SIGKILL)
                    proc.wait()
    print("slowest usage lines:", ", ".join(f"{w} {t:.0f} s" for t, w in sorted(times, reverse=True)[:6]))
    assert not failures, "usage lines that do not run as written:\n" + "\n".join(failures)
    assert (tmp_path / "out" / "straight" / "results.md").is_file()
    assert (tmp_path / "logs" / "sim1").is_dir()
