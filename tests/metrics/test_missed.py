"""Missed-waypoint detection of compute_metrics on hand-made traces."""

import math

import numpy as np
import pytest

from auvguide.metrics import compute_metrics

WPTS = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [100.0, 100.0, 0.0]])


def trace(points, k_active):
    p = np.asarray(points, dtype=float)
    k = np.asarray(k_active, dtype=float)
    x_e = np.empty(len(p))
    for i, (pt, kk) in enumerate(zip(p, k.astype(int))):
        a, b = WPTS[min(kk, 1)], WPTS[min(kk, 1) + 1]
        d = (b - a) / np.linalg.norm(b - a)
        x_e[i] = (pt - a) @ d
    n = len(p)
    return {"t": np.arange(n) * 1.0, "x": p[:, 0], "y": p[:, 1], "z": p[:, 2], "x_e": x_e, "k_active": k,
            "y_e": np.full(n, 0.5), "z_e": np.zeros(n)}


def test_switch_inside_the_sphere_is_not_a_miss():
    ch = trace([[0, 0, 0], [50, 0, 0], [98, 0, 0], [100, 50, 0], [100, 99, 0], [100, 120, 0]], [0, 0, 1, 1, 2, 2])
    m = compute_metrics(ch, n_waypoints=3, waypoints=WPTS, acceptance_radius=4.0)
    assert m["n_missed_waypoints"] == 0 and m["accepted_all"] == 1.0 and math.isnan(m["t_first_miss_s"])


def test_switch_by_a_fallback_far_from_the_waypoint_is_a_miss():
    # the switch to segment 1 happens 6 m beside waypoint 1 (outside R = 4)
    ch = trace([[0, 0, 0], [50, 6, 0], [100, 6, 0], [100, 50, 0], [100, 99, 0], [100, 120, 0]], [0, 0, 1, 1, 2, 2])
    m = compute_metrics(ch, n_waypoints=3, waypoints=WPTS, acceptance_radius=4.0)
    assert m["n_missed_waypoints"] == 1 and m["t_first_miss_s"] == 2.0
    assert m["completed"] == 1.0 and m["accepted_all"] == 0.0
    # with R = 8 the same trace accepts every waypoint
    m8 = compute_metrics(ch, n_waypoints=3, waypoints=WPTS, acceptance_radius=8.0)
    assert m8["n_missed_waypoints"] == 0 and m8["accepted_all"] == 1.0


def test_a_run_stuck_past_its_waypoint_counts_to_the_miss():
    pts = [[0, 0, 0], [50, 0, 0], [95, 6, 0], [101, 6, 0], [150, 6, 0], [300, 6, 0]]
    ch = trace(pts, [0, 0, 0, 0, 0, 0])
    m = compute_metrics(ch, n_waypoints=3, waypoints=WPTS, acceptance_radius=4.0)
    assert m["completed"] == 0.0 and m["n_missed_waypoints"] == 1
    assert m["t_first_miss_s"] == 3.0 and m["span_end_s"] == 3.0 and m["n_samples"] == 4
    assert m["rmse_cross_track_m"] == 0.5
    # without the waypoints, nothing is detected and the span runs to the end
    m0 = compute_metrics(ch, n_waypoints=3)
    assert math.isnan(m0["n_missed_waypoints"]) and m0["span_end_s"] == 5.0


def test_crab_rmse_skips_low_speed_samples():
    n = 100
    t = np.arange(n) * 0.1
    u = np.where(t < 2.0, 0.1, 2.0)
    beta = np.where(t < 2.0, np.radians(120.0), np.radians(5.0))  # huge while at rest
    ch = {"t": t, "k_active": np.zeros(n), "u": u, "beta": beta, "beta_hat": np.radians(4.0) * np.ones(n),
          "alpha": np.zeros(n), "alpha_hat": np.radians(1.0) * np.ones(n)}
    m = compute_metrics(ch, n_waypoints=2)
    assert m["n_crab_samples"] == 80
    assert m["rmse_beta_deg"] == pytest.approx(1.0) and m["rmse_alpha_deg"] == pytest.approx(1.0)
    m0 = compute_metrics(ch, n_waypoints=2, crab_min_surge=0.0)
    assert m0["n_crab_samples"] == 100 and m0["rmse_beta_deg"] > 50.0
