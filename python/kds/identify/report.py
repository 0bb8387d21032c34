"""The report section "How close the model comes to the paper, and why" (``kds reproduce``)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure as MplFigure

from kds.identify.paper import PaperAnalysis, paper_analysis
from kds.parameters import PARAMETERS
from kds.report import Figure, Section, Table

__all__ = ["paper_section", "conflict_figure"]

_MODE_COLUMNS = [
    "label", "target_f_hz", "target_zeta", "start_f_hz", "start_zeta", "fitted_f_hz",
    "fitted_zeta", "start_error_pct", "fitted_error_pct", "model_label",
]  # fmt: skip


def conflict_figure(analysis: PaperAnalysis) -> MplFigure:
    """Left: the singular values of the anti-symmetric modes' sensitivities and the needed
    change along each direction; right: the roll / left–right hop trade-off."""
    c = analysis.conflict
    fig = MplFigure(figsize=(10, 4))
    ax1, ax2 = fig.subplots(1, 2)
    k = np.arange(1, len(c.singular_values) + 1)
    ax1.semilogy(k, c.singular_values, "o-", label="singular value (residual per log unit)")
    ax1.semilogy(k, np.abs(c.components), "s--", label="|needed change| along it")
    ax1.semilogy(k, np.abs(c.steps), "^:", label="log-parameter step it takes")
    ax1.set_xlabel("direction (left singular vector)")
    ax1.set_xticks(k)
    ax1.legend(fontsize=8)
    ax1.grid(alpha=0.3)
    ax1.set_title("sensitivities of roll, left–right and warp hop", fontsize=9)
    t = analysis.tradeoff
    ax2.plot(t["roll error %"], t["hop-left-right error %"], "o")
    for _, row in t.iterrows():
        ax2.annotate(
            f"w {row['roll weight']:g}/{row['hop-left-right weight']:g}",
            (row["roll error %"], row["hop-left-right error %"]),
            fontsize=7,
        )
    ax2.axhline(0, c="0.6", lw=0.8)
    ax2.axvline(0, c="0.6", lw=0.8)
    ax2.set_xlabel("roll frequency error (%)")
    ax2.set_ylabel("left–right hop frequency error (%)")
    ax2.set_title("fits weighting roll against left–right hop", fontsize=9)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def paper_section(quick: bool = False, executor: Any = None) -> Section:
    """The section, computed (see :func:`kds.identify.paper.paper_analysis`)."""
    a = paper_analysis(quick=quick, executor=executor)
    section = Section("paper_fit", "How close the model comes to the paper, and why")
    n = section.numbers
    vcs, vkds, c = a.vcs, a.vkds, a.conflict
    for name in vcs.free:
        n[f"VCS_{name}"] = float(vcs.parameters.loc[name, "estimate"])
        n[f"VCS_{name}_std_error"] = float(vcs.parameters.loc[name, "std_error"])
    n["VCS_worst_error_pct"] = float(vcs.modes["fitted_error_pct"].abs().max())
    modes = vkds.modes.set_index("label")
    for label in ("roll", "hop-left-right"):
        n[f"VKDS_{label}_start_error_pct"] = float(modes.loc[label, "start_error_pct"])
        n[f"VKDS_{label}_fitted_error_pct"] = float(modes.loc[label, "fitted_error_pct"])
        n[f"VKDS_{label}_fitted_zeta_error"] = float(modes.loc[label, "fitted_zeta_error"])
    n["VKDS_cost_start"] = vkds.start_cost
    n["VKDS_cost_fitted"] = vkds.cost
    n["VKDS_undetermined"] = float(len(vkds.unidentifiable))
    for k, (s, step) in enumerate(zip(c.singular_values, c.steps), start=1):
        n[f"conflict_singular_{k}"] = float(s)
        n[f"conflict_step_{k}"] = float(step)
    ratio = c.damping_ratio
    same_sign = [p for p in ratio.index if ratio[p] > 0 and abs(c.jacobian.loc["roll zeta", p]) > 1]
    weakest = c.directions.iloc[:, -1]
    lead = weakest.abs().sort_values(ascending=False).index[:3]
    weak_text = ", ".join(f"{weakest[r]:+.2f} {r}" for r in lead)
    eta_text = "; ".join(
        f"{p} = {vcs.parameters.loc[p, 'estimate']:.4f} ± {vcs.parameters.loc[p, 'std_error']:.3f}"
        f" (MODEL.md {PARAMETERS[p].paper_value:g})"
        for p in vcs.free
    )
    section.intro = (
        "Identification of the parameters the paper does not give, from its Table 1 "
        "(kds.identify.fit_modes: least squares on log parameters, residuals 1 % in f and 0.01 "
        "in ζ per unit, from "
        f"{len(vkds.starts)} starts). VCS, bar motion ratios free: {eta_text}; worst "
        f"frequency error {n['VCS_worst_error_pct']:.2f} %. VKDS, every identified parameter "
        f"free ({', '.join(vkds.free)}): cost {n['VKDS_cost_start']:.1f} at the preset, "
        f"{vkds.cost:.1f} fitted; roll {n['VKDS_roll_start_error_pct']:+.2f} % → "
        f"{n['VKDS_roll_fitted_error_pct']:+.2f} % (ζ {n['VKDS_roll_fitted_zeta_error']:+.3f}), "
        f"left–right hop {n['VKDS_hop-left-right_start_error_pct']:+.2f} % → "
        f"{n['VKDS_hop-left-right_fitted_error_pct']:+.2f} % "
        f"(ζ {n['VKDS_hop-left-right_fitted_zeta_error']:+.3f}); the data leave "
        f"{len(vkds.unidentifiable)} parameter combinations undetermined. Why roll and "
        "left–right hop are not met together: the KDS changes only the three anti-symmetric "
        "modes; the singular values of their sensitivities to the 12 parameters that enter "
        "the modes are " + ", ".join(f"{s:.3g}" for s in c.singular_values) + ". Meeting Table "
        "1 needs, along the last two directions, log-parameter steps of "
        f"{c.steps[-2]:.2g} and {c.steps[-1]:.2g} (2.3 is a factor 10 in a parameter): out of "
        f"reach. The weakest direction is {weak_text}. Every hydraulic loss that damps the "
        "roll damps the left–right hop with it (dζ_hop / dζ_roll: "
        + ", ".join(f"{p} {ratio[p]:.2f}" for p in same_sign)
        + "): both modes stroke the two cylinders the same way and push fluid through the same "
        "lines. Weighting one mode against the other trades one error for the other (table)."
    )
    section.tables += [
        Table("paper_fit_vcs_modes", vcs.modes[_MODE_COLUMNS], "VCS: Table 1 and the fit.",
              index=False),
        Table("paper_fit_vcs_parameters", vcs.parameters, "VCS: fitted bar motion ratios."),
        Table("paper_fit_vkds_modes", vkds.modes[_MODE_COLUMNS],
              "VKDS: Table 1, the preset (start) and the closest fit.", index=False),
        Table("paper_fit_vkds_parameters", vkds.parameters,
              "VKDS: the closest fit's parameters (standard errors are infinite for the "
              "parameters in an undetermined combination)."),
        Table("paper_fit_sensitivities", c.jacobian,
              "d residual / d log parameter at the preset (residual units: 1 % in f, 0.01 in ζ)."),
        Table("paper_fit_directions", pd.concat([c.directions, pd.DataFrame(
            [c.singular_values, c.components, c.steps], columns=c.directions.columns,
            index=["singular value", "needed change along it", "log-parameter step"])]),
              "Left singular vectors of the sensitivities (the combinations of the modes' f "
              "and ζ the parameters move, strongest first), their singular values, the change "
              "Table 1 needs along each and the log-parameter step that takes."),
        Table("paper_fit_tradeoff", a.tradeoff,
              "Fits weighting roll against the left–right hop (weights per mode).", index=False),
    ]  # fmt: skip
    section.figures.append(
        Figure(
            "paper_fit_conflict",
            conflict_figure(a),
            "Left: singular values of the anti-symmetric modes' sensitivities, the needed "
            "change along each direction and the step it takes. Right: roll and left–right "
            "hop frequency errors of fits that weight one against the other.",
        )
    )
    return section

