"""ALOS against MSS GNC/ALOS3D.m called in sequence (tests/data/mss/alos3d_sequence.csv, provenance in
its header and tests/data/mss/PROVENANCE.md). Tolerance 1e-9 (an independent re-implementation
matches to ~7e-15). psi_ref is not wrapped by MSS: angles are compared modulo 2 pi."""

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from auvguide.guidance import get_law
from auvguide.guidance.runner import GuidanceRunner
from auvguide.paths.switching import MssAcceptanceSphere
from auvguide.paths.waypoints import Waypoints
from tests.conftest import mss_csv

WPTS = Waypoints.from_columns([0, 150, 250, 200], [0, 50, 200, 350], [0, 20, 40, 30])
TOL = 1e-9


def angle_diff(a, b):
    return np.abs(np.mod(np.asarray(a) - np.asarray(b) + math.pi, 2 * math.pi) - math.pi)


def run_sequence(d, **overrides):
    r0 = d.iloc[0]
    law = get_law("alos")
    params = law.default_params(
        Delta_h=r0.Delta_h, Delta_v=r0.Delta_v, gamma_h=r0.gamma_h, gamma_v=r0.gamma_v, M_theta=r0.M_theta, **overrides
    )
    runner = GuidanceRunner(law, WPTS, MssAcceptanceSphere(R=r0.R_switch), params=params)
    rows = []
    for r in d.itertuples():
        cmd, diag, k, _ = runner.update([r.x_n, r.y_n, r.z_n], r.h)
        sw = runner.switch_state
        rows.append((cmd.psi_d, cmd.theta_d, diag.y_e, diag.z_e, diag.alpha_hat, diag.beta_hat,
                     sw.k + int(sw.pending) + 1, diag.aux))
    return np.array(rows)


def reference_errors(out, d):
    """Per-row max error against the MSS columns (k_active_after compared exactly)."""
    e = np.column_stack([
        angle_diff(out[:, 0], d.psi_ref),
        np.abs(out[:, 1] - d.theta_ref),
        np.abs(out[:, 2] - d.y_e),
        np.abs(out[:, 3] - d.z_e),
        np.abs(out[:, 4] - d.alpha_c_hat),
        np.abs(out[:, 5] - d.beta_c_hat),
    ])
    return e.max(axis=1)


@pytest.fixture(scope="module")
def sequences():
    df = mss_csv("alos3d_sequence.csv")
    return {int(s): d.reset_index(drop=True) for s, d in df.groupby("seq")}


@pytest.mark.parametrize("seq", [1, 2])
def test_mss_projection_reproduces_alos3d(sequences, seq):
    d = sequences[seq]
    assert len(d) == 800
    out = run_sequence(d, mss_projection=True)
    assert reference_errors(out, d).max() < TOL
    np.testing.assert_array_equal(out[:, 6], d.k_active_after)
    assert np.all(out[:, 0] >= -math.pi) and np.all(out[:, 0] < math.pi)
    # the data really exercise the projection (aux flags) and the extension (k = 4 in MSS numbering)
    assert (out[:, 7] > 0).any() and d.k_active_after.max() == 4


def first_smooth_band_row(d):
    """First row whose update has the projection active with |hat| < M + epsilon (c < 1): there the
    smooth projection still lets the estimate move while MSS freezes it."""
    M, eps = d.M_theta.iloc[0], 1e-3
    for i, r in d.iterrows():
        for hat, err in ((r.alpha_c_hat, r.z_e), (r.beta_c_hat, r.y_e)):
            if abs(hat) > M and hat * err > 0 and abs(hat) < M + eps:
                return i
    return None


def test_smooth_projection_seq1_agrees_everywhere(sequences):
    # seq 1: beta_hat overshoots M_theta = 20 deg by more than epsilon in one step (c = 1), where the
    # smooth projection also stops the estimate, so both projections give the same numbers.
    d = sequences[1]
    assert first_smooth_band_row(d) is None
    out = run_sequence(d)
    assert reference_errors(out, d).max() < TOL


def test_smooth_projection_seq2_agrees_until_it_acts_then_differs(sequences):
    d = sequences[2]
    n_star = first_smooth_band_row(d)
    assert n_star == 270  # alpha_hat sits 5.07e-5 rad above M_theta = 3 deg
    out = run_sequence(d)
    err = reference_errors(out, d)
    assert err[: n_star + 1].max() < TOL  # up to and including the row whose update differs
    assert err[n_star + 1] > 1e-7  # the next command already differs
    assert err[n_star + 1 :].max() > 1e-4
    # the smooth estimate moved past MSS's frozen value but stayed below M_hat + one step
    assert np.abs(out[:, 4]).max() > np.abs(d.alpha_c_hat).max()


def test_larger_epsilon_differs_from_first_active_row(sequences):
    # with epsilon = 0.02 rad the first overshoot of seq 2 (row 1) lies inside the band
    d = sequences[2]
    out = run_sequence(d, epsilon=0.02)
    err = reference_errors(out, d)
    assert err[:2].max() < TOL and err[2] > 1e-6


def test_interpreted_path_reproduces_alos3d_too():
    """AUVGUIDE_NO_JIT=1: the same kernels run as plain Python and match MSS as well."""
    root = Path(__file__).resolve().parents[2]
    code = (
        "import numpy as np\n"
        "from auvguide.core.jit import HAVE_NUMBA\n"
        "assert not HAVE_NUMBA\n"
        "from tests.conftest import mss_csv\n"
        "from tests.guidance.test_alos_reference import run_sequence, reference_errors\n"
        "df = mss_csv('alos3d_sequence.csv')\n"
        "d = df[df.seq == 2].reset_index(drop=True).iloc[:300]\n"
        "out = run_sequence(d, mss_projection=True)\n"
        "print(reference_errors(out, d).max(), int((out[:, 6] != d.k_active_after).sum()))\n"
    )
    env = dict(os.environ, AUVGUIDE_NO_JIT="1")
    res = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    err, mismatches = res.stdout.split()
    assert float(err) < TOL and int(mismatches) == 0
