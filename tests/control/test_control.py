"""Autopilots, LOS observer and propeller: MSS reference sequences and invariants."""

import math

import numpy as np
import pytest

from auvguide.control import (
    HeadingPIDParams,
    HeadingState,
    IntegralSMCParams,
    LOSObserverParams,
    LOSObserverState,
    PitchPIDParams,
    PitchPIDState,
    PropellerState,
    RpmRampParams,
    SpeedPIParams,
    heading_pid_step,
    integral_smc_step,
    los_observer_step,
    pitch_pid_step,
    propeller_step,
)
from auvguide.core.errors import ConfigError
from tests.conftest import mss_csv


@pytest.mark.parametrize("seq", [1, 2])
def test_integral_smc_reproduces_mss_sequence(seq):
    # MSS GNC/integralSMCheading.m run in Octave (tests/data/mss, README "Other helpers"); tolerance 1e-9.
    g = mss_csv("integralsmc_heading_sequence.csv").query("seq == @seq")
    r0 = g.iloc[0]
    p = IntegralSMCParams(K_d=r0.K_d, K_sigma=r0.K_sigma, lam=r0["lambda"], phi_b=r0.phi_b,
                          K_nomoto=r0.K_nomoto, T_nomoto=r0.T_nomoto)
    state = HeadingState()
    out = []
    for r in g.itertuples():
        d, state = integral_smc_step(p, state, r.psi, r.r, r.psi_d, r.r_d, r.a_d, r.h)
        out.append(d)
    np.testing.assert_allclose(out, g.delta.to_numpy(), rtol=0, atol=1e-9)
    assert len(out) == 600


def test_smc_method4_preset_equals_seq1_settings():
    p = IntegralSMCParams.mss_method4()
    r0 = mss_csv("integralsmc_heading_sequence.csv").query("seq == 1").iloc[0]
    assert (p.K_d, p.K_sigma, p.lam, p.phi_b, p.K_nomoto, p.T_nomoto) == (
        r0.K_d, r0.K_sigma, r0["lambda"], r0.phi_b, r0.K_nomoto, r0.T_nomoto)


def test_los_observer_reproduces_mss_sequence():
    # MSS GNC/LOSobserver.m at HEAD (T_f = 1/(1+sqrt(K_f))^2, xi driven by angle_k); tolerance 1e-9.
    df = mss_csv("losobserver_sequence.csv")
    p = LOSObserverParams(K_f=0.5, version="head")
    assert p.T_f_effective == pytest.approx(0.3431457505076198, abs=1e-15)
    state = LOSObserverState(0.0, 0.0)
    angles, rates = [], []
    for r in df.itertuples():
        # chained: our own output feeds the next row (the CSV's inputs are the previous outputs)
        assert abs(state.angle - r.angle_in) < 1e-9 and abs(state.rate - r.rate_in) < 1e-9
        state = los_observer_step(p, state, r.command, 0.05)
        angles.append(state.angle)
        rates.append(state.rate)
    np.testing.assert_allclose(angles, df.angle_out, rtol=0, atol=1e-9)
    np.testing.assert_allclose(rates, df.rate_out, rtol=0, atol=1e-9)
    # the -3.0 command wraps through +pi: the unwrapped angle goes past pi
    assert max(angles) > math.pi


def test_los_observer_versions_differ_and_converge():
    for version, T_f in (("head", 0.3431457505), ("2024-08", 0.3431457505), ("2024-04", 0.4)):
        p = LOSObserverParams(version=version)
        assert p.T_f_effective == pytest.approx(T_f, abs=1e-9)
        s = LOSObserverState()
        for _ in range(2000):
            s = los_observer_step(p, s, 1.0, 0.05)
        assert s.angle == pytest.approx(1.0, abs=1e-9) and s.rate == pytest.approx(0.0, abs=1e-9)
    s_head = los_observer_step(LOSObserverParams(version="head"), LOSObserverState(), 1.0, 0.05)
    s_old = los_observer_step(LOSObserverParams(version="2024-08"), LOSObserverState(), 1.0, 0.05)
    # xi driven by angle_k (HEAD): rate_1 = angle_1 = h K_f; by angle_{k+1}: rate_1 = Phi h K_f
    assert s_head.rate == pytest.approx(0.025, abs=1e-15)
    assert s_old.rate == pytest.approx(0.025 * math.exp(-0.05 / 0.3431457505076198), abs=1e-15)


