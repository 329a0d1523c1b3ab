"""Metrics on analytic signals: RMSE of a sine, offsets, wrap-around, settling of an exponential, spans."""

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvguide.core.errors import ConfigError
from auvguide.metrics import (
    METRIC_KEYS,
    Span,
    angle_error,
    angle_rmse_deg,
    completion_index,
    compute_metrics,
    mae,
    max_abs,
    rms,
    rms_rate,
    rmse,
    settling_time,
    total_variation,
)

DT = 0.1
T = np.arange(0.0, 200.0, DT)  # 2000 samples


# ------------------------------------------------------------------------------------- primitives


def test_sine_over_whole_periods():
    A, w = 3.0, 2 * math.pi / 10.0  # 20 whole periods in 200 s
    e = A * np.sin(w * T)
    assert rmse(e) == pytest.approx(A / math.sqrt(2), rel=1e-9)
    # mean |sin| of N equally spaced samples per period (N even) is (2/N) cot(pi/N), -> 2/pi
    N = 100
    assert mae(e) == pytest.approx(A * (2 / N) / math.tan(math.pi / N), rel=1e-12)
    assert mae(e) == pytest.approx(2 * A / math.pi, rel=1e-3)
    assert max_abs(e) == pytest.approx(A, rel=1e-6)
    assert rms(e) == rmse(e)


def test_constant_offsets():
    e = np.full(50, -1.5)
    assert rmse(e) == 1.5 and mae(e) == 1.5 and max_abs(e) == 1.5
    # offset plus zero-mean sine: rmse^2 = c^2 + A^2/2
    e = 2.0 + 1.0 * np.sin(2 * math.pi * T / 10.0)
    assert rmse(e) == pytest.approx(math.sqrt(4.0 + 0.5), rel=1e-9)
    assert total_variation(np.full(10, 7.0)) == 0.0


def test_nan_propagates():
    e = np.array([0.0, 1.0, np.nan])
    assert math.isnan(rmse(e)) and math.isnan(mae(e)) and math.isnan(max_abs(e))


def test_angle_differences_are_wrapped():
    est = np.radians([179.0, -179.0, 10.0])
    true = np.radians([-179.0, 179.0, 10.0])
    np.testing.assert_allclose(np.degrees(angle_error(est, true)), [-2.0, 2.0, 0.0], atol=1e-12)
    assert angle_rmse_deg(est, true) == pytest.approx(math.sqrt((4 + 4 + 0) / 3), rel=1e-12)
    # a constant 3 deg bias measured across the +-pi seam
    true = np.radians(np.linspace(170.0, 190.0, 41))
    assert angle_rmse_deg(true + math.radians(3.0), (true + math.pi) % (2 * math.pi) - math.pi) == pytest.approx(3.0)


def test_total_variation_of_yaw_across_the_seam():
    # heading turning steadily through +-180 deg: 20 deg of change, not 340
    psi = np.radians(np.linspace(170.0, 190.0, 21))
    psi = (psi + math.pi) % (2 * math.pi) - math.pi
    assert total_variation(psi, angular=True) == pytest.approx(math.radians(20.0), rel=1e-9)
    assert total_variation(psi) > math.radians(300.0)  # unwrapped differences see the jump
    t = np.arange(21) * 0.5
    assert rms_rate(t, psi, angular=True) == pytest.approx(math.radians(1.0) / 0.5, rel=1e-9)


def test_total_variation_and_rms_of_a_sine():
    A = 0.2
    x = A * np.sin(2 * math.pi * T / 20.0)  # 10 periods: TV = 4 A per period
    # the samples hit every peak; the last sample is 0.1 s short of the tenth period's end
    assert total_variation(x) == pytest.approx(10 * 4 * A - A * math.sin(2 * math.pi * DT / 20.0), rel=1e-9)
    assert rms(x) == pytest.approx(A / math.sqrt(2), rel=1e-9)
    w = 2 * math.pi / 20.0
    assert rms_rate(T, x) == pytest.approx(A * w / math.sqrt(2), rel=1e-3)


@pytest.mark.parametrize("e0, lam, thr", [(10.0, 0.2, 0.5), (3.0, 1.0, 0.01), (100.0, 0.05, 1.0)])
def test_settling_time_of_an_exponential(e0, lam, thr):
    e = e0 * np.exp(-lam * T)
    ts = math.log(e0 / thr) / lam
    got = settling_time(T, e, thr)
    assert 0.0 <= got - ts <= DT + 1e-12  # within one sample, never early
    # sign does not matter
    assert settling_time(T, -e, thr) == got


