"""Dependencies point one way: core <- paths, environment, vehicles, control, navigation <- guidance <- sim <- scenarios...

Checked on the source (every ``import``/``from ... import``, also inside functions) of the lower layers:
a module of a layer may import only its own layer and the layers below it.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[2] / "src" / "auvguide"

BELOW = {
    "core": set(),
    "paths": {"core"},
    "environment": {"core"},
    "vehicles": {"core"},
    "control": {"core"},
    "navigation": {"core"},
    "guidance": {"core", "paths", "environment", "vehicles", "control"},
    "sim": {"core", "paths", "environment", "vehicles", "control", "navigation", "guidance"},
}


def imported_layers(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = set()
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
        for n in names:
            parts = n.split(".")
            if parts[0] == "auvguide" and len(parts) > 1:
                out.add(parts[1])
    return out


@pytest.mark.parametrize("layer", sorted(BELOW))
def test_layer_imports_only_layers_below(layer):
    bad = {}
    for f in sorted((PKG / layer).rglob("*.py")):
        wrong = imported_layers(f) - BELOW[layer] - {layer, "__version__"}
        if wrong:
            bad[str(f.relative_to(PKG))] = sorted(wrong)
    assert not bad, f"imports against the layering: {bad}"


def test_the_kinematic_vehicle_and_its_loop_have_one_home_each():
    assert imported_layers(PKG / "vehicles" / "kinematic.py") <= {"core"}
    assert "guidance" in imported_layers(PKG / "sim" / "kinematic.py")
    assert not (PKG / "guidance" / "theory.py").exists() and (PKG / "sim" / "theory.py").exists()
