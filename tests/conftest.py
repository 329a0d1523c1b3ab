"""Shared test helpers: MSS reference data (copied from shared/reference/mss with provenance)."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

DATA = Path(__file__).parent / "data"
MSS = DATA / "mss"


def mss_csv(name: str) -> pd.DataFrame:
    """Read one MSS reference CSV (``#`` header lines skipped)."""
    return pd.read_csv(MSS / name, comment="#")


@pytest.fixture
def mss_ref():
    return mss_csv
