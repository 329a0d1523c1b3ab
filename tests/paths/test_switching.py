import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from auvguide.core.errors import ConfigError
from auvguide.core.jit import py_func
from auvguide.paths.switching import (
    POLICIES,
    SW_DELAYED,
    SW_N,
    AcceptanceCircle,
    AcceptanceSphere,
    CircleOrPassedEnd,
    MssAcceptanceSphere,
    PassedEnd,
    SphereOrPassedEnd,
    SwitchState,
    WaypointSwitcher,
    make_policy,
    segment_table,
    switch_kernel,
    switch_table_kernel,
)
from auvguide.paths.waypoints import Waypoints
from tests.conftest import mss_csv

SQUARE = Waypoints([[0, 0, 0], [100, 0, 0], [100, 100, 0], [0, 100, 0]])


def run_kernel(sw, wpts, positions, k=0, pending=0):
    ks, pends = [], []
    for p in positions:
        k, pending = switch_kernel(sw, wpts, k, pending, float(p[0]), float(p[1]), float(p[2]))
        ks.append(int(k))
        pends.append(int(pending))
    return np.array(ks), np.array(pends)


# ---------------------------------------------------------------- validation and layout


@pytest.mark.parametrize("cls", list(POLICIES.values()))
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, "x"])
def test_R_must_be_finite_positive(cls, bad):
    with pytest.raises(ConfigError) as exc:
        cls(R=bad)
    assert exc.value.field == "R"


