"""Autopilots: pitch PID, heading PID, integral SMC heading, LOS observer, propeller setting.

Each piece is a frozen params dataclass (validated, ``ConfigError`` naming the field), an explicit
state value, a compiled scalar kernel and a pure Python ``*_step`` wrapper around it.
"""

from auvguide.control.autopilot import AutopilotConfig
from auvguide.control.heading import (
    HeadingPIDParams,
    HeadingState,
    IntegralSMCParams,
    heading_kernel,
    heading_pid_step,
    integral_smc_kernel,
    integral_smc_step,
)
from auvguide.control.observer import LOSObserverParams, LOSObserverState, los_observer_kernel, los_observer_step
from auvguide.control.pitch import PitchPIDParams, PitchPIDState, pitch_pid_kernel, pitch_pid_step
from auvguide.control.propeller import PropellerState, RpmRampParams, SpeedPIParams, propeller_kernel, propeller_step

__all__ = [
    "AutopilotConfig",
    "HeadingPIDParams",
    "HeadingState",
    "IntegralSMCParams",
    "LOSObserverParams",
    "LOSObserverState",
    "PitchPIDParams",
    "PitchPIDState",
    "PropellerState",
    "RpmRampParams",
    "SpeedPIParams",
    "heading_kernel",
    "heading_pid_step",
    "integral_smc_kernel",
    "integral_smc_step",
    "los_observer_kernel",
    "los_observer_step",
    "pitch_pid_kernel",
    "pitch_pid_step",
    "propeller_kernel",
    "propeller_step",
]
