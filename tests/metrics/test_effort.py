"""Effort and energy metrics against analytic cases (docs/metrics.md, "Effort and energy")."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvguide.core.errors import ConfigError
from auvguide.metrics import compute_metrics
from auvguide.metrics.effort import (
    fin_activity,
    hold_weights,
    propeller_thrust_torque,
    propulsive_energy,
    saturation_time,
    shaft_energy,
    water_relative_velocity,
)
from auvguide.vehicles.remus100 import Remus100Params


def test_fin_activity_of_a_sine_is_four_amplitudes_per_period():
    # delta = A sin(2 pi f t) over k whole periods: integral |d delta/dt| dt = 4 A k
    A, f, k = math.radians(7.0), 0.2, 6
    t = np.linspace(0.0, k / f, 20001)
    assert fin_activity(A * np.sin(2 * math.pi * f * t)) == pytest.approx(4 * A * k, rel=1e-6)
    assert fin_activity(np.full(50, 0.3)) == 0.0
    assert fin_activity([0.1]) == 0.0


def test_saturation_time_of_a_clipped_sine():
    # |A sin| >= L for a fraction 1 - (2/pi) asin(L/A) of the time; a clipped sine sits exactly at L
    A, L, f, k = 0.5, math.radians(20.0), 0.1, 5
    t = np.linspace(0.0, k / f, 200001)
    d = np.clip(A * np.sin(2 * math.pi * f * t), -L, L)
    expected = (k / f) * (1.0 - 2.0 / math.pi * math.asin(L / A))
    assert saturation_time(t, d, L) == pytest.approx(expected, rel=1e-3)
    assert saturation_time(t, 0.5 * d, L) == 0.0
    assert math.isnan(saturation_time([0.0, 1.0], [0.0, math.nan], L))
    with pytest.raises(ConfigError, match="limit"):
        saturation_time(t, d, 0.0)


def test_hold_weights_cover_the_span_plus_one_interval():
    t = np.arange(0.0, 10.0, 0.1)
    w = hold_weights(t)
    assert w.sum() == pytest.approx(t[-1] - t[0] + 0.1)
    with pytest.raises(ConfigError, match="increasing"):
        hold_weights([0.0, 0.0, 1.0])


def test_constant_thrust_energy_is_thrust_times_speed_times_time():
    t = np.arange(0.0, 100.0, 0.1)  # 1000 samples, each standing for 0.1 s: 100 s
    assert propulsive_energy(t, np.full(t.size, 20.0), np.full(t.size, 2.0), 0.1) == pytest.approx(0.9 * 20 * 2 * 100)
    assert propulsive_energy(t, np.full(t.size, 20.0), np.full(t.size, 2.0), 0.0) == pytest.approx(4000.0)
    # shaft: 2 pi n Q, n = 1200 rpm = 20 rev/s, Q = 0.5 N m, 100 s
    assert shaft_energy(t, np.full(t.size, 1200.0), np.full(t.size, 0.5)) == pytest.approx(2 * math.pi * 20 * 0.5 * 100)
    with pytest.raises(ConfigError, match="thrust_deduction"):
        propulsive_energy(t, np.ones(t.size), np.ones(t.size), 1.0)


def test_propeller_model_matches_the_remus100_figures():
    # MSS remus100.m propeller at 1525 rpm: 116.3 N at U = 0, 88.1 N at 1 m/s, 59.9 N at 2 m/s,
    # 45.8 N at 2.5 m/s (Va = 0.944 U)
    U = np.array([0.0, 1.0, 2.0, 2.5])
    T, Q = propeller_thrust_torque(np.full(4, 1525.0), 0.944 * U)
    assert T == pytest.approx([116.3, 88.1, 59.9, 45.8], abs=0.06)
    assert np.all(Q > 0) and np.all(np.diff(Q) < 0)
    # saturation at 1525 rpm inside the model
    T2, _ = propeller_thrust_torque(np.array([3000.0]), np.array([0.0]))
    assert T2[0] == pytest.approx(T[0])
    # reverse: no advance-speed term, thrust negative
    T3, Q3 = propeller_thrust_torque(np.array([-1000.0]), np.array([1.0]))
    assert T3[0] < 0 and Q3[0] < 0
    # open-water efficiency J K_T / (2 pi K_Q) below 1 at the operating point
    n_p, Va = 1300 / 60, 0.944 * 2.0
    Tn, Qn = propeller_thrust_torque(np.array([1300.0]), np.array([Va]))
    eta0 = Tn[0] * Va / (2 * math.pi * n_p * Qn[0])
    assert 0.3 < eta0 < 1.0


def test_water_relative_velocity_removes_the_current():
    u_r, v_r, w_r = water_relative_velocity([1.0], [0.0], [0.1], [0.0], [0.5], [0.0], [0.1])
    assert (u_r[0], v_r[0], w_r[0]) == pytest.approx((0.5, 0.0, 0.0))
    u_r, v_r, _ = water_relative_velocity([0.0], [0.0], [0.0], [0.0], [1.0], [math.pi / 2], [0.0])
    assert (u_r[0], v_r[0]) == pytest.approx((0.0, -1.0), abs=1e-12)


def _channels(n=2001, dt=0.1):
    t = np.arange(n) * dt
    z = np.zeros(n)
    A = math.radians(10.0)
    ch = {name: z.copy() for name in ("x_e", "y_e", "z_e", "alpha_hat", "beta_hat", "alpha", "beta", "psi_d",
                                      "theta_d", "v", "w", "psi", "Vc", "betaVc", "w_c")}
    ch.update(t=t, k_active=z.copy(), u=np.full(n, 2.0), U=np.full(n, 2.0), n_rpm=np.full(n, 1200.0),
              delta_r=A * np.sin(2 * math.pi * 0.1 * t), delta_s=np.full(n, math.radians(20.0)))
    return ch


def test_compute_metrics_reports_effort_and_energy():
    ch = _channels()
    m = compute_metrics(ch, n_waypoints=2, fin_limit=math.radians(20.0))
    A = math.radians(10.0)
    assert m["fin_activity_delta_r_rad"] == pytest.approx(4 * A * 20, rel=1e-3)  # 20 periods of 10 s
    assert m["fin_activity_delta_s_rad"] == 0.0
    span = 2001 * 0.1
    assert m["t_saturated_delta_s_s"] == pytest.approx(span)
    assert m["t_saturated_delta_r_s"] == 0.0
    T, Q = propeller_thrust_torque(np.array([1200.0]), np.array([0.944 * 2.0]))
    assert m["energy_propulsive_J"] == pytest.approx(0.9 * T[0] * 2.0 * span)
    assert m["energy_shaft_J"] == pytest.approx(2 * math.pi * 20.0 * Q[0] * span)
    assert m["propulsive_efficiency"] == pytest.approx(m["energy_propulsive_J"] / m["energy_shaft_J"])
    # without the fin limit the saturation times are NaN; without the propeller channels energy is NaN
    m2 = compute_metrics({k: v for k, v in ch.items() if k != "n_rpm"}, n_waypoints=2)
    assert math.isnan(m2["t_saturated_delta_r_s"]) and math.isnan(m2["energy_shaft_J"])
    with pytest.raises(ConfigError, match="fin_limit"):
        compute_metrics(ch, n_waypoints=2, fin_limit=-1.0)


def test_energy_uses_the_vehicles_advance_speed_option():
    ch = _channels()
    ch["Vc"] = np.full(ch["t"].size, 0.5)  # head-on current against psi = 0: through the water 2.5 m/s
    ch["betaVc"] = np.full(ch["t"].size, math.pi)
    mss = compute_metrics(ch, n_waypoints=2, vehicle=Remus100Params())
    rel = compute_metrics(ch, n_waypoints=2, vehicle=Remus100Params(propeller_relative_speed=True))
    T_g, _ = propeller_thrust_torque(np.array([1200.0]), np.array([0.944 * 2.0]))
    T_r, _ = propeller_thrust_torque(np.array([1200.0]), np.array([0.944 * 2.5]))
    span = 2001 * 0.1
    assert mss["energy_propulsive_J"] == pytest.approx(0.9 * T_g[0] * 2.5 * span)
    assert rel["energy_propulsive_J"] == pytest.approx(0.9 * T_r[0] * 2.5 * span)