@pytest.mark.parametrize("cls", list(POLICIES.values()))
def test_policies_are_frozen_and_R_below_shortest_segment(cls):
    pol = cls(R=4.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        pol.R = 3.0
    wp = Waypoints([[0, 0, 0], [100, 0, 0], [100, 6, 0]])  # shortest segment 6 m
    WaypointSwitcher(wp, cls(R=5.9))
    with pytest.raises(ConfigError, match="shortest 3-D segment length \\(6 m, segment 1 -> 2\\)") as exc:
        WaypointSwitcher(wp, cls(R=6.0))
    assert exc.value.field == "R"


def test_circle_policies_check_horizontal_lengths():
    wp = Waypoints([[0, 0, 0], [100, 0, 0], [101, 0, 50]])  # 50 m long but 1 m horizontally
    WaypointSwitcher(wp, AcceptanceSphere(R=4.0))
    for cls in (AcceptanceCircle, CircleOrPassedEnd):
        with pytest.raises(ConfigError, match="horizontal") as exc:
            WaypointSwitcher(wp, cls(R=4.0))
        assert exc.value.field == "R"


def test_R_pass_validation():
    with pytest.raises(ConfigError) as exc:
        SphereOrPassedEnd(R=4.0, R_pass=-1.0)
    assert exc.value.field == "R_pass"
    with pytest.raises(ConfigError) as exc:
        WaypointSwitcher(Waypoints([[0, 0, 0], [10, 0, 0]]), SphereOrPassedEnd(R=4.0, R_pass=10.0))
    assert exc.value.field == "R_pass"


def test_kernel_layouts():
    np.testing.assert_array_equal(AcceptanceSphere(4).to_kernel(), [1, 0, 0, 4, 0, 0, 0])
    np.testing.assert_array_equal(AcceptanceCircle(4).to_kernel(), [0, 1, 0, 4, 0, 0, 0])
    np.testing.assert_array_equal(MssAcceptanceSphere().to_kernel(), [1, 0, 0, 5, 0, 1, 1])
    np.testing.assert_array_equal(PassedEnd(3).to_kernel(), [0, 0, 1, 3, 3, 0, 0])
    np.testing.assert_array_equal(SphereOrPassedEnd(4, R_pass=1).to_kernel(), [1, 0, 1, 4, 1, 0, 0])
    np.testing.assert_array_equal(CircleOrPassedEnd(4).to_kernel(), [0, 1, 1, 4, 0, 0, 0])
    assert all(p().to_kernel().shape == (SW_N,) for p in POLICIES.values())


def test_make_policy():
    assert make_policy("mss-sphere", R=5.0) == MssAcceptanceSphere(5.0)
    assert make_policy("sphere-or-passed-end", R=4.0, R_pass=0.5) == SphereOrPassedEnd(4.0, 0.5)
    assert make_policy("mss", R=5.0) == MssAcceptanceSphere(5.0)
    assert make_policy("along-track", R=2.0) == PassedEnd(2.0)
    assert make_policy("sphere-or-passed", R=4.0) == SphereOrPassedEnd(4.0)
    assert make_policy("circle-or-passed", R=4.0) == CircleOrPassedEnd(4.0)
    with pytest.raises(ConfigError) as exc:
        make_policy("nope", R=1.0)
    assert exc.value.field == "switching"
    with pytest.raises(ConfigError):
        make_policy("sphere", radius=1.0)


# ---------------------------------------------------------------- decisions


def test_paper_sphere_is_inclusive_and_immediate():
    sw = WaypointSwitcher(SQUARE, AcceptanceSphere(R=4.0))
    st0 = sw.initial_state()
    seg, k, done, st1 = sw.update(st0, [96.0, 0.0, 0.0])  # distance exactly R: '<=' switches
    assert (k, done, st1) == (1, False, SwitchState(1, False))
    assert seg.index == 1 and np.array_equal(seg.start, [100, 0, 0])
    assert sw.update(st0, [95.999, 0.0, 3.0])[1] == 0  # 5 m away in 3-D


def test_mss_sphere_is_strict_and_one_call_late():
    sw = WaypointSwitcher(SQUARE, MssAcceptanceSphere(R=4.0))
    st0 = sw.initial_state()
    assert sw.update(st0, [96.0, 0.0, 0.0]).state == SwitchState(0, False)  # exactly R: '<' does not
    seg, k, done, st1 = sw.update(st0, [97.0, 0.0, 0.0])
    assert k == 0 and seg.index == 0 and st1 == SwitchState(0, True)  # decided, not applied
    seg, k, done, st2 = sw.update(st1, [50.0, 0.0, 0.0])  # applied on the next call wherever we are
    assert k == 1 and seg.index == 1 and st2 == SwitchState(1, False)


def test_passed_end_and_circle():
    sw = WaypointSwitcher(SQUARE, PassedEnd(R=2.0))
    st0 = sw.initial_state()
    assert sw.update(st0, [97.9, 30.0, 0.0]).k == 0
    assert sw.update(st0, [98.0, 30.0, 0.0]).k == 1  # x_e >= L - R, far off the track
    circ = WaypointSwitcher(SQUARE, AcceptanceCircle(R=4.0))
    sph = WaypointSwitcher(SQUARE, AcceptanceSphere(R=4.0))
    above = [100.0, 0.0, -10.0]  # 10 m straight above the waypoint
    assert circ.update(st0, above).k == 1
    assert sph.update(st0, above).k == 0


def test_missed_sphere_orbits_without_fallback_and_completes_with_it():
    # a vehicle passing 10 m beside every corner of the square, R = 4 m
    pts = []
    for a, b in ([0, 0], [110, 0]), ([110, -10], [110, 110]), ([110, 110], [0, 110]):
        for s in np.linspace(0, 1, 200):
            pts.append([a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]) - (10 if a == [0, 0] else 0), 0.0])
    pts = np.array(pts)
    ks_sphere, _ = run_kernel(AcceptanceSphere(4.0).to_kernel(), SQUARE.to_kernel(), pts)
    ks_mss, _ = run_kernel(MssAcceptanceSphere(4.0).to_kernel(), SQUARE.to_kernel(), pts)
    ks_fb, _ = run_kernel(SphereOrPassedEnd(4.0).to_kernel(), SQUARE.to_kernel(), pts)
    assert ks_sphere.max() == 0 and ks_mss.max() == 0  # stuck on segment 0 for ever
    assert ks_fb[-1] == 3  # completed


