"""Integrators, the multi-rate closed loop and the SimulationResult.

``simulate``/``SimConfig`` are imported lazily so that ``auvguide.sim.result`` (read by metrics,
plotting and the CLI) does not pull in the vehicle model and the compiled loop.
"""

from auvguide.sim.result import CHANNELS, SimulationResult

__all__ = ["CHANNELS", "SimulationResult", "SimConfig", "simulate"]


def __getattr__(name):
    if name in ("SimConfig", "simulate"):
        from auvguide.sim import loop

        return getattr(loop, name)
    raise AttributeError(name)
