"""Plant integrators (auvguide.sim.integrators) and open-loop behaviour of the REMUS 100 model."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from auvguide.core.errors import ConfigError
from auvguide.sim.integrators import (
    METHOD_EULER,
    METHOD_QUAT,
    METHOD_RK4,
    WORK_N,
    euler_step_kernel,
    quat_step_kernel,
    rk4_step_kernel,
    step,
    step_kernel,
)
from auvguide.vehicles.remus100 import Remus100Params, mss_derivatives
from tests.vehicles._refdata import assert_close, load

P = Remus100Params().to_kernel()
ROOT = Path(__file__).resolve().parents[2]


def _run(kernel, x0, ui, cur, h, n):
    x = np.array(x0, float)
    xn = np.empty_like(x)
    work = np.empty(WORK_N)
    ui = np.asarray(ui, float)
    for _ in range(n):
        kernel(x, ui, cur[0], cur[1], cur[2], P, h, xn, work)
        x, xn = xn, x
    return x


@pytest.mark.parametrize("n_rpm, U_ss", [(1000.0, 1.664), (1300.0, 2.165), (1525.0, 2.540)])
def test_open_loop_steady_speed_matches_mss_notes(n_rpm, U_ss):
    # notes 1.7: HEAD model, RK4 h = 0.05 s, zero fins, no current, 300 s
    x0 = np.zeros(12)
    x0[0] = 1.0
    x = _run(rk4_step_kernel, x0, (0.0, 0.0, n_rpm), (0.0, 0.0, 0.0), 0.05, 6000)
    U = math.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2)
    assert round(U, 3) == U_ss
    # steady: one more second changes the speed by less than 1e-6 m/s
    x2 = _run(rk4_step_kernel, x, (0.0, 0.0, n_rpm), (0.0, 0.0, 0.0), 0.05, 20)
    assert abs(math.sqrt(x2[0] ** 2 + x2[1] ** 2 + x2[2] ** 2) - U) < 1e-6
    # level: no heave, pitch rate or pitch (the propeller torque K_prop/10 only heels
    # the vehicle a few degrees; the sway drift this couples in through z_G sinks it by 0.1-0.4 m)
    np.testing.assert_allclose(x[[2, 4, 10]], 0.0, atol=1e-12)
    assert 0.0 < x[9] < math.radians(5.0)


def _rk4_numpy(x, ui, cur, h):
    f = lambda s: mss_derivatives(s, ui, *cur)[0]  # noqa: E731
    k1 = f(x)
    k2 = f(x + h / 2 * k1)
    k3 = f(x + h / 2 * k2)
    k4 = f(x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


@pytest.mark.parametrize("kind", ["euler", "quat"])
def test_rk4_kernel_equals_classic_rk4_on_reference_points(kind):
    X, UI, CUR, _, U, _ = load(kind)
    work = np.empty(WORK_N)
    for i in range(0, len(X), 10):
        xn = np.empty_like(X[i])
        u = rk4_step_kernel(X[i], UI[i], *CUR[i], P, 0.05, xn, work)
        np.testing.assert_allclose(xn, _rk4_numpy(X[i], UI[i], CUR[i], 0.05), rtol=1e-14, atol=1e-14)
        assert_close(u, U[i])  # returns U at the start of the step


def test_euler_step_kernel_is_forward_euler():
    X, UI, CUR, XDOT, _, _ = load("euler")
    xn = np.empty(12)
    euler_step_kernel(X[0], UI[0], *CUR[0], P, 0.1, xn, np.empty(WORK_N))
    assert_close(xn, X[0] + 0.1 * XDOT[0])


def test_quat_step_follows_the_mss_recipe():
    X, UI, CUR, XDOT, _, _ = load("quat")
    h = 0.05
    for i in range(0, len(X), 20):
        x = X[i]
        xn = np.empty(13)
        quat_step_kernel(x, UI[i], *CUR[i], P, h, xn, np.empty(WORK_N))
        nu1 = x[0:6] + h * XDOT[i, 0:6]  # forward Euler on nu
        assert_close(xn[0:6], nu1)
        eta, e = x[9], x[10:13]
        S = np.array([[0, -e[2], e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]])
        R = np.eye(3) + 2 * eta * S + 2 * S @ S  # R(q_k), old attitude
        np.testing.assert_allclose(xn[6:9], x[6:9] + h * R @ nu1[0:3], rtol=1e-13, atol=1e-13)
        w = nu1[3:6]
        Sw = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        T = np.zeros((4, 4))
        T[0, 1:] = -w
        T[1:, 0] = w
        T[1:, 1:] = -Sw
        q = scipy.linalg.expm(h * 0.5 * T) @ x[9:13]  # new angular velocity, exact exponential
        np.testing.assert_allclose(xn[9:13], q / np.linalg.norm(q), rtol=0, atol=2e-15)


def test_quat_step_keeps_unit_norm_over_a_long_manoeuvre():
    x = np.zeros(13)
    x[0], x[9] = 1.0, 1.0
    xn = np.empty(13)
    work = np.empty(WORK_N)
    ui = np.array([0.2, -0.1, 1300.0])
    worst = 0.0
    for k in range(6000):  # 300 s turning and diving in a current
        quat_step_kernel(x, ui, 0.4, 1.0, 0.05, P, 0.05, xn, work)
        x, xn = xn, x
        worst = max(worst, abs(np.linalg.norm(x[9:13]) - 1.0))
    assert worst < 1e-14
    assert abs(x[5]) > 0.01 and np.all(np.isfinite(x))  # it did turn


def test_quat_step_tracks_rk4_euler_run():
    # the same manoeuvre in the two MSS kinematic forms converges as h shrinks (first order)
    ui = (0.1, 0.05, 1200.0)
    cur = (0.3, 1.0, 0.05)
    x0e = np.zeros(12)
    x0e[0] = 1.0
    x0q = np.zeros(13)
    x0q[0], x0q[9] = 1.0, 1.0
    ref = _run(rk4_step_kernel, x0e, ui, cur, 0.01, 2000)
    errs = []
    for h, n in ((0.04, 500), (0.02, 1000)):
        xq = _run(quat_step_kernel, x0q, ui, cur, h, n)
        errs.append(np.linalg.norm(xq[6:9] - ref[6:9]))
    assert errs[1] < 0.6 * errs[0] and errs[1] < 0.5  # metres after 20 s


def test_step_kernel_dispatch_and_python_wrapper():
    X, UI, CUR, _, _, _ = load("quat")
    work = np.empty(WORK_N)
    for method, kern in ((METHOD_EULER, euler_step_kernel), (METHOD_RK4, rk4_step_kernel),
                         (METHOD_QUAT, quat_step_kernel)):
        a = np.empty(13)
        b = np.empty(13)
        step_kernel(method, X[0], UI[0], *CUR[0], P, 0.05, a, work)
        kern(X[0], UI[0], *CUR[0], P, 0.05, b, work)
        np.testing.assert_array_equal(a, b)
    xn, U = step(X[0], UI[0], 0.05, tuple(CUR[0]), method="quat")
    np.testing.assert_array_equal(xn, b)
    with pytest.raises(ConfigError, match="^method: "):
        step(X[0], UI[0], 0.05, method="rk5")
    with pytest.raises(ConfigError, match="^x: .*13"):
        step(np.zeros(12), UI[0], 0.05, method="quat")
    with pytest.raises(ConfigError, match="^h: "):
        step(X[0], UI[0], -0.05)
    with pytest.raises(ConfigError, match="^current: "):
        step(X[0], UI[0], 0.05, (0.0, float("nan"), 0.0))


_NOJIT_SCRIPT = r"""
import json, sys
import numpy as np
from auvguide.core import jit
from auvguide.vehicles.remus100 import mss_derivatives, remus100_xdot_kernel, Remus100Params
from auvguide.sim.integrators import rk4_step_kernel, quat_step_kernel, WORK_N
from tests.vehicles._refdata import load
out = {"jit_disabled": jit.JIT_DISABLED, "compiled": hasattr(remus100_xdot_kernel, "py_func"), "err": 0.0}
for kind in ("euler", "quat", "edge"):
    X, UI, CUR, XDOT, U, _ = load(kind)
    for i in range(len(X)):
        xd, u = mss_derivatives(X[i], UI[i], *CUR[i])
        e = np.max(np.abs(xd - XDOT[i]) / (1e-9 * np.abs(XDOT[i]) + 1e-12))
        out["err"] = max(out["err"], float(e), abs(u - U[i]) / (1e-9 * abs(U[i]) + 1e-12))
