"""One filter for everyone: NavFilter and the simulator run the same kernels; compiled == interpreted."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from auvguide.navigation import DepthSpec, DvlSpec, GpsSpec, HeadingSpec, NavFilter, NavFilterParams, SensorSpec
from auvguide.navigation import kernels as K
from auvguide.navigation.sensors import NOISE_N, NZ_GPS, NZ_LOST, SensorSuite
from auvguide.navigation.simnav import NavSimConfig
from auvguide.sim.loop import SimConfig, simulate

ROOT = Path(__file__).resolve().parents[2]
SURFACING = [[0, 0, 10], [200, 0, 10], [300, 0, 1], [800, 0, 1]]

# A filter session touching every kernel: delayed fixes, a rejection, coasting, blending, a reset,
# and the ramp/history arrays regrown past their initial capacity (fixes at 10 Hz, 10 s history at 50 Hz).
_SCRIPT = r"""
import json, sys
import numpy as np
from auvguide.core.jit import JIT_DISABLED
from auvguide.navigation import NavFilter, NavFilterParams

def session():
    rng = np.random.default_rng(4)
    f = NavFilter(NavFilterParams(delay_s=0.4, blend_s=5.0, history_s=10.0), p0=(3.0, -2.0))
    p = np.array([3.0, -2.0])
    rows = []
    for k in range(1, 1201):
        dt = 0.02 if k < 800 else 0.2
        v = np.array([1.4, 0.3 * np.sin(0.01 * k)])
        p = p + dt * v
        f.predict(dt, None if 300 <= k < 320 else v + [0.02, -0.01] + rng.normal(0.0, 0.01, 2))
        if k % 5 == 0:
            z = p + rng.normal(0.0, 1.0, 2) + (400.0 if k == 500 else 0.0)
            r = f.fix(z)
            rows.append([float(r.accepted), r.nis, *r.innovation, *r.correction])
        if k == 1000:
            f.reset((p[0], p[1]))
        q = f.quality()
        rows.append([*f.output, *f.position, *f.correction, f.sigma_m, q.offset_m, float(q.reliable)])
    return {"rows": rows, "P": f.P.tolist(), "n": [f.n_accepted, f.n_rejected], "jit_disabled": JIT_DISABLED}

def loop():
    from auvguide.navigation.simnav import NavSimConfig
    from auvguide.sim.loop import SimConfig, simulate
    wp = [[0, 0, 0], [-5, 50, 2.5], [-25, 150, 25]]
    r = simulate(wp, "alos", config=SimConfig(t_max=15.0), rng=np.random.default_rng(3),
                 navigation=NavSimConfig(gps_period_s=0.5, first_fix_jump_m=(4.0, 1.0)))
    return {k: r[k].tolist() for k in r}

if __name__ == "__main__":
    json.dump({"session": session(), "loop": loop()}, sys.stdout)
