"""Closed loop of the MSS 3-D ALOS demo (SIMremus100 method 4, HEAD) against the MSS reference run.

Reference: tests/data/mss/simremus100_trajectory_1400s_1Hz.csv (MSS commit 736a3d1, Octave 7.3, RK4,
h = 0.05 s, 1400 s, logged every 20th step). Settings: ALOS (Delta = 20 m, gamma = 0.001, M = 20 deg,
MSS projection freeze), MSS 5 m switching sphere applied on the next call, integral SMC heading, HEAD
pitch PID, LOS observers (K_f = 0.5, HEAD version, r_d clipped at 5 deg/s), rpm ramp 0.1 rpm/step from
1000 to 1300 rpm, w_c = 0.1 m/s, MSS order of operations, psi_0 along the first segment, u_0 = 1 m/s.

The demo adds white noise to Vc (0.002 m/s) and betaVc (0.001 rad) every step; the CSV keeps only
every 20th value, so the other 19 are unknown. The logged Vc/betaVc are replayed with linear
interpolation (after 500/800 s the current is a filtered, smooth signal, which interpolation follows;
before, the noise is white either way). Measured max deviations over 1400 s (numba build):

    replay  |dx| m   |dy| m   |dz| m   |dpsi| rad  |dtheta| rad   switch times - h vs README
    linear  0.0157   0.0180   0.0016   0.00091    3.2e-5        identical (100.55 ... 1080.85)
    hold    0.0334   0.0268   0.0031   0.00195    9.8e-5        identical

Both replays are legitimate reconstructions of the unknown noise, so the deviation of the cruder one
(hold) is the scale the data cannot resolve. Tolerance: twice the hold deviation (0.07 m horizontal,
0.006 m depth, 0.004 rad heading, 2e-4 rad pitch); switch times within one step (h = 0.05 s, about
0.1 m of travel at 2 m/s). ``test_tolerances_reject_other_readings`` shows that the tolerances are
tight enough to reject each plausible alternative reading of the demo (another observer version, the
sampled order of operations, Euler integration, switching in the same call).
"""

import math

import numpy as np
import pytest

from auvguide.control import AutopilotConfig
from auvguide.environment import ReplayCurrent
from auvguide.guidance.alos import ALOSParams
from auvguide.paths.switching import AcceptanceSphere, MssAcceptanceSphere
from auvguide.sim.loop import SimConfig, simulate
from tests.conftest import mss_csv

WPTS = np.array([[0, -20, -100, 0, 200, 200, 400], [0, 200, 600, 950, 1300, 1800, 2200],
                 [0, 10, 100, 100, 50, 50, 50]], dtype=float).T
MSS_SWITCH_TIMES = (100.55, 282.2, 447.45, 640.65, 864.85, 1080.85)  # README, decision calls
ALOS_MSS = ALOSParams(Delta_h=20, Delta_v=20, gamma_h=0.001, gamma_v=0.001, M_theta=math.radians(20),
                      mss_projection=True)


@pytest.fixture(scope="module")
def ref():
    return mss_csv("simremus100_trajectory_1400s_1Hz.csv")


def run(ref, method="linear", autopilot=None, **cfg):
    cur = ReplayCurrent(t=ref.t.to_numpy(), Vc=ref.Vc.to_numpy(), betaVc=ref.betaVc.to_numpy(), w_c=0.1, method=method)
    return simulate(WPTS, "alos", ALOS_MSS, config=SimConfig.mss_demo(**cfg),
                    autopilot=autopilot or AutopilotConfig.mss_method4(), switching=MssAcceptanceSphere(R=5.0),
                    current=cur)


TOL = {"x": 0.07, "y": 0.07, "z": 0.006, "psi": 0.004, "theta": 2e-4}


def exceeds(d):
    """The names of the deviations above the tolerance."""
    return [k for k, v in d.items() if v > TOL[k]]


def deviations(r, ref):
    n = min(len(r), len(ref))
    d = {}
    for ours, theirs in (("x", "x_n"), ("y", "y_n"), ("z", "z_n"), ("psi", "psi"), ("theta", "theta")):
        d[ours] = float(np.max(np.abs(r[ours][:n] - ref[theirs].to_numpy()[:n])))
    return d


