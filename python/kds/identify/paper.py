"""The paper's Table 1 as fit targets, and why the model meets it where it does.

:func:`paper_analysis` fits both vehicles to Table 1 — the VCS's bar motion ratios, every
"identified" parameter of the VKDS — and measures, from the sensitivities of the
anti-symmetric modes (roll, left–right hop, warp hop: the only ones the KDS touches), why the
VKDS's roll and left–right hop cannot be met together. :func:`paper_section` renders it for
``kds reproduce``.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import numpy.typing as npt
import pandas as pd

from kds import paper
from kds.identify.fit import DEFAULT_WEIGHTS, FitResult, _bounds, _jacobian, _Problem, fit_modes
from kds.identify.targets import Targets
from kds.parameters import PARAMETERS
from kds.vehicle import Vehicle

__all__ = [
    "ANTISYMMETRIC_MODES",
    "paper_targets",
    "identified_free",
    "Conflict",
    "conflict",
    "PaperAnalysis",
    "paper_analysis",
]

_F64 = npt.NDArray[np.float64]

#: The modes anti-symmetric left to right: the only ones the roll-coupled KDS changes.
ANTISYMMETRIC_MODES = ("roll", "hop-left-right", "hop-warp")


def paper_targets(suspension: str = "kds") -> Targets:
    """Table 1 of the paper for one vehicle, as fit targets."""
    # The copy of the paper's Table 1 the package ships (kds/data, read by kds.paper).
    return Targets.of(paper.table1(), suspension, "Table 1")


def identified_free(suspension: str) -> list[str]:
    """The parameters to fit to Table 1: the VCS's bar motion ratios; the VKDS's parameters
    whose provenance is "identified" (not given by the paper), except K_v, which is 0 in the
    preset and absent from the linearized model the modes come from."""
    if suspension == "conventional":
        return ["eta_f", "eta_r"]
    return [
        name
        for name, spec in PARAMETERS.items()
        if spec.provenance == "identified" and spec.used_for(suspension) and name != "K_v"
    ]


@dataclass
class Conflict:
    """The sensitivities of the anti-symmetric modes at one vehicle.

    Attributes
    ----------
    jacobian : DataFrame
        d residual / d log parameter: rows "<mode> f" (relative frequency, per 1 %) and
        "<mode> zeta" (per 0.01), one column per parameter.
    singular_values : ndarray
        Of ``jacobian``, largest first.
    directions : DataFrame
        The left singular vectors: which combinations of the modes' f and ζ the parameters
        move, strongest first (columns ``u1 …``).
    needed : Series
        The change of the residuals that would meet Table 1 (minus the residuals).
    components : ndarray
        ``needed`` along each direction.
    steps : ndarray
        The log-parameter step each component would take, ``components / singular_values``
        (a step of 2.3 is a factor 10 in a parameter).
    damping_ratio : Series
        Per parameter, dζ(left–right hop) / dζ(roll): how much a change that damps the roll
        damps the left–right hop too (positive: both together).
    """

    jacobian: pd.DataFrame
    singular_values: _F64
    directions: pd.DataFrame
    needed: pd.Series[float]
    components: _F64
    steps: _F64
    damping_ratio: pd.Series[float]


def conflict(vehicle: Vehicle, free: list[str], targets: Targets | None = None) -> Conflict:
    """The sensitivities of roll, left–right hop and warp hop to ``free`` at ``vehicle``."""
    table = (targets or paper_targets(vehicle.suspension)).to_frame()
    anti = Targets.of(table[table["label"].isin(ANTISYMMETRIC_MODES)])
    lower, upper = _bounds(vehicle, free, None)
    weights = (DEFAULT_WEIGHTS["f"], DEFAULT_WEIGHTS["zeta"], DEFAULT_WEIGHTS["mac"])
    problem = _Problem(vehicle, anti, tuple(free), lower, upper, weights)
    x = np.log([vehicle.params[n] for n in free])
    jac, _ = _jacobian(problem, x)
    residual = problem.residuals(x)
    rows = [f"{label} {q}" for label in anti.labels for q in ("f", "zeta")]
    u, s, _ = np.linalg.svd(jac, full_matrices=False)
    components = u.T @ (-residual)
    frame = pd.DataFrame(jac, index=rows, columns=free)
    damping = pd.Series(
        jac[rows.index("hop-left-right zeta")] / jac[rows.index("roll zeta")], index=free
    )
    return Conflict(
        jacobian=frame,
        singular_values=s,
        directions=pd.DataFrame(u, index=rows, columns=[f"u{k + 1}" for k in range(len(s))]),
        needed=pd.Series(-residual, index=rows),
        components=components,
        steps=components / s,
        damping_ratio=damping,
    )


@dataclass
class PaperAnalysis:
    """Both fits, the conflict at the preset and the roll / left–right hop trade-off."""

    vcs: FitResult
    vkds: FitResult
    conflict: Conflict
    #: One row per weighting of roll against the left–right hop: the weights and the
    #: resulting errors of both modes (% in f, absolute in ζ).
    tradeoff: pd.DataFrame


def cell(frame: pd.DataFrame, row: Any, column: str) -> float:
    """One number of a table, as a float."""
    return float(cast(Any, frame.at[row, column]))


def _errors(fit: FitResult, label: str) -> dict[str, float]:
    modes = fit.modes.set_index("label")
    return {
        f"{label} error %": cell(modes, label, "fitted_error_pct"),
        f"{label} zeta error": cell(modes, label, "fitted_zeta_error"),
    }


def _tradeoff_row(roll_weight: float, lr_weight: float, fit: FitResult) -> dict[str, float]:
    others = fit.modes.loc[~fit.modes["label"].isin(["roll", "hop-left-right"]), "fitted_error_pct"]
    return {
        "roll weight": roll_weight,
        "hop-left-right weight": lr_weight,
        **_errors(fit, "roll"),
        **_errors(fit, "hop-left-right"),
        "worst other error %": float(others.abs().max()),
    }


def paper_analysis(quick: bool = False, executor: Any = None) -> PaperAnalysis:
    """Fit both vehicles to Table 1 and measure the roll / left–right hop conflict.

    ``quick``: one start per fit, in this process, and two trade-off points (for ``kds
    reproduce --quick``); else 16 starts for the VKDS fit and 4 for each of four trade-off
    points, on ``executor`` (default: one process pool for all the fits).
    """
    if quick or executor is not None:
        return _paper_analysis(quick, executor)
    # One pool for every fit: a process costs about a second to start (its imports).
    with cf.ProcessPoolExecutor(os.cpu_count() or 1) as pool:
        return _paper_analysis(quick, pool)


def _paper_analysis(quick: bool, executor: Any) -> PaperAnalysis:
    workers = 1 if quick else None
    vcs = Vehicle.paper("conventional")
    vcs_fit = fit_modes(
        vcs,
        paper_targets("conventional"),
        identified_free("conventional"),
        starts=1 if quick else 4,
        workers=1,
    )
    vkds = Vehicle.paper("kds")
    free = identified_free("kds")
    vkds_fit = fit_modes(
        vkds,
        paper_targets("kds"),
        free,
        starts=1 if quick else 16,
        executor=executor,
        workers=workers,
    )
    mechanical = [n for n in free if n != "h"]  # h enters no mode (the roll moment's arm)
    found = conflict(vkds, mechanical)
    rows = [_tradeoff_row(1.0, 1.0, vkds_fit)]
    table = paper_targets("kds").to_frame()
    pairs = (
        [(1.0, 0.01), (0.01, 1.0)] if quick else [(1.0, 0.1), (1.0, 0.01), (0.1, 1.0), (0.01, 1.0)]
    )
    for roll_weight, lr_weight in pairs:
        weighted = table.assign(
            weight=[
                roll_weight if m == "roll" else lr_weight if m == "hop-left-right" else 1.0
                for m in table["label"]
            ]
        )
        fit = fit_modes(
            vkds, weighted, free, starts=1 if quick else 4, executor=executor, workers=workers
        )
        rows.append(_tradeoff_row(roll_weight, lr_weight, fit))
    return PaperAnalysis(vcs_fit, vkds_fit, found, pd.DataFrame(rows))
