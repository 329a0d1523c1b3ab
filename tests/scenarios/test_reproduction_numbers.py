"""Regression: the README's reproduction table, pinned (straight and curved paths, a few seeds).

Two references, both checked:

* ``README``: the 20-seed means the README prints (two decimals). The mean of our first three seeds must
  lie within ``sqrt(3) * std + 0.005`` of it: the standard error of a 3-seed mean is ``std / sqrt(3)``;
  three standard errors, plus the README's rounding, with ``std`` the 20-seed sample standard deviation of
  ``docs/results/*-results.json``. Nothing wider: a change of the scenario, the vehicle, a law or a metric
  that moves a number by more than the disturbance noise does fails.
* ``docs/results/*-results.json``: every run's value, seed by seed. The runs are deterministic
  (``numpy.random.default_rng(seed)`` owns all randomness), so a seed must give its recorded value to a
  tenth of the seed-to-seed spread.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from auvguide.scenarios.reproduce import reproduce

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results"
SEEDS = 3
KEYS = ("rmse_cross_track_m", "rmse_vertical_track_m", "rmse_beta_deg", "rmse_alpha_deg")

#: The README table (20-seed means): label -> (RMSE y_e, RMSE z_e, RMSE beta, RMSE alpha, missed waypoints).
README = {
    "straight": {
        "alos": (0.99, 1.29, 3.49, 4.02, 1.0),
        "afxtlos": (0.36, 0.52, 3.36, 3.52, 0.0),
        "tvld-afxtlos": (0.37, 0.53, 3.37, 4.19, 0.0),
    },
    "curved": {
        "alos": (3.12, 1.81, 13.33, 4.59, 12.2),
        "alos-R8": (3.61, 1.80, 19.75, 4.83, 0.0),
        "afxtlos": (1.47, 0.54, 14.03, 3.87, 1.0),
        "tvld-afxtlos": (1.54, 0.53, 14.69, 4.42, 1.1),
    },
}


@pytest.fixture(scope="module", params=["straight", "curved"])
def study(request, tmp_path_factory):
    exp = request.param
    out = tmp_path_factory.mktemp(exp) / "out"
    doc = reproduce(exp, out, seeds=SEEDS, progress=False, figures=False, traces=False)
    ref = json.loads((RESULTS / f"{exp}-results.json").read_text())
    return exp, doc, ref


def test_three_seed_means_match_the_readme_table(study):
    exp, doc, ref = study
    assert set(doc["laws"]) == set(README[exp])
    for label, expected in README[exp].items():
        for key, want in zip(KEYS, expected[:4]):
            std20 = ref["laws"][label][key]["std"]
            mean3 = sum(r[key] for r in doc["runs"][label]) / SEEDS
            tol = math.sqrt(3.0) * std20 + 0.005
            assert abs(mean3 - want) <= tol, (exp, label, key, mean3, want, tol)
        assert all(r["status"] == "completed" for r in doc["runs"][label])


def test_each_seed_gives_its_recorded_value(study):
    exp, doc, ref = study
    for label, rows in doc["runs"].items():
        for row, rec in zip(rows, ref["runs"][label][:SEEDS]):
            assert row["seed"] == rec["seed"]
            for key in (*KEYS, "max_cross_track_m", "t_complete_s"):
                spread = ref["laws"][label][key]["std"] or 0.0
                assert row[key] == pytest.approx(rec[key], abs=max(0.1 * spread, 1e-6)), (exp, label, key, row["seed"])
            assert row["n_missed_waypoints"] == rec["n_missed_waypoints"]


def test_missed_waypoints_as_the_readme_says(study):
    exp, doc, _ = study
    for label, expected in README[exp].items():
        missed = [r["n_missed_waypoints"] for r in doc["runs"][label]]
        if expected[4] == 0.0:
            assert missed == [0.0] * SEEDS, (label, missed)
        else:
            assert all(m >= 1 for m in missed), (label, missed)
    if exp == "curved":  # "it misses 9 to 15 of the 41 waypoints"
        assert all(9 <= r["n_missed_waypoints"] <= 15 for r in doc["runs"]["alos"])