def test_completion_and_extension():
    wp = Waypoints([[0, 0, 0], [50, 0, 0]])
    sw = WaypointSwitcher(wp, AcceptanceSphere(R=4.0))
    seg, k, done, st = sw.update(sw.initial_state(), [49.0, 0, 0])
    assert (k, done) == (1, True) and seg.extension and sw.completed(st)
    seg2, k2, done2, st2 = sw.update(st, [0.0, 0.0, 0.0])  # never switches back or further
    assert (k2, done2, st2) == (1, True, SwitchState(1, False))
    # kernel: a pending flag on the extension is cleared; an out-of-range k is clamped to N-1
    assert switch_kernel(MssAcceptanceSphere(4.0).to_kernel(), wp.to_kernel(), 1, 1, 0.0, 0.0, 0.0) == (1, 0)
    assert switch_kernel(AcceptanceSphere(4.0).to_kernel(), wp.to_kernel(), 7, 0, 0.0, 0.0, 0.0) == (1, 0)


def test_switcher_rejects_bad_position_and_policy():
    sw = WaypointSwitcher(SQUARE, AcceptanceSphere(R=4.0))
    with pytest.raises(ConfigError) as exc:
        sw.update(sw.initial_state(), [0.0, math.nan, 0.0])
    assert exc.value.field == "p_ned"
    with pytest.raises(ConfigError):
        WaypointSwitcher(SQUARE, "sphere")


def test_mss_switch_indices_match_alos3d_reference():
    """k_active_after of MSS ALOS3D (1-based persistent k after the call) = k + pending + 1."""
    df = mss_csv("alos3d_sequence.csv")
    wpts = Waypoints.from_columns([0, 150, 250, 200], [0, 50, 200, 350], [0, 20, 40, 30]).to_kernel()
    for _, d in df.groupby("seq"):
        ks, pends = run_kernel(MssAcceptanceSphere(5.0).to_kernel(), wpts, d[["x_n", "y_n", "z_n"]].to_numpy())
        np.testing.assert_array_equal(ks + pends + 1, d.k_active_after.to_numpy())
        assert ks.max() == 3  # the sequences run onto the extension


def test_compiled_and_interpreted_kernels_agree():
    rng = np.random.default_rng(3)
    wpts = SQUARE.to_kernel()
    pyk = py_func(switch_kernel)
    for cls in POLICIES.values():
        sw = cls(R=6.0).to_kernel()
        for _ in range(200):
            k = int(rng.integers(0, 4))
            pend = int(rng.integers(0, 2))
            p = rng.uniform(-10, 110, 3)
            assert tuple(switch_kernel(sw, wpts, k, pend, *p)) == tuple(pyk(sw, wpts, k, pend, *p))


def test_table_kernel_decides_as_the_kernel_bit_for_bit():
    """The loop's switching reads the along-track geometry from a table made once per run; every
    decision equals the per-call kernel's, including positions on the "passed the end" boundary."""
    rng = np.random.default_rng(11)
    wp = Waypoints([[0, 0, 0], [-5, 50, 2.5], [-25, 150, 25], [0, 240, 25], [25, 325, 12.5], [12.5, 450, 2.5]])
    wpts = wp.to_kernel()
    geo = segment_table(wpts)
    assert geo.shape == (wp.n - 1, 5)
    for k in range(wp.n - 1):  # the table holds the segment's rotation entries and length
        seg = wp.segment(k)
        assert tuple(geo[k]) == (math.cos(seg.pi_h), math.sin(seg.pi_h), math.cos(seg.pi_v), math.sin(seg.pi_v),
                                 math.sqrt(sum((wpts[k + 1] - wpts[k]) ** 2)))
    no_table = np.zeros((0, 5))
    n_switch = 0
    for cls in POLICIES.values():
        sw = cls(R=4.0).to_kernel()
        for _ in range(400):
            k = int(rng.integers(0, wp.n))
            pend = int(rng.integers(0, 2))
            j = min(k + 1, wp.n - 1)
            if rng.random() < 0.5:  # near the end of the active segment, where the tests decide
                p = wpts[j] + rng.normal(0.0, 5.0, 3)
            else:
                p = rng.uniform(-50, 500, 3)
            want = tuple(switch_kernel(sw, wpts, k, pend, *p))
            assert tuple(switch_table_kernel(sw, wpts, geo, k, pend, *p)) == want
            assert tuple(switch_table_kernel(sw, wpts, no_table, k, pend, *p)) == want
            n_switch += want[0] != max(k, 0) or want[1] != 0
    assert n_switch > 200  # both outcomes were exercised


