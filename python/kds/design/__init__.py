"""Multi-objective design of a vehicle: the Pareto set of study metrics over free parameters.

>>> import kds
>>> from kds.design import optimize
>>> r = optimize(kds.Vehicle.paper(), {"R_v": (1e8, 1e11, "log")},
...              ["max modes.roll.zeta", "min R_v"], population=8, generations=3)
>>> bool(r.pareto["modes.roll.zeta"].max() > r.preset["modes.roll.zeta"])
True
"""

from kds.design.goals import Constraint, Objective, parse_constraint, parse_objective
from kds.design.optimize import ALGORITHMS, DesignResult, non_dominated, optimize
from kds.design.spec import optimize_toml

__all__ = [
    "ALGORITHMS",
    "Constraint",
    "DesignResult",
    "Objective",
    "non_dominated",
    "optimize",
    "optimize_toml",
    "parse_constraint",
    "parse_objective",
]
