#!/usr/bin/env python3
"""Mutation check: apply plausible bugs one at a time and report which the test suite catches.

    python3 scripts/mutants.py              # every mutant
    python3 scripts/mutants.py --list       # the mutants, without running them
    python3 scripts/mutants.py G2 C1        # only these

Each mutant is one exact text replacement in one file (the text must occur exactly once, or the
script stops: a mutant that no longer applies is reported, never skipped silently). It is applied in a
temporary copy of the tree (``src/``, ``tests/``, ``docs/results/``, ``pyproject.toml``), never in
place, and the tests selected for it run there (``pytest -x``). A mutant is *caught* when those tests
fail; the script exits 0 only when every mutant is caught, 1 otherwise.

Speed: numba's on-disk cache is copied with the tree (file times preserved), so a mutant outside the
compiled kernels reuses it. A mutant inside a compiled kernel runs its tests with ``AUVGUIDE_NO_JIT=1``
(the same source, interpreted; numba's cache does not track calls between files, so a stale compiled
caller could otherwise hide the mutant); those mutants are checked by the unit-level tests, which
are quick interpreted.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

LAWS = "tests/guidance/test_paper_equations.py"
CRAB = "tests/vehicles/test_crab.py"
NUMBERS = "tests/scenarios/test_reproduction_numbers.py"
# the per-run metrics are computed by a compiled pass (metrics/fast.py) that must equal the numpy
# definitions in metrics/summary.py and signals.py exactly: a bug in either shows as a difference there
FAST = "tests/metrics/test_fast.py"
SWITCH = "tests/paths/test_switching.py"


@dataclass(frozen=True)
class Mutant:
    id: str
    what: str
    file: str
    old: str
    new: str
    tests: tuple[str, ...]
    kernel: bool = False  # the change is inside a numba kernel: run the tests interpreted


MUTANTS = (
    # --- guidance laws (compiled kernels; checked against the paper's equations with random gains)
    Mutant("G1", "AFxTLOS adaptation uses ceil(e) without its gain k", "src/auvguide/guidance/fxtlos.py",
           "_adapt(s, s_next, dt, delta_h, delta_v, tau_h, tau_v, p[5]",
           "_adapt(s, s_next, dt, delta_h, delta_v, tau_h / p[2], tau_v / p[3], p[5]", (LAWS,), True),
    Mutant("G2", "AFxTLOS k1 and k2 exchanged", "src/auvguide/guidance/fxtlos.py",
           "_fxt_core(seg, pos, s[0], s[1], delta_h, delta_v, p[2], p[3], p[4], diag)",
           "_fxt_core(seg, pos, s[0], s[1], delta_h, delta_v, p[3], p[2], p[4], diag)", (LAWS,), True),
    Mutant("G3", "FxTLOS family: sign of the crab term in psi_d", "src/auvguide/guidance/fxtlos.py",
           "wrap_scalar(seg[6] - beta + math.atan(-tau_h / delta_h))",
           "wrap_scalar(seg[6] + beta + math.atan(-tau_h / delta_h))", (LAWS,), True),
    Mutant("G4", "TVLD: k_Delta_y used in the vertical look-ahead too", "src/auvguide/guidance/fxtlos.py",
           "delta_v = tvld_delta_kernel(z_e, p[2], p[3], p[5])",
           "delta_v = tvld_delta_kernel(z_e, p[2], p[3], p[4])", (LAWS,), True),
    Mutant("G5", "TVLD: Delta_h_max and Delta_h_min exchanged", "src/auvguide/guidance/fxtlos.py",
           "delta_h = tvld_delta_kernel(y_e, p[0], p[1], p[4])",
           "delta_h = tvld_delta_kernel(y_e, p[1], p[0], p[4])", (LAWS,), True),
    Mutant("G6", "ceil(z, mu): exponent 1 - 1/mu replaced by 1 - 1/(2 mu)", "src/auvguide/guidance/fxtlos.py",
           "return math.copysign(a * r + a + a / r, z)",
           "return math.copysign(a * r + a + a / math.sqrt(r), z)", (LAWS,), True),
    Mutant("G7", "projection: c not limited to 1", "src/auvguide/guidance/projection.py",
           "        if c > 1.0:\n            c = 1.0\n", "", (LAWS,), True),
    Mutant("G8", "ALOS: gamma_h used for the vertical estimate", "src/auvguide/guidance/alos.py",
           "alpha_hat + dt * gamma_v * Delta_v", "alpha_hat + dt * gamma_h * Delta_v", (LAWS,), True),
    Mutant("G9", "ALOS: Delta_h in the vertical LOS term", "src/auvguide/guidance/alos.py",
           "clamp_pitch(pi_v + alpha_hat + math.atan(z_e / Delta_v))",
           "clamp_pitch(pi_v + alpha_hat + math.atan(z_e / Delta_h))", (LAWS,), True),
    Mutant("G10", "ILOS: sign of the integral term", "src/auvguide/guidance/ilos.py",
           "ey = y_e + kappa_h * y_int", "ey = y_e - kappa_h * y_int", (LAWS,), True),
    Mutant("G11", "LOS: sign of the vertical LOS term", "src/auvguide/guidance/los.py",
           "clamp_pitch(seg[7] + math.atan(z_e / Delta_v))", "clamp_pitch(seg[7] - math.atan(z_e / Delta_v))",
           (LAWS,), True),
    # --- crab angles (compiled kernel; checked against their definition and MSS's columns)
    Mutant("C1", "true horizontal crab angle beta: sign flipped", "src/auvguide/vehicles/crab.py",
           "beta = math.atan2(num_b, den_b)", "beta = math.atan2(-num_b, den_b)", (CRAB,), True),
    Mutant("C2", "vertical crab angle alpha: sin and cos of phi exchanged", "src/auvguide/vehicles/crab.py",
           "num_a = v * sph + w * cph", "num_a = v * cph + w * sph", (CRAB,), True),
    Mutant("C3", "U_h without its beta factor", "src/auvguide/vehicles/crab.py",
           "U_h = math.sqrt(den_b * den_b + num_b * num_b)", "U_h = math.sqrt(den_b * den_b)", (CRAB,), True),
    # --- switching (compiled kernel)
    Mutant("W1", "passed-the-end fallback: off by R (x_e >= L + R_pass)", "src/auvguide/paths/switching.py",
           "if x_e >= L - sw[SW_R_PASS]:", "if x_e >= L + sw[SW_R_PASS]:", (SWITCH,), True),
    Mutant("W2", "paper sphere made strict (d < R)", "src/auvguide/paths/switching.py",
           "        if (d < R) if strict else (d <= R):\n            return True\n    if sw[SW_CIRCLE]",
           "        if d < R:\n            return True\n    if sw[SW_CIRCLE]", (SWITCH,), True),
    # --- scenarios (catalogue files and the runner; checked by the pinned reproduction numbers)
    Mutant("S1", "straight scenario: current 0.9 m/s towards 60 deg", "src/auvguide/scenarios/catalogue/paper-straight-v1.toml",
           "speed_m_s = 0.5\ndirection_deg = 150.0", "speed_m_s = 0.9\ndirection_deg = 60.0", (NUMBERS,)),
    Mutant("S2", "curved scenario: current change at 150 s instead of 110 s", "src/auvguide/scenarios/catalogue/paper-curved-v1.toml",
           "change_at_s = 110.0", "change_at_s = 150.0", (NUMBERS,)),
    Mutant("S3", "curved scenario: turn radius 22 m", "src/auvguide/scenarios/catalogue/paper-curved-v1.toml",
           "turn_radius_m = 20.0", "turn_radius_m = 22.0", (NUMBERS,)),
    Mutant("S4", "curved study: the ALOS rerun at R = 6 m instead of 8 m", "src/auvguide/scenarios/reproduce.py",
           '(("switching.radius_m", 8.0),)', '(("switching.radius_m", 6.0),)', (NUMBERS,)),
    Mutant("S5", "runner: the direction after the change ignored", "src/auvguide/scenarios/runner.py",
           "betaVc_after=c.direction_after_deg * _DEG", "betaVc_after=c.direction_deg * _DEG", (NUMBERS,)),
    Mutant("S6", "runner: heading PID kp and kd exchanged", "src/auvguide/scenarios/runner.py",
           "Kp=a.heading.kp, Kd=a.heading.kd", "Kp=a.heading.kd, Kd=a.heading.kp", (NUMBERS,)),
    Mutant("S7", "runner: vertical disturbance bounds exchanged for the mean", "src/auvguide/scenarios/runner.py",
           "vertical_high=c.vertical_high_m_s", "vertical_high=c.vertical_low_m_s", (NUMBERS,)),
    # --- metrics (checked by the pinned reproduction numbers)
    # --- the compiled metrics pass that `auvguide run`, `reproduce`, `sweep` and `tune` actually use
    Mutant("F1", "compiled metrics: RMSE without its square root", "src/auvguide/metrics/fast.py",
           "out[i_rmse] = math.sqrt(_mean_sq(e, n))", "out[i_rmse] = _mean_sq(e, n)", (NUMBERS, FAST)),
    Mutant("F2", "compiled metrics: the u >= 1 m/s crab filter dropped", "src/auvguide/metrics/fast.py",
           "if crab_u <= 0.0 or us[i] >= crab_u:", "if crab_u <= 0.0 or us[i] >= 0.0:", (NUMBERS, FAST)),
    Mutant("F3", "compiled metrics: span starts 10 s late", "src/auvguide/metrics/fast.py",
           "if t[i] >= span_start:", "if t[i] >= span_start + 10.0:", (NUMBERS, FAST)),
    Mutant("M1", "metric span starts 10 s late", "src/auvguide/metrics/summary.py",
           "mask &= t >= span.start", "mask &= t >= span.start + 10.0", (NUMBERS, FAST)),
    Mutant("M2", "RMSE computed as the mean absolute error", "src/auvguide/metrics/signals.py",
           "return float(np.sqrt(np.mean(x * x)))", "return float(np.mean(np.abs(x)))", (NUMBERS, FAST)),
    Mutant("M3", "missed waypoints: distance to the previous waypoint (off by one)", "src/auvguide/metrics/summary.py",
           "reached = min(k[j], last)", "reached = min(k[j] - 1, last)", (NUMBERS, FAST)),
    Mutant("M4", "crab RMSE over every sample (the u >= 1 m/s filter dropped)", "src/auvguide/metrics/summary.py",
           'keep = get("u") >= crab_u if crab_u > 0.0 else', 'keep = get("u") >= 0.0 if crab_u > 0.0 else', (NUMBERS, FAST)),
    Mutant("M5", "metric span ends 400 samples (40 s) before completion", "src/auvguide/metrics/summary.py",
           "        stop = i_c  # the samples before", "        stop = i_c - 400  # the samples before", (NUMBERS, FAST)),
    # --- what the loop computes once instead of every step (fifth speed round)
    Mutant("L1", "switching table: every segment's length is the first segment's", "src/auvguide/paths/switching.py",
           "            L = geo[k, GEO_L]\n", "            L = geo[0, GEO_L]\n", (SWITCH,), True),
    Mutant("L2", "segment layout: sin(pi_v) stored as sin(pi_h)", "src/auvguide/paths/segment.py",
           "    seg[9] = math.sin(pi_h)\n", "    seg[9] = math.sin(pi_v)\n", ("tests/paths/test_waypoints.py", LAWS), True),
    Mutant("L3", "loop: the held current's NED components kept when only the direction changes", "src/auvguide/sim/loop.py",
           " or beta_bits[i] != beta_bits[cur_k]:", ":", ("tests/sim/test_fast_paths.py",), True),
    Mutant("L4", "loop: the segment layout never refilled after the first segment", "src/auvguide/sim/loop.py",
           "            if k != seg_k:\n", "            if seg_k < 0:\n", ("tests/sim/test_loop.py",)),
)


def _copy_tree(dst: Path) -> None:
    for name in ("src", "tests"):
        shutil.copytree(ROOT / name, dst / name, copy_function=shutil.copy2, symlinks=True,
                        ignore=shutil.ignore_patterns(".pytest_cache", ".hypothesis"))
    (dst / "docs").mkdir()
    shutil.copytree(ROOT / "docs" / "results", dst / "docs" / "results", copy_function=shutil.copy2)
    shutil.copy2(ROOT / "pyproject.toml", dst / "pyproject.toml")


def apply(m: Mutant, tree: Path) -> None:
    f = tree / m.file
    text = f.read_text(encoding="utf-8")
    n = text.count(m.old)
    if n != 1:
        raise SystemExit(f"mutant {m.id}: the text to replace occurs {n} times in {m.file} (must be once); update the mutant")
    f.write_text(text.replace(m.old, m.new), encoding="utf-8")


def run_one(m: Mutant, timeout: float) -> tuple[bool, float, str]:
    """(caught, seconds, last line of pytest's output)."""
    with tempfile.TemporaryDirectory(prefix=f"auvguide-mutant-{m.id}-") as tmp:
        tree = Path(tmp)
        _copy_tree(tree)
        apply(m, tree)
        env = dict(os.environ, PYTHONPATH=str(tree / "src"), MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
        if m.kernel:
            env["AUVGUIDE_NO_JIT"] = "1"
        t0 = time.perf_counter()
        try:
            r = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *m.tests],
                               cwd=tree, env=env, capture_output=True, text=True, timeout=timeout)
            out = (r.stdout + r.stderr).strip().splitlines()
            last = out[-1] if out else ""
            code = r.returncode
        except subprocess.TimeoutExpired:
            return False, time.perf_counter() - t0, f"timed out after {timeout:.0f} s (not counted as caught)"
        dt = time.perf_counter() - t0
        # pytest: 1 = tests failed (caught); 0 = all passed (survived); other codes = the run itself broke
        if code not in (0, 1):
            return False, dt, f"pytest exit {code}: {last}"
        return code == 1, dt, last


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("ids", nargs="*", help="mutant ids to run (default: all)")
    ap.add_argument("--list", action="store_true", help="list the mutants and exit")
    ap.add_argument("--timeout", type=float, default=600.0, help="per-mutant timeout (s)")
    args = ap.parse_args(argv)
    known = {m.id: m for m in MUTANTS}
    bad = [i for i in args.ids if i not in known]
    if bad:
        print(f"mutants.py: unknown mutant id(s): {', '.join(bad)}; known: {', '.join(known)}", file=sys.stderr)
        return 2
    chosen = [known[i] for i in args.ids] if args.ids else list(MUTANTS)
    if args.list:
        for m in chosen:
            print(f"{m.id:<4} {m.file:<58} {m.what}")
        return 0
    # check that every chosen mutant still applies before running any
    with tempfile.TemporaryDirectory() as tmp:
        for m in chosen:
            f = ROOT / m.file
            if f.read_text(encoding="utf-8").count(m.old) != 1:
                print(f"mutants.py: mutant {m.id} does not apply to {m.file} (its text is not there exactly once)", file=sys.stderr)
                return 2
    caught = 0
    t_all = time.perf_counter()
    for m in chosen:
        ok, dt, last = run_one(m, args.timeout)
        caught += ok
        print(f"{m.id:<4} {'CAUGHT  ' if ok else 'SURVIVED'} {dt:6.1f} s  {m.what}  [{', '.join(m.tests)}]  -> {last}",
              flush=True)
    print(f"{caught}/{len(chosen)} mutants caught in {time.perf_counter() - t_all:.0f} s")
    return 0 if caught == len(chosen) else 1


if __name__ == "__main__":
    raise SystemExit(main())
