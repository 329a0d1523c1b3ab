"""Core utilities shared by every layer: angles, errors, strict JSON, the JIT switch."""

from auvguide.core.angles import sat, wrap
from auvguide.core.errors import AuvguideError, ConfigError

__all__ = ["wrap", "sat", "AuvguideError", "ConfigError"]
