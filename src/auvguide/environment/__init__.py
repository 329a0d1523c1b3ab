"""Ocean currents and vertical disturbances, sampled on the simulation grid with a seeded generator."""

from auvguide.environment.currents import (
    CURRENT_TYPES,
    ConstantCurrent,
    CurrentSeries,
    GaussMarkovCurrent,
    MSSDemoCurrent,
    NoCurrent,
    PaperCurrent,
    ReplayCurrent,
    make_current,
    paper_current_deg,
)

__all__ = [
    "CURRENT_TYPES",
    "ConstantCurrent",
    "CurrentSeries",
    "GaussMarkovCurrent",
    "MSSDemoCurrent",
    "NoCurrent",
    "PaperCurrent",
    "ReplayCurrent",
    "make_current",
    "paper_current_deg",
]
