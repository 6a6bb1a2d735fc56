"""aquawalk: dynamic walking of legged robots under water.

After Cely et al., "Dynamic Walking of a Legged Robot in Underwater Environments" (Sensors 2019):
the underwater zero moment point (Uzmp), an MPC walking pattern generator, a reaction step from
the measured fluid velocity, model-based control of a hydraulic planar biped, hydrodynamic
identification, and a MuJoCo twin of the robot in water.
"""

from __future__ import annotations

from .errors import AquawalkError, DataError, ParameterError, SimulationError, SolverError

TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import Any

    from .params import Params, load_params

__version__ = "0.1.0"


def __getattr__(name: str) -> Any:
    # the parameter model is imported on first use, so that ``import aquawalk.cli.main`` stays
    # light and the command line installs its signal handlers before anything heavy is loaded
    if name in ("Params", "load_params"):
        from . import params

        return getattr(params, name)
    raise AttributeError(f"module 'aquawalk' has no attribute {name!r}")


__all__ = [
    "AquawalkError",
    "DataError",
    "ParameterError",
    "Params",
    "SimulationError",
    "SolverError",
    "__version__",
    "load_params",
]
