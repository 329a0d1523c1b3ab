"""The latest navigation from the frontseat, with the tick and time at which each part arrived.

``NavState.update(msg, tick, t)`` (``t``: arrival time, s, on the driver's monotonic mission
clock; default ``tick``-based) keeps the newest ``$OSI`` (position from UVC's GPS + dead-reckoning
solution, speed, mode), ``$C`` (attitude and pressure depth), ``$DVL`` (body velocities) and
``$GPRMC``. ``NavState.solution(frame, tick, dt, t)`` returns a :class:`NavSolution` in SI and NED:
position from ``$OSI`` lat/lon through the mission's :class:`~auvguide.backseat.geodesy.LocalFrame`,
depth from the compass (pressure sensor, else ``$OSI`` DFS), attitude from the compass (heading
from ``$OSI`` if no compass has arrived), body velocities from the DVL, crab angles from those
(paper definitions, :func:`auvguide.vehicles.crab.crab_angles_kernel`; 0 below 0.2 m/s surge, where
they are undefined), and the ages (s) of the
position and the attitude at time ``t`` (measured in time, not counted in ticks; without ``t``:
``tick * dt``). A plausibility gate (:mod:`auvguide.backseat.gate`) runs before ``update`` in
the driver, and a navigation filter can sit between the two.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from auvguide.backseat.geodesy import LocalFrame
from auvguide.backseat.iver import DVL, GPRMC, KNOT, OSI, Compass, IverConfig, compass_to_si, osi_depth_m
from auvguide.core.angles import wrap


@dataclass(frozen=True)
class NavSolution:
    """Navigation at one tick (SI, NED, rad). ``None`` ages mean "never received"."""

    x: float
    y: float
    z: float
    lat: float
    lon: float
    phi: float
    theta: float
    psi: float
    U: float
    u: float
    v: float
    w: float
    alpha: float
    beta: float
    nav_age: float
    att_age: float
    fs_mode: str

    @property
    def p_ned(self) -> tuple[float, float, float]:
        return (self.x, self.y, self.z)


class NavState:
    """Newest message of each kind and its arrival tick."""

    def __init__(self, cfg: IverConfig):
        self.cfg = cfg
        self.osi: OSI | None = None
        self.osi_tick = -1
        self.osi_t = math.nan
        self.compass: Compass | None = None
        self.compass_tick = -1
        self.compass_t = math.nan
        self.dvl: DVL | None = None
        self.dvl_tick = -1
        self.dvl_t = math.nan
        self.gps: GPRMC | None = None
        self.gps_tick = -1
        self.gps_t = math.nan

    def update(self, msg, tick: int, t: float | None = None) -> bool:
        """Store ``msg`` (arrived at ``tick``, time ``t`` s) if it carries navigation; True when it did."""
        if isinstance(msg, OSI):
            if msg.lat_deg is None or msg.lon_deg is None:
                return False
            self.osi, self.osi_tick, self.osi_t = msg, tick, t
        elif isinstance(msg, Compass):
            self.compass, self.compass_tick, self.compass_t = msg, tick, t
        elif isinstance(msg, DVL):
            self.dvl, self.dvl_tick, self.dvl_t = msg, tick, t
        elif isinstance(msg, GPRMC):
            self.gps, self.gps_tick, self.gps_t = msg, tick, t
        else:
            return False
        return True

    @property
    def ready(self) -> bool:
        """A position and an attitude have arrived."""
        return self.osi is not None and (self.compass is not None or self.osi.true_heading_deg is not None)

    def solution(self, frame: LocalFrame, tick: int, dt: float, t: float | None = None) -> NavSolution | None:
        if not self.ready:
            return None
        osi = self.osi
        x, y = frame.to_ne(osi.lat_deg, osi.lon_deg)
        nan = math.nan
        if self.compass is not None:
            att = compass_to_si(self.cfg, self.compass)
            phi, theta, psi, z = att.phi, att.theta, att.psi, att.depth
            att_tick, att_t = self.compass_tick, self.compass_t
        else:
            phi, theta = 0.0, 0.0
            psi = wrap(math.radians(osi.true_heading_deg))
            z = osi_depth_m(self.cfg, osi)
            att_tick, att_t = self.osi_tick, self.osi_t
        if z is None:
            z = osi_depth_m(self.cfg, osi) if osi.depth_dfs is not None else 0.0
        U = nan if osi.speed_kn is None else osi.speed_kn * KNOT
        u = v = w = alpha = beta = nan
        d = self.dvl
        if d is not None and None not in (d.vx_mps, d.vy_mps, d.vz_mps):
            u, v, w = d.vx_mps, d.vy_mps, d.vz_mps
            if u > 0.2:
                from auvguide.vehicles.crab import crab_angles

                alpha, beta = crab_angles(u, v, w, phi, theta)
            else:  # undefined at rest (and meaningless while accelerating from it): taken as 0
                alpha = beta = 0.0
        return NavSolution(
            x=x, y=y, z=float(z), lat=osi.lat_deg, lon=osi.lon_deg, phi=phi, theta=theta, psi=psi, U=U,
            u=u, v=v, w=w, alpha=alpha, beta=beta,
            nav_age=(tick - self.osi_tick) * dt if t is None or self.osi_t is None else max(0.0, t - self.osi_t),
            att_age=(tick - att_tick) * dt if t is None or att_t is None else max(0.0, t - att_t),
            fs_mode=osi.mode,
        )
