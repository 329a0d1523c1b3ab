"""SimulationResult: access, DataFrame, Parquet/CSV round trips with meta, status, t_complete."""

import math

import numpy as np
import pytest

from auvguide.core.errors import ConfigError
from auvguide.sim.loop import SimConfig, simulate
from auvguide.sim.result import CHANNELS, SimulationResult


@pytest.fixture(scope="module")
def result():
    return simulate([[0, 0, 0], [60, 0, 5], [120, 40, 5]], "alos", config=SimConfig(t_max=200.0, run_on=2.0),
                    meta={"scenario": "unit/short-v1", "seed": 11})


def test_access(result):
    assert result["y_e"] is result.y_e
    assert "psi_d" in result and "nope" not in result
    assert len(result) == result["t"].size
    with pytest.raises(KeyError, match="no channel"):
        result["nope"]
    with pytest.raises(AttributeError):
        result.nope
    with pytest.raises(ValueError):
        result["t"][0] = 1.0  # channels are read-only
    with pytest.raises(AttributeError):
        result.status = "x"


def test_dataframe(result):
    df = result.to_dataframe()
    assert list(df.columns) == list(CHANNELS)
    assert df.attrs["status"] == "completed" and df.attrs["meta"]["seed"] == 11
    np.testing.assert_array_equal(df["z_e"].to_numpy(), result["z_e"])


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_round_trip(result, tmp_path, suffix):
    assert result.status == "completed" and math.isfinite(result.t_complete)
    p = result.save(tmp_path / f"run{suffix}")
    back = SimulationResult.load(p)
    assert back == result  # bit-exact channels, meta, status, t_complete
    assert back.meta["scenario"] == "unit/short-v1" and back.meta["waypoints"][1] == [60.0, 0.0, 5.0]
    assert back.t_complete == result.t_complete


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_round_trip_nan_t_complete_and_status(tmp_path, suffix):
    r = SimulationResult({"t": [0.0, 0.1], "y_e": [1.0, float("nan")]}, meta={"law": "los"}, status="diverged")
    back = SimulationResult.load(r.save(tmp_path / f"r{suffix}"))
    assert back.status == "diverged" and math.isnan(back.t_complete)
    assert math.isnan(back["y_e"][1]) and back == r


def test_bad_inputs(tmp_path):
    with pytest.raises(ConfigError) as e:
        SimulationResult({"t": [0.0, 1.0], "x": [1.0]})
    assert e.value.field == "channels"
    with pytest.raises(ConfigError) as e:
        SimulationResult({"t": [0.0]}, status="done")
    assert e.value.field == "status"
    with pytest.raises(ConfigError) as e:
        SimulationResult({"t": [0.0]}).save(tmp_path / "r.txt")
    assert e.value.field == "path"


def test_from_record_equals_the_checked_constructor_and_is_read_only():
    import numpy as np

    from auvguide.sim.result import CHANNELS, N_CH, SimulationResult

    rec = np.random.default_rng(0).standard_normal((N_CH, 50))
    a = SimulationResult.from_record(rec, 37, meta={"law": "los"}, status="completed", t_complete=3.0)
    b = SimulationResult({name: rec[j, :37] for j, name in enumerate(CHANNELS)}, meta={"law": "los"},
                         status="completed", t_complete=3.0)
    assert a == b and len(a) == 37 and a.channels == CHANNELS
    assert np.shares_memory(a["y_e"], rec)  # views, no copies
    with pytest.raises(ValueError):
        a["y_e"][0] = 1.0
    rec[0, 0] = 99.0  # the caller's block stays writeable
    for bad in (dict(rec=rec[:3], n=3), dict(rec=rec, n=51), dict(rec=rec.astype(np.float32), n=3)):
        with pytest.raises(ConfigError, match="rec"):
            SimulationResult.from_record(bad["rec"], bad["n"])
    with pytest.raises(ConfigError, match="status"):
        SimulationResult.from_record(rec, 3, status="done")
