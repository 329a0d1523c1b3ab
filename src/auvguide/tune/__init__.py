"""Multi-objective gain tuning: Pareto fronts of tracking error against control effort and energy.

* :mod:`auvguide.tune.spec`: the ``[tune]`` spec (laws, scenarios, seeds, objectives, search spaces).
* :mod:`auvguide.tune.engine`: :func:`run_tune`, one Optuna study per law on sweep executors.
* :mod:`auvguide.tune.worker`: a trial's runs in a worker, objectives from run metrics.
* :mod:`auvguide.tune.report`: ``pareto.csv``, compromise points, held-out re-evaluation, figures.

See ``docs/tuning.md``.
"""

from auvguide.tune.spec import EXAMPLE_SPEC, OBJECTIVES, TuneSpec, load_spec, parse_spec

__all__ = ["EXAMPLE_SPEC", "OBJECTIVES", "TuneSpec", "load_spec", "parse_spec", "run_tune"]


def __getattr__(name):
    if name == "run_tune":
        from auvguide.tune.engine import run_tune

        return run_tune
    raise AttributeError(name)
