"""GuidanceRunner: law + state + switching policy over waypoints."""

import math

import numpy as np
import pytest

from auvguide.core.errors import ConfigError
from auvguide.guidance import get_law, law_names
from auvguide.guidance.runner import GuidanceRunner
from auvguide.paths.switching import AcceptanceSphere, MssAcceptanceSphere, SphereOrPassedEnd
from auvguide.paths.waypoints import Waypoints

WP = Waypoints([[0, 0, 0], [100, 0, 10], [100, 120, 30], [0, 150, 30]])


def fly(runner, p, dt=0.2, U=1.5, n=3000, crab=None):
    """Kinematic vehicle that holds the commanded attitude; stops after completing."""
    ks, t_done = [], None
    for i in range(n):
        cmd, diag, k, done = runner.update(p, dt, crab=crab)
        ks.append(k)
        if done and t_done is None:
            t_done = i * dt
            break
        psi, th = cmd
        p = p + dt * U * np.array([math.cos(th) * math.cos(psi), math.cos(th) * math.sin(psi), -math.sin(th)])
    return np.array(ks), t_done, p


@pytest.mark.parametrize("name", law_names())
def test_every_law_completes_the_path_through_the_runner(name):
    law = get_law(name)
    runner = GuidanceRunner(name, WP, SphereOrPassedEnd(R=4.0))
    ks, t_done, p = fly(runner, np.array([0.0, 5.0, 0.0]), crab=(0.0, 0.0) if law.needs_crab else None)
    assert t_done is not None
    assert list(np.unique(ks)) == [0, 1, 2, 3] and np.all(np.diff(ks) >= 0)
    assert runner.completed and runner.segment.extension
    # the last waypoint was passed close by
    assert np.linalg.norm(p - WP.points[-1]) < 8.0


def test_runner_defaults_and_state_flow():
    r = GuidanceRunner("alos", WP)
    assert r.policy == AcceptanceSphere(R=4.0) and r.params == get_law("alos").default_params()
    s0 = r.state
    cmd, diag, k, done = r.update([10.0, 5.0, 1.0], 0.1)
    assert k == 0 and not done and r.state != s0  # estimates moved
    # same numbers as the pure step
    _, _, nxt = get_law("alos").step(r.params, s0, WP.segment(0), [10.0, 5.0, 1.0], 0.1)
    assert r.state == nxt
    r.reset()
    assert r.state == s0 and r.switch_state.k == 0


def test_runner_with_mss_policy_applies_switch_next_call():
    r = GuidanceRunner("los", WP, MssAcceptanceSphere(R=5.0))
    assert r.update([98.0, 0.0, 10.0], 0.1).k_active == 0
    assert r.switch_state.pending
    assert r.update([99.0, 0.0, 10.0], 0.1).k_active == 1


def test_runner_bad_inputs_leave_it_unchanged():
    r = GuidanceRunner("alos", WP)
    r.update([10.0, 5.0, 1.0], 0.1)
    st, sw = r.state, r.switch_state
    for args in (([10.0, math.nan, 1.0], 0.1), ([98.0, 0.0, 10.0], 0.0)):
        with pytest.raises(ConfigError):
            r.update(*args)
        assert r.state == st and r.switch_state == sw


def test_runner_validation():
    with pytest.raises(ConfigError) as exc:
        GuidanceRunner("nope", WP)
    assert exc.value.field == "guidance"
    with pytest.raises(ConfigError) as exc:
        GuidanceRunner("alos", WP, params=get_law("los").default_params())
    assert exc.value.field == "params"
    with pytest.raises(ConfigError) as exc:
        GuidanceRunner("alos", WP, AcceptanceSphere(R=101.0))
    assert exc.value.field == "R"
    with pytest.raises(ConfigError) as exc:
        GuidanceRunner("alos", [[0, 0, 0]])
    assert exc.value.field == "waypoints"