def test_los_observer_rate_clip_is_fed_back():
    p = LOSObserverParams(rate_max=math.radians(5))
    s = LOSObserverState()
    for _ in range(100):
        s = los_observer_step(p, s, 2.0, 0.05)
        assert abs(s.rate) <= math.radians(5) + 1e-15


def test_pitch_presets_and_law():
    head = PitchPIDParams.mss_head()
    assert (head.Kp, head.Kd, head.Ki) == pytest.approx((5.009503177857403, 10.019006355714806, 0.40076025422859224), abs=1e-14)
    p24 = PitchPIDParams.mss_2024()
    assert (p24.Kp, p24.Kd, p24.Ki, p24.K_w) == (5.0, 2.0, 0.3, 5.0)
    # nose below the reference (theta < theta_d) -> controller delta_s > 0 (the loop sends -delta_s,
    # which pitches the nose up on the MSS model)
    d, s = pitch_pid_step(head, PitchPIDState(), theta=-0.01, theta_d=0.0, q=0.0, dt=0.05)
    assert d == pytest.approx(head.Kp * 0.01)
    assert s.theta_int == pytest.approx(-0.0005)
    d, _ = pitch_pid_step(head, PitchPIDState(), theta=0.0, theta_d=0.0, q=0.01, dt=0.05)
    assert d == pytest.approx(-head.Kd * 0.01)
    # heave feedback and saturation
    d, _ = pitch_pid_step(p24, PitchPIDState(), theta=0.0, theta_d=0.0, q=0.0, dt=0.05, w=0.01)
    assert d == pytest.approx(-0.05)
    d, _ = pitch_pid_step(head, PitchPIDState(), theta=1.0, theta_d=0.0, q=0.0, dt=0.05)
    assert d == -math.radians(20)
    # paper form: derivative on (theta_dot - theta_d_dot)
    pp = PitchPIDParams(derivative="paper")
    d, _ = pitch_pid_step(pp, PitchPIDState(), 0.0, 0.0, q=0.3, dt=0.05, theta_dot=0.02, theta_d_dot=0.02)
    assert d == 0.0


def test_pitch_error_is_wrapped():
    p = PitchPIDParams(Kp=1.0, Kd=0.0, Ki=0.0, delta_max=10.0)
    d1, _ = pitch_pid_step(p, PitchPIDState(), theta=0.1 + 2 * math.pi, theta_d=0.0, q=0.0, dt=0.1)
    assert d1 == pytest.approx(-0.1, abs=1e-12)


def test_heading_pid_presets_and_wrap():
    m = HeadingPIDParams.mss_2024()
    assert (m.Kp, m.Kd, m.Ki, m.derivative) == (1.875, 7.5, 0.09375, "mss")
    r = HeadingPIDParams.reproduction()
    assert (r.Kp, r.Kd, r.Ki) == (5.0, 2.0, 0.3)
    p = HeadingPIDParams(Kp=1.0, Kd=0.0, Ki=0.0, delta_max=10.0)
    # psi = 179 deg, psi_d = -179 deg: error is -2 deg, so positive rudder (turn to starboard)
    d, s = heading_pid_step(p, HeadingState(), math.radians(179), math.radians(-179), 0.0, 0.1)
    assert d == pytest.approx(math.radians(2), abs=1e-12)
    assert s.psi_int == pytest.approx(-0.1 * math.radians(2), abs=1e-12)
    pd = HeadingPIDParams(Kp=0.0, Kd=2.0, Ki=0.0, derivative="paper")
    d, _ = heading_pid_step(pd, HeadingState(), 0.0, 0.0, r=0.5, dt=0.1, psi_dot=0.1, psi_d_dot=0.05)
    assert d == pytest.approx(-0.1)
    pm = HeadingPIDParams(Kp=0.0, Kd=2.0, Ki=0.0, derivative="mss")
    d, _ = heading_pid_step(pm, HeadingState(), 0.0, 0.0, r=0.05, dt=0.1, psi_dot=0.1, psi_d_dot=0.05)
    assert d == pytest.approx(-0.1)


