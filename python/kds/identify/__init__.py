"""Identification (model updating) from measured modes.

>>> import kds
>>> from kds.identify import fit_modes, paper_targets
>>> fit = fit_modes(kds.Vehicle.paper("conventional"), paper_targets("conventional"),
...                 free=["eta_f", "eta_r"], starts=2, workers=1)
>>> fit.parameters["estimate"].round(3).tolist()
[0.399, 0.594]

The fit (:mod:`kds.identify.fit`), the targets and their pairing
(:mod:`kds.identify.targets`), the paper's Table 1 and the analysis of why the model meets it
where it does (:mod:`kds.identify.paper`) and its report section
(:mod:`kds.identify.report`) each have their module.
"""

from kds.identify.fit import DEFAULT_WEIGHTS, FitResult, fit_modes
from kds.identify.paper import (
    Conflict,
    PaperAnalysis,
    conflict,
    identified_free,
    paper_analysis,
    paper_targets,
)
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
    "Conflict",
    "PaperAnalysis",
    "conflict",
    "identified_free",
    "paper_analysis",
    "paper_targets",
]
