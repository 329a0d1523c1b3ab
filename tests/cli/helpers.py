"""Helpers for the CLI tests: the command run as a user runs it, tree snapshots, Markdown tables."""

from __future__ import annotations

import hashlib
import re
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src"
ENV = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def cli(*args: str, cwd, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "auvguide", *map(str, args)], cwd=cwd, env=ENV,
                          capture_output=True, text=True, timeout=timeout)


def one_line(r: subprocess.CompletedProcess, code: int, *needles: str) -> str:
    """Assert exit ``code``, exactly one non-empty stderr line containing every needle, no traceback."""
    lines = [l for l in r.stderr.splitlines() if l.strip()]
    assert r.returncode == code, (r.returncode, r.stdout, r.stderr)
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


def snapshot(root: Path) -> dict[str, str]:
    """Every file under ``root`` (relative path -> sha256), and every directory (-> 'dir')."""
    out = {}
    if not root.exists():
        return out
    for p in sorted(root.rglob("*")):
        rel = str(p.relative_to(root))
        out[rel] = "dir" if p.is_dir() else hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def strict_json(path: Path):
    """Parse ``path`` as strict JSON (NaN, Infinity rejected)."""
    def bad(c):
        raise ValueError(f"non-standard JSON constant {c} in {path}")
    return json.loads(path.read_text(), parse_constant=bad)


def markdown_tables(text: str) -> list[tuple[list[str], list[list[str]]]]:
    """The tables of a Markdown document as rendered by markdown-it-py (GFM tables):
    a list of (header cells, body rows), cell texts as rendered inline."""
    from markdown_it import MarkdownIt

    tokens = MarkdownIt("commonmark").enable("table").parse(text)
    tables, cur, row, in_head = [], None, None, False
    for t in tokens:
        if t.type == "table_open":
            cur = ([], [])
        elif t.type == "thead_open":
            in_head = True
        elif t.type == "thead_close":
            in_head = False
        elif t.type == "tr_open":
            row = []
        elif t.type == "inline" and row is not None and cur is not None:
            row.append(t.content)
        elif t.type == "tr_close":
            (cur[0].extend(row) if in_head else cur[1].append(row))
            row = None
        elif t.type == "table_close":
            tables.append(cur)
            cur = None
    return tables


def pipe_rows(text: str) -> list[str]:
    """Lines of ``text`` that look like Markdown table rows (start with '|')."""
    return [l for l in text.splitlines() if l.startswith("|")]


SHORT_SCENARIO = textwrap.dedent("""\
    # a short path that every law completes in about 25 s of simulated time
    laws = ["afxtlos", "los"]
    [scenario]
    id = "test/short-v1"
    [path]
    kind = "waypoints"
    waypoints_ned_m = [[0, 0, 0], [25, 0, 1], [50, 0, 2]]
    [switching]
    policy = "sphere-or-passed"
    radius_m = 4.0
    [autopilot]
    rate_hz = 10.0
    [current]
    kind = "none"
    [sim]
    t_max_s = 120.0
    """)


def raw_cell_counts(text: str) -> list[list[int]]:
    """For each block of consecutive '|' lines: the number of cells of each line, counted as GFM splits
    them (on every pipe not escaped by a backslash, also inside code spans)."""
    blocks, cur = [], []
    for line in text.splitlines() + [""]:
        if line.lstrip().startswith("|"):
            cells = re.split(r"(?<!\\)\|", line.strip())
            cur.append(len(cells) - 2)  # the leading and trailing pipes
        elif cur:
            blocks.append(cur)
            cur = []
    return blocks