# ---------------------------------------------------------------- properties


@st.composite
def waypoint_problems(draw):
    n = draw(st.integers(2, 6))
    pts = [np.zeros(3)]
    for _ in range(n - 1):
        az = draw(st.floats(-math.pi, math.pi))
        el = draw(st.floats(-0.6, 0.6))
        L = draw(st.floats(8.0, 60.0))
        pts.append(pts[-1] + L * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), -math.sin(el)]))
    wp = Waypoints(np.array(pts))
    Lmin = float(wp.segment_lengths().min())
    R = draw(st.floats(1.0, 0.45 * Lmin))
    return wp, R


def straight_pass(wp: Waypoints, ds: float) -> np.ndarray:
    """Positions along the polyline through every waypoint (each waypoint included), then 3 more
    samples along the extension."""
    out = []
    P = wp.points
    for a, b in zip(P[:-1], P[1:]):
        m = max(2, int(math.ceil(np.linalg.norm(b - a) / ds)) + 1)
        out.extend(a + (b - a) * s for s in np.linspace(0.0, 1.0, m)[:-1])
    out.append(P[-1])
    ext = wp.segment(wp.n - 1)
    d = np.array([math.cos(ext.pi_h), math.sin(ext.pi_h), 0.0])
    out.extend(P[-1] + d * ds * i for i in (1, 2, 3))
    return np.array(out)


def policy_instances(R):
    return [AcceptanceSphere(R), AcceptanceCircle(R), MssAcceptanceSphere(R), PassedEnd(R),
            SphereOrPassedEnd(R), CircleOrPassedEnd(R, R_pass=0.5 * R)]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(waypoint_problems(), st.floats(0.2, 0.9))
def test_straight_pass_completes_monotonically_for_every_policy(problem, frac):
    wp, R = problem
    positions = straight_pass(wp, frac * R)
    for pol in policy_instances(R):
        if pol.circle and not (wp.horizontal_lengths().min() > R):
            continue  # not a valid configuration for a circle policy
        WaypointSwitcher(wp, pol)  # validates
        ks, pends = run_kernel(pol.to_kernel(), wp.to_kernel(), positions)
        steps = np.diff(np.concatenate([[0], ks]))
        assert np.all((steps == 0) | (steps == 1)), pol  # never decreases, never skips
        assert ks[-1] == wp.n - 1 and pends[-1] == 0, pol  # completed
        assert set(ks.tolist()) == set(range(wp.n)), pol  # every segment was active


@settings(max_examples=60, deadline=None)
@given(waypoint_problems(), st.integers(0, 2**32 - 1))
def test_arbitrary_motion_never_skips_and_mss_is_one_call_late(problem, seed):
    wp, R = problem
    rng = np.random.default_rng(seed)
    # random positions scattered around the waypoints (in and out of the spheres)
    idx = rng.integers(0, wp.n, 300)
    positions = wp.points[idx] + rng.normal(0.0, 1.5 * R, (300, 3))
    wpts = wp.to_kernel()
    for pol in policy_instances(R):
        ks, _ = run_kernel(pol.to_kernel(), wpts, positions)
        steps = np.diff(np.concatenate([[0], ks]))
        assert np.all((steps == 0) | (steps == 1)), pol
    mss = MssAcceptanceSphere(R).to_kernel()
    now = mss.copy()
    now[SW_DELAYED] = 0.0  # same test ('<'), applied in the same call
    k_mss, _ = run_kernel(mss, wpts, positions)
    k_now, _ = run_kernel(now, wpts, positions)
    assert k_mss[0] == 0
    np.testing.assert_array_equal(k_mss[1:], k_now[:-1])
