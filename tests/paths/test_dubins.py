"""2-D and 3-D Dubins paths: analytic lengths, sampling, bounds, and properties over random poses."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvguide.core.angles import wrap
from auvguide.core.errors import ConfigError
from auvguide.paths.dubins import (
    WORDS,
    CurvedPathParams,
    DubinsPath,
    dubins_3d,
    dubins_lengths,
    dubins_shortest,
    dubins_waypoints,
    dubins_word,
    dubins_words,
    paper_curved_path,
    paper_curved_waypoints,
)

R20 = 20.0
U_TURN = ((0.0, 0.0, 0.0), (0.0, 0.0, math.pi))


def menger_curvature(xy: np.ndarray) -> np.ndarray:
    """Curvature of the circle through each three consecutive points (0 for collinear points)."""
    a = xy[1:-1] - xy[:-2]
    b = xy[2:] - xy[1:-1]
    c = xy[2:] - xy[:-2]
    cross = np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    return 2.0 * cross / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1) * np.linalg.norm(c, axis=1))


def assert_pose_close(p, q, tol):
    assert abs(p[0] - q[0]) < tol and abs(p[1] - q[1]) < tol
    assert abs(wrap(p[2] - q[2])) < tol


# ---------------------------------------------------------------------------------------------- 2-D


def test_u_turn_word_lengths_match_the_reproduction_notes():
    paths = dubins_words(*U_TURN, R20)
    assert list(paths) == list(WORDS)
    assert paths["LSR"] is None and paths["RSL"] is None
    # LSL/RSR: 3/2 pi turn, 2r straight, 3/2 pi turn -> (3 pi + 2) r
    for w in ("LSL", "RSR"):
        assert paths[w].length == pytest.approx((3 * math.pi + 2) * R20, rel=1e-12)
        assert paths[w].length == pytest.approx(228.5, abs=0.05)
        np.testing.assert_allclose(paths[w].normalised, (1.5 * math.pi, 2.0, 1.5 * math.pi), rtol=1e-12)
    # RLR/LRL: pi/3, 5 pi/3, pi/3 -> 7 pi r / 3
    for w in ("RLR", "LRL"):
        assert paths[w].length == pytest.approx(7 * math.pi / 3 * R20, rel=1e-12)
        assert paths[w].length == pytest.approx(146.6, abs=0.05)
        np.testing.assert_allclose(paths[w].normalised, (math.pi / 3, 5 * math.pi / 3, math.pi / 3), rtol=1e-12)
    assert paths["RLR"].length == pytest.approx(paths["LRL"].length, rel=1e-14)
    lengths = dubins_lengths(*U_TURN, R20)
    assert lengths["LSR"] == math.inf and lengths["RSL"] == math.inf
    assert lengths["RLR"] == paths["RLR"].length and lengths["LSL"] == paths["LSL"].length


def test_tie_break_is_deterministic_and_selectable():
    assert dubins_shortest(*U_TURN, R20).word == "RLR"  # canonical order: RLR before LRL
    assert dubins_shortest(*U_TURN, R20, words=("LRL", "RLR")).word == "LRL"
    assert dubins_shortest(*U_TURN, R20, words=("LSL", "RSR")).word == "LSL"
    assert dubins_shortest(*U_TURN, R20, words=("RSR", "LSL")).word == "RSR"
    # with a zero tolerance the ULP-level difference decides; the choice is still repeatable
    picks = {dubins_shortest(*U_TURN, R20, tie_rtol=0.0).word for _ in range(3)}
    assert len(picks) == 1 and picks <= {"RLR", "LRL"}


def test_shortest_errors_name_the_field():
    with pytest.raises(ConfigError, match="words"):
        dubins_shortest(*U_TURN, R20, words=("LSR", "RSL"))
    with pytest.raises(ConfigError, match="words"):
        dubins_shortest(*U_TURN, R20, words=("XYZ",))
    with pytest.raises(ConfigError, match="radius"):
        dubins_word(*U_TURN, -1.0, "LSL")
    with pytest.raises(ConfigError, match="start"):
        dubins_word((0.0, 0.0), U_TURN[1], R20, "LSL")


def test_turn_directions_follow_ned_headings():
    # R = starboard = psi increasing: the RSR path of a U-turn ends at psi = +3 pi (unwrapped)
    p = dubins_word(*U_TURN, R20, "RLR")
    _, _, psi = p.pose_at([0.0, 1.0])
    assert psi[1] > psi[0]
    x, y, _ = p.pose_at([1.0])
    assert y[0] > 0.0  # a starboard turn from heading north moves east
    q = dubins_word(*U_TURN, R20, "LRL")
    x, y, psi = q.pose_at([1.0])
    assert y[0] < 0.0 and psi[0] < 0.0


def test_straight_ahead_is_a_straight_line():
    p = dubins_shortest((0.0, 0.0, 0.3), (100 * math.cos(0.3), 100 * math.sin(0.3), 0.3), 10.0)
    assert p.length == pytest.approx(100.0, rel=1e-12)
    assert p.word[1] == "S" and p.seg_lengths[0] == pytest.approx(0.0, abs=1e-9)


def test_sampling_spacing_continuity_and_curvature():
    p = dubins_word(*U_TURN, R20, "LSL")
    xy, psi = p.sample(5.0)
    n = len(xy) - 1
    assert n == math.floor(p.length / 5.0)
    ds = p.length / n
    assert 5.0 <= ds < 5.0 * (1 + 1 / n)
    chords = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    # an arc of length ds has chord 2 r sin(ds / 2r); a straight piece has chord ds
    assert np.all(chords <= ds + 1e-9)
    assert np.all(chords >= 2 * R20 * math.sin(ds / (2 * R20)) - 1e-9)
    # heading changes by at most ds / r between samples, curvature never above 1/r
    assert np.all(np.abs(np.diff(psi)) <= ds / R20 + 1e-12)
    assert np.max(menger_curvature(xy)) <= 1 / R20 * (1 + 1e-9)
    assert np.max(menger_curvature(xy)) == pytest.approx(1 / R20, rel=1e-6)  # the arcs are there
    assert_pose_close((xy[-1, 0], xy[-1, 1], psi[-1]), U_TURN[1], 1e-9)


def test_path_validation():
    with pytest.raises(ConfigError, match="seg_lengths"):
        DubinsPath(start=(0, 0, 0), word="LSL", radius=1.0, seg_lengths=(1.0, -1.0, 0.0))
    with pytest.raises(ConfigError, match="spacing"):
        dubins_word(*U_TURN, R20, "LSL").sample(0.0)


# ------------------------------------------------------------------------------- property tests 2-D

coord = st.floats(-200.0, 200.0, allow_nan=False)
heading = st.floats(-2 * math.pi, 2 * math.pi, allow_nan=False)
radius = st.floats(1.0, 50.0, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(coord, coord, heading, coord, coord, heading, radius)
def test_every_feasible_word_reaches_the_goal_and_shortest_is_the_minimum(x0, y0, p0, x1, y1, p1, r):
    start, goal = (x0, y0, p0), (x1, y1, p1)
    paths = dubins_words(start, goal, r)
    feas = {w: p for w, p in paths.items() if p is not None}
    assert "LSL" in feas and "RSR" in feas  # always feasible
    scale = 1e-8 * (1.0 + math.hypot(x1 - x0, y1 - y0) + r)
    for w, p in feas.items():
        assert all(s >= 0.0 for s in p.seg_lengths)
        assert_pose_close(p.end_pose(), goal, scale)
        # straight part is a straight part, arcs turn less than a full circle
        for kind, s in zip(w, p.normalised):
            if kind != "S":
                assert s < 2 * math.pi + 1e-9
    best = dubins_shortest(start, goal, r)
    shortest = min(p.length for p in feas.values())
    assert best.length == pytest.approx(shortest, rel=1e-9, abs=1e-12)
    tied = [w for w in WORDS if w in feas and feas[w].length <= shortest * (1 + 1e-9) + 1e-12]
    assert best.word == tied[0]  # ties go to the first word of the preference order
    # the shortest is never longer than the straight distance plus two full circles, never shorter
    assert best.length >= math.hypot(x1 - x0, y1 - y0) - 1e-9
    xy, psi = best.sample(max(best.length / 7.0, 1e-3))
    assert_pose_close((xy[-1, 0], xy[-1, 1], psi[-1]), goal, scale)
    np.testing.assert_allclose(xy[0], (x0, y0), atol=1e-12)
    if len(xy) >= 3:
        assert np.max(menger_curvature(xy)) <= (1 / r) * (1 + 1e-6)


def test_a_sub_round_off_arc_is_no_path():
    # hypothesis found it (explore profile, seed 118): equal poses with heading -5e-324 gave an LSL whose
    # last arc was 5e-324 rad, a path of positive length that sampling at length / 9 could not cut
    p = dubins_3d((0.0, 0.0, 0.0, -5e-324), (0.0, 0.0, 0.0, -5e-324), 1.0, gamma_max=0.5)
    assert p.length == 0.0
    pts, _ = p.sample(1.0)
    assert len(pts) == 1 and np.allclose(pts[0], 0.0)


def test_coincident_poses_lsr_may_differ_by_two_whole_turns_under_rotation_never_by_a_fraction():
    # the example hypothesis found (seed 100 of the explore profile): start == goal, rotated by 1 rad
    x = 1.978515625
    a = dubins_words((x, x, x), (x, x, x), 1.0)
    c, s = math.cos(1.0), math.sin(1.0)
    q = (c * x - s * x + 7.0, s * x + c * x - 3.0, x + 1.0)
    b = dubins_words(q, q, 1.0)
    assert dubins_shortest((x, x, x), (x, x, x), 1.0).length == 0.0  # LSR with three empty parts
    assert a["LSR"].length == 0.0 and abs(b["LSR"].length - 4 * math.pi) < 1e-6  # two whole turns apart
    for w in WORDS:
        if a[w] is not None and b[w] is not None:
            d = abs(a[w].length - b[w].length)
            assert min(abs(d - k * 2 * math.pi) for k in (0, 1, 2)) < 1e-6, w


@settings(max_examples=100, deadline=None)
@given(coord, coord, heading, coord, coord, heading, radius, st.floats(-np.pi, np.pi))
def test_rotating_and_translating_the_problem_keeps_the_lengths(x0, y0, p0, x1, y1, p1, r, rot):
    c, s = math.cos(rot), math.sin(rot)
    a = dubins_words((x0, y0, p0), (x1, y1, p1), r)
    b = dubins_words((c * x0 - s * y0 + 7.0, s * x0 + c * y0 - 3.0, p0 + rot),
                     (c * x1 - s * y1 + 7.0, s * x1 + c * y1 - 3.0, p1 + rot), r)
    for w in WORDS:
        if a[w] is not None and b[w] is not None:
            # A word's length is discontinuous where one of its arcs sits at the 0 / 2 pi wrap: there the
            # round-off of rotating the problem can turn an arc of 0 into a full turn. Coincident poses put
            # BOTH arcs of LSR / RSL there (the middle segment is p = sqrt(p_sq) with p_sq ~ 1e-16 of
            # round-off, i.e. p ~ 1e-8, which shifts each arc by ~p/2, far beyond the 1e-10 snap), so the
            # lengths may then differ by two full turns (this was the flaky case: start == goal, LSR
            # 0 vs 4 pi r). Anything else than whole turns is a real difference.
            d = abs(a[w].length - b[w].length)
            turns = round(d / (2 * math.pi * r))
            assert turns <= 2, (w, a[w].length, b[w].length)
            assert abs(d - turns * 2 * math.pi * r) < 1e-6 * (1 + max(a[w].length, b[w].length)), (w, d)


# ---------------------------------------------------------------------------------------------- 3-D


def test_paper_curved_defaults():
    path = paper_curved_path()
    assert path.word == "RLR" and path.base_length == pytest.approx(7 * math.pi / 3 * 20.0)
    # 100 m at 15 deg needs 373.2 m horizontally: 146.6 m + 2 full circles (125.7 m each)
    assert path.n_turns == 2 and path.helix_on == "first"
    assert path.horizontal_length == pytest.approx((7 * math.pi / 3 + 4 * math.pi) * 20.0, rel=1e-12)
    assert path.gamma == pytest.approx(-math.atan2(100.0, path.horizontal_length), rel=1e-12)
    assert abs(path.gamma) <= math.radians(15.0)
    assert math.degrees(path.gamma) == pytest.approx(-14.106, abs=1e-3)
    assert path.length == pytest.approx(math.hypot(path.horizontal_length, 100.0), rel=1e-12)
    assert path.length == pytest.approx(path.horizontal_length / math.cos(path.gamma), rel=1e-12)
    # turns on the first arc: that arc is pi/3 + 4 pi of starboard turn
    assert path.horizontal.seg_lengths[0] == pytest.approx((math.pi / 3 + 4 * math.pi) * 20.0)


def test_paper_curved_waypoints_properties():
    p = CurvedPathParams()
    w = paper_curved_waypoints(p)
    path = paper_curved_path(p)
    assert w.shape == (math.floor(path.length / 10.0) + 1, 3)
    np.testing.assert_array_equal(w[0], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(w[-1], [0.0, 0.0, 100.0])
    d3 = np.linalg.norm(np.diff(w, axis=0), axis=1)
    assert np.all(d3 > p.acceptance_radius)  # distinct and outside each other's acceptance sphere
    ds = path.length / (len(w) - 1)
    assert 10.0 <= ds < 10.3
    # chord of a helix piece of 3-D arc length ds: horizontal chord of the arc, vertical ds sin(gamma);
    # pieces across the R/L junctions are straighter, so their chords lie between that and ds
    dh = ds * math.cos(path.gamma)
    chord = math.hypot(2 * 20.0 * math.sin(dh / 40.0), ds * math.sin(path.gamma))
    assert np.all(d3 >= chord * (1 - 1e-12)) and np.all(d3 <= ds)
    assert np.sum(np.isclose(d3, chord, rtol=1e-9)) >= len(d3) - 2  # at most two pieces straddle a junction
    # flight-path angle between consecutive waypoints never above the bound
    horiz = np.linalg.norm(np.diff(w[:, :2], axis=0), axis=1)
    fpa = np.arctan2(np.diff(w[:, 2]), horiz)
    assert np.all(np.abs(fpa) <= math.radians(15.0))
    assert np.all(np.diff(w[:, 2]) > 0)  # monotone descent
    assert np.max(menger_curvature(w[:, :2])) <= (1 / 20.0) * (1 + 1e-9)
    # end heading: 180 deg from the start heading
    _, psi = path.sample(10.0)
    assert wrap(psi[-1] - math.pi) == pytest.approx(0.0, abs=1e-12)
    assert psi[0] == 0.0


@pytest.mark.parametrize("helix_on", ["first", "middle", "last"])
@pytest.mark.parametrize("word", ["RLR", "LRL"])
def test_helix_placement_puts_the_turns_on_the_chosen_arc(helix_on, word):
    path = paper_curved_path(word=word, helix_on=helix_on)
    arc = {"first": 0, "middle": 1, "last": 2}[helix_on]
    base = dubins_word(*U_TURN, 20.0, word)
    extra = np.array(path.horizontal.seg_lengths) - np.array(base.seg_lengths)
    expect = np.zeros(3)
    expect[arc] = 2 * 2 * math.pi * 20.0
    np.testing.assert_allclose(extra, expect, atol=1e-9)
    w = paper_curved_waypoints(word=word, helix_on=helix_on)
    np.testing.assert_array_equal(w[-1], [0.0, 0.0, 100.0])
    assert np.max(menger_curvature(w[:, :2])) <= (1 / 20.0) * (1 + 1e-9)


def test_helix_on_a_straight_arc_is_refused():
    with pytest.raises(ConfigError, match="helix_on"):
        paper_curved_path(word="LSL", helix_on="middle")
    path = paper_curved_path(word="LSL", helix_on="last")  # 228.5 m + 2 circles (k = ceil(1.15))
    assert path.n_turns == 2


def test_enlarged_radius_mode_flies_exactly_at_the_bound():
    path = paper_curved_path(helix_mode="radius")
    # k = floor((373.2 - 146.6) / 125.7) = 1; (7 pi / 3 + 2 pi) R = 100 / tan(15 deg)
    assert path.n_turns == 1
    assert path.radius == pytest.approx(100.0 / math.tan(math.radians(15)) / (13 * math.pi / 3), rel=1e-9)
    assert path.gamma == pytest.approx(-math.radians(15.0), rel=1e-9)
    w = paper_curved_waypoints(helix_mode="radius")
    assert np.max(menger_curvature(w[:, :2])) <= 1 / 20.0
    np.testing.assert_array_equal(w[-1], [0.0, 0.0, 100.0])


def test_low_altitude_case_has_no_helix():
    path = paper_curved_path(depth=20.0)  # 20 m over 146.6 m: 7.8 deg < 15 deg
    assert path.n_turns == 0
    assert path.gamma == pytest.approx(-math.atan2(20.0, 7 * math.pi / 3 * 20.0))
    assert paper_curved_path(gamma_max=math.radians(40.0)).n_turns == 0  # 100 m over 146.6 m: 34 deg


def test_gamma_max_option_changes_the_turns():
    # 100 m at 10 deg needs 567.1 m: 146.6 + 4 circles (3.35 -> 4)
    path = paper_curved_path(gamma_max=math.radians(10.0))
    assert path.n_turns == 4 and abs(path.gamma) <= math.radians(10.0)


@pytest.mark.parametrize(
    "kw, field",
    [
        ({"spacing": 8.0}, "spacing"),  # not more than the 8 m acceptance radius
        ({"spacing": 4.0, "acceptance_radius": 4.0}, "spacing"),
        ({"acceptance_radius": 0.0}, "acceptance_radius"),
        ({"gamma_max": math.pi / 2}, "gamma_max"),
        ({"gamma_max": 0.0}, "gamma_max"),
        ({"word": "LLL"}, "word"),
        ({"helix_on": "second"}, "helix_on"),
        ({"helix_mode": "spiral"}, "helix_mode"),
        ({"radius": float("nan")}, "radius"),
        ({"depth": float("inf")}, "depth"),
        ({"words": ()}, "words"),
    ],
)
def test_curved_params_validation_names_the_field(kw, field):
    with pytest.raises(ConfigError) as exc:
        paper_curved_waypoints(**kw)
    assert exc.value.field == field


def test_infeasible_forced_word_is_refused():
    with pytest.raises(ConfigError, match="word"):
        paper_curved_waypoints(word="LSR")


def test_small_spacing_accepted_for_the_4m_radius():
    w = paper_curved_waypoints(spacing=5.0, acceptance_radius=4.0)
    assert np.all(np.linalg.norm(np.diff(w, axis=0), axis=1) > 4.0)


def test_chord_check_catches_spacing_that_only_the_arc_exceeds():
    # tight radius: spacing just above R on the arc, but the chord is shorter than R
    with pytest.raises(ConfigError, match="spacing"):
        paper_curved_waypoints(radius=3.0, spacing=8.2, acceptance_radius=8.0, word="RLR")


pose3 = st.tuples(coord, coord, st.floats(0.0, 150.0), heading)


@settings(max_examples=150, deadline=None)
@given(pose3, pose3, radius, st.floats(math.radians(3), math.radians(40)),
       st.sampled_from(["first", "last"]), st.sampled_from(["turns", "radius"]))
def test_3d_paths_reach_the_goal_within_the_bound(start, goal, r, gmax, helix_on, mode):
    try:
        path = dubins_3d(start, goal, r, gamma_max=gmax, helix_on=helix_on, helix_mode=mode)
    except ConfigError as e:  # radius mode may find no radius for this word; turns mode never fails
        assert mode == "radius" and e.field == "helix_mode"
        return
    scale = 1e-7 * (1.0 + path.length)
    hx, hy, hpsi = path.horizontal.end_pose()
    assert_pose_close((hx, hy, hpsi), (goal[0], goal[1], goal[3]), scale)
    assert abs(path.gamma) <= gmax * (1 + 1e-9)
    assert path.radius >= r
    assert path.length == pytest.approx(math.hypot(path.horizontal_length, goal[2] - start[2]), rel=1e-12)
    if path.n_turns and mode == "turns":
        # fewest turns: one turn less would break the bound
        shorter = path.horizontal_length - 2 * math.pi * r
        assert abs(goal[2] - start[2]) > shorter * math.tan(gmax) * (1 - 1e-9)
    if path.length > 0:
        p, psi = path.sample(path.length / 9.0)
        assert len(p) == 10
        np.testing.assert_allclose(p[-1], goal[:3], atol=scale)
        np.testing.assert_allclose(p[0], start[:3], atol=1e-12)
        step = np.linalg.norm(np.diff(p, axis=0), axis=1)
        assert np.all(step <= path.length / 9.0 * (1 + 1e-9) + scale)


def test_generic_waypoints_match_the_paper_helper_and_validate():
    a = paper_curved_waypoints(word="LRL", helix_on="last")
    b = dubins_waypoints((0, 0, 0, 0), (0, 0, 100, math.pi), 20.0, word="LRL", helix_on="last")
    np.testing.assert_array_equal(a, b)
    # a translated, rotated problem gives the same waypoints, translated and rotated
    c, s = math.cos(0.7), math.sin(0.7)
    w = dubins_waypoints((10.0, -5.0, 2.0, 0.7), (10.0, -5.0, 102.0, 0.7 + math.pi), 20.0, word="LRL",
                         helix_on="last")
    rot = np.column_stack([c * a[:, 0] - s * a[:, 1] + 10.0, s * a[:, 0] + c * a[:, 1] - 5.0, a[:, 2] + 2.0])
    np.testing.assert_allclose(w, rot, atol=1e-9)
    with pytest.raises(ConfigError, match="spacing"):
        dubins_waypoints((0, 0, 0, 0), (0, 0, 0, 0), 20.0)  # zero-length path
    with pytest.raises(ConfigError, match="spacing"):
        dubins_waypoints((0, 0, 0, 0), (100, 0, 0, 0), 20.0, spacing=4.0, acceptance_radius=4.0)
