"""Reference rows of the MSS remus100 golden files as numpy arrays (provenance: tests/data/mss)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from tests.conftest import mss_csv

FILES = {
    "euler": ("remus100_derivatives.csv", 12),
    "quat": ("remus100_derivatives_quat.csv", 13),
    "edge": ("remus100_derivatives_edge.csv", 12),
}


@lru_cache(maxsize=None)
def load(kind: str):
    """``(X, UI, CUR, XDOT, U, nargin)`` for one golden file; CUR columns = (Vc, betaVc, w_c)."""
    name, nx = FILES[kind]
    df = mss_csv(name)
    cols = list(df.columns)
    i0 = cols.index("u")
    X = df.iloc[:, i0:i0 + nx].to_numpy(float)
    UI = df.iloc[:, i0 + nx:i0 + nx + 3].to_numpy(float)
    CUR = df[["Vc", "betaVc", "w_c"]].to_numpy(float)
    XDOT = df[[c for c in cols if c.startswith("d_")]].to_numpy(float)
    U = df["U"].to_numpy(float)
    nargin = df["call_nargin"].to_numpy(int) if "call_nargin" in cols else np.full(len(df), 5)
    assert XDOT.shape[1] == nx
    return X, UI, CUR, XDOT, U, nargin


def assert_close(actual, expected, what=""):
    """Relative error < 1e-9 with an absolute floor of 1e-12."""
    actual = np.asarray(actual, float)
    expected = np.asarray(expected, float)
    err = np.abs(actual - expected)
    bad = err > 1e-9 * np.abs(expected) + 1e-12
    assert not np.any(bad), f"{what}: max err {err.max():.3e}; bad at {np.argwhere(bad)[:5].tolist()}"
