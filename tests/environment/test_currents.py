"""Current models: contract, statistics of each reading, MSS demo profile, replay, bad input."""

import math

import numpy as np
import pytest

from auvguide.core.errors import ConfigError
from auvguide.environment import (
    ConstantCurrent,
    GaussMarkovCurrent,
    MSSDemoCurrent,
    NoCurrent,
    PaperCurrent,
    ReplayCurrent,
    make_current,
    paper_current_deg,
)
from tests.conftest import mss_csv

H = 0.05

MODELS = [
    NoCurrent(),
    ConstantCurrent(),
    GaussMarkovCurrent(betaVc_sigma=0.1),
    MSSDemoCurrent(),
    MSSDemoCurrent(variant="2024"),
    PaperCurrent(),
    PaperCurrent(noise="per-step", vertical="zero-mean-wave"),
    PaperCurrent(noise="gauss-markov", vertical="zero-mean-uniform", convention="from"),
    ReplayCurrent(t=(0.0, 1.0), Vc=(0.1, 0.2), betaVc=(0.0, 0.1)),
]


@pytest.mark.parametrize("model", MODELS, ids=lambda m: type(m).__name__)
def test_contract_lengths_finite_and_seeded(model):
    a = model.sample(1001, H, np.random.default_rng(7))
    b = model.sample(1001, H, np.random.default_rng(7))
    for arr, arr2 in zip(a, b):
        assert arr.shape == (1001,) and arr.dtype == np.float64
        assert np.all(np.isfinite(arr))
        np.testing.assert_array_equal(arr, arr2)  # same generator state, same arrays
    assert np.all(a.Vc >= 0.0)


def test_random_models_need_a_generator():
    for model in (GaussMarkovCurrent(), MSSDemoCurrent(), PaperCurrent()):
        with pytest.raises(ConfigError) as e:
            model.sample(10, H)
        assert e.value.field == "rng"
    ConstantCurrent().sample(10, H)  # deterministic: no generator needed


def test_constant_and_direction_convention():
    c = ConstantCurrent(Vc=0.3, betaVc=math.radians(150), w_c=0.1).sample(5, H)
    assert np.all(c.Vc == 0.3) and np.all(c.w_c == 0.1)
    np.testing.assert_allclose(c.betaVc, math.radians(150), atol=1e-15)
    f = ConstantCurrent(betaVc=math.radians(150), convention="from").sample(5, H)
    np.testing.assert_allclose(f.betaVc, math.radians(-30), atol=1e-12)


def test_gauss_markov_statistics():
    gm = GaussMarkovCurrent(Vc_mean=0.5, Vc_sigma=0.05, T_Vc=5.0, Vc_max=5.0)
    s = gm.sample(400_000, H, np.random.default_rng(1))
    assert s.Vc.mean() == pytest.approx(0.5, abs=0.01)
    assert s.Vc.std() == pytest.approx(0.05, rel=0.1)
    # lag-T autocorrelation of a first-order process is e^-1
    lag = int(5.0 / H)
    x = s.Vc - s.Vc.mean()
    rho = np.dot(x[:-lag], x[lag:]) / np.dot(x, x)
    assert rho == pytest.approx(math.exp(-1), abs=0.06)


def test_gauss_markov_respects_bounds():
    s = GaussMarkovCurrent(Vc_mean=0.05, Vc_sigma=0.2, T_Vc=1.0, Vc_min=0.0, Vc_max=0.3).sample(20_000, H, np.random.default_rng(3))
    assert s.Vc.min() >= 0.0 and s.Vc.max() <= 0.3


