import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvguide.core.errors import ConfigError
from auvguide.guidance import GuidanceState, get_law
from auvguide.guidance.alos import ALOSParams
from auvguide.paths.segment import Segment

ALOS = get_law("alos")
SEG = Segment(start=[0, 0, 0], end=[150, 50, 20])


def test_defaults_are_the_paper_table_and_mss_bound():
    p = ALOSParams()
    assert (p.Delta_h, p.Delta_v, p.gamma_h, p.gamma_v) == (20.0, 20.0, 0.002, 0.002)
    assert p.M_theta == pytest.approx(math.radians(20.0), abs=1e-16)
    assert p.epsilon == 1e-3 and p.mss_projection is False
    np.testing.assert_array_equal(p.to_kernel(), [20, 20, 0.002, 0.002, math.radians(20), 1e-3, 0])
    assert ALOSParams(mss_projection=True).to_kernel()[6] == 1.0


@pytest.mark.parametrize(
    "field, value",
    [("Delta_h", 0.0), ("Delta_v", -1.0), ("gamma_h", math.nan), ("gamma_v", math.inf), ("M_theta", 2.0),
     ("epsilon", 0.0), ("mss_projection", "yes"), ("mss_projection", 2)],
)
def test_validation_names_the_field(field, value):
    with pytest.raises(ConfigError) as exc:
        ALOSParams(**{field: value})
    assert exc.value.field == field


def test_one_step_by_hand():
    p = ALOSParams(Delta_h=15.0, Delta_v=12.0, gamma_h=0.01, gamma_v=0.02)
    s = GuidanceState(alpha_hat=0.05, beta_hat=-0.1)
    pos = np.array([40.0, 30.0, 5.0])
    cmd, diag, nxt = ALOS.step(p, s, SEG, pos, 0.2)
    x_e, y_e, z_e = SEG.track_errors(pos)
    assert cmd.psi_d == pytest.approx(SEG.pi_h + 0.1 - math.atan(y_e / 15.0), abs=1e-15)
    assert cmd.theta_d == pytest.approx(SEG.pi_v + 0.05 + math.atan(z_e / 12.0), abs=1e-15)
    assert nxt.beta_hat == pytest.approx(-0.1 + 0.2 * 0.01 * 15.0 / math.hypot(15.0, y_e) * y_e, abs=1e-15)
    assert nxt.alpha_hat == pytest.approx(0.05 + 0.2 * 0.02 * 12.0 / math.hypot(12.0, z_e) * z_e, abs=1e-15)
    # diagnostics report the pre-update estimates (as ALOS3D returns them) and no projection
    assert (diag.alpha_hat, diag.beta_hat, diag.aux) == (0.05, -0.1, 0.0)
    assert (diag.Delta_h, diag.Delta_v) == (15.0, 12.0)
    assert (nxt.y_int, nxt.z_int) == (0.0, 0.0)


def test_projection_flags_and_freeze_vs_smooth():
    M = math.radians(20.0)
    seg = Segment(start=[0, 0, 0], end=[100, 0, 0])
    pos = [10.0, 5.0, 4.0]  # y_e = 5 > 0, z_e = 4 > 0
    # beta_hat just above M and pushed outward: frozen by MSS, slowed (not stopped) by the smooth form
    s = GuidanceState(alpha_hat=0.0, beta_hat=M + 2e-4)
    _, d_mss, n_mss = ALOS.step(ALOSParams(mss_projection=True), s, seg, pos, 0.1)
    _, d_smooth, n_smooth = ALOS.step(ALOSParams(), s, seg, pos, 0.1)
    _, _, n_free = ALOS.step(ALOSParams(M_theta=1.0), s, seg, pos, 0.1)
    assert d_mss.aux == 2.0 and d_smooth.aux == 2.0
    assert n_mss.beta_hat == s.beta_hat
    c = ((M + 2e-4) ** 2 - M**2) / ((M + 1e-3) ** 2 - M**2)
    assert n_smooth.beta_hat - s.beta_hat == pytest.approx((1 - c) * (n_free.beta_hat - s.beta_hat), rel=1e-12)
    # pushed back inside: the projection passes the update through in both forms
    s_in = GuidanceState(alpha_hat=-(M + 0.05), beta_hat=-(M + 0.05))
    _, d, n = ALOS.step(ALOSParams(mss_projection=True), s_in, seg, pos, 0.1)
    assert d.aux == 0.0 and n.beta_hat > s_in.beta_hat and n.alpha_hat > s_in.alpha_hat
    # both estimates out and pushed outward: aux = 1 + 2
    _, d, _ = ALOS.step(ALOSParams(), GuidanceState(alpha_hat=M + 0.1, beta_hat=M + 0.1), seg, pos, 0.1)
    assert d.aux == 3.0


@settings(max_examples=60, deadline=None)
@given(
    st.booleans(),
    st.floats(0.05, 0.5),
    st.floats(1e-3, 0.05),
    st.floats(5.0, 40.0),
    st.integers(0, 2**32 - 1),
)
def test_estimates_never_leave_the_projection_bound(mss, M, eps, delta, seed):
    """Starting inside, |hat| <= M + epsilon + dt gamma Delta (smooth) or M + dt gamma Delta (MSS),
    whatever errors drive the adaptation."""
    rng = np.random.default_rng(seed)
    dt, gamma = 0.5, 0.02
    p = ALOSParams(Delta_h=delta, Delta_v=delta, gamma_h=gamma, gamma_v=gamma, M_theta=M, epsilon=eps, mss_projection=mss)
    seg = Segment(start=[0, 0, 0], end=[1000, 0, 0])
    s = GuidanceState()
    bias = rng.normal(0, 30, 3)
    bound = (M if mss else M + eps) + dt * gamma * delta + 1e-12
    for _ in range(400):
        pos = bias + rng.normal(0, 20, 3)
        _, _, s = ALOS.step(p, s, seg, pos, dt)
        assert abs(s.alpha_hat) <= bound and abs(s.beta_hat) <= bound
