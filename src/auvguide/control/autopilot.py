"""The autopilot bundle the closed loop runs: heading, pitch, propeller and the optional LOS observers.

``AutopilotConfig`` is a frozen value; :meth:`AutopilotConfig.mss_method4` is the HEAD MSS 3-D ALOS
demo (integral SMC, HEAD pitch PID, LOS observers on both angles with the yaw rate clipped to 5 deg/s,
rpm ramp 0.1 rpm/step) and :meth:`AutopilotConfig.paper` the paper's setting (PID on both angles,
eqs. (37)/(38)), speed held near 2 m/s, no observer).

``desired_rate`` says where the derivative terms of the paper-form PIDs and the SMC's ``r_d`` get the
desired rate from:

* ``"observer"``: the LOS observer's rate output (MSS; requires the observer of that angle);
* ``"difference"``: backward difference of the reference between two autopilot updates (wrapped for
  yaw), ``(ref_k - ref_{k-1}) / dt``;
* ``"zero"``: 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Union

from auvguide.control._validate import choice
from auvguide.control.heading import HeadingPIDParams, IntegralSMCParams
from auvguide.control.observer import LOSObserverParams
from auvguide.control.pitch import PitchPIDParams
from auvguide.control.propeller import RpmRampParams, SpeedPIParams
from auvguide.core.errors import ConfigError

HeadingParams = Union[HeadingPIDParams, IntegralSMCParams]
PropellerParams = Union[RpmRampParams, SpeedPIParams]
DESIRED_RATE = ("observer", "difference", "zero")


@dataclass(frozen=True)
class AutopilotConfig:
    """Heading controller, pitch controller, propeller setting, observers and the desired-rate source."""

    heading: HeadingParams = field(default_factory=HeadingPIDParams.reproduction)
    pitch: PitchPIDParams = field(default_factory=PitchPIDParams.mss_2024)
    propeller: PropellerParams = field(default_factory=SpeedPIParams)
    psi_observer: LOSObserverParams | None = None
    theta_observer: LOSObserverParams | None = None
    desired_rate: str = "difference"

    def __post_init__(self):
        if not isinstance(self.heading, (HeadingPIDParams, IntegralSMCParams)):
            raise ConfigError("autopilot.heading", f"must be HeadingPIDParams or IntegralSMCParams, got {type(self.heading).__name__}")
        if not isinstance(self.pitch, PitchPIDParams):
            raise ConfigError("autopilot.pitch", f"must be PitchPIDParams, got {type(self.pitch).__name__}")
        if not isinstance(self.propeller, (RpmRampParams, SpeedPIParams)):
            raise ConfigError("autopilot.propeller", f"must be RpmRampParams or SpeedPIParams, got {type(self.propeller).__name__}")
        for name in ("psi_observer", "theta_observer"):
            v = getattr(self, name)
            if v is not None and not isinstance(v, LOSObserverParams):
                raise ConfigError(f"autopilot.{name}", f"must be LOSObserverParams or None, got {type(v).__name__}")
        choice("autopilot.desired_rate", self.desired_rate, DESIRED_RATE)
        if self.desired_rate == "observer" and (self.psi_observer is None or self.theta_observer is None):
            raise ConfigError("autopilot.desired_rate", "'observer' needs both psi_observer and theta_observer")

    @classmethod
    def mss_method4(cls, observer_version: str = "head") -> "AutopilotConfig":
        """HEAD ``SIMremus100`` control method 4 (3-D ALOS demo)."""
        return cls(
            heading=IntegralSMCParams.mss_method4(),
            pitch=PitchPIDParams.mss_head(),
            propeller=RpmRampParams.mss_head(),
            psi_observer=LOSObserverParams(K_f=0.5, version=observer_version, rate_max=math.radians(5.0)),
            theta_observer=LOSObserverParams(K_f=0.5, version=observer_version),
            desired_rate="observer",
        )

    @classmethod
    def paper(cls, **kw) -> "AutopilotConfig":
        """The paper's PIDs (derivative on the rate error), reproduction-note gains, speed PI at 2 m/s."""
        base = dict(
            heading=HeadingPIDParams.reproduction(),
            pitch=PitchPIDParams(Kp=5.0, Kd=2.0, Ki=0.3, derivative="paper"),
            propeller=SpeedPIParams(U_d=2.0),
            desired_rate="difference",
        )
        base.update(kw)
        return cls(**base)
