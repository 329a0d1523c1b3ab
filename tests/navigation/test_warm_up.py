"""NavAiding.warm_up compiles every kernel a filter session calls, so a loop with a watchdog (the
backseat, the ROS guidance node) never compiles in the middle of a mission."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

from auvguide.core.jit import HAVE_NUMBA

SCRIPT = textwrap.dedent("""
    import json
    from numba.core.registry import CPUDispatcher
    from auvguide.navigation import kernels as K
    from auvguide.navigation.aiding import NavAiding
    from auvguide.navigation.filter import NavFilterParams

    def compiled():
        return {n: len(f.signatures) for n, f in vars(K).items() if isinstance(f, CPUDispatcher)}

    before = compiled()
    a = NavAiding(NavFilterParams(delay_s=0.2), 0.2)
    a.warm_up()
    warmed = compiled()
    # a session: start, predictions, a coast, accepted, delayed and rejected fixes, a reset
    for k in range(80):
        uvw = None if k % 17 == 0 else (1.5, 0.05, 0.01)
        fix = (0.3 * k, 0.1) if k % 5 == 0 else ((9e3, 0.0) if k == 42 else None)
        a.step((0.0, 0.0), uvw, (0.01, 0.02, 0.3), fix)
        a.filter.quality()
    a.filter.reset((1.0, 2.0))
    a.step((0.0, 0.0), (1.5, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 2.0))
    print(json.dumps({"before": before, "warmed": warmed, "after": compiled(), "nav": a.filter.n_rejected}))
""")


@pytest.mark.skipif(not HAVE_NUMBA, reason="needs numba")
def test_warm_up_compiles_everything_a_session_calls():
    import json

    env = dict(os.environ)
    env.pop("AUVGUIDE_NO_JIT", None)
    out = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    d = json.loads(out.stdout.strip().splitlines()[-1])
    assert all(v == 0 for v in d["before"].values())  # nothing compiled or loaded at import
    assert d["nav"] >= 1  # the session did reject a fix
    assert d["after"] == d["warmed"], "compiled during the session, after warm_up"
    assert sum(d["warmed"].values()) >= 5
