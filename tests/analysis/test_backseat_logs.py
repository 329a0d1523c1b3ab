"""Analysis of backseat logs on a log written by the real RunLog with known values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvguide.analysis.backseat_logs import crab_comparison, leg_errors, load_run, summary
from auvguide.backseat.logs import RunLog


def _write(tmp_path, partial=False):
    log = RunLog(tmp_path / "run", fsync=False, meta={"law": "afxtlos", "mode": "oms"})
    k = 0
    for leg, (ye, ze) in enumerate([(1.0, 0.5), (-2.0, 0.0), (3.0, -1.0)]):
        for i in range(50):
            sign = 1 if i % 2 == 0 else -1  # |y_e| constant, RMSE = |y_e|
            log.cycle({"tick": k, "t": 0.2 * k, "state": "active", "k_active": leg, "y_e": sign * ye, "z_e": ze,
                       "alpha_hat": 0.01, "alpha": 0.03, "beta_hat": 0.1 * leg, "beta": 0.1 * leg + 0.02})
            k += 1
    log.cycle({"tick": k, "t": 0.2 * k, "state": "completed", "y_e": 100.0})
    log.event(k, 0.2 * k, "end", status="completed", garbage={"checksum": 3})
    log.close()
    if partial:
        with open(tmp_path / "run" / "cycles.csv", "a") as f:
            f.write("151,30.2,,,,act")
    return tmp_path / "run"


@pytest.mark.parametrize("partial", [False, True])
def test_leg_errors_and_crab_comparison(tmp_path, partial):
    run = load_run(_write(tmp_path, partial))
    assert run.dropped_partial_line is partial
    le = leg_errors(run)
    assert le.loc["0", "mae_y_e"] == pytest.approx(1.0) and le.loc["1", "rmse_y_e"] == pytest.approx(2.0)
    assert le.loc["2", "rmse_z_e"] == pytest.approx(1.0) and le.loc["0", "n"] == 50
    assert le.loc["all", "rmse_y_e"] == pytest.approx(math.sqrt((1 + 4 + 9) / 3))
    assert le.loc["0", "duration_s"] == pytest.approx(10.0)
    cc = crab_comparison(run)
    assert cc.loc["all", "rmse_alpha_hat"] == pytest.approx(0.02)
    assert cc.loc["2", "rmse_beta_hat"] == pytest.approx(0.02)
    assert cc.loc["1", "mean_beta_hat"] == pytest.approx(0.1)
    s = summary(run)
    assert s["status"] == "completed" and s["garbage"] == {"checksum": 3} and s["active_cycles"] == 150
    assert np.isfinite(s["rmse_y_e"])
