"""Every Markdown table of the README, docs/ and the committed results renders as a table.

Two checks per document (code blocks removed): markdown-it-py (CommonMark + GFM tables) finds a table
for every block of '|' lines, and every row of a block has as many cells as its header, counted as GFM
splits them (an unescaped '|' inside a cell, as in ``max |y_e|``, would add a column).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.cli.helpers import markdown_tables, raw_cell_counts

ROOT = Path(__file__).resolve().parents[2]
FILES = [ROOT / "README.md"] + sorted((ROOT / "docs").rglob("*.md"))


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_tables_render(path):
    text = re.sub(r"^```.*?^```", "", path.read_text(encoding="utf-8"), flags=re.S | re.M)
    blocks = raw_cell_counts(text)
    tables = markdown_tables(text)
    assert len(tables) == len(blocks), f"{len(blocks)} blocks of '|' lines but {len(tables)} tables"
    for counts, (head, body) in zip(blocks, tables):
        assert len(set(counts)) == 1, f"rows with different cell counts {counts} in the table {head}"
        assert counts[0] == len(head) and len(body) == len(counts) - 2


def test_results_tables_have_the_escaped_max_columns():
    md = (ROOT / "docs" / "results" / "straight-results.md").read_text()
    head = markdown_tables(md)[0][0]
    assert r"max |y_e| (m)" in head and r"max |z_e| (m)" in head
    assert "± 0.00 (n" not in md
