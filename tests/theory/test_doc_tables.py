"""docs/theory.md shows exactly what auvguide.sim.theory.doc_tables() regenerates."""

from pathlib import Path

from auvguide.sim.theory import doc_tables

DOC = Path(__file__).resolve().parents[2] / "docs" / "theory.md"


def test_doc_tables_are_current():
    doc = DOC.read_text()
    rows = [line for line in doc_tables().splitlines() if line.startswith("|")]
    assert len(rows) > 20
    missing = [line for line in rows if line not in doc]
    assert not missing, "docs/theory.md is stale; regenerate with doc_tables():\n" + "\n".join(missing)
