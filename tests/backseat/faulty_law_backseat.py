"""``auvguide`` with two extra guidance laws that have a bug, for the ``guidance_failed`` watchdog tests.

    python tests/backseat/faulty_law_backseat.py backseat --guidance faulty-raise --port ... --mission ... --log ...

The shipped laws cannot be made to fail by anything the frontseat sends: the codec rejects NaN, inf
and out-of-range fields, and every law returns finite commands for every in-range navigation. The
watchdog's ``guidance_failed`` path is the defence against a law with a bug, so the test uses laws
with one: classic LOS (the real kernel, the mission's gains) that, once the frontseat reports a
depth beyond ``FAULT_DEPTH_M`` (the ``$C`` depth, converted by the real navigation code),

* ``faulty-raise``: raises ``ZeroDivisionError`` (as a division by a vanishing term would);
* ``faulty-nan``: returns a NaN pitch command;
* ``faulty-hang``: hangs once for ``HANG_S`` of wall time (as a call that blocks would), for the
  monitor thread's ``loop_stalled`` trip while the loop is stuck in the law.

They are registered through the public registry, as a user's own law would be; everything else is
the real CLI, driver, link and frontseat.
"""

from __future__ import annotations

import math
import sys

from auvguide.cli.main import main
from auvguide.guidance.base import GuidanceLaw, get_law, register
from auvguide.guidance.los import LOSParams

FAULT_DEPTH_M = 1.0
"""Depth (m) beyond which the faulty laws fail; the field mission's legs run at 2 m."""

_los = get_law("los")


def _raise_kernel(p, s, seg, pos, crab, dt, s_next, diag):
    psi_d, theta_d = _los.kernel(p, s, seg, pos, crab, dt, s_next, diag)
    if pos[2] > FAULT_DEPTH_M:
        raise ZeroDivisionError(f"float division by zero at depth {pos[2]:.2f} m")
    return psi_d, theta_d


def _nan_kernel(p, s, seg, pos, crab, dt, s_next, diag):
    psi_d, theta_d = _los.kernel(p, s, seg, pos, crab, dt, s_next, diag)
    if pos[2] > FAULT_DEPTH_M:
        return psi_d, math.nan
    return psi_d, theta_d


HANG_S = 2.0
"""Wall time (s) the ``faulty-hang`` law blocks, once, at its first step beyond ``FAULT_DEPTH_M``."""
_hung = []


def _hang_kernel(p, s, seg, pos, crab, dt, s_next, diag):
    psi_d, theta_d = _los.kernel(p, s, seg, pos, crab, dt, s_next, diag)
    if pos[2] > FAULT_DEPTH_M and not _hung:
        import time

        _hung.append(time.monotonic())
        time.sleep(HANG_S)
    return psi_d, theta_d


register(GuidanceLaw("faulty-hang", LOSParams, _hang_kernel, "LOS that blocks once below 1 m (test fault)"))
register(GuidanceLaw("faulty-raise", LOSParams, _raise_kernel, "LOS that raises below 1 m (test fault)"))
register(GuidanceLaw("faulty-nan", LOSParams, _nan_kernel, "LOS with a NaN pitch below 1 m (test fault)"))

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
