"""The fault-tolerant hold of the adaptive laws: the estimates are held exactly, only when enabled."""

from __future__ import annotations

import pytest

from auvguide.core.errors import ConfigError
from auvguide.guidance import get_law
from auvguide.guidance.base import GuidanceState
from auvguide.guidance.runner import GuidanceRunner
from auvguide.paths.segment import Segment

ADAPTIVE = ("alos", "ilos", "afxtlos", "tvld-afxtlos")
SEG = Segment((0.0, 0.0, 0.0), (100.0, 0.0, 5.0))
POS = (10.0, 6.0, -1.5)  # off the path in both planes: every estimate moves when not held
S0 = GuidanceState(0.01, -0.02, 0.3, -0.4)
H_IDX, V_IDX = (1, 2), (0, 3)



@pytest.mark.parametrize("name", ADAPTIVE)
def test_unreliable_position_holds_every_estimate_exactly(name):
    law = get_law(name)
    on = law.default_params(freeze_unreliable=True)
    cmd_f, diag_f, held = law.step(on, S0, SEG, POS, 0.2, nav_reliable=False)
    cmd, diag, free = law.step(on, S0, SEG, POS, 0.2, nav_reliable=True)
    assert held == S0  # bit-identical
    assert free != S0  # and it would have moved
    assert (cmd_f, diag_f) == (cmd, diag)  # the command of the call is unchanged
    # off by default: the flag alone changes nothing (paper reproduction)
    off = law.default_params()
    assert law.step(off, S0, SEG, POS, 0.2, nav_reliable=False)[2] == law.step(off, S0, SEG, POS, 0.2)[2]


@pytest.mark.parametrize("name", ADAPTIVE)
def test_saturation_holds_only_its_plane(name):
    law = get_law(name)
    p = law.default_params(freeze_saturated=True)
    free = law.step(p, S0, SEG, POS, 0.2)[2]
    h = law.step(p, S0, SEG, POS, 0.2, saturated=(True, False))[2]
    v = law.step(p, S0, SEG, POS, 0.2, saturated=(False, True))[2]
    for i in range(4):
        assert h[i] == (S0[i] if i in H_IDX else free[i])
        assert v[i] == (S0[i] if i in V_IDX else free[i])
    # saturation does not hold unless enabled; unreliability does not hold with freeze_saturated alone
    q = law.default_params(freeze_unreliable=True)
    assert law.step(q, S0, SEG, POS, 0.2, saturated=(True, True))[2] == law.step(q, S0, SEG, POS, 0.2)[2]
    assert law.step(p, S0, SEG, POS, 0.2, nav_reliable=False)[2] == free


@pytest.mark.parametrize("name", ADAPTIVE)
def test_runner_holds_through_a_long_unreliable_period(name):
    law = get_law(name)
    r = GuidanceRunner(law, [[0, 0, 0], [200, 0, 5]], params=law.default_params(freeze_unreliable=True))
    for k in range(20):  # adapt a while
        r.update((5.0 + k, 8.0, 1.0), 0.2)
    s = r.state
    for k in range(200):  # 40 s of unreliable navigation with large errors
        r.update((25.0 + k * 0.3, 15.0, -3.0), 0.2, nav_reliable=False)
    assert r.state == s
    r.update((90.0, 15.0, -3.0), 0.2)
    assert r.state != s  # resumes


@pytest.mark.parametrize("name", ("los", "fxtlos"))
def test_non_adaptive_laws_ignore_the_flags(name):
    law = get_law(name)
    p = law.default_params()
    crab = (0.01, 0.02) if law.needs_crab else None
    a = law.step(p, S0, SEG, POS, 0.2, crab=crab)
    b = law.step(p, S0, SEG, POS, 0.2, crab=crab, nav_reliable=False, saturated=(True, True))
    assert a == b


@pytest.mark.parametrize("name", ADAPTIVE)
def test_hold_options_are_validated_and_not_in_the_kernel_layout(name):
    law = get_law(name)
    with pytest.raises(ConfigError, match="freeze_unreliable"):
        law.default_params(freeze_unreliable="yes")
    assert list(law.default_params(freeze_unreliable=True, freeze_saturated=True).to_kernel()) == list(
        law.default_params().to_kernel())
