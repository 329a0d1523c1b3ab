"""Adaptive laws on the kinematic model: estimates converge to a constant crab angle; rates; comparison with ALOS."""

import math

import numpy as np
import pytest

from auvguide.guidance.fxtlos import AFxTLOSParams
from auvguide.sim.theory import settling_time
from auvguide.paths.segment import Segment
from auvguide.sim.kinematic import simulate

LINE = Segment([0.0, 0.0, 0.0], [1000.0, 0.0, 0.0])
DT = 0.1


def run(law, alpha, beta, *, p0=(0.0, 10.0, 0.0), duration=600.0, path=LINE, **kw):
    return simulate(law, path, duration=duration, dt=DT, p0=p0, alpha=alpha, beta=beta, crab=None, **kw)


@pytest.mark.parametrize("law", ["afxtlos", "tvld-afxtlos"])
@pytest.mark.parametrize("alpha, beta", [(0.05, 0.1), (-0.08, -0.2), (0.0, 0.3)])
def test_estimates_converge_to_constant_crab_angles(law, alpha, beta):
    r = run(law, alpha, beta, p0=(0.0, 10.0, -5.0))
    assert r["alpha_hat"][-1] == pytest.approx(alpha, abs=1e-5)
    assert r["beta_hat"][-1] == pytest.approx(beta, abs=1e-5)
    assert abs(r["y_e"][-1]) < 1e-3 and abs(r["z_e"][-1]) < 1e-3
    # the final state returned by the simulator is the last update
    assert r.final_state.beta_hat == pytest.approx(beta, abs=1e-5)


def test_estimate_saturates_near_the_bound_when_the_crab_angle_exceeds_it():
    # beta = 25 deg > M_beta = 20 deg: the estimate stops inside M_beta + epsilon and the fixed-time
    # term keeps a steady cross-track offset with k ceil(Y)/Delta = tan(beta - beta_hat)
    p = AFxTLOSParams()
    beta = math.radians(25.0)
    r = run("afxtlos", 0.0, beta, params=p, duration=1500.0)
    b = r["beta_hat"]
    assert np.all(np.abs(b) <= p.M_beta + p.epsilon)
    assert b[-1] > p.M_beta
    target = math.tan(beta - b[-1]) * 20.0
    y = r["y_e"][-1]
    assert y + math.sqrt(y) + y**1.5 == pytest.approx(target, rel=1e-3)


def test_quasi_static_adaptation_rate_is_gamma_delta_for_both_laws():
    # once the errors are small, beta_tilde decays like exp(-gamma Delta t) (= 0.04 1/s) for ALOS and AFxTLOS
    for law in ("alos", "afxtlos"):
        r = run(law, 0.05, 0.1, duration=300.0)
        t = r["t"]
        m = (t >= 100.0) & (t < 200.0)
        rate = np.polyfit(t[m], np.log(np.abs(r["beta_hat"][m] - 0.1)), 1)[0]
        assert rate == pytest.approx(-0.002 * 20.0, rel=0.5), law


def test_afxtlos_settles_sooner_than_alos_with_the_same_adaptation_gain():
    # both start with zero estimates against alpha = 0.05, beta = 0.1 rad (the paper's comparison)
    for e0 in (1.0, 10.0, 100.0, 1000.0):
        dur = e0 / 2.0 + 600.0
        t = {}
        for law in ("alos", "afxtlos", "tvld-afxtlos"):
            r = run(law, 0.05, 0.1, p0=(0.0, e0, 0.0), duration=dur)
            t[law] = settling_time(r["t"], r["y_e"], r["z_e"], tol=0.1)
            assert math.isfinite(t[law])
        assert t["afxtlos"] < t["alos"], (e0, t)
        assert t["tvld-afxtlos"] < t["alos"], (e0, t)


def test_sloped_path_estimate_absorbs_the_perturbation():
    # amplitude speed mode, pi_v = 0.2 rad, beta = 0.1: alpha_hat converges not to alpha but to
    # alpha + atan(tan(pi_v)/cos(beta)) - pi_v, the pitch offset that keeps the vehicle on the slope
    L, pv, alpha, beta = 2000.0, 0.2, 0.05, 0.1
    seg = Segment([0, 0, 0], [L * math.cos(pv), 0, -L * math.sin(pv)])
    r = run("afxtlos", alpha, beta, p0=(0.0, 10.0, 5.0), duration=900.0, path=seg, speed_mode="amplitude")
    assert r["alpha_hat"][-1] == pytest.approx(alpha + math.atan(math.tan(pv) / math.cos(beta)) - pv, abs=1e-5)
    assert r["beta_hat"][-1] == pytest.approx(beta, abs=1e-5)
    assert abs(r["z_e"][-1]) < 1e-3
