"""Closed loop: compiled vs interpreted, rates, stop events, options, bad input."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from auvguide.control import AutopilotConfig, LOSObserverParams
from auvguide.core.errors import ConfigError
from auvguide.environment import ConstantCurrent, PaperCurrent
from auvguide.guidance.alos import ALOSParams
from auvguide.paths.switching import AcceptanceSphere
from auvguide.sim.loop import SimConfig, simulate
from auvguide.sim.result import CHANNELS

ROOT = Path(__file__).resolve().parents[2]
STRAIGHT = [[0, 0, 0], [-5, 50, 2.5], [-25, 150, 25], [0, 240, 25], [25, 325, 12.5], [12.5, 450, 2.5], [5, 550, 7.5]]
SHORT = [[0, 0, 0], [60, 0, 5], [120, 40, 5]]

# A short run exercising the sampled order, observers, paper PIDs, speed PI and the paper current;
# executed in this process (numba) and in a subprocess with AUVGUIDE_NO_JIT=1 (pure Python).
_SCRIPT = r"""
import json, math, sys
import numpy as np
from auvguide.control import AutopilotConfig, LOSObserverParams
from auvguide.environment import PaperCurrent
from auvguide.sim.loop import SimConfig, simulate

def runs():
    out = {}
    wp = [[0, 0, 0], [-5, 50, 2.5], [-25, 150, 25]]
    ap = AutopilotConfig.paper(psi_observer=LOSObserverParams(), theta_observer=LOSObserverParams())
    r = simulate(wp, "alos", config=SimConfig(t_max=15.0, record_every=1), autopilot=ap,
                 current=PaperCurrent(t_change=5.0), rng=np.random.default_rng(3))
    out["sampled"] = {k: r[k].tolist() for k in r}
    r = simulate(wp, "alos", config=SimConfig.mss_demo(t_max=8.0, record_every=1, integrator="quat"),
                 autopilot=AutopilotConfig.mss_method4())
    out["mss-quat"] = {k: r[k].tolist() for k in r}
    from auvguide.core.jit import JIT_DISABLED
    out["jit_disabled"] = JIT_DISABLED
    return out

if __name__ == "__main__":
    json.dump(runs(), sys.stdout)
