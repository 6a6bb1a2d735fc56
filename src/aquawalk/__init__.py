"""aquawalk: dynamic walking of legged robots under water.

After Cely et al., "Dynamic Walking of a Legged Robot in Underwater Environments" (Sensors 2019):
the underwater zero moment point (Uzmp), an MPC walking pattern generator, a reaction step from
the measured fluid velocity, model-based control of a hydraulic planar biped, hydrodynamic
identification, and a MuJoCo twin of the robot in water.

From Python, one import (see :mod:`aquawalk.api`)::

    import aquawalk

    r = aquawalk.walk(duration=10)           # or aquawalk.recover(), aquawalk.sweep(...)
    r.summary["fell"], r.summary["distance_m"]
    r.log                                    # a pandas DataFrame: the columns of log.csv
    r.figures()                              # {name: matplotlib Figure}
    r.save("walk")                           # what `aquawalk walk --out walk` writes
"""

from __future__ import annotations

from .errors import AquawalkError, DataError, ParameterError, SimulationError, SolverError

TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import Any

    from .api import Recovery, Sweep, Walk, recover, sweep, walk
    from .params import Params, load_params

    __version__: str


_API = ("Recovery", "Sweep", "Walk", "recover", "walk")


def __getattr__(name: str) -> Any:
    # the parameter model and the API are imported on first use, so that ``import aquawalk.cli.main``
    # stays light and the command line installs its signal handlers before anything heavy is loaded
    if name in ("Params", "load_params"):
        from . import params

        return getattr(params, name)
    if name in _API:
        from . import api

        return getattr(api, name)
    if name == "__version__":  # the installed distribution's (pyproject.toml is its one source)
        import importlib.metadata

        return importlib.metadata.version("aquawalk")
    if name == "sweep":
        # the package aquawalk.sweep, callable: ``aquawalk.sweep(config, out=...)`` is
        # :func:`aquawalk.api.sweep` (importing the package makes it this module's attribute anyway)
        import importlib

        return importlib.import_module(".sweep", __name__)
    raise AttributeError(f"module 'aquawalk' has no attribute {name!r}")


__all__ = [
    "AquawalkError",
    "DataError",
    "ParameterError",
    "Params",
    "Recovery",
    "SimulationError",
    "SolverError",
    "Sweep",
    "Walk",
    "__version__",
    "load_params",
    "recover",
    "sweep",
    "walk",
]
