"""Every registered guidance law against the numbered contract of auvguide.guidance.base.

The laws come from ``auvguide.guidance.law_names()``, so a law registered later is checked without
editing this file. Laws with ``needs_crab`` get crab angles."""

import copy
import dataclasses
import math

import numpy as np
import pytest

from auvguide.cli.main import main as cli_main
from auvguide.core.errors import ConfigError
from auvguide.core.jit import py_func
from auvguide.guidance import Diagnostics, GuidanceCommand, GuidanceState, get_law, law_names
from auvguide.guidance.base import DIAG_N, STATE_N
from auvguide.paths.segment import Segment
from auvguide.paths.waypoints import Waypoints

LAWS = law_names()
CRAB = (0.05, -0.1)

SEGMENTS = [
    Segment(start=[0, 0, 0], end=[150, 50, 20]),  # descending
    Segment(start=[250, 200, 40], end=[200, 350, 30]),  # climbing, pi_h in the 2nd quadrant
    Segment(start=[0, 0, 0], end=[-100, -1, 0]),  # pi_h near -pi (wrap boundary)
    Segment(start=[0, 0, 0], end=[1, 0, 200]),  # almost straight down
    Waypoints([[0, 0, 0], [100, 0, 10], [50, 80, 10]]).segment(2),  # extension
]
POSITIONS = [
    [0.0, 0.0, 0.0],
    [30.0, -12.0, 9.0],
    [-40.0, 25.0, -8.0],
    [5000.0, -3000.0, 900.0],
    [1e-9, 1e-9, 1e-9],
]


def crab_for(law):
    return CRAB if law.needs_crab else None


def states_for(law, params):
    s0 = law.initial_state(params)
    return [s0, GuidanceState(alpha_hat=0.1, beta_hat=-0.2, y_int=3.0, z_int=-1.0)]


def number_fields(params):
    out = []
    for f in dataclasses.fields(params):
        v = getattr(params, f.name)
        if isinstance(v, float) and not isinstance(v, bool):
            out.append(f.name)
    return out


def test_registry_has_our_laws():
    assert {"los", "ilos", "alos"} <= set(LAWS)
    for name in LAWS:
        assert get_law(name).name == name
    with pytest.raises(ConfigError, match="unknown guidance law 'nope'") as exc:
        get_law("nope")
    assert exc.value.field == "guidance"


def test_cli_list_prints_registered_laws(capsys):
    assert cli_main(["list"]) == 0
    out = capsys.readouterr().out
    listed = [line.split()[0] for line in out.splitlines() if line.startswith("  ")]
    for name in {"los", "ilos", "alos"} | set(LAWS):
        assert name in listed
        assert get_law(name).description in out


# 1. params: frozen dataclass, validated, to_kernel
@pytest.mark.parametrize("name", LAWS)
def test_params_frozen_validated_and_kernel_vector(name):
    law = get_law(name)
    params = law.default_params()
    assert isinstance(params, law.params_type) and dataclasses.is_dataclass(params)
    assert law.params_type.__dataclass_params__.frozen
    fields = [f.name for f in dataclasses.fields(params)]
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(params, fields[0], 1.0)
    vec = params.to_kernel()
    assert isinstance(vec, np.ndarray) and vec.dtype == np.float64 and vec.ndim == 1
    assert np.all(np.isfinite(vec))
    assert law.default_params() == params  # deterministic defaults
    nums = number_fields(params)
    assert nums, "a law without numeric parameters?"
    for field in nums:
        for bad in (math.nan, math.inf, "x"):
            with pytest.raises(ConfigError) as exc:
                law.default_params(**{field: bad})
            assert exc.value.field == field, (field, bad, exc.value)


# 2. initial state
@pytest.mark.parametrize("name", LAWS)
def test_initial_state(name):
    law = get_law(name)
    s0 = law.initial_state(law.default_params())
    assert isinstance(s0, GuidanceState)
    assert np.all(np.isfinite(s0.to_kernel())) and s0.to_kernel().shape == (STATE_N,)
    with pytest.raises((AttributeError, dataclasses.FrozenInstanceError)):
        s0.alpha_hat = 1.0