"""


def test_compiled_and_interpreted_loops_agree(tmp_path):
    script = tmp_path / "loop_runs.py"
    script.write_text(_SCRIPT)
    env = dict(os.environ, AUVGUIDE_NO_JIT="1", PYTHONPATH=str(ROOT / "src"))
    proc = subprocess.run([sys.executable, str(script)], env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    interp = json.loads(proc.stdout)
    ns: dict = {}
    exec(compile(_SCRIPT, str(script), "exec"), ns)
    compiled = ns["runs"]()
    assert interp["jit_disabled"] is True and compiled["jit_disabled"] is False
    for case in ("sampled", "mss-quat"):
        assert set(interp[case]) == set(CHANNELS)
        for name in CHANNELS:
            a = np.array(compiled[case][name])
            b = np.array(interp[case][name])
            assert a.shape == b.shape and a.size > 100
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12, err_msg=f"{case}:{name}")


def test_guidance_and_autopilot_rates():
    cfg = SimConfig(t_max=20.0, guidance_period=0.2, autopilot_period=0.1, record_every=1)
    r = simulate(SHORT, "alos", config=cfg)
    t = r["t"]
    assert np.allclose(np.diff(t), 0.05)
    i = np.arange(len(t))
    # guidance output changes only at ticks that are multiples of 4, autopilot output of 2
    dpsi = np.flatnonzero(np.diff(r["psi_d"]) != 0) + 1
    ddr = np.flatnonzero(np.diff(r["delta_r"]) != 0) + 1
    assert dpsi.size > 10 and np.all(i[dpsi] % 4 == 0)
    assert ddr.size > 10 and np.all(i[ddr] % 2 == 0)


def test_record_every_and_channels():
    r = simulate(SHORT, "los", config=SimConfig(t_max=10.0, record_every=5))
    assert r.channels == CHANNELS
    assert len(r) == 41  # ticks 0, 5, ..., 200
    assert r["t"][-1] == pytest.approx(10.0)
    assert np.all(np.isfinite(np.column_stack([r[c] for c in CHANNELS])))


def test_completion_and_run_on():
    cfg = SimConfig(t_max=300.0, run_on=5.0, record_every=1)
    r = simulate(SHORT, "alos", config=cfg, switching=AcceptanceSphere(R=4.0))
    assert r.status == "completed"
    assert 40.0 < r.t_complete < 150.0
    assert r["t"][-1] == pytest.approx(r.t_complete + 5.0)
    assert r["k_active"][-1] == 2  # N - 1: on the extension
    ts = r.meta["t_segment_start"]
    assert ts[0] == 0.0 and ts[1] < ts[2] == pytest.approx(r.t_complete)
    # without run-on the run continues to t_max but is still completed
    r2 = simulate(SHORT, "alos", config=SimConfig(t_max=200.0, run_on=None, record_every=20))
    assert r2.status == "completed" and r2["t"][-1] == pytest.approx(200.0)
    assert r2.t_complete == pytest.approx(r.t_complete)


def test_timeout_status():
    r = simulate(STRAIGHT, "alos", config=SimConfig(t_max=20.0))
    assert r.status == "timeout" and math.isnan(r.t_complete)


def test_divergence_status_track_error():
    cfg = SimConfig(t_max=60.0, max_track_error=2.0, initial_position=(0.0, -5.0, 0.0))
    r = simulate(SHORT, "alos", config=cfg)
    assert r.status == "diverged" and r.meta["diverge_reason"] == "track-error limit"
    assert r.meta["t_end"] < 1.0


def test_divergence_status_speed():
    # a 12 m/s current drags the vehicle past the 10 m/s speed limit
    r = simulate(SHORT, "alos", config=SimConfig(t_max=60.0), current=ConstantCurrent(Vc=12.0, betaVc=0.0))
    assert r.status == "diverged" and r.meta["diverge_reason"] == "speed limit"


def test_initial_heading_and_speed_options():
    r = simulate(STRAIGHT, "alos", config=SimConfig(t_max=1.0, initial_heading="path", initial_speed=1.5))
    assert r["psi"][0] == pytest.approx(math.atan2(50, -5)) and r["u"][0] == 1.5
    r = simulate(STRAIGHT, "alos", config=SimConfig(t_max=1.0, initial_heading="zero"))
    assert r["psi"][0] == 0.0 and r["u"][0] == 0.0
    r = simulate(STRAIGHT, "alos", config=SimConfig(t_max=1.0, initial_heading=0.3, integrator="quat"))
    assert r["psi"][0] == pytest.approx(0.3, abs=1e-12)


def test_paper_autopilot_holds_about_2_m_s_and_crab_angles_recorded():
    cfg = SimConfig(t_max=120.0, record_every=4)
    r = simulate(STRAIGHT, "alos", config=cfg, current=PaperCurrent(t_change=60.0, vertical="none"), rng=np.random.default_rng(0))
    U = r["U"][r["t"] > 40]
    assert U.mean() == pytest.approx(2.0, abs=0.05) and U.min() > 1.85 and U.max() < 2.15
    # true crab angles are what vehicles.crab computes from the recorded state
    from auvguide.vehicles.crab import crab_angles

    j = len(r) // 2
    a, b = crab_angles(r["u"][j], r["v"][j], r["w"][j], r["phi"][j], r["theta"][j])
    assert (r["alpha"][j], r["beta"][j]) == (pytest.approx(a, abs=1e-15), pytest.approx(b, abs=1e-15))
    # the current columns are the sampled series
    assert np.all(r["Vc"][r["t"] < 60] == 0.5)


def test_observer_smooths_waypoint_step():
    base = dict(config=SimConfig(t_max=150.0, record_every=1), switching=AcceptanceSphere(R=4.0))
    raw = simulate(SHORT, "alos", **base)
    ap = AutopilotConfig.paper(psi_observer=LOSObserverParams(), theta_observer=LOSObserverParams())
    obs = simulate(SHORT, "alos", autopilot=ap, **base)
    assert raw.status == obs.status == "completed"
    # without the observer psi_ref is psi_d; with it, its largest step is far smaller than psi_d's
    np.testing.assert_array_equal(raw["psi_ref"], raw["psi_d"])
    jump = lambda a: np.max(np.abs(np.diff(np.unwrap(a))))  # noqa: E731
    assert jump(obs["psi_ref"]) < 0.2 * jump(obs["psi_d"])


def test_meta_is_json_and_complete():
    r = simulate(SHORT, "alos", ALOSParams(gamma_h=0.001), config=SimConfig(t_max=2.0), meta={"scenario": "unit/x-v1", "seed": 3})
    doc = json.loads(json.dumps(r.meta))
    assert doc["law"] == "alos" and doc["law_params"]["gamma_h"] == 0.001
    assert doc["scenario"] == "unit/x-v1" and doc["seed"] == 3
    assert doc["sim"]["h"] == 0.05 and doc["switching"]["policy"] == "sphere"
    assert doc["autopilot"]["heading"]["type"] == "HeadingPIDParams"


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(h=0.0), "h"),
        (dict(h=float("nan")), "h"),
        (dict(t_max=-1.0), "t_max"),
        (dict(guidance_period=0.07), "guidance_period"),
        (dict(autopilot_period=0.025), "autopilot_period"),
        (dict(guidance_period=float("nan")), "guidance_period"),
        (dict(record_every=0), "record_every"),
        (dict(record_every=1.5), "record_every"),
        (dict(integrator="rk45"), "integrator"),
        (dict(order="random"), "order"),
        (dict(run_on=-1.0), "run_on"),
        (dict(initial_heading="north"), "initial_heading"),
        (dict(initial_heading=float("inf")), "initial_heading"),
        (dict(initial_speed=-1.0), "initial_speed"),
        (dict(initial_position=(0, 0)), "initial_position"),
        (dict(max_pitch=2.0), "max_pitch"),
        (dict(max_speed=0.0), "max_speed"),
    ],
)
def test_sim_config_errors_name_the_field(kwargs, field):
    with pytest.raises(ConfigError) as e:
        SimConfig(**kwargs)
    assert e.value.field == field


def test_simulate_input_errors():
    with pytest.raises(ConfigError) as e:
        simulate(SHORT, "no-such-law")
    assert e.value.field == "guidance"
    with pytest.raises(ConfigError) as e:
        simulate(SHORT, "alos", law_params=object())
    assert e.value.field == "law_params"
    with pytest.raises(ConfigError) as e:
        simulate([[0, 0, 0]], "alos")
    assert e.value.field == "waypoints"
    with pytest.raises(ConfigError) as e:
        simulate([[0, 0, 0], [3, 0, 0], [50, 0, 0]], "alos", switching=AcceptanceSphere(R=4.0))
    assert e.value.field == "R"
    with pytest.raises(ConfigError) as e:
        simulate(SHORT, "alos", current=PaperCurrent())  # random model, no generator
    assert e.value.field == "rng"
    with pytest.raises(ConfigError) as e:
        simulate(SHORT, "alos", config={"h": 0.05})
    assert e.value.field == "config"
    with pytest.raises(ConfigError) as e:
        AutopilotConfig(desired_rate="observer")
    assert e.value.field == "autopilot.desired_rate"