def test_mss_demo_profile_matches_reference_statistics():
    # MSS SIMremus100 method 4; the logged Vc/betaVc of the reference run (every 20th step) have the same
    # deterministic profile; the noise streams differ (Octave randn), so compare means per phase.
    n = 28001
    s = MSSDemoCurrent().sample(n, H, np.random.default_rng(1))
    ref = mss_csv("simremus100_trajectory_1400s_1Hz.csv")
    t = np.arange(n) * H
    for lo, hi in ((0, 500), (600, 800), (1300, 1400)):
        m_ours = s.Vc[(t >= lo) & (t <= hi)].mean()
        m_ref = ref.Vc[(ref.t >= lo) & (ref.t <= hi)].mean()
        assert m_ours == pytest.approx(m_ref, abs=0.01)
        b_ours = s.betaVc[(t >= lo) & (t <= hi)].mean()
        b_ref = ref.betaVc[(ref.t >= lo) & (ref.t <= hi)].mean()
        assert b_ours == pytest.approx(b_ref, abs=0.01)
    # before t = 500 s the direction is reset each step: white noise of std 0.001 rad about 150 deg
    early = s.betaVc[t <= 500]
    assert early.std() == pytest.approx(0.001, rel=0.05)
    assert early.mean() == pytest.approx(math.radians(150), abs=1e-4)
    # the switch is by ticks: t = 800.00 still 0.5 + noise, the filter starts at the next step
    i800 = 16000
    assert abs(s.Vc[i800] - 0.5) < 0.01


def test_mss_demo_variant_2024_noise_and_rate():
    s = MSSDemoCurrent(variant="2024").sample(12_000, H, np.random.default_rng(2))
    assert s.betaVc[:10_000].std() == pytest.approx(math.radians(0.05), rel=0.05)


