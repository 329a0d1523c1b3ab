"""The kinematic amplitude-phase vehicle (auvguide.vehicles.kinematic) and its closed loop (auvguide.sim.kinematic)."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from auvguide.core.errors import ConfigError
from auvguide.paths.segment import Segment
from auvguide.paths.switching import AcceptanceSphere
from auvguide.sim.kinematic import CHANNELS, kinematic_step_kernel, simulate

SEG = Segment([0.0, 0.0, 0.0], [300.0, 400.0, 0.0])


def test_on_path_with_exact_crab_moves_along_the_path():
    r = simulate("fxtlos", SEG, duration=50.0, dt=0.1, U_h=1.5, U_v=1.5, alpha=0.04, beta=0.12)
    t = r["t"]
    # Rounding-level track errors (1e-16 m) grow into the sampled law's 2-cycle of amplitude
    # (dt U k / (2 Delta))^2 = 1.4e-5 m (sig^(1/2) expands near 0), so "on the path" means within it.
    band = (0.1 * 1.5 / 20.0 / 2.0) ** 2
    np.testing.assert_allclose(r["x"], 1.5 * t * 0.6, atol=2 * band)
    np.testing.assert_allclose(r["y"], 1.5 * t * 0.8, atol=2 * band)
    np.testing.assert_allclose(r["z"], 0.0, atol=2 * band)
    assert np.max(np.abs(r["y_e"])) <= band * 1.01
    assert np.max(np.abs(r["psi"][1:] - (SEG.pi_h - 0.12))) < 2 * math.sqrt(band) / 20.0  # heading = command
    assert np.max(np.abs(r["theta"][1:] - 0.04)) < 2 * math.sqrt(band) / 20.0
    assert set(r.channels) == set(CHANNELS) and len(t) == 500
    assert r.status == "timeout" and math.isnan(r.t_complete)


def test_amplitude_mode_horizontal_speed():
    r = simulate("fxtlos", SEG, duration=20.0, p0=(0, 0, 30.0), U_v=2.0, alpha=0.05, beta=0.2, speed_mode="amplitude")
    expected = 2.0 * np.cos(r["theta"] - 0.05) / math.cos(0.2)  # eq. (13)
    np.testing.assert_allclose(r["U_h"], expected, rtol=1e-12)
    np.testing.assert_allclose(r["U"], np.hypot(r["U_h"], 2.0 * np.sin(r["theta"] - 0.05)), rtol=1e-12)


def test_attitude_lag_step_is_exact():
    dt, T = 0.2, 1.5
    state = np.array([0.0, 0.0, 0.0, 1.0, 0.3])
    out = np.empty(5)
    psi_d, theta_d, U = 0.2, -0.1, 2.0
    for _ in range(10):
        kinematic_step_kernel(state, psi_d, theta_d, U, U, 0.0, 0.0, 0, T, T, dt, out)
        state = out.copy()
    f = math.exp(-2.0 / T)
    assert state[3] == pytest.approx(psi_d + 0.8 * f, abs=1e-12)
    assert state[4] == pytest.approx(theta_d + 0.4 * f, abs=1e-12)
    # position: Simpson's rule per step over the exact exponential attitude, vs adaptive quadrature
    psi = lambda t: psi_d + 0.8 * math.exp(-t / T)  # noqa: E731
    x_ref = quad(lambda t: U * math.cos(psi(t)), 0, 2.0)[0]
    y_ref = quad(lambda t: U * math.sin(psi(t)), 0, 2.0)[0]
    assert state[0] == pytest.approx(x_ref, abs=1e-6) and state[1] == pytest.approx(y_ref, abs=1e-6)


def test_heading_lag_wraps_the_short_way():
    state = np.array([0.0, 0.0, 0.0, 3.0, 0.0])
    out = np.empty(5)
    kinematic_step_kernel(state, -3.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0, 1.0, 0.0, 0.1, out)
    assert out[3] > 3.0 or out[3] < -3.1  # moved across +-pi, not through 0


def test_waypoint_list_completes_and_switches_in_order():
    wpts = [[0, 0, 0], [150, 0, 10], [150, 150, 10], [300, 150, 0]]
    r = simulate("afxtlos", wpts, duration=400.0, p0=(0, 5, 3), alpha=0.03, beta=0.1, crab=None,
                 policy=AcceptanceSphere(R=4.0), T_psi=0.5, T_theta=0.5)
    k = r["k_active"]
    assert r.status == "completed" and 200.0 < r.t_complete < 400.0
    assert k[0] == 0 and k[-1] == 3 and np.all(np.diff(k) >= 0) and set(np.unique(k)) == {0, 1, 2, 3}
    s = simulate("afxtlos", wpts, duration=400.0, p0=(0, 5, 3), alpha=0.03, beta=0.1, crab=None,
                 T_psi=0.5, T_theta=0.5, stop_at_completion=True)
    assert s.t_complete == r.t_complete and s["t"][-1] < s.t_complete
    np.testing.assert_array_equal(s["y"], r["y"][: len(s["y"])])


def test_per_step_crab_and_record_every():
    n = 1000
    beta = np.linspace(0.0, 0.2, n)
    r = simulate("fxtlos", SEG, duration=100.0, dt=0.1, beta=beta, record_every=10)
    assert len(r["t"]) == 100 and r["t"][1] == pytest.approx(1.0)
    np.testing.assert_allclose(r["beta"], beta[::10])
    np.testing.assert_allclose(r["beta_hat"], beta[::10])  # exact crab supplied
    assert np.max(np.abs(r["y_e"])) < 1e-2
    noisy = simulate("fxtlos", SEG, duration=100.0, dt=0.1, beta=0.1, crab=(0.0, 0.0))
    assert abs(noisy["y_e"][-1]) > 0.1  # uncompensated crab leaves an offset


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"dt": 0.0}, "dt"),
        ({"duration": 0.0}, "duration"),
        ({"speed_mode": "fast"}, "speed_mode"),
        ({"crab": None}, "crab"),
        ({"U_v": 0.0}, "U_v"),
        ({"U_h": np.ones(3)}, "U_h"),
        ({"record_every": 0}, "record_every"),
        ({"T_psi": -1.0}, "T_psi"),
        ({"beta": 2.0}, "crab"),
        ({"p0": (0, 0)}, "p0"),
    ],
)
def test_validation(kwargs, field):
    base = {"duration": 10.0}
    base.update(kwargs)
    with pytest.raises(ConfigError) as exc:
        simulate("fxtlos", SEG, **base)
    assert exc.value.field == field
