"""The compiled metrics pass gives the reference (per-metric numpy) values bit for bit.

``compute_metrics`` runs ``auvguide.metrics.fast.metrics_pass`` whenever every channel it reads is
present and falls back to the reference code otherwise; these tests run both on real closed-loop
runs (completed, timed out, with missed waypoints, several spans and options) and on hand-made
traces, and compare every key exactly (NaN with NaN).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvguide.core.errors import ConfigError
from auvguide.core.jit import HAVE_NUMBA
from auvguide.metrics import METRIC_KEYS, Span, compute_metrics
from auvguide.metrics import summary as S
from auvguide.metrics.fast import PASS_CHANNELS
from auvguide.scenarios.runner import cached_case, simulate_prepared

# without numba compute_metrics always runs the reference code (the pass would be interpreted)
pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="the compiled pass needs numba")


def _both(channels, n_waypoints, *, span=None, thr=1.0, crab_u=1.0, waypoints=None, R=None, fin_limit=None,
          vehicle=None):
    span = span or Span()
    fast = S._compute_fast(channels, n_waypoints, span, thr, crab_u, waypoints, R, fin_limit, vehicle)
    ref = S._compute_reference(channels, n_waypoints, span, thr, crab_u, waypoints, R, fin_limit, vehicle)
    return fast, ref


def _same(a: dict, b: dict) -> list[str]:
    assert list(a) == list(b) == list(METRIC_KEYS)
    return [k for k in a if not (a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])))]


# (scenario, law, overrides): a completed run, a run stopped by t_max before completion, a curved path
RUNS = [
    ("paper/straight-v1", "afxtlos", {}),
    ("paper/straight-v1", "los", {"sim.t_max_s": 120.0}),
    ("paper/curved-v1", "ilos", {}),
    ("tune/lawnmower-v1", "tvld-afxtlos", {}),
]


@pytest.mark.parametrize("scenario,law,overrides", RUNS)
def test_compiled_pass_equals_reference_bit_for_bit_on_real_runs(scenario, law, overrides):
    case = cached_case(scenario, law, overrides)
    r = simulate_prepared(case, 3)
    nw = len(case.waypoints)
    checked = 0
    for span in (Span(), Span(start=25.0), Span(end="run")):
        for opts in (dict(waypoints=case.waypoints, R=case.switching.R, fin_limit=0.2, vehicle=case.vehicle),
                     dict(crab_u=0.0), dict(thr=0.3, fin_limit=math.radians(30.0))):
            fast, ref = _both(r, nw, span=span, **opts)
            assert fast is not None, "every channel is present: the compiled pass must run"
            assert _same(fast, ref) == []
            checked += 1
    assert checked == 9
    # what the sweep task records is the compiled pass's result
    m = compute_metrics(r, n_waypoints=nw, waypoints=case.waypoints, acceptance_radius=case.switching.R,
                        fin_limit=0.2, vehicle=case.vehicle)
    assert _same(m, S._compute_reference(r, nw, Span(), 1.0, 1.0, case.waypoints, case.switching.R, 0.2, case.vehicle)) == []
    if overrides:
        assert m["completed"] == 0.0 and math.isnan(m["t_complete_s"])
    else:
        assert m["completed"] == 1.0


def _synthetic(n=300, seed=0):
    """A hand-made trace with every channel: a switch far from waypoint 1 (a miss), NaN-free."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.1
    ch = {name: rng.standard_normal(n) for name in PASS_CHANNELS}
    ch["t"] = t
    ch["k_active"] = np.where(t < 10.0, 0.0, np.where(t < 20.0, 1.0, 2.0))
    ch["u"] = 1.5 + 0.6 * rng.standard_normal(n)  # some samples below the crab threshold
    ch["n_rpm"] = 1500.0 + 300.0 * rng.standard_normal(n)
    ch["psi_d"] = np.cumsum(rng.uniform(-3.0, 3.0, n))  # differences that need wrapping
    ch["delta_r"] = np.clip(ch["delta_r"], -0.4, 0.4)  # time at saturation
    return ch


def test_compiled_pass_equals_reference_on_synthetic_traces_with_misses_and_saturation():
    wpts = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [100.0, 100.0, 0.0], [0.0, 100.0, 0.0]])
    for seed in range(3):
        ch = _synthetic(seed=seed)
        for nw in (3, 4):
            fast, ref = _both(ch, nw, waypoints=wpts, R=4.0, fin_limit=0.4, span=Span(start=1.0))
            assert fast is not None and _same(fast, ref) == []
            assert fast["t_saturated_delta_r_s"] > 0 and fast["n_missed_waypoints"] >= 1
    # NaN samples propagate the same way in both
    ch = _synthetic(seed=5)
    ch["y_e"] = ch["y_e"].copy()
    ch["y_e"][50] = math.nan
    ch["delta_s"] = ch["delta_s"].copy()
    ch["delta_s"][10] = math.nan
    fast, ref = _both(ch, 3, fin_limit=0.4)
    assert fast is not None and _same(fast, ref) == []
    assert math.isnan(fast["max_cross_track_m"]) and math.isnan(fast["t_saturated_delta_s_s"])


def test_reference_code_runs_when_a_channel_is_missing_or_the_input_is_bad():
    ch = _synthetic()
    del ch["Vc"]
    assert S._compute_fast(ch, 3, Span(), 1.0, 1.0, None, None, None, None) is None
    m = compute_metrics(ch, n_waypoints=3)
    assert math.isnan(m["energy_propulsive_J"]) and not math.isnan(m["rmse_cross_track_m"])
    # the errors are the reference code's
    ch = _synthetic()
    ch["t"] = ch["t"].copy()
    ch["t"][5] = ch["t"][4]
    with pytest.raises(ConfigError, match="strictly increasing"):
        compute_metrics(ch, n_waypoints=3)
    with pytest.raises(ConfigError, match="span"):
        compute_metrics(_synthetic(), n_waypoints=3, span=Span(start=1e6))
    with pytest.raises(ConfigError, match="fin_limit"):
        compute_metrics(_synthetic(), n_waypoints=3, fin_limit=-1.0)


def test_the_record_block_path_gives_the_channel_path_bit_for_bit():
    # a closed-loop result hands the pass its record block (metrics_pass_block); a plain mapping of
    # the same channels goes through metrics_pass: every metric must agree to the last bit
    from auvguide.metrics import compute_metrics
    from auvguide.metrics.summary import _block_rows
    from auvguide.scenarios import runner as RN
    from auvguide.sim.result import SimulationResult

    for scenario, law in (("paper/straight-v1", "afxtlos"), ("tune/lawnmower-v1", "alos")):
        case = RN.cached_case(scenario, law, {})
        res = RN.simulate_prepared(case, 5)
        assert _block_rows(res) is not None  # the block path is the one taken
        plain = {k: np.array(res[k]) for k in res.channels}
        assert getattr(SimulationResult(plain), "_block", None) is None
        kw = dict(n_waypoints=len(case.waypoints), waypoints=case.waypoints, acceptance_radius=case.switching.R,
                  fin_limit=min(case.autopilot.heading.delta_max, case.autopilot.pitch.delta_max), vehicle=case.vehicle)
        a = compute_metrics(res, **kw)
        b = compute_metrics(plain, **kw)
        assert a.keys() == b.keys()
        for k in a:
            assert a[k] == b[k] or (np.isnan(a[k]) and np.isnan(b[k])), k