def test_paper_defaults_readings():
    n = 20_000  # 1000 s, change at 500 s
    p = PaperCurrent()
    s = p.sample(n, H, np.random.default_rng(4))
    assert np.all(s.Vc[: n // 2] == 0.5)
    np.testing.assert_allclose(s.betaVc[: n // 2], math.radians(150), atol=1e-15)
    after = slice(n // 2, n)
    assert s.Vc[after].mean() == pytest.approx(0.65, abs=0.002)   # "added": 0.5 + 0.15
    assert s.Vc[after].std() == pytest.approx(0.02, rel=0.1)
    assert s.betaVc[after].mean() == pytest.approx(math.radians(160), abs=1e-3)
    assert s.betaVc[after].std() == pytest.approx(math.radians(0.1), rel=0.1)  # std 0.1 deg
    # per-sample: held over 0.1 s = 2 base steps
    assert np.all(s.Vc[n // 2::2] == s.Vc[n // 2 + 1::2])
    # vertical: heave current uniform in [0.4, 0.8] for the whole run
    assert 0.4 <= s.w_c.min() and s.w_c.max() <= 0.8
    assert s.w_c.mean() == pytest.approx(0.6, abs=0.01)


def test_paper_alternative_readings():
    n = 20_000
    rng = lambda: np.random.default_rng(5)  # noqa: E731
    nm = PaperCurrent(speed_reading="new-mean").sample(n, H, rng())
    assert nm.Vc[n // 2:].mean() == pytest.approx(0.15, abs=0.002)
    rad = PaperCurrent(direction_std_unit="rad").sample(n, H, rng())
    assert rad.betaVc[n // 2:].std() == pytest.approx(0.1, rel=0.1)
    ps = PaperCurrent(noise="per-step").sample(n, H, rng())
    assert np.mean(ps.Vc[n // 2::2] == ps.Vc[n // 2 + 1::2]) < 0.01
    gm = PaperCurrent(noise="gauss-markov", t_change=100.0).sample(n, H, rng())
    assert gm.Vc[2000] == pytest.approx(0.5, abs=0.01)  # relaxes from 0.5
    assert gm.Vc[-4000:].mean() == pytest.approx(0.65, abs=0.01)
    tc = PaperCurrent(t_change=200.0).sample(n, H, rng())
    assert np.all(tc.Vc[:4000] == 0.5) and np.any(tc.Vc[4000:] != 0.5)
    zw = PaperCurrent(vertical="zero-mean-wave").sample(n, H, rng())
    assert abs(zw.w_c.mean()) < 0.02 and 0.4 <= np.abs(zw.w_c).max() <= 0.8
    zu = PaperCurrent(vertical="zero-mean-uniform").sample(n, H, rng())
    assert zu.w_c.min() >= -0.2 and zu.w_c.max() <= 0.2 and abs(zu.w_c.mean()) < 0.01
    up = PaperCurrent(vertical_sign=-1).sample(n, H, rng())
    assert up.w_c.max() <= -0.4
    fr = PaperCurrent(convention="from").sample(n, H, rng())
    np.testing.assert_allclose(fr.betaVc[0], math.radians(-30), atol=1e-12)
    none = PaperCurrent(vertical="none").sample(n, H, rng())
    assert np.all(none.w_c == 0.0)


def test_paper_current_deg_helper():
    p = paper_current_deg(betaVc0_deg=90.0, betaVc_after_deg=100.0)
    assert p.betaVc0 == pytest.approx(math.pi / 2) and p.betaVc_after == pytest.approx(math.radians(100))


def test_replay_hold_and_linear():
    r = ReplayCurrent(t=(0.0, 1.0, 2.0), Vc=(0.1, 0.2, 0.3), betaVc=(3.1, -3.1, 0.0), w_c=0.1)
    s = r.sample(41, H)
    assert s.Vc[0] == 0.1 and s.Vc[19] == 0.1 and s.Vc[20] == 0.2 and s.Vc[40] == 0.3
    assert np.all(s.w_c == 0.1)
    lin = ReplayCurrent(t=(0.0, 1.0, 2.0), Vc=(0.1, 0.2, 0.3), betaVc=(3.1, -3.1, 0.0), method="linear").sample(41, H)
    assert lin.Vc[10] == pytest.approx(0.15)
    # the direction is unwrapped before interpolation: halfway between 3.1 and -3.1 is near pi, not 0
    assert abs(abs(lin.betaVc[10]) - math.pi) < 0.01
    # past the last sample the end value is held
    assert ReplayCurrent(t=(0.0,), Vc=(0.4,), betaVc=(1.0,)).sample(3, H).Vc.tolist() == [0.4, 0.4, 0.4]


def test_replay_of_mss_reference_columns_hold():
    ref = mss_csv("simremus100_trajectory_1400s_1Hz.csv")
    s = ReplayCurrent(t=ref.t, Vc=ref.Vc, betaVc=ref.betaVc, w_c=0.1).sample(28001, H)
    assert s.Vc[20 * 700] == ref.Vc[700] and s.Vc[20 * 700 + 19] == ref.Vc[700]


@pytest.mark.parametrize(
    "factory, field",
    [
        (lambda: make_current("tidal"), "current.type"),
        (lambda: make_current("constant", speed=1.0), "current"),
        (lambda: ConstantCurrent(Vc=-1.0), "Vc"),
        (lambda: ConstantCurrent(convention="to"), "convention"),
        (lambda: GaussMarkovCurrent(T_Vc=0.0), "T_Vc"),
        (lambda: GaussMarkovCurrent(Vc_mean=3.0), "Vc_mean"),
        (lambda: MSSDemoCurrent(variant="2025"), "variant"),
        (lambda: PaperCurrent(speed_reading="sum"), "speed_reading"),
        (lambda: PaperCurrent(direction_std_unit="grad"), "direction_std_unit"),
        (lambda: PaperCurrent(noise="pink"), "noise"),
        (lambda: PaperCurrent(vertical="waves"), "vertical"),
        (lambda: PaperCurrent(vertical_low=0.9), "vertical_high"),
        (lambda: PaperCurrent(vertical_sign=2), "vertical_sign"),
        (lambda: PaperCurrent(Vc0=float("nan")), "Vc0"),
        (lambda: PaperCurrent(t_change=12.34).sample(1000, H, np.random.default_rng(0)), "t_change"),
        (lambda: PaperCurrent(sample_period=0.125).sample(100, H, np.random.default_rng(0)), "sample_period"),
        (lambda: ReplayCurrent(t=(0.0, 0.0), Vc=(1, 1), betaVc=(0, 0)), "t"),
        (lambda: ReplayCurrent(t=(0.0, 1.0), Vc=(1,), betaVc=(0, 0)), "Vc"),
        (lambda: ReplayCurrent(t=(0.0, 1.0), Vc=(1, 1), betaVc=(0, 0), method="cubic"), "method"),
        (lambda: ConstantCurrent().sample(0, H), "n"),
        (lambda: ConstantCurrent().sample(10, -0.1), "h"),
    ],
)
def test_bad_input_names_the_field(factory, field):
    with pytest.raises(ConfigError) as e:
        factory()
    assert e.value.field == field


def test_make_current_builds_each_type():
    assert isinstance(make_current("paper", noise="per-step"), PaperCurrent)
    assert isinstance(make_current("mss-demo"), MSSDemoCurrent)
    assert isinstance(make_current("none"), NoCurrent)
