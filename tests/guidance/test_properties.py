"""Hypothesis properties over every registered guidance law (``law_names()``).

* Translating the whole problem (segment and position) leaves commands, diagnostics and the next
  state unchanged.
* Rotating it about the down axis by ``phi`` shifts ``psi_d`` by ``phi`` (mod 2 pi) and leaves
  ``theta_d``, the track errors and the next state unchanged. Crab angles are body-relative, so
  they are passed unchanged.
* Outputs are finite, ``psi_d`` in ``[-pi, pi)``, ``theta_d`` in ``(-pi/2, pi/2)``; inputs are never
  mutated.

Positions with |y_e| or |z_e| below 1 mm are skipped in the invariance tests: the fixed-time laws
use |e|^(1 - 1/mu), which is not Lipschitz at 0, so rounding of 1e-13 m there could move the
command by ~1e-7 rad. Tolerance: 1e-8 rad / 1e-8 m.
"""

import math

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from auvguide.guidance import GuidanceState, get_law, law_names
from auvguide.paths.segment import Segment

LAWS = law_names()
TOL = 1e-8

coord = st.floats(-500.0, 500.0, allow_nan=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False)


@st.composite
def problems(draw):
    start = np.array([draw(coord), draw(coord), draw(coord)])
    az = draw(angle)
    el = draw(st.floats(-1.2, 1.2))
    L = draw(st.floats(5.0, 500.0))
    end = start + L * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), -math.sin(el)])
    p = start + np.array([draw(st.floats(-300, 300)), draw(st.floats(-300, 300)), draw(st.floats(-300, 300))])
    state = GuidanceState(
        alpha_hat=draw(st.floats(-0.3, 0.3)),
        beta_hat=draw(st.floats(-0.3, 0.3)),
        y_int=draw(st.floats(-20, 20)),
        z_int=draw(st.floats(-20, 20)),
    )
    crab = (draw(st.floats(-0.3, 0.3)), draw(st.floats(-0.3, 0.3)))
    dt = draw(st.sampled_from([0.05, 0.1, 0.2, 0.5]))
    name = draw(st.sampled_from(LAWS))
    return name, start, end, p, state, crab, dt


def Rz(phi):
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def step(name, start, end, p, state, crab, dt):
    law = get_law(name)
    seg = Segment(start=start, end=end)
    p = np.array(p, dtype=float)
    p0 = p.copy()
    crab_arr = np.array(crab)
    out = law.step(law.default_params(), state, seg, p, dt, crab=crab_arr if law.needs_crab else None)
    np.testing.assert_array_equal(p, p0)  # inputs never mutated
    np.testing.assert_array_equal(crab_arr, crab)
    cmd, diag, nxt = out
    assert math.isfinite(cmd.psi_d) and -math.pi <= cmd.psi_d < math.pi
    assert math.isfinite(cmd.theta_d) and -math.pi / 2 < cmd.theta_d < math.pi / 2
    assert all(math.isfinite(v) for v in diag) and np.all(np.isfinite(nxt.to_kernel()))
    return out


def angdiff(a, b):
    return abs(math.remainder(a - b, 2 * math.pi))


@settings(max_examples=300, deadline=None)
@given(problems(), st.lists(st.floats(-1000, 1000), min_size=3, max_size=3))
def test_translation_invariance(problem, offset):
    name, start, end, p, state, crab, dt = problem
    off = np.array(offset)
    cmd, diag, nxt = step(name, start, end, p, state, crab, dt)
    assume(abs(diag.y_e) > 1e-3 and abs(diag.z_e) > 1e-3)
    cmd2, diag2, nxt2 = step(name, start + off, end + off, p + off, state, crab, dt)
    assert angdiff(cmd.psi_d, cmd2.psi_d) < TOL
    assert abs(cmd.theta_d - cmd2.theta_d) < TOL
    np.testing.assert_allclose(diag2, diag, rtol=1e-9, atol=TOL)
    np.testing.assert_allclose(nxt2.to_kernel(), nxt.to_kernel(), rtol=1e-9, atol=1e-10)


@settings(max_examples=300, deadline=None)
@given(problems(), angle)
def test_rotation_about_down_axis_shifts_heading(problem, phi):
    name, start, end, p, state, crab, dt = problem
    cmd, diag, nxt = step(name, start, end, p, state, crab, dt)
    assume(abs(diag.y_e) > 1e-3 and abs(diag.z_e) > 1e-3)
    R = Rz(phi)
    cmd2, diag2, nxt2 = step(name, R @ start, R @ end, R @ p, state, crab, dt)
    assert angdiff(cmd2.psi_d, cmd.psi_d + phi) < TOL
    assert abs(cmd2.theta_d - cmd.theta_d) < TOL
    np.testing.assert_allclose(diag2, diag, rtol=1e-9, atol=TOL)
    np.testing.assert_allclose(nxt2.to_kernel(), nxt.to_kernel(), rtol=1e-9, atol=1e-10)


@settings(max_examples=200, deadline=None)
@given(problems(), st.integers(1, 40))
def test_sequences_stay_finite_wrapped_and_pure(problem, n):
    """A sequence of steps from the same inputs is reproducible and every output is in range."""
    name, start, end, p, state, crab, dt = problem
    s1 = s2 = state
    for i in range(n):
        q = p + i * np.array([1.0, -0.5, 0.2])
        a = step(name, start, end, q, s1, crab, dt)
        b = step(name, start, end, q, s2, crab, dt)
        assert a == b
        s1, s2 = a[2], b[2]
