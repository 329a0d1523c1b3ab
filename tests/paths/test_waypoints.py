import math

import numpy as np
import pytest

from auvguide.core.errors import ConfigError
from auvguide.paths.segment import SEG_N, track_errors_kernel
from auvguide.paths.waypoints import EXTENSION_LENGTH, Waypoints, segment_kernel

W = [[0, 0, 0], [150, 50, 20], [250, 200, 40], [200, 350, 30]]  # MSS alos3d_sequence.csv waypoints


def test_valid_list_lengths_and_segments():
    wp = Waypoints(W)
    assert wp.n == 4 and len(wp) == 4 and wp.n_segments == 3
    expected = [math.sqrt(150**2 + 50**2 + 20**2), math.sqrt(100**2 + 150**2 + 20**2), math.sqrt(50**2 + 150**2 + 10**2)]
    np.testing.assert_allclose(wp.segment_lengths(), expected, rtol=1e-15)
    assert wp.total_length == pytest.approx(sum(expected), rel=1e-15)
    np.testing.assert_allclose(wp.horizontal_lengths(), [math.hypot(150, 50), math.hypot(100, 150), math.hypot(50, 150)])
    s1 = wp.segment(1)
    np.testing.assert_array_equal(s1.start, W[1])
    np.testing.assert_array_equal(s1.end, W[2])
    assert s1.index == 1 and not s1.extension
    assert [s.length for s in wp.segments()] == pytest.approx(expected)


def test_points_are_read_only_and_kernel_copy_is_writable():
    src = np.array(W, dtype=float)
    wp = Waypoints(src)
    src[0, 0] = 99.0  # the list keeps its own copy
    assert wp.points[0, 0] == 0.0
    with pytest.raises(ValueError):
        wp.points[0, 0] = 1.0
    k = wp.to_kernel()
    assert k.flags.writeable and k.flags.c_contiguous and k.dtype == np.float64
    k[0, 0] = 5.0
    assert wp.points[0, 0] == 0.0


@pytest.mark.parametrize(
    "pts, match",
    [
        ([[0, 0, 0]], "at least 2"),
        ([[0, 0], [1, 1]], "N x 3"),
        ([[0, 0, 0], [1, 2, 3], [1, 2, 3]], "row 2 repeats row 1"),
        ([[0, 0, 0], [1, 2, math.nan]], "row 1 must be finite"),
        ([[0, 0, 0], [1, 2, 3], [math.inf, 0, 0]], "row 2 must be finite"),
        ("abc", "array of numbers"),
    ],
)
def test_invalid_lists_name_field_and_row(pts, match):
    with pytest.raises(ConfigError, match=match) as exc:
        Waypoints(pts)
    assert exc.value.field == "waypoints"


def test_non_consecutive_repeats_are_allowed():
    wp = Waypoints([[0, 0, 0], [10, 0, 0], [0, 0, 0]])  # out and back
    assert wp.n_segments == 2


def test_segment_kernel_matches_segment_objects_and_extension():
    wp = Waypoints(W)
    seg = np.empty(SEG_N)
    for k in range(wp.n):
        segment_kernel(wp.to_kernel(), k, seg)
        np.testing.assert_array_equal(seg, wp.segment(k).to_kernel())
        np.testing.assert_array_equal(seg, wp.segment_layout(k))
        # the rotation entries stored with the segment are the cos/sin of its angles, to the bit
        assert tuple(seg[8:12]) == (math.cos(seg[6]), math.sin(seg[6]), math.cos(seg[7]), math.sin(seg[7]))
    # extension: starts at the last waypoint, last horizontal bearing, level (pi_v = 0), 1e10 m long
    ext = wp.segment(wp.n - 1)
    assert ext.extension and ext.index == 3
    np.testing.assert_array_equal(ext.start, W[-1])
    assert ext.pi_h == pytest.approx(math.atan2(150, -50), abs=1e-15)
    assert ext.pi_v == 0.0
    assert ext.end[2] == 30.0
    assert ext.length == pytest.approx(EXTENSION_LENGTH, rel=1e-12)
    # a point 100 m past the last waypoint along the bearing has zero cross and vertical error
    b = math.atan2(150, -50)
    p = np.array(W[-1]) + [100 * math.cos(b), 100 * math.sin(b), 0.0]
    x_e, y_e, z_e = track_errors_kernel(ext.to_kernel(), *p)
    assert x_e == pytest.approx(100.0, abs=1e-9) and abs(y_e) < 1e-9 and z_e == 0.0
    # a float k works the same way (kernels are called with floats by some layers)
    seg2 = np.empty(SEG_N)
    segment_kernel(wp.to_kernel(), 3.0, seg2)
    np.testing.assert_array_equal(seg2, ext.to_kernel())


def test_segment_index_out_of_range():
    wp = Waypoints(W)
    with pytest.raises(ConfigError) as exc:
        wp.segment(4)
    assert exc.value.field == "k"


def test_from_columns_and_translated():
    wp = Waypoints.from_columns([0, 150, 250, 200], [0, 50, 200, 350], [0, 20, 40, 30])
    np.testing.assert_array_equal(wp.points, np.array(W, float))
    t = wp.translated([1, 2, 3])
    np.testing.assert_array_equal(t.points - wp.points, np.tile([1.0, 2.0, 3.0], (4, 1)))
