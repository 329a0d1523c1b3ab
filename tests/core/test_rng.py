"""``seeded_generator(seed)`` is ``numpy.random.default_rng(seed)``: the same state, the same draws."""

import threading

import numpy as np
import pytest

from auvguide.core import rng as R
from auvguide.core.jit import py_func


def _seeds():
    r = np.random.default_rng(2024)
    return (list(range(1500)) + [int(x) for x in r.integers(0, 2**63 - 1, 2500)]
            + [2**31 - 1, 2**31, 2**32 - 1, 2**32, 2**32 + 1, 2**62, 2**63 - 1])


def test_the_pcg64_state_equals_numpy_s_seeding_on_4000_seeds():
    bad = [s for s in _seeds() if R._pcg64_state(s) != tuple(np.random.PCG64(s).state["state"].values())]
    assert bad == []


def test_draws_equal_default_rng_and_every_call_starts_afresh():
    for s in (0, 3, 2**40 + 9, 2**63 - 1):
        want = np.random.default_rng(s)
        got = R.seeded_generator(s)
        assert np.array_equal(got.standard_normal(1000), want.standard_normal(1000))
        assert np.array_equal(got.uniform(0.4, 0.8, 1000), want.uniform(0.4, 0.8, 1000))
        assert got.integers(0, 2**62) == want.integers(0, 2**62)  # the 32-bit buffer state too
        again = R.seeded_generator(s)  # reseeded: the same stream from its start
        assert np.array_equal(again.standard_normal(5), np.random.default_rng(s).standard_normal(5))


def test_interpreted_kernel_gives_the_compiled_words():
    for s in (0, 1, 2**32 - 1, 2**32, 2**63 - 1):
        a, b = np.empty(4, np.uint64), np.empty(4, np.uint64)
        R._seed_state_kernel(s, a)
        py_func(R._seed_state_kernel)(s, b)
        assert np.array_equal(a, b)


@pytest.mark.parametrize("seed", [-1, 2**63, 2**100, np.int64(5), True, "12"])
def test_other_seeds_take_numpy_s_own_path(seed):
    try:
        want = np.random.default_rng(seed)
    except (ValueError, TypeError) as e:
        with pytest.raises(type(e)):
            R.seeded_generator(seed)
        return
    g = R.seeded_generator(seed)
    assert g is not getattr(R._LOCAL, "gen", None)
    assert np.array_equal(g.standard_normal(4), want.standard_normal(4))


def test_a_failed_self_check_falls_back_to_default_rng(monkeypatch):
    monkeypatch.setattr(R, "_CHECKED", [])
    monkeypatch.setattr(R, "_pcg64_state", lambda seed: (1, 3))  # a seeding that disagrees with numpy
    g = R.seeded_generator(11)
    assert R._CHECKED == [False]
    assert np.array_equal(g.standard_normal(4), np.random.default_rng(11).standard_normal(4))


def test_each_thread_has_its_own_generator():
    out = {}
    both = threading.Barrier(4)

    def work(i):
        g = R.seeded_generator(100 + i)
        both.wait()  # every thread holds its generator at once: their ids cannot be reused
        out[i] = (id(g), g.standard_normal(200))
        both.wait()

    ts = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert len({v[0] for v in out.values()}) == 4
    for i, (_, z) in out.items():
        assert np.array_equal(z, np.random.default_rng(100 + i).standard_normal(200))