def test_rpm_ramp_chatters_like_mss():
    p = RpmRampParams.mss_head()
    s = PropellerState(p.n0_rpm)
    ns = []
    for _ in range(6000):
        s = propeller_step(p, s, 0.05)
        ns.append(s.n_rpm)
    assert ns[0] == pytest.approx(1000.1, abs=1e-9)
    assert ns[2999] == pytest.approx(1300.0, abs=1e-6)
    tail = np.array(ns[3100:])
    assert tail.min() == pytest.approx(1300.0, abs=1e-6) and tail.max() == pytest.approx(1300.1, abs=1e-6)
    assert len(np.unique(np.round(tail, 6))) == 2


def test_speed_pi_rate_limit_clamp_and_antiwindup():
    p = SpeedPIParams(U_d=2.0, n0_rpm=0.0)
    s = propeller_step(p, PropellerState(0.0), 0.1, U=0.0)
    assert s.n_rpm == pytest.approx(20.0)  # 200 rpm/s slew
    s = PropellerState(1525.0, 0.0)
    s2 = propeller_step(p, s, 0.1, U=0.0)  # wants more than n_max: clamp holds, integral frozen
    assert s2.n_rpm == 1525.0 and s2.n_int == 0.0
    s3 = propeller_step(p, PropellerState(1200.0, 0.0), 0.1, U=2.0)
    assert s3.n_rpm == pytest.approx(1200.0) and s3.n_int == 0.0


@pytest.mark.parametrize(
    "factory, field",
    [
        (lambda: PitchPIDParams(Kp=-1), "Kp"),
        (lambda: PitchPIDParams(delta_max=0), "delta_max"),
        (lambda: PitchPIDParams(derivative="d"), "derivative"),
        (lambda: HeadingPIDParams(Ki=float("nan")), "Ki"),
        (lambda: IntegralSMCParams(phi_b=0), "phi_b"),
        (lambda: IntegralSMCParams(K_nomoto=-1), "K_nomoto"),
        (lambda: LOSObserverParams(K_f=0), "K_f"),
        (lambda: LOSObserverParams(version="2023"), "version"),
        (lambda: LOSObserverParams(rate_max=float("nan")), "rate_max"),
        (lambda: RpmRampParams(rate_rpm_per_s=0), "rate_rpm_per_s"),
        (lambda: SpeedPIParams(n_min_rpm=2000), "n_min_rpm"),
        (lambda: SpeedPIParams(speed="v"), "speed"),
    ],
)
def test_bad_params_name_the_field(factory, field):
    with pytest.raises(ConfigError) as e:
        factory()
    assert e.value.field == field


def test_step_wrappers_reject_bad_inputs():
    with pytest.raises(ConfigError, match="dt"):
        pitch_pid_step(PitchPIDParams(), PitchPIDState(), 0.0, 0.0, 0.0, 0.0)
    with pytest.raises(ConfigError, match="psi_d"):
        integral_smc_step(IntegralSMCParams(), HeadingState(), 0.0, 0.0, float("nan"), 0.0, 0.0, 0.05)
    with pytest.raises(ConfigError, match="command"):
        los_observer_step(LOSObserverParams(), LOSObserverState(), float("inf"), 0.05)
