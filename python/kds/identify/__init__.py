"""Identification (model updating) from measured modes.

>>> import kds
>>> from kds.identify import fit_modes, paper_targets
>>> fit = fit_modes(kds.Vehicle.paper("conventional"), paper_targets("conventional"),
...                 free=["eta_f", "eta_r"], starts=2, workers=1)
>>> fit.parameters["estimate"].round(3).tolist()
[0.396, 0.592]
"""

from kds.identify.fit import DEFAULT_WEIGHTS, FitResult, fit_modes
from kds.identify.targets import SHAPE_COORDINATES, Targets, mac, pair_modes, read_targets

__all__ = [
    "DEFAULT_WEIGHTS",
    "FitResult",
    "fit_modes",
    "SHAPE_COORDINATES",
    "Targets",
    "mac",
    "pair_modes",
    "read_targets",
]
