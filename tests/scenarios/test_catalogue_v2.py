"""paper/*-v2: the -v1 scenarios with the current change at half the run (the paper's "after running
half of the simulation"); -v1 keeps its meaning (54 % of the run)."""

from __future__ import annotations

import pytest

from auvguide.scenarios.catalogue import catalogue_document, scenario_ids
from auvguide.scenarios.runner import run_case


def _strip(doc):
    doc = {k: (dict(v) if isinstance(v, dict) else v) for k, v in doc.items()}
    doc["scenario"].pop("id")
    change = doc["current"].pop("change_at_s")
    return doc, change


@pytest.mark.parametrize("name", ["straight", "curved"])
def test_v2_differs_from_v1_only_in_the_change_time(name):
    assert f"paper/{name}-v2" in scenario_ids() and f"paper/{name}-v1" in scenario_ids()
    v1, c1 = _strip(catalogue_document(f"paper/{name}-v1"))
    v2, c2 = _strip(catalogue_document(f"paper/{name}-v2"))
    assert v1 == v2
    assert (c1, c2) == ((150.0, 140.0) if name == "straight" else (110.0, 102.0))


@pytest.mark.parametrize("name", ["straight", "curved"])
def test_v2_changes_the_current_at_half_of_the_run(name):
    for law in ("alos", "afxtlos"):
        m = run_case(f"paper/{name}-v2", law, {}, 0)
        assert m["completed"] == 1.0
        change = catalogue_document(f"paper/{name}-v2")["current"]["change_at_s"]
        assert 0.47 <= change / m["t_complete_s"] <= 0.53, (law, change, m["t_complete_s"])