def test_settling_time_edge_cases():
    t = np.arange(5.0)
    assert settling_time(t, [0.1, 0.2, 0.0, 0.1, 0.0], 1.0) == 0.0  # below throughout
    assert math.isnan(settling_time(t, [0, 0, 0, 0, 2.0], 1.0))  # not settled at the end
    assert settling_time(t, [0, 2.0, 0, 0, 0], 1.0) == 2.0  # re-entry counts
    assert settling_time(t, [0, 1.0, 0, 0, 0], 1.0) == 2.0  # equal to threshold is not below
    assert settling_time(t, [0, np.nan, 0, 0, 0], 1.0) == 2.0  # NaN is not settled
    with pytest.raises(ConfigError, match="threshold"):
        settling_time(t, np.zeros(5), 0.0)


def test_primitive_validation():
    with pytest.raises(ConfigError, match="e"):
        rmse([])
    with pytest.raises(ConfigError, match="true"):
        angle_rmse_deg([0.0, 1.0], [0.0])
    with pytest.raises(ConfigError, match="t"):
        rms_rate([0.0, 0.0, 1.0], [1.0, 2.0, 3.0])
    with pytest.raises(ConfigError, match="e"):
        rmse(np.zeros((2, 2)))


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-1e3, 1e3).filter(lambda v: v == 0.0 or abs(v) > 1e-100), min_size=1, max_size=50))
def test_ordering_of_error_norms(xs):
    e = np.array(xs)
    assert mae(e) <= rmse(e) * (1 + 1e-12) + 1e-300
    assert rmse(e) <= max_abs(e) * (1 + 1e-12) + 1e-300


# ----------------------------------------------------------------------------------- compute_metrics


def make_run(n_waypoints=5, complete_at=None, n=len(T)):
    """Channels of a synthetic run: known errors, crab angles and commands on the 0.1 s grid."""
    t = T[:n]
    k = np.minimum(np.floor(t / 40.0), n_waypoints - 2)  # a waypoint every 40 s, never completes
    if complete_at is not None:
        k = np.where(t >= complete_at, n_waypoints - 1, np.minimum(k, n_waypoints - 2))
    beta = np.radians(10.0) * np.ones_like(t)
    return {
        "t": t,
        "k_active": k.astype(float),
        "y_e": 2.0 * np.sin(2 * math.pi * t / 10.0),
        "z_e": np.full_like(t, -0.5),
        "beta": beta,
        "beta_hat": beta + np.radians(2.0),
        "alpha": np.radians(179.0) * np.ones_like(t),
        "alpha_hat": np.radians(-179.0) * np.ones_like(t),  # 2 deg away across the seam
        "psi_d": np.zeros_like(t),
        "theta_d": np.full_like(t, 0.1),
        "delta_r": 0.3 * np.sin(2 * math.pi * t / 20.0),
        "delta_s": np.full_like(t, -0.05),
    }


def test_compute_metrics_values_on_a_completed_run():
    run = make_run(complete_at=100.0)
    m = compute_metrics(run, n_waypoints=5)
    assert list(m) == list(METRIC_KEYS) and all(isinstance(v, float) for v in m.values())
    assert m["completed"] == 1.0 and m["t_complete_s"] == pytest.approx(100.0)
    assert m["t_end_s"] == pytest.approx(T[-1])
    assert m["span_start_s"] == 0.0 and m["span_end_s"] == pytest.approx(100.0 - DT)
    assert m["n_samples"] == 1000.0  # 0 .. 99.9 s: 10 whole periods of y_e
    assert m["rmse_cross_track_m"] == pytest.approx(2.0 / math.sqrt(2), rel=1e-9)
    assert m["max_cross_track_m"] == pytest.approx(2.0, rel=1e-6)
    assert m["rmse_vertical_track_m"] == 0.5 and m["mae_vertical_track_m"] == 0.5
    assert m["max_vertical_track_m"] == 0.5
    assert m["settling_time_vertical_track_s"] == 0.0  # 0.5 < 1.0 throughout
    # |2 sin(2 pi t / 10)| >= 1 last on [95.83, 99.17] s inside the span (which ends at 99.9 s)
    assert m["settling_time_cross_track_s"] == pytest.approx(99.2)
    assert m["rmse_beta_deg"] == pytest.approx(2.0, rel=1e-9)
    assert m["rmse_alpha_deg"] == pytest.approx(2.0, rel=1e-9)
    assert m["tv_psi_d_rad"] == 0.0 and m["rms_rate_psi_d_rad_s"] == 0.0
    assert m["rms_theta_d_rad"] == pytest.approx(0.1) and m["tv_theta_d_rad"] == 0.0
    # 5 periods in 100 s, last sample 0.1 s short of the end
    assert m["tv_delta_r_rad"] == pytest.approx(5 * 4 * 0.3 - 0.3 * math.sin(2 * math.pi * DT / 20.0), rel=1e-9)
    assert m["rms_delta_r_rad"] == pytest.approx(0.3 / math.sqrt(2), rel=1e-9)
    assert m["rms_delta_s_rad"] == pytest.approx(0.05) and m["tv_delta_s_rad"] == 0.0