# 3-5, 7. step pure, outputs, diagnostics, kernel == step, compiled == interpreted
@pytest.mark.parametrize("name", LAWS)
def test_step_contract(name):
    law = get_law(name)
    params = law.default_params()
    params_copy = copy.deepcopy(params)
    crab = crab_for(law)
    for seg in SEGMENTS:
        seg_start, seg_end = seg.start.copy(), seg.end.copy()
        for state in states_for(law, params):
            for p in POSITIONS:
                p_arr = np.array(p)
                crab_arr = None if crab is None else np.array(crab)
                cmd, diag, nxt = law.step(params, state, seg, p_arr, 0.1, crab=crab_arr)
                # types
                assert isinstance(cmd, GuidanceCommand) and isinstance(diag, Diagnostics)
                assert isinstance(nxt, GuidanceState)
                # 4. ranges
                assert math.isfinite(cmd.psi_d) and -math.pi <= cmd.psi_d < math.pi
                assert math.isfinite(cmd.theta_d) and -math.pi / 2 < cmd.theta_d < math.pi / 2
                # 5. diagnostics
                assert all(math.isfinite(v) for v in diag)
                np.testing.assert_allclose(diag[:3], seg.track_errors(p_arr), rtol=1e-12, atol=1e-9)
                assert diag.Delta_h > 0 and diag.Delta_v > 0
                if law.needs_crab:
                    assert (diag.alpha_hat, diag.beta_hat) == CRAB
                assert np.all(np.isfinite(nxt.to_kernel()))
                # 3. pure: same answer twice, inputs untouched
                again = law.step(params, state, seg, p_arr, 0.1, crab=crab_arr)
                assert again == (cmd, diag, nxt)
                np.testing.assert_array_equal(p_arr, p)
                if crab is not None:
                    np.testing.assert_array_equal(crab_arr, crab)
                assert params == params_copy
                np.testing.assert_array_equal(seg.start, seg_start)
                np.testing.assert_array_equal(seg.end, seg_end)
                # 7. the compiled kernel gives identical numbers, the interpreted one the same
                pk, sk, segk = params.to_kernel(), state.to_kernel(), seg.to_kernel()
                crab_k = np.array(crab if crab is not None else (math.nan, math.nan))
                for fn, exact in ((law.kernel, True), (py_func(law.kernel), False)):
                    s_next, dg = np.empty(STATE_N), np.empty(DIAG_N)
                    out = fn(pk, sk, segk, p_arr.copy(), crab_k, 0.1, s_next, dg)
                    if exact:
                        assert (float(out[0]), float(out[1])) == tuple(cmd)
                        assert tuple(dg) == tuple(diag) and tuple(s_next) == tuple(nxt.to_kernel())
                    else:
                        np.testing.assert_allclose(out, tuple(cmd), rtol=1e-12, atol=1e-12)
                        np.testing.assert_allclose(dg, tuple(diag), rtol=1e-12, atol=1e-12)
                        np.testing.assert_allclose(s_next, nxt.to_kernel(), rtol=1e-12, atol=1e-15)
                np.testing.assert_array_equal(sk, state.to_kernel())


