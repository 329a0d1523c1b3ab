"""Which optional extra of ``pip install auvguide[...]`` provides a module.

The core install (numpy, numba, pyserial; ``tomli`` on Python 3.10) runs the guidance laws, the
backseat driver and the simulated frontseat. Everything else comes with an extra (pyproject.toml):

=========  ==========================================  =============================================
extra      packages                                    for
=========  ==========================================  =============================================
``sim``    pandas, pyarrow, scipy, tqdm                ``run``, ``reproduce``, ``analyze``: traces,
                                                       tables, progress bars
``plot``   matplotlib                                  figures (``run``, ``plot``, ``sweep-report``)
``sweep``  dask[distributed] + ``sim``                 ``sweep`` (local pool or a Dask cluster)
``tune``   optuna + ``sim``                            ``tune``
``ros``    (ROS 2 packages, see docs/ros2.md)          ``ros``
``all``    ``sim``, ``plot``, ``sweep``, ``tune``      everything but ROS
=========  ==========================================  =============================================

A command that needs a module of a missing extra fails with one line naming the extra (exit 2),
through :func:`missing_extra`.
"""

from __future__ import annotations

#: Top-level module -> the extra that installs it.
MODULE_EXTRA = {
    "pandas": "sim",
    "pyarrow": "sim",
    "scipy": "sim",
    "tqdm": "sim",
    "matplotlib": "plot",
    "dask": "sweep",
    "distributed": "sweep",
    "optuna": "tune",
    "rclpy": "ros",
    "rosbags": "ros",
}


#: Commands that need more than one extra, or an extra that includes others: name them all at once.
COMMAND_EXTRAS = {
    "run": ("sim", "plot"),
    "reproduce": ("sim", "plot"),
    "plot": ("sim", "plot"),
    "sweep": ("sweep",),
    "sweep-report": ("sim", "plot"),
    "tune": ("tune",),
}
_INCLUDES = {"sweep": {"sweep", "sim"}, "tune": {"tune", "sim"}, "sim": {"sim"}, "plot": {"plot"}}


def missing_extra(exc: BaseException, command: str | None = None) -> str | None:
    """The one-line message for an ImportError of a module that an extra provides, else None."""
    if not isinstance(exc, ImportError):
        return None
    name = (getattr(exc, "name", None) or "").split(".")[0]
    extra = MODULE_EXTRA.get(name)
    if extra is None:
        return None
    extras = COMMAND_EXTRAS.get(command or "", ())
    if not any(extra in _INCLUDES.get(e, {e}) for e in extras):
        extras = (extra,)
    what = f"auvguide {command}" if command else "this command"
    names = " and ".join(f"'{e}'" for e in extras)
    return (f"{what} needs the {names} extra{'s' if len(extras) > 1 else ''} (no module named {name!r}): "
            f"pip install 'auvguide[{','.join(extras)}]'")