P = Remus100Params().to_kernel()
X, UI, CUR, _, _, _ = load("euler")
xn = np.empty(12)
rk4_step_kernel(X[5], UI[5], *CUR[5], P, 0.05, xn, np.empty(WORK_N))
out["rk4"] = xn.tolist()
X, UI, CUR, _, _, _ = load("quat")
xq = np.empty(13)
quat_step_kernel(X[5], UI[5], *CUR[5], P, 0.05, xq, np.empty(WORK_N))
out["quat"] = xq.tolist()
print(json.dumps(out))
"""


def test_fully_interpreted_run_matches_reference_and_compiled_steps():
    env = dict(os.environ, AUVGUIDE_NO_JIT="1", PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    res = subprocess.run([sys.executable, "-c", _NOJIT_SCRIPT], cwd=ROOT, env=env, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out["jit_disabled"] is True and out["compiled"] is False
    assert out["err"] <= 1.0  # every row within rel 1e-9 + abs 1e-12
    X, UI, CUR, _, _, _ = load("euler")
    xn = np.empty(12)
    rk4_step_kernel(X[5], UI[5], *CUR[5], P, 0.05, xn, np.empty(WORK_N))
    np.testing.assert_allclose(out["rk4"], xn, rtol=1e-13, atol=1e-14)
    X, UI, CUR, _, _, _ = load("quat")
    xq = np.empty(13)
    quat_step_kernel(X[5], UI[5], *CUR[5], P, 0.05, xq, np.empty(WORK_N))
    np.testing.assert_allclose(out["quat"], xq, rtol=1e-13, atol=1e-14)
