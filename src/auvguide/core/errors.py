"""Exceptions raised by auvguide. Library code raises; only the CLI turns errors into exit codes."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


class AuvguideError(Exception):
    """Base class of every error auvguide raises on purpose."""


class ConfigError(AuvguideError, ValueError):
    """Bad input: a parameter, a state, a scenario field. ``field`` names what was wrong."""

    def __init__(self, field: str, message: str):
        self.field = field
        super().__init__(f"{field}: {message}")


def require_finite(field: str, value: Any) -> np.ndarray:
    """Return ``value`` as a float array, or raise :class:`ConfigError` if any entry is NaN/inf."""
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ConfigError(field, f"must be finite, got {value!r}")
    return arr


def require_positive(field: str, value: float, *, allow_zero: bool = False) -> float:
    """Return ``float(value)``; raise :class:`ConfigError` unless it is finite and > 0 (>= 0)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(field, f"must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ConfigError(field, f"must be finite and {bound}, got {value!r}")
    return v


def require_shape(field: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """Return ``value`` as a finite float array of exactly ``shape``."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise ConfigError(field, f"must have shape {shape}, got {arr.shape}")
    return require_finite(field, arr)
