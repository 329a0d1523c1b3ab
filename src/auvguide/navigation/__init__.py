"""Navigation: a Kalman filter on horizontal position and DR velocity error, fusing DVL/compass dead
reckoning with GPS fixes (chi-square innovation gate, corrections spread over time), its math as
compiled kernels (:mod:`~auvguide.navigation.kernels`), seeded sensor models for simulation, and the
closed-loop simulator's navigation mode (:class:`NavSimConfig`). See ``docs/navigation.md``.

Layer: uses :mod:`auvguide.core` only; used by the backseat, the ROS nodes, the simulated frontseat,
the closed-loop simulator and the analysis.
"""

from auvguide.navigation.filter import FixResult, NavFilter, NavFilterParams, NavQuality
from auvguide.navigation.sensors import DvlSpec, GpsSpec, HeadingSpec, DepthSpec, SensorSuite, SensorSpec
from auvguide.navigation.simnav import NavSimConfig

__all__ = [
    "NavFilter", "NavFilterParams", "NavQuality", "FixResult",
    "DvlSpec", "GpsSpec", "HeadingSpec", "DepthSpec", "SensorSpec", "SensorSuite", "NavSimConfig",
]
