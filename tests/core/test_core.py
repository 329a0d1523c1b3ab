import math

import numpy as np
import pytest

from auvguide.core.angles import sat, wrap, wrap_scalar
from auvguide.core.errors import ConfigError, require_positive, require_shape
from auvguide.paths.segment import Segment, track_errors_kernel
from tests.conftest import mss_csv


def test_wrap_matches_mss_ssa_semantics():
    # ssa(a) = mod(a + pi, 2 pi) - pi, numpy mod semantics: range [-pi, pi)
    assert wrap(math.pi) == -math.pi
    assert wrap(-math.pi) == -math.pi
    assert wrap(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    a = np.linspace(-20, 20, 1001)
    w = wrap(a)
    assert np.all(w >= -math.pi) and np.all(w < math.pi)
    np.testing.assert_allclose(np.sin(w), np.sin(a), atol=1e-12)
    np.testing.assert_array_equal(w, np.mod(a + np.pi, 2 * np.pi) - np.pi)
    assert all(wrap_scalar(float(x)) == float(y) for x, y in zip(a[::50], w[::50]))


def test_sat():
    assert sat(3.0, 2.0) == 2.0 and sat(-3.0, 2.0) == -2.0 and sat(1.0, 2.0) == 1.0


def test_require_helpers_name_the_field():
    with pytest.raises(ConfigError, match="h: must be finite and > 0"):
        require_positive("h", 0.0)
    with pytest.raises(ConfigError, match="x: must have shape"):
        require_shape("x", [1, 2], (3,))
    with pytest.raises(ConfigError, match="x: must be finite"):
        require_shape("x", [1, 2, float("nan")], (3,))


def test_track_errors_match_alos3d_reference():
    df = mss_csv("crosstrack3d.csv")
    for r in df.itertuples():
        seg = Segment(start=[r.x1, r.y1, r.z1], end=[r.x2, r.y2, r.z2])
        _, y_e, z_e = seg.track_errors([r.x, r.y, r.z])
        assert y_e == pytest.approx(r.ye_alos3d, rel=1e-9, abs=1e-12)
        assert z_e == pytest.approx(r.ze_alos3d, rel=1e-9, abs=1e-12)


def test_track_errors_are_a_rotation():
    rng = np.random.default_rng(1)
    for _ in range(100):
        p0, p1, p = rng.normal(0, 50, (3, 3))
        seg = Segment(start=p0, end=p1)
        e = np.array(track_errors_kernel(seg.to_kernel(), *p))
        assert np.linalg.norm(e) == pytest.approx(np.linalg.norm(p - p0), rel=1e-12)
        # the end point lies on the x axis of the path frame at distance = length
        e1 = np.array(seg.track_errors(p1))
        np.testing.assert_allclose(e1, [seg.length, 0, 0], atol=1e-9)


def test_segment_validation():
    with pytest.raises(ConfigError, match="coincide"):
        Segment(start=[0, 0, 0], end=[0, 0, 0])
    with pytest.raises(ConfigError, match="finite"):
        Segment(start=[0, 0, math.inf], end=[1, 0, 0])


def test_wrap_scalar_is_the_modulo_formula_bit_for_bit():
    # the fast path (no modulo when a + pi is already in [0, 2 pi)) must not change a single bit
    import math

    from auvguide.core.angles import TWO_PI, wrap_scalar
    from auvguide.core.jit import py_func

    rng = np.random.default_rng(11)
    edge = [0.0, -0.0, math.pi, -math.pi, TWO_PI, -TWO_PI, math.nextafter(-math.pi, 0.0),
            math.nextafter(-math.pi, -9.0), math.nextafter(math.pi, 9.0), math.nextafter(math.pi, 0.0),
            1e300, -1e300, 5e-324, 3 * math.pi, -3 * math.pi]
    vals = [*edge, *rng.uniform(-20, 20, 3000), *(rng.normal(0, 1e-9, 300) + math.pi),
            *(rng.normal(0, 1e-9, 300) - math.pi)]
    for f in (wrap_scalar, py_func(wrap_scalar)):
        for v in vals:
            a, b = f(float(v)), (float(v) + math.pi) % TWO_PI - math.pi
            assert a == b and math.copysign(1.0, a) == math.copysign(1.0, b), v
        assert math.isnan(f(math.nan)) and math.isnan(f(math.inf))
