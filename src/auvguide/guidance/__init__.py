"""Guidance laws behind one protocol (:mod:`auvguide.guidance.base`) and a registry by name.

Importing this package registers the built-in laws (each module calls ``register`` on import).
"""

from auvguide.guidance.base import (
    CrabAngles,
    Diagnostics,
    GuidanceCommand,
    GuidanceLaw,
    GuidanceState,
    get_law,
    law_names,
    register,
)

# Built-in laws (import order = registration order; names never change meaning).
from auvguide.guidance import los as _los  # noqa: E402,F401
from auvguide.guidance import ilos as _ilos  # noqa: E402,F401
from auvguide.guidance import alos as _alos  # noqa: E402,F401
from auvguide.guidance import fxtlos  # noqa: F401

__all__ = [
    "CrabAngles",
    "Diagnostics",
    "GuidanceCommand",
    "GuidanceLaw",
    "GuidanceState",
    "get_law",
    "law_names",
    "register",
]