def test_a_run_that_never_completes_counts_to_its_end_and_is_flagged():
    run = make_run()
    m = compute_metrics(run, n_waypoints=5)
    assert m["completed"] == 0.0 and math.isnan(m["t_complete_s"])
    assert m["span_end_s"] == m["t_end_s"] == pytest.approx(T[-1])
    assert m["n_samples"] == len(T)
    assert m["rmse_cross_track_m"] == pytest.approx(math.sqrt(2.0), rel=1e-9)
    # the same channels against a shorter path do complete (k reaches 3 at t = 120 s)
    m4 = compute_metrics(run, n_waypoints=4)
    assert m4["completed"] == 1.0 and m4["t_complete_s"] == pytest.approx(120.0)


def test_span_selection():
    run = make_run(complete_at=100.0)
    # exclude a 50 s start-up transient: 50.0 .. 99.9 s, 5 periods of y_e
    m = compute_metrics(run, n_waypoints=5, span=Span(start=50.0))
    assert m["span_start_s"] == pytest.approx(50.0) and m["n_samples"] == 500.0
    assert m["rmse_cross_track_m"] == pytest.approx(math.sqrt(2.0), rel=1e-9)
    # errors only before t = 50 s: excluded by the span
    run["z_e"] = np.where(run["t"] < 50.0, 9.0, 0.0)
    m = compute_metrics(run, n_waypoints=5, span=Span(start=50.0))
    assert m["max_vertical_track_m"] == 0.0 and m["settling_time_vertical_track_s"] == pytest.approx(50.0)
    m0 = compute_metrics(run, n_waypoints=5)
    assert m0["max_vertical_track_m"] == 9.0 and m0["settling_time_vertical_track_s"] == pytest.approx(50.0)
    # "run": also the extension after completion
    mr = compute_metrics(run, n_waypoints=5, span=Span(end="run"))
    assert mr["n_samples"] == len(T) and mr["span_end_s"] == pytest.approx(T[-1])
    assert mr["completed"] == 1.0 and mr["t_complete_s"] == pytest.approx(100.0)


def test_errors_after_completion_are_not_counted():
    run = make_run(complete_at=100.0)
    run["y_e"] = np.where(run["t"] >= 100.0, 50.0, 0.0)  # huge error on the extension only
    m = compute_metrics(run, n_waypoints=5)
    assert m["max_cross_track_m"] == 0.0 and m["rmse_cross_track_m"] == 0.0
    assert compute_metrics(run, n_waypoints=5, span=Span(end="run"))["max_cross_track_m"] == 50.0


def test_settling_threshold_and_exponential_in_compute_metrics():
    run = make_run(complete_at=150.0)
    run["y_e"] = 8.0 * np.exp(-0.1 * run["t"])
    m = compute_metrics(run, n_waypoints=5, settling_threshold=0.5)
    ts = math.log(8.0 / 0.5) / 0.1
    assert 0.0 <= m["settling_time_cross_track_s"] - ts <= DT + 1e-12


def test_any_mapping_works_and_missing_channels_give_nan():
    run = make_run(complete_at=100.0)
    df = pd.DataFrame(run)
    a = compute_metrics(run, n_waypoints=5)
    b = compute_metrics(df, n_waypoints=5)
    assert a == b

    class ResultLike:  # only __getitem__, like SimulationResult
        def __init__(self, d):
            self._d = d

        def __getitem__(self, k):
            return self._d[k]

    minimal = {k: run[k] for k in ("t", "k_active", "y_e", "z_e")}
    m = compute_metrics(ResultLike(minimal), n_waypoints=5)
    assert list(m) == list(METRIC_KEYS)
    assert m["rmse_cross_track_m"] == a["rmse_cross_track_m"]
    for key in ("rmse_beta_deg", "rmse_alpha_deg", "tv_psi_d_rad", "rms_delta_s_rad", "rms_rate_theta_d_rad_s"):
        assert math.isnan(m[key])


def test_compute_metrics_validation():
    run = make_run()
    with pytest.raises(ConfigError, match="channels"):
        compute_metrics({"t": run["t"]}, n_waypoints=5)
    with pytest.raises(ConfigError, match="n_waypoints"):
        compute_metrics(run, n_waypoints=1)
    with pytest.raises(ConfigError, match="span"):
        compute_metrics(run, n_waypoints=5, span=Span(start=1e6))
    with pytest.raises(ConfigError, match="span.end"):
        Span(end="finish")
    bad = dict(run, y_e=run["y_e"][:-1])
    with pytest.raises(ConfigError, match="y_e"):
        compute_metrics(bad, n_waypoints=5)
    with pytest.raises(ConfigError, match="settling_threshold"):
        compute_metrics(run, n_waypoints=5, settling_threshold=-1.0)


def test_completion_index():
    assert completion_index([0, 0, 1, 2, 3, 3], 4) == 4
    assert completion_index([0, 1, 2, 2], 4) is None
    assert completion_index(np.array([0.0, 1.0]), 2) == 1
