"""auvguide: 3-D line-of-sight path following for autonomous underwater vehicles.

Guidance laws (FxTLOS, AFxTLOS, TVLD-AFxTLOS, ALOS, LOS, ILOS), a REMUS 100 6-DOF model that
matches Fossen's MSS, autopilots, currents, a multi-rate simulator, the paper's experiments,
Monte-Carlo sweeps and an Iver 3 backseat driver.
"""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("auvguide")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
