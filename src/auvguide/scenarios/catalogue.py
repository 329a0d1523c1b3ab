"""The versioned scenario catalogue. An id (``paper/straight-v1``) never changes meaning: a changed
choice gets a new id. Files live in ``scenarios/catalogue/*.toml`` inside the package."""

from __future__ import annotations

from auvguide._compat import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from auvguide.core.errors import ConfigError
from auvguide.scenarios.schema import Scenario, load_scenario_file, parse_scenario


def _files() -> dict[str, Any]:
    out = {}
    root = resources.files("auvguide.scenarios").joinpath("catalogue")
    for entry in root.iterdir():
        if entry.name.endswith(".toml"):
            data = tomllib.loads(entry.read_text(encoding="utf-8"))
            sid = data.get("scenario", {}).get("id")
            if sid:
                out[sid] = data
    return out


def scenario_ids() -> list[str]:
    """All catalogue ids, sorted."""
    return sorted(_files())


def catalogue_document(sid: str) -> dict[str, Any]:
    """The raw TOML document (a dict) of catalogue scenario ``sid``."""
    files = _files()
    if sid not in files:
        raise ConfigError("scenario", f"unknown scenario id {sid!r}; known: {', '.join(sorted(files))}")
    return files[sid]


def load_scenario(id_or_path: str | Path) -> Scenario:
    """A catalogue id (``paper/straight-v1``) or the path of a TOML file."""
    s = str(id_or_path)
    if s in _files():
        return parse_scenario(catalogue_document(s))
    if s.endswith(".toml") or Path(s).exists():
        return load_scenario_file(s)
    raise ConfigError("scenario", f"unknown scenario id or file {s!r}; known ids: {', '.join(scenario_ids())}")
