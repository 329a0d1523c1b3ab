"""Guidance laws behind one protocol (:mod:`auvguide.guidance.base`) and a registry by name.

Importing this package registers the built-in laws.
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