def test_mss_demo_follows_reference(ref):
    r = run(ref)
    assert len(r) == 1401
    np.testing.assert_array_equal(r["t"], ref.t.to_numpy())
    d = deviations(r, ref)
    print("deviation (linear replay):", d)
    assert not exceeds(d), d
    # the ramp is deterministic: the logged rpm is reproduced exactly up to float accumulation
    np.testing.assert_allclose(r["n_rpm"], ref.ui_n_rpm.to_numpy(), atol=1e-9)
    # commands: the model input is [delta_r, -delta_s, n]
    assert np.max(np.abs(r["delta_r"] - ref.ui_delta_r.to_numpy())) < 0.01
    assert np.max(np.abs(-r["delta_s"] - ref.ui_delta_s.to_numpy())) < 0.002
    # references used at each step (CSV psi_d/theta_d are the observer outputs before the update)
    assert np.max(np.abs(r["psi_ref"] - ref.psi_d.to_numpy())) < 0.005
    assert np.max(np.abs(r["theta_ref"] - ref.theta_d.to_numpy())) < 5e-4
    assert np.max(np.abs(r["beta_hat"] - ref.beta_c_hat.to_numpy())) < 0.003
    # largest logged rudder angle (1 Hz samples; the 20 deg saturation falls between them)
    assert np.max(np.abs(r["delta_r"])) == pytest.approx(np.max(np.abs(ref.ui_delta_r)), abs=0.005)


def test_mss_demo_switch_times(ref):
    r = run(ref)
    t_start = r.meta["t_segment_start"]
    # MSS decides a switch in one call and uses the new segment from the next call (h later);
    # the README times are the deciding calls, so ours = README + h, to within one step.
    for k, t_mss in enumerate(MSS_SWITCH_TIMES, start=1):
        assert abs((t_start[k] - 0.05) - t_mss) <= 0.05 + 1e-9, (k, t_start[k], t_mss)
    assert r.status == "timeout" or r.status == "completed"
    assert r.t_complete == pytest.approx(t_start[-1])
    # the logged active index (1-based, after the call) changes exactly one record later than ours
    k_ref = ref.k_active_after.to_numpy() - 1  # 0-based segment after the call
    k_ours = r["k_active"]
    assert np.count_nonzero(k_ours != k_ref) <= 6


def test_hold_replay_is_within_tolerance(ref):
    assert not exceeds(deviations(run(ref, method="hold"), ref))


@pytest.mark.parametrize(
    "case",
    ["observer-2024-04", "observer-2024-08", "sampled-order", "euler", "same-call-switching"],
)
def test_tolerances_reject_other_readings(ref, case):
    # measured (1400 s): 2024-04 observer dtheta 7.2e-4; 2024-08 dpsi 0.021; sampled order dz 0.016,
    # dpsi 0.010; Euler dz 0.011, dpsi 0.0096; same-call switching dpsi 0.0091
    if case == "same-call-switching":
        cur = ReplayCurrent(t=ref.t.to_numpy(), Vc=ref.Vc.to_numpy(), betaVc=ref.betaVc.to_numpy(), w_c=0.1, method="linear")
        r = simulate(WPTS, "alos", ALOS_MSS, config=SimConfig.mss_demo(), autopilot=AutopilotConfig.mss_method4(),
                     switching=AcceptanceSphere(R=5.0), current=cur)
    elif case.startswith("observer"):
        r = run(ref, autopilot=AutopilotConfig.mss_method4(observer_version=case[len("observer-"):]))
    elif case == "sampled-order":
        r = run(ref, order="sampled")
    else:
        r = run(ref, integrator="euler")
    d = deviations(r, ref)
    assert exceeds(d), d


def test_mss_demo_quaternion_run():
    # simremus100_trajectory_quat_1400s_5s.csv: the same demo with MSS's quaternion step, logged every
    # 100th step, so 99 of 100 noise values are unknown. Measured max deviations (linear / hold replay):
    # x 0.088 / 0.113 m, y 0.092 / 0.165 m, z 0.010 / 0.016 m, psi 0.0038 / 0.0076 rad.
    # Tolerance as above: twice the hold deviation.
    ref = mss_csv("simremus100_trajectory_quat_1400s_5s.csv")
    cur = ReplayCurrent(t=ref.t.to_numpy(), Vc=ref.Vc.to_numpy(), betaVc=ref.betaVc.to_numpy(), w_c=0.1, method="linear")
    r = simulate(WPTS, "alos", ALOS_MSS, config=SimConfig.mss_demo(integrator="quat", record_every=100),
                 autopilot=AutopilotConfig.mss_method4(), current=cur)
    assert len(r) == len(ref) == 281
    assert np.max(np.abs(r["x"] - ref.x_n.to_numpy())) < 0.23
    assert np.max(np.abs(r["y"] - ref.y_n.to_numpy())) < 0.33
    assert np.max(np.abs(r["z"] - ref.z_n.to_numpy())) < 0.032
    psi_ref = np.arctan2(2 * (ref.eta * ref.eps3 + ref.eps1 * ref.eps2), 1 - 2 * (ref.eps2**2 + ref.eps3**2)).to_numpy()
    assert np.max(np.abs(np.mod(r["psi"] - psi_ref + np.pi, 2 * np.pi) - np.pi)) < 0.015
