"""kds — modal and dynamic analysis of vehicles with kinetic dynamic suspension.

The physics (MODEL.md) lives in the Rust extension ``kds._core``; this package holds the
vehicles, scenarios, results, plots and the command line.

>>> import kds
>>> kds.Vehicle.paper().linearize().A.shape
(32, 32)
"""

from kds import scenarios, simulation
from kds._core import __version__
from kds.errors import (
    ConvergenceError,
    IntegrationError,
    InvalidInputError,
    InvalidParameterError,
    KdsError,
    MemoryLimitError,
    UnknownChannelError,
)
from kds.limits import memory_limit, set_memory_limit
from kds.parameters import PARAMETERS
from kds.simulation import SimResult
from kds.vehicle import SUSPENSIONS, LinearModel, Vehicle

__all__ = [
    "__version__",
    "Vehicle",
    "LinearModel",
    "SUSPENSIONS",
    "PARAMETERS",
    "KdsError",
    "InvalidParameterError",
    "InvalidInputError",
    "MemoryLimitError",
    "UnknownChannelError",
    "IntegrationError",
    "ConvergenceError",
    "scenarios",
    "simulation",
    "SimResult",
    "memory_limit",
    "set_memory_limit",
]
