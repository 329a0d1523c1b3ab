"""Test helpers: MSS reference data (tests/data/mss, provenance in its PROVENANCE.md), the hypothesis profile.

Hypothesis runs derandomised by default (profile ``ci``: the same examples on every run and machine, no
deadline), so that a property test cannot pass on one run and fail on the next. ``HYPOTHESIS_PROFILE=explore``
draws fresh random examples (to look for new counter-examples locally).
"""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

from hypothesis import HealthCheck, settings  # noqa: E402

settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("explore", deadline=None, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

DATA = Path(__file__).parent / "data"
MSS = DATA / "mss"


def mss_csv(name: str) -> pd.DataFrame:
    """Read one MSS reference CSV (``#`` header lines skipped)."""
    return pd.read_csv(MSS / name, comment="#")


@pytest.fixture
def mss_ref():
    return mss_csv
