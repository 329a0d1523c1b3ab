"""The closed-form cross-flow strip sums equal the strip loop of MSS ``crossFlowDrag.m``."""

import math

import numpy as np
import pytest

from auvguide.core.jit import py_func
from auvguide.vehicles.hydro import strip_sums_kernel


def _loop(a, b, x0, dx, n):
    xs = x0 + np.arange(n) * dx
    f = a + b * xs
    return float(np.sum(np.abs(f) * f)), float(np.sum(xs * np.abs(f) * f)), xs


@pytest.mark.parametrize("fn", [strip_sums_kernel, py_func(strip_sums_kernel)], ids=["compiled", "python"])
def test_strip_sums_equal_loop_to_round_off(fn):
    rng = np.random.default_rng(7)
    dx = 1.6 / 20
    for trial in range(3000):
        a = rng.normal() * rng.choice([1e-6, 1e-2, 1.0, 10.0])
        b = rng.normal() * rng.choice([0.0, 1e-6, 1e-2, 1.0, 10.0])
        n = int(rng.integers(1, 40))
        x0 = -0.8 if trial % 2 else -0.76
        if trial % 5 == 0:  # the sign change exactly on a strip point
            b = b if b != 0.0 else 1.0
            a = -b * (x0 + int(rng.integers(0, n)) * dx)
        q0, q1, xs = _loop(a, b, x0, dx, n)
        g0, g1 = fn(a, b, x0, dx, n)
        scale = float(np.sum(a * a + (b * xs) ** 2))
        assert abs(g0 - q0) <= 1e-14 * scale + 1e-300
        assert abs(g1 - q1) <= 1e-14 * float(np.sum(np.abs(xs) * (a * a + (b * xs) ** 2))) + 1e-300


def test_strip_sums_known_values():
    # f = x on x = -1, 0, 1: sum |x| x = 0, sum x |x| x = 2
    assert strip_sums_kernel(0.0, 1.0, -1.0, 1.0, 3) == pytest.approx((0.0, 2.0), abs=1e-15)
    # f = 2 everywhere on 4 points x = 0..3: 4 * 4 and 4 * (0 + 1 + 2 + 3)
    assert strip_sums_kernel(2.0, 0.0, 0.0, 1.0, 4) == (16.0, 24.0)
    # f = -1 - x on x = 0, 1 (all negative): -(1 + 4), -(0 + 4)
    g = strip_sums_kernel(-1.0, -1.0, 0.0, 1.0, 2)
    assert g == pytest.approx((-5.0, -4.0), rel=1e-15)