@pytest.mark.parametrize("name", LAWS)
def test_commands_point_along_and_toward_the_path(name):
    """Zero estimates and zero crab: on the path the law commands the path direction; off the path
    it turns toward it (y_e > 0: to port; z_e > 0, below: nose up)."""
    law = get_law(name)
    params = law.default_params()
    crab = (0.0, 0.0) if law.needs_crab else None
    seg = Segment(start=[0, 0, 0], end=[150, 50, 20])
    s0 = GuidanceState()
    on = seg.start + 0.3 * (seg.end - seg.start)
    cmd, diag, _ = law.step(params, s0, seg, on, 0.1, crab=crab)
    assert abs(diag.y_e) < 1e-12 and abs(diag.z_e) < 1e-12
    assert cmd.psi_d == pytest.approx(seg.pi_h, abs=1e-12)
    assert cmd.theta_d == pytest.approx(seg.pi_v, abs=1e-12)
    # frame: y axis of {p} is horizontal, to starboard; z axis of {p} points down, perpendicular
    ch, sh, cv, sv = math.cos(seg.pi_h), math.sin(seg.pi_h), math.cos(seg.pi_v), math.sin(seg.pi_v)
    starboard = np.array([-sh, ch, 0.0])
    below = np.array([sv * ch, sv * sh, cv])
    cmd_s, diag_s, _ = law.step(params, s0, seg, on + 5 * starboard, 0.1, crab=crab)
    cmd_b, diag_b, _ = law.step(params, s0, seg, on + 5 * below, 0.1, crab=crab)
    assert diag_s.y_e == pytest.approx(5.0) and diag_b.z_e == pytest.approx(5.0)
    assert math.remainder(cmd_s.psi_d - seg.pi_h, 2 * math.pi) < -1e-3
    assert cmd_b.theta_d - seg.pi_v > 1e-3


@pytest.mark.parametrize("name", LAWS)
def test_long_run_stays_finite(name):
    """A 300-step sequence with evolving state and a vehicle moving off and along the path."""
    law = get_law(name)
    params = law.default_params()
    state = law.initial_state(params)
    seg = Segment(start=[0, 0, 0], end=[400, 0, 50])
    p = np.array([0.0, 40.0, -20.0])
    crab = crab_for(law)
    for _ in range(300):
        cmd, diag, state = law.step(params, state, seg, p, 0.5, crab=crab)
        assert -math.pi <= cmd.psi_d < math.pi and abs(cmd.theta_d) < math.pi / 2
        p = p + 0.5 * 1.5 * np.array(
            [math.cos(cmd.theta_d) * math.cos(cmd.psi_d), math.cos(cmd.theta_d) * math.sin(cmd.psi_d), -math.sin(cmd.theta_d)]
        ) + 0.5 * np.array([0.0, 0.3, 0.05])
        assert all(math.isfinite(v) for v in diag) and np.all(np.isfinite(state.to_kernel()))


# 6. crab angles
@pytest.mark.parametrize("name", LAWS)
def test_crab_handling(name):
    law = get_law(name)
    params = law.default_params()
    s0 = law.initial_state(params)
    seg = SEGMENTS[0]
    if law.needs_crab:
        for bad in (None, (math.nan, 0.0), (0.1,)):
            with pytest.raises(ConfigError) as exc:
                law.step(params, s0, seg, [1.0, 2.0, 3.0], 0.1, crab=bad)
            assert exc.value.field == "crab"
    else:
        # laws that do not need crab angles ignore them when given
        a = law.step(params, s0, seg, [1.0, 2.0, 3.0], 0.1)
        b = law.step(params, s0, seg, [1.0, 2.0, 3.0], 0.1, crab=CRAB)
        assert a == b


@pytest.mark.parametrize("name", LAWS)
def test_step_rejects_bad_inputs(name):
    law = get_law(name)
    params = law.default_params()
    s0 = law.initial_state(params)
    crab = crab_for(law)
    for dt in (0.0, -0.1, math.nan):
        with pytest.raises(ConfigError) as exc:
            law.step(params, s0, SEGMENTS[0], [1.0, 2.0, 3.0], dt, crab=crab)
        assert exc.value.field == "dt"
    with pytest.raises(ConfigError) as exc:
        law.step(params, s0, SEGMENTS[0], [1.0, math.inf, 3.0], 0.1, crab=crab)
    assert exc.value.field == "p_ned"
    other = next(get_law(n) for n in LAWS if get_law(n).params_type is not law.params_type)
    with pytest.raises(ConfigError) as exc:
        law.step(other.default_params(), s0, SEGMENTS[0], [1.0, 2.0, 3.0], 0.1, crab=crab)
    assert exc.value.field == "params"
