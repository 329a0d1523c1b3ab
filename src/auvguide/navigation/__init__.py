"""Navigation: a Kalman filter on horizontal position and DR velocity error, fusing DVL/compass dead
reckoning with GPS fixes (chi-square innovation gate, corrections spread over time), and seeded sensor
models for simulation. See ``docs/navigation.md``.

Layer: uses :mod:`auvguide.core` only; used by the backseat, the simulated frontseat and the analysis.
"""

from auvguide.navigation.filter import FixResult, NavFilter, NavFilterParams, NavQuality
from auvguide.navigation.sensors import DvlSpec, GpsSpec, HeadingSpec, DepthSpec, SensorSuite, SensorSpec

__all__ = [
    "NavFilter", "NavFilterParams", "NavQuality", "FixResult",
    "DvlSpec", "GpsSpec", "HeadingSpec", "DepthSpec", "SensorSpec", "SensorSuite",
]
