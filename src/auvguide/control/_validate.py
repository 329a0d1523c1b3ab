"""Small validation helpers shared by the autopilot params classes (internal)."""

from __future__ import annotations

import math

from auvguide.core.errors import ConfigError


def finite(field: str, value) -> float:
    """``float(value)`` or ConfigError if it is not a finite number."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(field, f"must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ConfigError(field, f"must be finite, got {value!r}")
    return v


def nonneg(field: str, value) -> float:
    v = finite(field, value)
    if v < 0.0:
        raise ConfigError(field, f"must be >= 0, got {value!r}")
    return v


def positive(field: str, value) -> float:
    v = finite(field, value)
    if v <= 0.0:
        raise ConfigError(field, f"must be > 0, got {value!r}")
    return v


def positive_or_inf(field: str, value) -> float:
    """> 0, ``math.inf`` allowed (means "no limit")."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(field, f"must be a number, got {value!r}") from None
    if math.isnan(v) or v <= 0.0:
        raise ConfigError(field, f"must be > 0 (inf allowed), got {value!r}")
    return v


def choice(field: str, value, options: tuple[str, ...]) -> str:
    if value not in options:
        raise ConfigError(field, f"must be one of {', '.join(repr(o) for o in options)}, got {value!r}")
    return value


def fix(obj, name: str, value) -> None:
    """Store a normalised value on a frozen dataclass inside ``__post_init__``."""
    object.__setattr__(obj, name, value)