"""


def test_compiled_and_interpreted_filters_agree(tmp_path):
    script = tmp_path / "filter_session.py"
    script.write_text(_SCRIPT)
    env = dict(os.environ, AUVGUIDE_NO_JIT="1", PYTHONPATH=str(ROOT / "src"))
    proc = subprocess.run([sys.executable, str(script)], env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout)
    interp = out["session"]
    ns: dict = {}
    exec(compile(_SCRIPT, str(script), "exec"), ns)
    compiled = ns["session"]()
    # the closed loop's navigation mode, interpreted and compiled
    lc, li = ns["loop"](), out["loop"]
    assert set(lc) == set(li) and "x_nav" in lc and len(lc["t"]) > 100
    assert sum(v != 0.0 for v in lc["nav_fix"]) > 5
    for name in lc:
        np.testing.assert_allclose(lc[name], li[name], rtol=1e-11, atol=1e-11, err_msg=name)
    assert interp["jit_disabled"] is True and compiled["jit_disabled"] is False
    assert compiled["n"] == interp["n"] and compiled["n"][1] >= 1 and compiled["n"][0] > 200
    assert len(compiled["rows"]) == len(interp["rows"]) > 1400
    for ra, rb in zip(compiled["rows"], interp["rows"]):
        np.testing.assert_allclose(ra, rb, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(compiled["P"], interp["P"], rtol=1e-12, atol=1e-15)


def test_capacity_regrowth_changes_nothing():
    # the same session with the arrays regrown from capacity 1 and with room to spare from the start
    prm = NavFilterParams(delay_s=0.5, blend_s=8.0)
    small, big = NavFilter(prm), NavFilter(prm)
    small._st = K.new_state(prm.to_kernel(), 0.0, 0.0, 0.0, 1, 1)
    big._st = K.new_state(prm.to_kernel(), 0.0, 0.0, 0.0, 100, 200)
    rng = np.random.default_rng(2)
    for k in range(1, 400):
        v = (1.5, 0.2)
        for f in (small, big):
            f.predict(0.1, v)
        if k % 3 == 0:
            z = (0.15 * k + rng.normal(0, 2.0), 0.02 * k + rng.normal(0, 2.0))
            assert small.fix(z) == big.fix(z)
        assert small.output == big.output and small.quality() == big.quality() and small.ramps == big.ramps
    assert small.state[K.S_RCAP] >= 27 and small.state[K.S_HCAP] >= 51  # 8 s of 0.3 s fixes, 5 s of 0.1 s ticks


def test_the_simulator_runs_the_same_filter_as_navfilter():
    # exact sensors with a known DVL offset: the measured velocities and the fixes are known from the
    # record, so a NavFilter fed them must reproduce what the compiled loop handed the guidance, bit for bit
    b, jump = 0.05, 300.0
    prm = NavFilterParams()
    sens = SensorSpec(dvl=DvlSpec(scale_std=0.0, offset_std=0.0, noise_std=0.0), heading=HeadingSpec(0.0, 0.0, 0.0),
                      depth=DepthSpec(0.0), gps=GpsSpec(sigma_m=0.0, delay_s=0.0, surface_depth_m=3.0))
    nav = NavSimConfig(sensors=sens, filter=prm, dvl_offset=(b, 0.0, 0.0), first_fix_jump_m=(jump, 0.0))
    r = simulate(SURFACING, "ilos", config=SimConfig(t_max=180.0, run_on=None), navigation=nav)
    f = NavFilter(prm, p0=(0.0, 0.0))
    first = True
    n_fix = 0
    for j in range(len(r)):
        if j > 0:
            um = r["u"][j] * 1.0 + b + 0.0
            vn, ve = K.body_to_ned_kernel(um, r["v"][j] * 1.0 + 0.0 + 0.0, r["w"][j] * 1.0 + 0.0 + 0.0,
                                          r["phi"][j] + 0.0, r["theta"][j] + 0.0, r["psi"][j] + 0.0 + 0.0)
            f.predict(0.1, (vn, ve))
        if r["nav_fix"][j] != 0.0:
            z = (r["x"][j] + 0.0 + (jump if first else 0.0), r["y"][j] + 0.0)
            first = False
            res = f.fix(z)
            assert res.accepted == (r["nav_fix"][j] == 1.0)
            n_fix += 1
        assert f.output == (r["x_nav"][j], r["y_nav"][j]), j
        assert f.quality().reliable == bool(r["nav_reliable"][j]), j
    assert n_fix > 30 and f.n_rejected == 1


def test_draw_ticks_is_seeded_and_scaled():
    spec = SensorSpec(dvl=DvlSpec(loss_rate_per_s=0.05, loss_s=5.0))
    a = SensorSuite(spec, 9).draw_ticks(20000, 0.1)
    assert a.shape == (20000, NOISE_N) and np.array_equal(a, SensorSuite(spec, 9).draw_ticks(20000, 0.1))
    assert a[:, 0].std() == pytest.approx(spec.dvl.noise_std, rel=0.05)
    assert a[:, NZ_GPS].std() == pytest.approx(spec.gps.sigma_m, rel=0.05)
    # losses: about rate * loss_s / (1 + rate * loss_s) of the time, in runs of loss_s
    frac = a[:, NZ_LOST].mean()
    assert frac == pytest.approx(0.25 / 1.25, abs=0.06)
    assert SensorSuite(SensorSpec(), 9).draw_ticks(10, 0.1)[:, NZ_LOST].sum() == 0.0
