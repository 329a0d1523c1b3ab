"""Monte-Carlo and parameter sweeps: local process pool by default, Dask cluster on request.

::

    from auvguide.sweep import load_spec, run_sweep, load_results, sweep_report

    spec = load_spec("k1.toml")                  # [sweep] table: scenario, laws, grid/random, seeds
    summary = run_sweep(spec, "out/k1")          # every core; DaskExecutor("tcp://127.0.0.1:8786") for a cluster
                                                 # (tls://HOST:PORT with security=make_security(ca, cert, key))
    df = load_results("out/k1")                  # one row per run: params, seed, metrics, status, error
    sweep_report("out/k1")                       # tables, box plots, heat maps in out/k1/report

See ``docs/sweep.md``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

# Names are imported on first use: a worker process imports only ``auvguide.sweep.worker`` and the
# task, not pandas, pyarrow and the engine.
_EXPORTS = {
    "SweepSummary": "engine", "auto_chunksize": "engine", "run_sweep": "engine",
    "DaskExecutor": "executors", "Executor": "executors", "InlineExecutor": "executors",
    "LocalExecutor": "executors", "make_executor": "executors", "ExecutorLost": "executors",
    "make_security": "executors", "parse_scheduler_address": "executors", "check_parameters": "spec",
    "SweepReport": "report", "sweep_report": "report",
    "DEFAULT_TASK": "spec", "RandomRange": "spec", "RunTask": "spec", "SweepSpec": "spec",
    "load_spec": "spec", "parse_spec": "spec", "run_id": "spec",
    "ResultStore": "store", "load_results": "store",
}
__all__ = sorted(_EXPORTS)

if TYPE_CHECKING:  # pragma: no cover
    from auvguide.sweep.engine import SweepSummary, auto_chunksize, run_sweep  # noqa: F401
    from auvguide.sweep.executors import (  # noqa: F401
        DaskExecutor, Executor, ExecutorLost, InlineExecutor, LocalExecutor, make_executor, make_security,
        parse_scheduler_address,
    )
    from auvguide.sweep.report import SweepReport, sweep_report  # noqa: F401
    from auvguide.sweep.spec import (  # noqa: F401
        DEFAULT_TASK, RandomRange, RunTask, SweepSpec, check_parameters, load_spec, parse_spec, run_id,
    )
    from auvguide.sweep.store import ResultStore, load_results  # noqa: F401


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'auvguide.sweep' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"auvguide.sweep.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(list(globals()) + __all__)
