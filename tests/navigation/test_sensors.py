"""Sensor models: seeded and within their specs; the simulated frontseat with sensors on: its dead
reckoning drifts as its sensors make it, and a backseat filter fed its $DVL/$C reproduces it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvguide.backseat.geodesy import LocalFrame
from auvguide.backseat.iver import DVL, GPRMC, OSI, Compass, IverConfig, ServoCommand, compass_to_si, format_message, oms_from_si, parse
from auvguide.core.errors import ConfigError
from auvguide.navigation.filter import NavFilter, NavFilterParams, body_to_ned_horizontal
from auvguide.navigation.sensors import DvlSpec, GpsSpec, SensorSpec, SensorSuite


def test_suite_is_seeded_and_draws_within_spec():
    spec = SensorSpec()
    a, b = SensorSuite(spec, 7), SensorSuite(spec, 7)
    assert a.dvl((1.5, 0.0, 0.0), 5.0, 0.2) == b.dvl((1.5, 0.0, 0.0), 5.0, 0.2)
    assert SensorSuite(spec, 8).heading_bias != a.heading_bias
    # over many seeds the drawn constants have the specified spread (2-sigma bands of the sample std)
    scales = np.array([SensorSuite(spec, s).dvl_scale for s in range(400)])
    biases = np.array([SensorSuite(spec, s).heading_bias for s in range(400)])
    assert scales.std() == pytest.approx(spec.dvl.scale_std, rel=0.15)
    assert biases.std() == pytest.approx(spec.heading.bias_std, rel=0.15)
    # noise: the mean of many pings is the biased velocity, their spread the ping noise
    s = SensorSuite(SensorSpec(dvl=DvlSpec(scale_std=0.0, offset_std=0.0)), 1)
    v = np.array([s.dvl((1.5, 0.1, 0.0), 5.0, 0.2) for _ in range(4000)])
    assert v.mean(axis=0) == pytest.approx((1.5, 0.1, 0.0), abs=1e-3)
    assert v.std(axis=0) == pytest.approx((0.01,) * 3, rel=0.1)


def test_bottom_lock_loss():
    s = SensorSuite(SensorSpec(dvl=DvlSpec(max_altitude_m=30.0)), 1)
    assert s.dvl((1.0, 0.0, 0.0), 31.0, 0.2) is None and s.dvl((1.0, 0.0, 0.0), 29.0, 0.2) is not None
    s = SensorSuite(SensorSpec(dvl=DvlSpec(loss_rate_per_s=0.05, loss_s=5.0)), 3)
    lost = [s.dvl((1.0, 0.0, 0.0), 5.0, 0.2) is None for _ in range(50000)]  # 10000 s
    frac = np.mean(lost)
    assert 0.1 < frac < 0.3  # 0.05/s * 5 s = 0.25 expected, minus overlaps: 0.2


def test_parse_spec():
    assert SensorSpec.parse("none") is None and SensorSpec.parse("") is None
    assert SensorSpec.parse("typical") == SensorSpec()
    s = SensorSpec.parse("typical,dvl.noise_std=0.02,gps.delay_s=0.5")
    assert s.dvl.noise_std == 0.02 and s.gps == GpsSpec(delay_s=0.5)
    with pytest.raises(ConfigError, match="sensors.dvl.nope"):
        SensorSpec.parse("dvl.nope=1")
    with pytest.raises(ConfigError, match="sensors.noise_std"):
        SensorSpec.parse("dvl.noise_std=-1")


def test_frontseat_dead_reckoning_is_the_sensors_and_a_backseat_filter_reproduces_it():
    from auvguide.backseat.frontseat import FaultSpec, FrontseatConfig, FrontseatSim

    cfg = FrontseatConfig(sensors=SensorSpec(), faults=FaultSpec(dr_drift=0.03, dr_dir_deg=90.0, seed=5))
    sim = FrontseatSim(cfg)
    iv = IverConfig()
    sim.handle(parse(format_message(oms_from_si(iv, ServoCommand(0.3, 3.0, math.radians(20), 1.5, 120))), require_checksum=True))
    frame = LocalFrame(*cfg.origin)
    f = NavFilter(NavFilterParams(), p0=(0.0, 0.0))
    att, uvw, osi_ne, started = None, None, None, False
    gps_status = set()
    n_steps = int(120.0 / cfg.h)
    for _ in range(n_steps):
        sim.step()
        msgs = [parse(format_message(m), require_checksum=True) for m in sim.sentences()]
        for m in msgs:
            if isinstance(m, Compass):
                a = compass_to_si(iv, m)
                att = (a.phi, a.theta, a.psi)
            elif isinstance(m, DVL):
                uvw = (m.vx_mps, m.vy_mps, m.vz_mps)
            elif isinstance(m, OSI):
                osi_ne = frame.to_ne(m.lat_deg, m.lon_deg)
            elif isinstance(m, GPRMC):
                gps_status.add((m.status, sim.x[8] < 0.3))
        if sim.step_n % cfg.osi_every == 0 and att is not None:
            if not started:  # start the backseat's DR where the frontseat's is (at the surface: the GPS)
                f.reset(osi_ne)
                started = True
            else:
                f.predict(cfg.osi_every * cfg.h, body_to_ned_horizontal(*uvw, *att))
    assert sim.x[8] > 2.0  # submerged
    truth = sim.x[6:8]
    e_fs = np.array(osi_ne) - truth
    # the frontseat's DR drifted (30 mm/s east for ~110 s plus the sensor errors) ...
    assert np.hypot(*e_fs) > 2.0
    assert np.allclose(e_fs, sim.e_dr, atol=0.05)
    # ... and the backseat's own DR from the same $DVL/$C sentences follows it within the wire rounding
    assert np.hypot(*(np.array(f.position) - np.array(osi_ne))) < 0.5
    assert ("V", False) in gps_status and ("A", False) not in gps_status  # no fix below the surface
