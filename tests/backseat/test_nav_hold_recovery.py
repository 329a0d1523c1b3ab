"""The recovery ramp after a hold (``hold_recover_s``), the scaled update (``adapt_gain``), the field
mission file's settings, and the paired surfacing jump of the simulated frontseat.

Known answers: with ``dt = 0.25`` s and ``hold_recover_s = 2`` s (both exact in binary) the k-th step
after a hold moves each estimate by exactly ``k / 8`` of the law's own update, and by all of it from
the 8th step on; the held plane is bit-identical, the other plane untouched."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from auvguide.core.errors import ConfigError
from auvguide.guidance import get_law
from auvguide.guidance.base import GuidanceState, apply_hold, recover_gain
from auvguide.guidance.runner import GuidanceRunner
from auvguide.paths.segment import Segment

ADAPTIVE = ("alos", "ilos", "afxtlos", "tvld-afxtlos")
WPS = [[0.0, 0.0, 0.0], [400.0, 0.0, 20.0]]
SEG = Segment(WPS[0], WPS[1], index=0)
DT, T_REC = 0.25, 2.0
H_IDX, V_IDX = (1, 2), (0, 3)


def _pos(k: int):
    return (5.0 + 0.4 * k, 8.0 - 0.01 * k, -2.0 + 0.005 * k)  # off the path in both planes: every estimate moves


@pytest.mark.parametrize("name", ADAPTIVE)
def test_ramp_after_an_unreliable_period_is_exact(name):
    law = get_law(name)
    p = law.default_params(freeze_unreliable=True, hold_recover_s=T_REC)
    free_p = law.default_params()  # the same gains, no fault tolerance: the law's own update
    r = GuidanceRunner(law, WPS, params=p)
    k = 0
    for _ in range(6):  # before any hold: the law as it is (gain 1, never held)
        s = r.state
        r.update(_pos(k), DT)
        assert r.state == law.step(free_p, s, SEG, _pos(k), DT)[2]
        k += 1
    s_hold = r.state
    for _ in range(12):  # 3 s unreliable: held exactly
        r.update(_pos(k), DT, nav_reliable=False)
        assert r.state == s_hold
        k += 1
    gains = []
    for j in range(1, 13):  # the ramp: j/8 of the update, then all of it
        s = r.state
        full = law.step(free_p, s, SEG, _pos(k), DT)[2]
        r.update(_pos(k), DT)
        g = min(1.0, j * DT / T_REC)
        gains.append(g)
        assert g == recover_gain(p, j * DT)
        for i in H_IDX + V_IDX:
            want = full[i] if g == 1.0 else s[i] + g * (full[i] - s[i])
            assert r.state[i] == want, (j, i)
        for idx in (H_IDX, V_IDX):  # each plane did move (ILOS: its integrators; the others: the estimates)
            assert any(r.state[i] != s[i] for i in idx)
        k += 1
    assert gains[:8] == [j / 8 for j in range(1, 9)] and gains[8:] == [1.0] * 4


@pytest.mark.parametrize("name", ADAPTIVE)
def test_ramp_after_saturation_acts_in_that_plane_only(name):
    law = get_law(name)
    p = law.default_params(freeze_saturated=True, hold_recover_s=T_REC)
    free_p = law.default_params()
    r = GuidanceRunner(law, WPS, params=p)
    k = 0
    for _ in range(4):
        r.update(_pos(k), DT)
        k += 1
    for _ in range(8):  # rudder at its limit: the horizontal plane held, the vertical one adapts fully
        s = r.state
        full = law.step(free_p, s, SEG, _pos(k), DT)[2]
        r.update(_pos(k), DT, saturated=(True, False))
        assert [r.state[i] for i in H_IDX] == [s[i] for i in H_IDX]
        assert [r.state[i] for i in V_IDX] == [full[i] for i in V_IDX]
        k += 1
    for j in range(1, 4):  # released: horizontal ramps, vertical untouched (never held)
        s = r.state
        full = law.step(free_p, s, SEG, _pos(k), DT)[2]
        r.update(_pos(k), DT)
        g = j / 8
        assert [r.state[i] for i in H_IDX] == [s[i] + g * (full[i] - s[i]) for i in H_IDX]
        assert [r.state[i] for i in V_IDX] == [full[i] for i in V_IDX]
        k += 1


@pytest.mark.parametrize("name", ADAPTIVE)
def test_default_is_the_paper_and_reset_forgets_the_hold(name):
    law = get_law(name)
    p = law.default_params(freeze_unreliable=True)  # hold_recover_s = 0: resumes at full gain at once
    assert p.hold_recover_s == 0.0
    free_p = law.default_params()
    r = GuidanceRunner(law, WPS, params=p)
    r.update(_pos(0), DT, nav_reliable=False)
    s = r.state
    r.update(_pos(1), DT)
    assert r.state == law.step(free_p, s, SEG, _pos(1), DT)[2]
    # with the ramp, reset() forgets the last hold: the first update after it is at full gain
    q = law.default_params(freeze_unreliable=True, hold_recover_s=T_REC)
    r = GuidanceRunner(law, WPS, params=q)
    r.update(_pos(0), DT, nav_reliable=False)
    r.reset()
    s = r.state
    r.update(_pos(1), DT)
    assert r.state == law.step(free_p, s, SEG, _pos(1), DT)[2]
    # not part of the compiled kernel's parameter vector
    assert list(q.to_kernel()) == list(free_p.to_kernel())


@pytest.mark.parametrize("name", ADAPTIVE)
def test_hold_recover_s_and_adapt_gain_are_validated(name):
    law = get_law(name)
    for bad in (-1.0, math.nan, math.inf, True, "20"):
        with pytest.raises(ConfigError) as exc:
            law.default_params(hold_recover_s=bad)
        assert exc.value.field == "hold_recover_s"
    p = law.default_params()
    s0 = law.initial_state(p)
    for bad in ((1.5, 1.0), (1.0, -0.1), (math.nan, 1.0), (1.0,), "x"):
        with pytest.raises(ConfigError, match="adapt_gain"):
            law.step(p, s0, SEG, _pos(0), DT, adapt_gain=bad)
    # adapt_gain alone (no fault-tolerance fields enabled) scales the update: 0 holds, 1 is the law
    full = law.step(p, s0, SEG, _pos(0), DT)[2]
    assert law.step(p, s0, SEG, _pos(0), DT, adapt_gain=(1.0, 1.0))[2] == full
    assert law.step(p, s0, SEG, _pos(0), DT, adapt_gain=(0.0, 0.0))[2] == s0
    half = law.step(p, s0, SEG, _pos(0), DT, adapt_gain=(0.5, 1.0))[2]
    assert [half[i] for i in H_IDX] == [s0[i] + 0.5 * (full[i] - s0[i]) for i in H_IDX]
    assert [half[i] for i in V_IDX] == [full[i] for i in V_IDX]


@pytest.mark.parametrize("name", ("los", "fxtlos"))
def test_non_adaptive_laws_ignore_the_gain(name):
    law = get_law(name)
    p = law.default_params()
    crab = (0.01, 0.02) if law.needs_crab else None
    s0 = GuidanceState(0.01, -0.02, 0.3, -0.4)
    assert law.step(p, s0, SEG, _pos(0), DT, crab=crab, adapt_gain=(0.0, 0.0)) == law.step(p, s0, SEG, _pos(0), DT, crab=crab)
    assert apply_hold(p, s0, GuidanceState(), gain=(0.0, 0.0)) == GuidanceState()


def test_field_mission_file_has_the_ramp_and_the_paper_setting_has_none():
    from auvguide.backseat.mission import example_config, mission_from_dict
    from auvguide.scenarios.field import _mission_text

    doc = tomllib.loads(example_config())
    for name in ADAPTIVE:
        g = doc["guidance"][name]
        assert g["freeze_unreliable"] is True and g["freeze_saturated"] is True and g["hold_recover_s"] == 20.0
    off = tomllib.loads(_mission_text(nav_filter=False, closing_leg=True))
    on = tomllib.loads(_mission_text(nav_filter=True, closing_leg=True))
    for name in ADAPTIVE:
        assert off["guidance"][name]["hold_recover_s"] == 0.0 and off["guidance"][name]["freeze_saturated"] is False
        assert on["guidance"][name]["hold_recover_s"] == 20.0
    # the mission parser builds the law params with it
    m = mission_from_dict(tomllib.loads(_mission_text(nav_filter=True)))
    law, params = m.make_law("afxtlos")
    assert params.hold_recover_s == 20.0 and params.freeze_unreliable and params.freeze_saturated


def _surface(sim) -> np.ndarray:
    """Put the simulated vehicle through one dive and surfacing of the navigation-error model."""
    sim.x[8] = 1.0
    sim._navigation_errors()
    sim.x[8] = 0.1
    sim._navigation_errors()
    return sim.jump.copy()


def test_surfacing_jump_direction_does_not_depend_on_what_the_backseat_did():
    from auvguide.backseat.frontseat import FaultSpec, FrontseatConfig, FrontseatSim

    cfg = FrontseatConfig(faults=FaultSpec(gps_jump=8.0, drop=0.1, corrupt=0.1, seed=3))
    a, b = FrontseatSim(cfg), FrontseatSim(cfg)
    b.rng.random(777)  # b's line faults drew 777 more numbers (other lines dropped/corrupted)
    ja1, jb1 = _surface(a), _surface(b)
    assert np.hypot(*ja1) == pytest.approx(8.0)
    assert ja1.tolist() == jb1.tolist()
    ja2, jb2 = _surface(a), _surface(b)  # the second surfacing: its own direction, again the same for both
    assert ja2.tolist() == jb2.tolist() and ja2.tolist() != ja1.tolist()
    c = FrontseatSim(FrontseatConfig(faults=FaultSpec(gps_jump=8.0, seed=4)))
    assert _surface(c).tolist() != ja1.tolist()  # another seed, another direction
