"""Strict JSON for every file auvguide writes.

``json.dumps`` writes ``NaN`` and ``Infinity`` by default, which strict parsers (RFC 8259, JavaScript's
``JSON.parse``, ``jq``) reject. :func:`dumps` writes a non-finite float as ``null`` instead, turns numpy
scalars and arrays into plain numbers and lists, and never emits a bare ``NaN``.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np


def to_plain(value: Any) -> Any:
    """``value`` with non-finite floats as ``None``, numpy types as Python types, tuples as lists."""
    if isinstance(value, dict):
        return {str(k): to_plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return [to_plain(v) for v in value.tolist()]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    if hasattr(value, "items"):  # MappingProxyType and other mappings
        return {str(k): to_plain(v) for k, v in value.items()}
    return value


def dumps(value: Any, *, indent: int | None = 2) -> str:
    """Strict JSON text of ``value`` (non-finite floats as ``null``), ending in a newline."""
    return json.dumps(to_plain(value), indent=indent, allow_nan=False) + "\n"
