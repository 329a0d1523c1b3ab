"""The speed paths give the results of the plain paths, bit for bit.

* ``PaperCurrent`` with held white noise fills its arrays in a compiled kernel: equal to the numpy
  expressions it replaced (written out here as the reference) for every option combination.
* ``run_plan(prepare_loop(...))`` over many seeds equals ``simulate`` per seed.
* ``run_case`` with its per-process case cache equals a fresh ``prepare_case`` + run, and a changed
  scenario file is parsed again.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from auvguide.environment import currents as C


def _reference_paper_sample(self, n, h, rng):
    k_c = n // 2 if self.t_change is None else C._ticks("t_change", self.t_change, h)
    k_c = min(k_c, n)
    per = 1 if self.noise == "per-step" else C._ticks("sample_period", self.sample_period, h)
    n_samp = -(-n // per)
    idx = np.arange(n) // per
    Vc = np.full(n, self.Vc0)
    beta = np.full(n, self.betaVc0)
    z_v = rng.standard_normal(n_samp)
    z_b = rng.standard_normal(n_samp)
    if k_c < n:
        j = idx[k_c:]
        Vc[k_c:] = np.maximum(self.Vc_after_mean + self.speed_std * z_v[j], 0.0)
        beta[k_c:] = self.betaVc_after + self.direction_std_rad * z_b[j]
    if self.vertical in ("uniform-current", "zero-mean-uniform"):
        w = rng.uniform(self.vertical_low, self.vertical_high, n_samp)[idx]
        if self.vertical == "zero-mean-uniform":
            w = w - 0.5 * (self.vertical_low + self.vertical_high)
    else:
        w = np.zeros(n)
    return C._direction(beta, self.convention), Vc, self.vertical_sign * np.asarray(w, dtype=float)


@pytest.mark.parametrize("noise,vertical", list(itertools.product(("per-sample", "per-step"),
                                                                 ("uniform-current", "zero-mean-uniform", "none"))))
def test_paper_current_kernel_equals_the_numpy_expressions(noise, vertical):
    for conv, t_change, sign, offset in itertools.product(("towards", "from"), (None, 150.0, 1000.0), (1, -1),
                                                           (0.15, -0.6)):
        c = C.PaperCurrent(noise=noise, vertical=vertical, convention=conv, t_change=t_change, vertical_sign=sign,
                           speed_offset=offset, speed_std=0.3, direction_std=50.0)
        for n in (1, 7, 12001):
            got = c.sample(n, 0.05, np.random.default_rng(3))
            beta, Vc, w = _reference_paper_sample(c, n, 0.05, np.random.default_rng(3))
            assert np.array_equal(got.Vc, Vc) and np.array_equal(got.betaVc, beta) and np.array_equal(got.w_c, w)
            assert np.all(got.Vc >= 0.0) and np.all((got.betaVc >= -math.pi) & (got.betaVc < math.pi))


def test_run_plan_equals_simulate_for_every_seed():
    from auvguide.environment import PaperCurrent
    from auvguide.sim.loop import SimConfig, prepare_loop, run_plan, simulate

    wpts = [[0, 0, 0], [-5, 50, 2.5], [-25, 150, 25]]
    cfg = SimConfig(t_max=60.0, run_on=None)
    cur = PaperCurrent(t_change=30.0)
    plan = prepare_loop(wpts, "afxtlos", config=cfg, current=cur)
    for seed in (0, 1, 2):
        a = run_plan(plan, np.random.default_rng(seed))
        b = simulate(wpts, "afxtlos", config=cfg, current=cur, rng=np.random.default_rng(seed))
        assert a.status == b.status and a.meta["steps"] == b.meta["steps"] == 1201
        for name in a.channels:
            assert np.array_equal(a[name], b[name], equal_nan=True), name
    # the plan's templates are not written by a run (the guidance state and x0 are copied)
    again = run_plan(plan, np.random.default_rng(0))
    assert np.array_equal(again["y_e"], run_plan(plan, np.random.default_rng(0))["y_e"])


def test_cached_run_case_equals_a_fresh_preparation(tmp_path):
    from auvguide.scenarios import runner

    fresh = runner.case_metrics(*(lambda c: (c, runner.simulate_prepared(c, 4)))(
        runner.prepare_case("paper/straight-v1", "alos", {"guidance.Delta_h": 15.0})))
    for _ in range(2):
        got = runner.run_case("paper/straight-v1", "alos", {"guidance.Delta_h": 15.0}, 4)
        for key, value in fresh.items():
            assert got[key] == value or (math.isnan(got[key]) and math.isnan(value)), key
    # a scenario file keyed by path, size and mtime: an edit is seen
    from importlib import resources

    text = resources.files("auvguide.scenarios").joinpath("catalogue", "paper-straight-v1.toml").read_text()
    text = text.replace('id = "paper/straight-v1"', 'id = "test/straight-file"')
    path = tmp_path / "s.toml"
    path.write_text(text)
    a = runner.run_case(str(path), "alos", {}, 0)
    assert runner.run_case(str(path), "alos", {}, 0) == a
    path.write_text(text.replace("radius_m = 4.0", "radius_m = 6.0 "))
    b = runner.run_case(str(path), "alos", {}, 0)
    assert b["rmse_cross_track_m"] != a["rmse_cross_track_m"]
    assert runner.cached_case(str(path), "alos", {}).switching.R == 6.0


def test_loop_through_the_law_pointer_equals_the_loop_through_the_dispatcher():
    # run_plan hands the compiled loop a _LawPointer (address looked up once); the dispatcher itself
    # is the reference argument: both must give the same record for every law
    from auvguide.guidance import get_law
    from auvguide.sim.loop import INFO_N, SimConfig, compiled_loop, law_argument, prepare_loop
    from auvguide.sim.result import N_CH

    cfg = SimConfig(t_max=30.0, run_on=None)
    cur = C.PaperCurrent(t_change=10.0).sample(601, 0.05, np.random.default_rng(1))
    for law in ("los", "ilos", "alos", "fxtlos", "afxtlos", "tvld-afxtlos"):
        plan = prepare_loop([[0, 0, 0], [-5, 50, 2.5], [-25, 150, 25]], law, config=cfg)
        kernel = get_law(law).kernel
        ptr = law_argument(kernel)
        assert law_argument(kernel) is ptr and ptr is not kernel
        recs = []
        for arg in (kernel, ptr):
            args = [a.copy() for a in plan.args]
            rec = np.full((N_CH, plan.n_rec_max), np.nan)
            n = compiled_loop()(arg, *args, *[np.ascontiguousarray(a) for a in cur], rec, np.empty(plan.n_waypoints),
                                np.empty_like(args[11]), np.zeros(INFO_N))
            recs.append(rec[:, :n])
        assert recs[0].shape[1] > 100 and np.array_equal(recs[0], recs[1], equal_nan=True), law


def test_gain_overrides_skip_the_reparse_and_give_the_parsed_case():
    # overrides of guidance keys only (a tune trial) replace the law tables of the cached parsed
    # scenario; any other key re-parses the whole document. Both must give the same case and run.
    from auvguide.core.errors import ConfigError
    from auvguide.scenarios import runner

    for scenario, law, gains in (("paper/straight-v1", "afxtlos", {"guidance.k1": 0.7, "guidance.Delta_h": 12.0}),
                                 ("paper/curved-v1", "alos", {"guidance.alos.Delta_h": 9.0}),
                                 ("tune/lawnmower-v1", "los", {"guidance.afxtlos.k1": 0.3})):
        fast = runner.prepare_case(scenario, law, gains)
        record_every = runner._base_scenario(scenario).sim.record_every
        full = runner.prepare_case(scenario, law, {**gains, "sim.record_every": record_every})  # same value
        assert fast.law_params == full.law_params and fast.config == full.config
        assert np.array_equal(fast.waypoints, full.waypoints)
        a = runner.case_metrics(fast, runner.simulate_prepared(fast, 2))
        b = runner.case_metrics(full, runner.simulate_prepared(full, 2))
        assert all(a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])) for k in a)
    # the same errors as a full parse
    with pytest.raises(ConfigError, match="guidance.nolaw"):
        runner.prepare_case("paper/straight-v1", "alos", {"guidance.nolaw.k1": 1.0})
    with pytest.raises(ConfigError, match="guidance.alos.bogus"):
        runner.prepare_case("paper/straight-v1", "alos", {"guidance.bogus": 1.0})
    with pytest.raises(ConfigError, match="guidance"):
        runner.prepare_case("paper/straight-v1", "alos", {"guidance.a.b.c": 1.0})


def test_current_cache_gives_the_runs_drawn_afresh_and_is_not_written():
    # simulate_prepared reuses a seed's sampled current (same model, grid and seed) across cases
    # (a tune trial's new gains); each run must equal the run that draws its current itself
    from auvguide.core.errors import ConfigError
    from auvguide.scenarios import runner
    from auvguide.sim.loop import run_plan, sample_current

    for scenario in ("paper/straight-v1", "tune/lawnmower-v1"):
        for gains in ({}, {"guidance.k1": 0.8}):
            case = runner.cached_case(scenario, "afxtlos", gains)
            for seed in (0, 1):
                got = runner.simulate_prepared(case, seed)
                again = runner.simulate_prepared(case, seed)  # from the cache
                ref = run_plan(case.plan, np.random.default_rng(seed))
                for name in ref.channels:
                    assert np.array_equal(got[name], ref[name], equal_nan=True), name
                    assert np.array_equal(again[name], ref[name], equal_nan=True), name
                cached = runner._current_series(case.plan, seed)
                fresh = sample_current(case.plan, np.random.default_rng(seed))
                assert all(np.array_equal(a, b) for a, b in zip(cached, fresh))  # not written by the runs
    plan = runner.cached_case("paper/straight-v1", "afxtlos", {}).plan
    cur = sample_current(plan, np.random.default_rng(0))
    with pytest.raises(ConfigError, match="current"):
        run_plan(plan, current=(cur[0], cur[1]))
    with pytest.raises(ConfigError, match="current"):
        run_plan(plan, current=(cur[0][:-1], cur[1], cur[2]))


def test_rk4_step_from_the_current_s_ned_components_equals_the_step_from_speed_and_direction():
    """The loop keeps ``(Vc cos betaVc, Vc sin betaVc)`` while the held current repeats and steps
    with ``rk4_step_ned_kernel``; that step is ``rk4_step_kernel``'s to the bit, signed zeros included."""
    from auvguide.sim.integrators import WORK_N, rk4_step_kernel, rk4_step_ned_kernel
    from auvguide.vehicles.remus100 import Remus100Params

    rng = np.random.default_rng(5)
    P = Remus100Params().to_kernel()
    for i in range(300):
        x = np.concatenate([rng.normal([1.5, 0, 0, 0, 0, 0], [0.5, 0.2, 0.2, 0.05, 0.05, 0.05]),
                            rng.normal(0, 50, 3), rng.normal(0, [0.1, 0.2, 3.0])])
        ui = np.array([rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), rng.uniform(0, 1525)])
        Vc = [0.0, -0.0, float(rng.uniform(0, 1))][i % 3]
        beta = [0.0, -0.0, float(rng.uniform(-4, 4))][(i // 3) % 3]
        a, b = np.empty(12), np.empty(12)
        Ua = rk4_step_kernel(x, ui, Vc, beta, 0.3, P, 0.05, a, np.empty(WORK_N))
        Ub = rk4_step_ned_kernel(x, ui, Vc * math.cos(beta), Vc * math.sin(beta), 0.3, P, 0.05, b, np.empty(WORK_N))
        assert Ua == Ub
        assert a.tobytes() == b.tobytes()


@pytest.mark.parametrize("order", ["sampled", "mss"])
def test_every_loop_step_is_one_rk4_step_from_its_recorded_state_and_current(order):
    """The loop keeps the current's NED components while the held samples repeat bit for bit, and
    the active segment while it does not change. Recorded every step, each state must be exactly one
    ``rk4_step_kernel`` (which takes ``cos``/``sin`` afresh) from the previous recorded state, input
    and current; the current here holds its samples for 1-3 steps and flips the sign of zeros."""
    from auvguide.sim.integrators import WORK_N, rk4_step_kernel
    from auvguide.sim.loop import SimConfig, prepare_loop, run_plan
    from auvguide.vehicles.remus100 import Remus100Params

    wpts = [[0, 0, 0], [-5, 50, 2.5], [-25, 150, 25], [0, 240, 25]]
    cfg = SimConfig(t_max=40.0, run_on=None, record_every=1, order=order)
    plan = prepare_loop(wpts, "tvld-afxtlos", config=cfg)
    n = plan.n_ticks
    rng = np.random.default_rng(9)
    held = np.repeat(np.arange(n), rng.integers(1, 4, n))[:n]  # sample index per tick: held 1-3 ticks
    vals_v = rng.choice([0.0, -0.0, 0.3, 0.5], n)
    vals_b = rng.choice([0.0, -0.0, 2.6, -1.0], n)
    Vc = np.ascontiguousarray(vals_v[held])
    beta = np.ascontiguousarray(vals_b[held])
    w_c = np.full(n, 0.2)
    r = run_plan(plan, current=(Vc, beta, w_c))
    assert r.meta["steps"] >= 700
    names = ["u", "v", "w", "p", "q", "r", "x", "y", "z", "phi", "theta", "psi"]
    X = np.stack([r[c] for c in names], axis=1)
    P = Remus100Params().to_kernel()
    work, x_next = np.empty(WORK_N), np.empty(12)
    for i in range(r.meta["steps"] - 1):
        ui = np.array([r["delta_r"][i], -r["delta_s"][i], r["n_rpm"][i]])
        rk4_step_kernel(np.ascontiguousarray(X[i]), ui, Vc[i], beta[i], w_c[i], P, plan.h, x_next, work)
        assert x_next.tobytes() == X[i + 1].tobytes(), i


def test_run_case_from_the_record_block_equals_the_metrics_of_the_full_result():
    """run_case goes from the compiled loop's record block straight to the metrics pass (no result
    object, no metadata); its metrics equal case_metrics of simulate_prepared's full result, bit for
    bit, for every law on a straight, a curved and a lawnmower case, with and without overrides."""
    import json

    from auvguide.scenarios import runner
    from auvguide.sim.loop import run_plan_block

    n = 0
    for scenario in ("paper/straight-v1", "paper/curved-v1", "tune/lawnmower-v1"):
        for law in ("afxtlos", "alos", "fxtlos", "tvld-afxtlos", "ilos", "los"):
            for ov in ({}, {"current.speed_m_s": 0.9, "switching.radius_m": 3.0}):
                case = runner.cached_case(scenario, law, ov)
                assert runner._case_block_metrics(case)  # the block path is the one taken
                for seed in (0, 5):
                    got = runner.run_case(scenario, law, ov, seed)
                    res = runner.simulate_prepared(case, seed)
                    want = runner.case_metrics(case, res)
                    want["diverged"] = 1.0 if res.status == "diverged" else 0.0
                    assert json.dumps(got, sort_keys=True) == json.dumps(want, sort_keys=True), (scenario, law, ov, seed)
                    rec, n_rec, status = run_plan_block(case.plan, runner._current_series(case.plan, seed))
                    assert status == res.status and n_rec == len(res["t"]) and not rec.flags.writeable
                    for j, name in enumerate(res.channels):
                        assert rec[j, :n_rec].tobytes() == res[name].tobytes(), name
                    n += 1
    assert n == 72


def test_run_case_with_the_navigation_mode_takes_the_full_path():
    from auvguide.scenarios import runner

    doc = runner.scenario_to_doc(runner._base_scenario("paper/straight-v1"))
    doc["navigation"] = {"enabled": True}
    case = runner.cached_case(doc, "afxtlos", {})
    assert case.plan.navigation is not None and runner._case_block_metrics(case) is False
    m = runner.run_case(doc, "afxtlos", {}, 1)
    assert "nav_horizontal_error_mean_m" in m and m["diverged"] == 0.0
