"""The closed loop's navigation mode against known answers (docs/simulation.md, "Navigation")."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvguide.core.errors import ConfigError
from auvguide.environment import PaperCurrent
from auvguide.guidance import get_law
from auvguide.guidance.alos import ALOSParams
from auvguide.guidance.base import GuidanceState
from auvguide.guidance.los import THETA_D_MAX
from auvguide.navigation import DepthSpec, DvlSpec, GpsSpec, HeadingSpec, NavFilter, NavFilterParams, SensorSpec
from auvguide.navigation.kernels import body_to_ned_kernel
from auvguide.navigation.simnav import NAV_CHANNELS, NavSimConfig
from auvguide.paths.waypoints import Waypoints
from auvguide.sim.loop import SimConfig, prepare_loop, run_plan, simulate
from auvguide.sim.result import CHANNELS

STRAIGHT = [[0, 0, 0], [-5, 50, 2.5], [-25, 150, 25], [0, 240, 25], [25, 325, 12.5], [12.5, 450, 2.5], [5, 550, 7.5]]
NORTH = [[0, 0, 10], [3000, 0, 10]]  # due north at 10 m: never at the surface
CURVED = [[0, 0, 10], [100, 50, 15], [200, 0, 10], [300, 100, 20]]
SURFACING = [[0, 0, 10], [200, 0, 10], [300, 0, 1], [800, 0, 1]]  # climbs above 3 m at about 136 s
DT = 0.1  # guidance period of SimConfig()


def exact(surface_depth_m=0.3, delay_s=0.0):
    """Sensors without noise, bias, scale or offset."""
    return SensorSpec(dvl=DvlSpec(scale_std=0.0, offset_std=0.0, noise_std=0.0),
                      heading=HeadingSpec(0.0, 0.0, 0.0), depth=DepthSpec(0.0),
                      gps=GpsSpec(sigma_m=0.0, delay_s=delay_s, surface_depth_m=surface_depth_m))


def test_exact_sensors_with_a_fix_every_tick_fly_the_true_position_bit_for_bit():
    # the antenna always "out of the water", a noise-free fix each guidance tick: DR snaps to the truth
    nav = NavSimConfig(sensors=exact(surface_depth_m=1e4), filter=None, gps_period_s=DT)
    cfg = SimConfig(t_max=200.0)
    ref = simulate(STRAIGHT, "alos", config=cfg, current=PaperCurrent(), rng=np.random.default_rng(3))
    r = simulate(STRAIGHT, "alos", config=cfg, current=PaperCurrent(), rng=np.random.default_rng(3), navigation=nav)
    assert r.channels == CHANNELS + NAV_CHANNELS
    for name in CHANNELS:
        assert np.array_equal(r[name], ref[name]), name
    for a, b in (("x_nav", "x"), ("y_nav", "y"), ("z_nav", "z")):
        assert np.array_equal(r[a], r[b])
    assert np.all(r["nav_fix"] == 1.0) and np.all(r["nav_reliable"] == 1.0)
    assert r.meta["navigation"]["fixes_accepted"] == len(r)


def test_exact_sensors_dead_reckoning_error_is_only_the_integration_error():
    # no fixes: the right-endpoint (Euler) dead reckoning of exact velocities is off by at most
    # dt * (total variation of the NED velocity), and the depth is exact
    r = simulate(CURVED, "ilos", config=SimConfig(t_max=250.0, run_on=None),
                 navigation=NavSimConfig(sensors=exact(), filter=None))
    v = np.array([body_to_ned_kernel(*a) for a in zip(r["u"], r["v"], r["w"], r["phi"], r["theta"], r["psi"])])
    tv = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(v, axis=0).T))])
    e = np.hypot(r["x_nav"] - r["x"], r["y_nav"] - r["y"])
    assert np.all(e <= 1.5 * DT * tv + 1e-12)
    assert e.max() > 1e-3  # and it is not zero: the guidance did fly on dead reckoning
    assert np.array_equal(r["z_nav"], r["z"]) and r.meta["navigation"]["fixes_accepted"] == 0


def test_a_constant_dvl_offset_makes_the_dead_reckoning_error_grow_as_offset_times_t():
    b = 0.02
    cfg = SimConfig(t_max=300.0, initial_speed=1.5, run_on=None)
    runs = [simulate(NORTH, "ilos", config=cfg, navigation=NavSimConfig(sensors=exact(), filter=None, dvl_offset=o))
            for o in ((0.0, 0.0, 0.0), (b, 0.0, 0.0))]
    t = runs[0]["t"]
    assert np.array_equal(t, runs[1]["t"]) and t[-1] == pytest.approx(300.0)
    en = [r["x_nav"] - r["x"] for r in runs]
    ee = [r["y_nav"] - r["y"] for r in runs]
    # heading 0, pitch ~0.007 rad: the surge offset is the north error rate, b t (cos(theta) - 1 ~ 3e-5)
    d = en[1] - en[0]
    assert d[0] == 0.0
    assert np.all(np.abs(d[1:] - b * t[1:]) <= 1e-4 * b * t[1:])
    assert np.all(np.abs(ee[1] - ee[0])[1:] <= 1e-4 * b * t[1:])
    assert d[-1] == pytest.approx(6.0, rel=1e-4)


def _first_event(r):
    ev = np.flatnonzero(r["nav_fix"] != 0.0)
    assert ev.size > 0
    return int(ev[0])


def test_a_noise_free_fix_at_the_surface_corrects_the_drift_by_the_kalman_gain():
    b = 0.05
    prm = NavFilterParams(blend_s=0.05)  # shorter than a tick: the output is the filter state one tick later
    nav = NavSimConfig(sensors=exact(surface_depth_m=3.0), filter=prm, dvl_offset=(b, 0.0, 0.0))
    r = simulate(SURFACING, "ilos", config=SimConfig(t_max=200.0, run_on=None), navigation=nav)
    g = _first_event(r)
    assert r["nav_fix"][g] == 1.0 and r["z"][g] < 3.0 <= r["z"][g - 1] and 120.0 < r["t"][g] < 160.0
    e = r["x_nav"] - r["x"]
    e_before = e[g]  # the output does not step at the fix (its correction is blended out)
    assert e_before == pytest.approx(b * r["t"][g], rel=0.02)
    # the gain: P evolves without the measurements (g predictions of DT, no fix before)
    f = NavFilter(prm)
    for _ in range(g):
        f.predict(DT, (0.0, 0.0))
    s2 = prm.sigma_gps ** 2
    k = f.P[0, 0] / (f.P[0, 0] + s2)
    kc = f.P[2, 0] / (f.P[0, 0] + s2)
    # one tick later: (1 - k) e, then a tick of dead reckoning with the offset and the corrected c
    expected = (1.0 - k) * e_before - DT * kc * e_before + DT * b
    assert 0.85 < k < 0.95
    assert e[g + 1] == pytest.approx(expected, abs=2e-3)
    assert e_before - e[g + 1] == pytest.approx(k * e_before, abs=0.02)
    # without a filter the dead reckoning snaps to the (exact) fix
    r0 = simulate(SURFACING, "ilos", config=SimConfig(t_max=200.0, run_on=None),
                  navigation=NavSimConfig(sensors=exact(surface_depth_m=3.0), filter=None, dvl_offset=(b, 0.0, 0.0)))
    g0 = _first_event(r0)
    assert r0["x_nav"][g0] == r0["x"][g0] and r0["y_nav"][g0] == r0["y"][g0]


def _jump_run(law="alos", params=None, filt=NavFilterParams(), t_max=200.0):
    nav = NavSimConfig(sensors=exact(surface_depth_m=3.0), filter=filt, dvl_offset=(0.05, 0.0, 0.0),
                       first_fix_jump_m=(300.0, 0.0))
    return simulate(SURFACING, law, params, config=SimConfig(t_max=t_max, run_on=None), navigation=nav)


def test_an_impossible_fix_is_rejected_in_the_loop():
    r = _jump_run()
    g = _first_event(r)
    ev = r["nav_fix"][r["nav_fix"] != 0.0]
    assert ev[0] == -1.0 and np.all(ev[1:] == 1.0) and ev.size > 30
    assert r.meta["navigation"]["fixes_rejected"] == 1
    # the estimate does not move by the jump: the step at the rejection is a tick of dead reckoning
    step = np.diff(r["x_nav"])
    assert abs(step[g - 1] - step[g - 2]) < 1e-3 and abs(step[g - 1]) < 0.3
    # flagged unreliable from the rejection for reject_hold_s (then the accepted drift correction blends)
    rel = r["nav_reliable"]
    assert rel[g - 1] == 1.0 and np.all(rel[g:g + 100] == 0.0)
    # the frontseat without a filter takes the jump
    r0 = _jump_run(filt=None)
    g0 = _first_event(r0)
    assert r0["x_nav"][g0] - r0["x"][g0] == pytest.approx(300.0)


def test_the_hold_keeps_the_estimates_bit_identical_while_unreliable():
    on = _jump_run(params=ALOSParams(freeze_unreliable=True))
    off = _jump_run(params=ALOSParams())
    un = np.flatnonzero(on["nav_reliable"] == 0.0)
    assert un.size > 150 and np.all(np.diff(un) == 1)  # one window: rejection hold, then blending
    a, b = int(un[0]), int(un[-1])
    # the diagnostics report the state entering the step: held from the step after the first flag
    for name in ("alpha_hat", "beta_hat"):
        assert np.all(on[name][a + 1:b + 2] == on[name][a + 1]), name
    assert np.unique(on["alpha_hat"][b + 2:b + 50]).size > 10  # and adapts again once reliable
    assert np.unique(off["alpha_hat"][a + 1:b + 2]).size > 100  # without the hold it adapts


@pytest.mark.parametrize("law, params", [
    ("alos", ALOSParams(freeze_unreliable=True, freeze_saturated=True)),
    ("afxtlos", None),
])
def test_the_compiled_hold_is_exactly_guidance_law_step(law, params):
    gl = get_law(law)
    if params is None:
        params = gl.default_params(freeze_unreliable=True, freeze_saturated=True)
    r = _jump_run(law, params, t_max=170.0)
    wp = Waypoints(SURFACING)
    lim = math.radians(20.0) * (1.0 - 1e-9)  # the paper autopilot's rudder and stern-plane limits
    s = gl.initial_state(params)
    n_sat = n_unrel = 0
    for j in range(len(r)):
        sat = (False, False)
        if j > 0:
            sat = (abs(r["delta_r"][j - 1]) >= lim,
                   abs(r["theta_d"][j - 1]) >= THETA_D_MAX * (1.0 - 1e-9) or abs(r["delta_s"][j - 1]) >= lim)
        rel = bool(r["nav_reliable"][j])
        n_sat += sat[0] or sat[1]
        n_unrel += not rel
        cmd, diag, s = gl.step(params, s, wp.segment(int(r["k_active"][j])),
                               (r["x_nav"][j], r["y_nav"][j], r["z_nav"][j]), DT,
                               crab=(r["alpha"][j], r["beta"][j]), nav_reliable=rel, saturated=sat)
        assert (cmd.psi_d, cmd.theta_d, diag.alpha_hat, diag.beta_hat) == (
            r["psi_d"][j], r["theta_d"][j], r["alpha_hat"][j], r["beta_hat"][j]), j
    assert n_sat >= 1 and n_unrel > 150
    assert isinstance(s, GuidanceState)


def test_same_seed_same_result_and_the_seed_matters():
    nav = NavSimConfig()  # typical datasheet sensors, the default filter
    cfg = SimConfig(t_max=120.0)
    a = simulate(STRAIGHT, "alos", config=cfg, current=PaperCurrent(), rng=np.random.default_rng(5), navigation=nav)
    b = simulate(STRAIGHT, "alos", config=cfg, current=PaperCurrent(), rng=np.random.default_rng(5), navigation=nav)
    c = simulate(STRAIGHT, "alos", config=cfg, current=PaperCurrent(), rng=np.random.default_rng(6), navigation=nav)
    assert a == b
    assert not np.array_equal(a["x_nav"], c["x_nav"])
    assert a.meta["navigation"]["sensor_seed"] == b.meta["navigation"]["sensor_seed"] != c.meta["navigation"]["sensor_seed"]
    # an explicit sensor seed overrides the generator (no current here: the generator is then unused)
    plan = prepare_loop(STRAIGHT, "alos", config=cfg, navigation=nav)
    p = run_plan(plan, np.random.default_rng(1), nav_seed=11)
    assert p == run_plan(plan, np.random.default_rng(2), nav_seed=11) and p.meta["navigation"]["sensor_seed"] == 11
    assert p.meta["navigation"]["dvl_offset"] != run_plan(plan, nav_seed=12).meta["navigation"]["dvl_offset"]
    # the estimate is what typical sensors give: within a few metres over the run, depth within cm
    assert np.max(np.abs(a["z_nav"] - a["z"])) < 0.15
    assert np.max(np.hypot(a["x_nav"] - a["x"], a["y_nav"] - a["y"])) < 10.0


def test_navigation_is_off_by_default_and_bad_settings_name_their_key():
    r = simulate(STRAIGHT, "los", config=SimConfig(t_max=5.0))
    assert r.channels == CHANNELS and "navigation" not in r.meta
    with pytest.raises(ConfigError, match="navigation"):
        simulate(STRAIGHT, "los", config=SimConfig(t_max=5.0), navigation="typical")
    with pytest.raises(ConfigError, match="gps_period_s"):
        prepare_loop(STRAIGHT, "los", config=SimConfig(t_max=5.0), navigation=NavSimConfig(gps_period_s=0.25))
    with pytest.raises(ConfigError, match="gps.delay_s"):
        NavSimConfig(sensors=SensorSpec(gps=GpsSpec(delay_s=2.0)), gps_period_s=1.0)
    with pytest.raises(ConfigError, match="dvl_offset"):
        NavSimConfig(dvl_offset=(0.1, 0.0))
    with pytest.raises(ConfigError, match="seabed_depth_m"):
        NavSimConfig(seabed_depth_m=-1.0)


def test_bottom_lock_out_of_range_coasts_on_the_last_velocity():
    # seabed 200 m, DVL range 80 m: no bottom lock at 10 m depth, so the dead reckoning holds the
    # last measured velocity: zero at the start (the vehicle starts at rest)
    nav = NavSimConfig(sensors=exact(), filter=None, seabed_depth_m=200.0)
    r = simulate(NORTH, "los", config=SimConfig(t_max=30.0, run_on=None), navigation=nav)
    assert np.all(r["x_nav"] == 0.0) and r["x"][-1] > 20.0


def test_true_track_errors_are_recorded_next_to_the_guidance_ones():
    nav = NavSimConfig()
    r = simulate(STRAIGHT, "alos", config=SimConfig(t_max=150.0), rng=np.random.default_rng(2), navigation=nav)
    ref = simulate(STRAIGHT, "alos", config=SimConfig(t_max=150.0))
    wp = Waypoints(STRAIGHT)
    for j in range(0, len(r), 97):
        seg = wp.segment(int(r["k_active"][j]))
        est = seg.track_errors((r["x_nav"][j], r["y_nav"][j], r["z_nav"][j]))
        true = seg.track_errors((r["x"][j], r["y"][j], r["z"][j]))
        assert (r["x_e"][j], r["y_e"][j], r["z_e"][j]) == pytest.approx(tuple(est), abs=1e-9)
        assert (r["x_e_true"][j], r["y_e_true"][j], r["z_e_true"][j]) == pytest.approx(tuple(true), abs=1e-9)
    # exact sensors with a fix every tick: the true errors are the guidance's
    e = simulate(STRAIGHT, "alos", config=SimConfig(t_max=150.0),
                 navigation=NavSimConfig(sensors=exact(surface_depth_m=1e4), filter=None, gps_period_s=DT))
    for a, b in (("x_e", "x_e_true"), ("y_e", "y_e_true"), ("z_e", "z_e_true")):
        np.testing.assert_allclose(e[a], e[b], atol=1e-12)
        np.testing.assert_array_equal(e[a], ref[a])


def test_delayed_fixes_arrive_late_and_the_filter_compensates_the_latency():
    # latency of a whole GPS period (1 s = 10 guidance ticks): no fix is lost, each is 1 s old
    sens = exact(surface_depth_m=1e4, delay_s=1.0)
    r = simulate(STRAIGHT, "alos", config=SimConfig(t_max=120.0), navigation=NavSimConfig(sensors=sens, filter=None))
    ev = np.flatnonzero(r["nav_fix"] != 0.0)
    assert np.array_equal(ev, np.arange(10, len(r), 10))
    assert all(r["x_nav"][j] == r["x"][j - 10] and r["y_nav"][j] == r["y"][j - 10] for j in ev)
    # the filter with delay_s = the latency compares each fix with its own time: the estimate stays
    # within the dead-reckoning integration error; without it, each fix pulls the estimate ~2 m back
    err = {}
    for d in (1.0, 0.0):
        q = simulate(STRAIGHT, "alos", config=SimConfig(t_max=200.0),
                     navigation=NavSimConfig(sensors=sens, filter=NavFilterParams(delay_s=d)))
        assert q.meta["navigation"]["fixes_accepted"] == 200 and q.meta["navigation"]["fixes_rejected"] == 0
        err[d] = np.hypot(q["x_nav"] - q["x"], q["y_nav"] - q["y"])[600:].max()
    assert err[1.0] < 0.2 and err[0.0] > 1.0


def test_the_saturation_hold_acts_without_navigation_exactly_as_guidance_law_step():
    # the true position, a sharp turn and the paper's current: fins at their limits for a while
    wp = [[0, 0, 0], [80, 0, 8], [80, 60, 8], [0, 60, 2]]
    gl = get_law("afxtlos")
    params = gl.default_params(freeze_saturated=True)
    cfg = SimConfig(t_max=150.0)
    r = simulate(wp, gl, params, config=cfg, current=PaperCurrent(), rng=np.random.default_rng(4))
    free = simulate(wp, gl, gl.default_params(), config=cfg, current=PaperCurrent(), rng=np.random.default_rng(4))
    assert "x_nav" not in r
    lim = math.radians(20.0) * (1.0 - 1e-9)
    way = Waypoints(wp)
    s = gl.initial_state(params)
    n_sat = 0
    for j in range(len(r)):
        sat = (False, False)
        if j > 0:
            sat = (abs(r["delta_r"][j - 1]) >= lim,
                   abs(r["theta_d"][j - 1]) >= THETA_D_MAX * (1.0 - 1e-9) or abs(r["delta_s"][j - 1]) >= lim)
        n_sat += sat[0] or sat[1]
        cmd, diag, s = gl.step(params, s, way.segment(int(r["k_active"][j])), (r["x"][j], r["y"][j], r["z"][j]), DT,
                               crab=(r["alpha"][j], r["beta"][j]), saturated=sat)
        assert (cmd.psi_d, cmd.theta_d, diag.alpha_hat, diag.beta_hat) == (
            r["psi_d"][j], r["theta_d"][j], r["alpha_hat"][j], r["beta_hat"][j]), j
    assert n_sat >= 10
    assert not np.array_equal(r["beta_hat"], free["beta_hat"]) or not np.array_equal(r["alpha_hat"], free["alpha_hat"])


def test_the_recovery_ramp_acts_in_the_compiled_loop_exactly_as_the_guidance_runner():
    # hold_recover_s: after each saturation hold the k-th free step adapts with gain min(1, k dt / T),
    # per plane, as GuidanceRunner.update computes it (guidance.base.held_planes / recover_gain)
    from auvguide.guidance.base import held_planes, recover_gain

    wp = [[0, 0, 0], [80, 0, 8], [80, 60, 8], [0, 60, 2]]
    gl = get_law("afxtlos")
    params = gl.default_params(freeze_saturated=True, hold_recover_s=5.0)
    cfg = SimConfig(t_max=150.0)
    r = simulate(wp, gl, params, config=cfg, current=PaperCurrent(), rng=np.random.default_rng(4))
    no_ramp = simulate(wp, gl, gl.default_params(freeze_saturated=True), config=cfg, current=PaperCurrent(),
                       rng=np.random.default_rng(4))
    lim = math.radians(20.0) * (1.0 - 1e-9)
    way = Waypoints(wp)
    s = gl.initial_state(params)
    since = (math.inf, math.inf)
    n_ramp = 0
    for j in range(len(r)):
        sat = (False, False)
        if j > 0:
            sat = (abs(r["delta_r"][j - 1]) >= lim,
                   abs(r["theta_d"][j - 1]) >= THETA_D_MAX * (1.0 - 1e-9) or abs(r["delta_s"][j - 1]) >= lim)
        held = held_planes(params, True, sat)
        gain = tuple(1.0 if h else recover_gain(params, t + DT) for h, t in zip(held, since))
        n_ramp += any(g < 1.0 for g in gain)
        cmd, diag, s = gl.step(params, s, way.segment(int(r["k_active"][j])), (r["x"][j], r["y"][j], r["z"][j]), DT,
                               crab=(r["alpha"][j], r["beta"][j]), saturated=sat, adapt_gain=gain)
        since = tuple(0.0 if h else t + DT for h, t in zip(held, since))
        assert (cmd.psi_d, cmd.theta_d, diag.alpha_hat, diag.beta_hat) == (
            r["psi_d"][j], r["theta_d"][j], r["alpha_hat"][j], r["beta_hat"][j]), j
    assert n_ramp >= 20  # the ramp was exercised
    assert not np.array_equal(r["beta_hat"], no_ramp["beta_hat"])  # and it changes the run
