"""NavFilter against known answers: a constant DR velocity bias, a known jump, the gate, a delayed fix."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvguide.core.errors import ConfigError
from auvguide.navigation.filter import NavFilter, NavFilterParams, body_to_ned_horizontal


def test_constant_bias_is_estimated_and_removed():
    # true velocity 1.5 m/s north; the DR velocity reads b too much; exact fixes every second
    b = np.array([0.03, -0.02])
    v_true = np.array([1.5, 0.0])
    f = NavFilter(NavFilterParams(sigma_gps=0.1, bias_walk=1e-4), p0=(0.0, 0.0))
    p = np.zeros(2)
    dt = 0.2
    for k in range(1, 1501):  # 300 s
        p = p + dt * v_true
        f.predict(dt, v_true + b)
        if k % 5 == 0:
            assert f.fix(p).accepted
    assert f.correction == pytest.approx((-b[0], -b[1]), abs=2e-3)
    assert f.position == pytest.approx(tuple(p), abs=0.2)
    # then 100 s of dead reckoning without fixes: the estimated correction keeps the error small
    for _ in range(500):
        p = p + dt * v_true
        f.predict(dt, v_true + b)
    assert math.hypot(*(np.array(f.position) - p)) < 0.5  # uncorrected DR would be 3.6 m off


def test_known_jump_is_the_kalman_gain_and_is_spread_over_blend_s():
    prm = NavFilterParams(sigma_p0=3.0, sigma_gps=2.5, blend_s=20.0)
    f = NavFilter(prm, p0=(0.0, 0.0))
    r = f.fix((8.0, 0.0))
    k = 9.0 / (9.0 + 6.25)
    assert r.accepted and r.correction == pytest.approx((8.0 * k, 0.0))
    assert r.nis == pytest.approx(64.0 / 15.25)
    assert f.position == pytest.approx((8.0 * k, 0.0))
    assert f.output == pytest.approx((0.0, 0.0), abs=1e-12)  # no step at the fix
    q = f.quality()
    assert not q.reliable and q.reason == "blending" and q.offset_m == pytest.approx(8.0 * k)
    # linear ramp: half-way after blend_s / 2 (velocity 0, correction state unchanged: P had no cross terms)
    for _ in range(50):
        f.predict(0.2, (0.0, 0.0))
    assert f.output[0] == pytest.approx(0.5 * 8.0 * k, rel=1e-9)
    steps = []
    prev = f.output[0]
    for _ in range(60):
        f.predict(0.2, (0.0, 0.0))
        steps.append(f.output[0] - prev)
        prev = f.output[0]
    assert f.output == pytest.approx(f.position, abs=1e-12)
    assert max(steps) <= 8.0 * k * 0.2 / 20.0 + 1e-12  # never more than |dp| dt / blend_s per step
    assert f.quality().reliable


def test_gate_rejects_an_impossible_fix_and_flags_it():
    prm = NavFilterParams(reject_hold_s=10.0)
    f = NavFilter(prm, p0=(0.0, 0.0))
    for _ in range(30):
        f.predict(1.0, (1.0, 0.0))
        assert f.fix((f.t * 1.0, 0.0)).accepted
    for _ in range(30):
        f.predict(1.0, (1.0, 0.0))  # let the blend finish
    before = (f.position, f.output, f.P.copy())
    r = f.fix((f.position[0] + 500.0, f.position[1]))
    assert not r.accepted and r.nis > 1000.0 and r.correction == (0.0, 0.0)
    assert (f.position, f.output) == before[:2] and np.array_equal(f.P, before[2])
    assert f.n_rejected == 1 and f.quality().reason == "rejected_fix"
    for _ in range(10):
        f.predict(1.0, (1.0, 0.0))
    assert f.quality().reliable


def test_uncertain_after_long_dead_reckoning():
    f = NavFilter(NavFilterParams(max_sigma_m=5.0), p0=(0.0, 0.0))
    assert f.quality().reliable
    t = 0.0
    while f.quality().reliable:
        f.predict(1.0, (1.5, 0.0))
        t += 1.0
    assert f.quality().reason == "uncertain" and f.sigma_m > 5.0
    # sigma^2 = 2 (sigma_p0^2 + sigma_c0^2 t^2 + pos_walk^2 t + ...) = 25 m^2 at t = 36.9 s
    assert t == 37.0


def test_delayed_fix_is_compared_with_the_estimate_of_its_time():
    f = NavFilter(NavFilterParams(delay_s=1.0), p0=(0.0, 0.0))
    for _ in range(10):
        f.predict(0.2, (2.0, 0.0))
    # the fix of the true position 1 s ago (2 m behind) carries no innovation
    r = f.fix((f.position[0] - 2.0, 0.0))
    assert r.accepted and r.innovation == pytest.approx((0.0, 0.0), abs=1e-9)


def test_coasting_without_velocity_uses_the_last_one():
    f = NavFilter(p0=(0.0, 0.0))
    f.predict(1.0, (1.0, 0.5))
    s0 = f.sigma_m
    f.predict(1.0, None)
    assert f.position == pytest.approx((2.0, 1.0))
    assert f.sigma_m ** 2 - s0 ** 2 > 2 * 0.5 ** 2  # both axes: at least the coasting velocity error over 1 s


def test_params_are_validated():
    with pytest.raises(ConfigError, match="sigma_gps"):
        NavFilterParams(sigma_gps=0.0)
    with pytest.raises(ConfigError, match="delay_s"):
        NavFilterParams(delay_s=20.0, history_s=10.0)
    with pytest.raises(ConfigError, match="fix"):
        NavFilter().fix((math.nan, 0.0))


def test_body_to_ned():
    assert body_to_ned_horizontal(1.0, 0.0, 0.0, 0.0, 0.0, math.pi / 2) == pytest.approx((0.0, 1.0))
    assert body_to_ned_horizontal(1.0, 0.0, 0.0, 0.0, math.radians(60), 0.0) == pytest.approx((0.5, 0.0))


def test_gps_noise_at_the_surface_is_blended_without_a_flag_and_each_correction_ramps_alone():
    rng = np.random.default_rng(3)
    f = NavFilter(NavFilterParams(), p0=(0.0, 0.0))
    p = np.zeros(2)
    flags = []
    for k in range(1, 1501):  # 300 s at 1.5 m/s, fixes of 2.5 m noise at 1 Hz
        p = p + 0.2 * np.array([1.5, 0.0])
        f.predict(0.2, (1.5, 0.0))
        if k % 5 == 0:
            f.fix(p + rng.normal(0.0, 2.5, 2))
        if k > 300:  # after the first minute
            flags.append(f.quality().reason)
    assert "blending" not in flags  # steady per-fix corrections are a few tenths of a metre
    assert f.n_rejected <= 3  # the 99.9 % gate rejects about one noise fix in a thousand
    # two corrections: each is let in over blend_s from its own time
    g = NavFilter(NavFilterParams(blend_s=10.0, sigma_p0=100.0), p0=(0.0, 0.0))
    d1 = g.fix((5.0, 0.0)).correction[0]
    for _ in range(25):
        g.predict(0.2, (0.0, 0.0))
    d2 = g.fix((g.position[0] + 3.0, 0.0)).correction[0]
    for _ in range(25):
        g.predict(0.2, (0.0, 0.0))
    # t = 10 s: the first ramp is done, the second half-way
    assert g.output[0] == pytest.approx(g.position[0] - 0.5 * d2, abs=1e-9) and d1 > 4.9


def test_rzyx_is_a_rotation_and_matches_the_horizontal_helper():
    from auvguide.navigation.filter import rzyx

    R = rzyx(0.1, -0.2, 2.0)
    assert np.allclose(R @ R.T, np.eye(3)) and np.linalg.det(R) == pytest.approx(1.0)
    v = R @ np.array([1.2, 0.3, -0.1])
    assert tuple(v[:2]) == pytest.approx(body_to_ned_horizontal(1.2, 0.3, -0.1, 0.1, -0.2, 2.0))
