"""The project stands alone: no pointer to material a user does not have, the paper cited by equation number.

Scanned: the package source, the catalogue, docs/*.md, and what `auvguide list` and `auvguide
example-config` print. Every package (the ROS nodes, backseat, sweep and analysis included), every page of docs/ and the
README are scanned; OWNED_ELSEWHERE stays empty.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.cli.helpers import cli

ROOT = Path(__file__).resolve().parents[2]
PKG = ROOT / "src" / "auvguide"
OWNED_ELSEWHERE: set[str] = set()  # every package and page is scanned

#: The paper's equation labels (its LaTeX source), which mean nothing to a reader of the PDF.
LABELS = ("eom-kinematics", "Uh_1", "ze_1", "FxTLOS-guidance", "AFxTLOS-adaptation", "AFxTLOS-projection",
          "AFxTLOS-guidance-proj", "proof-error", "proof-adaptation", "vertical_pid", "horizontal_pid",
          "wpt_acceptance_R", "nlfunc")
POINTERS = (r"\.\./shared", r"\bshared/(docs|paper|reference)", r"\bthe notes\b", r"\bdesign guide\b",
            r"mss-notes", r"reproduction[- ]notes", r"\bquirk \d", r"\bMSS notes\b")


def files():
    out = [p for p in PKG.rglob("*.py")] + list((PKG / "scenarios" / "catalogue").glob("*.toml"))
    out += sorted((ROOT / "docs").glob("*.md")) + [ROOT / "CITATION.cff", ROOT / "README.md"]
    return [p for p in out if not any(str(p.relative_to(ROOT)).startswith(o) for o in OWNED_ELSEWHERE)]


def offending(text: str) -> list[str]:
    hits = [m.group(0) for pat in POINTERS for m in re.finditer(pat, text, flags=re.I)]
    hits += [lab for lab in LABELS if lab in text]
    return hits


@pytest.mark.parametrize("path", files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_pointers_to_missing_material(path):
    assert offending(path.read_text(encoding="utf-8")) == []


def test_cli_output_cites_equation_numbers(tmp_path):
    for cmd in (["list"], ["example-config"]):
        r = cli(*cmd, cwd=tmp_path)
        assert r.returncode == 0 and offending(r.stdout) == [], (cmd, offending(r.stdout))
    assert "eqs. (23)-(24)" in cli("list", cwd=tmp_path).stdout


def test_citation_file_names_the_paper_and_mss():
    text = (ROOT / "CITATION.cff").read_text()
    assert "Adaptive Fixed-Time Line-of-Sight Guidance" in text and "Marine Systems Simulator" in text
