"""The report section "How close the model comes to the paper, and why" (``kds reproduce``)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure as MplFigure

from kds.identify.paper import PaperAnalysis, cell, paper_analysis
from kds.parameters import PARAMETERS
from kds.report import Figure, Section, Table

__all__ = ["paper_section", "conflict_figure"]

_MODE_COLUMNS = [
    "label",
    "target_f_hz",
    "target_zeta",
    "start_f_hz",
    "start_zeta",
    "fitted_f_hz",
    "fitted_zeta",
    "start_error_pct",
    "fitted_error_pct",
    "model_label",
]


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
        n[f"VCS_{name}"] = cell(vcs.parameters, name, "estimate")
        n[f"VCS_{name}_std_error"] = cell(vcs.parameters, name, "std_error")
    n["VCS_worst_error_pct"] = float(vcs.modes["fitted_error_pct"].abs().max())
    modes = vkds.modes.set_index("label")
    for label in ("roll", "hop-left-right"):
        n[f"VKDS_{label}_start_error_pct"] = cell(modes, label, "start_error_pct")
        n[f"VKDS_{label}_fitted_error_pct"] = cell(modes, label, "fitted_error_pct")
        n[f"VKDS_{label}_fitted_zeta_error"] = cell(modes, label, "fitted_zeta_error")
    n["VKDS_cost_start"] = vkds.start_cost
    n["VKDS_cost_fitted"] = vkds.cost
    n["VKDS_undetermined"] = float(len(vkds.unidentifiable))
    for k, (s, step) in enumerate(zip(c.singular_values, c.steps), start=1):
        n[f"conflict_singular_{k}"] = float(s)
        n[f"conflict_step_{k}"] = float(step)
    ratio = c.damping_ratio
    # The parameters of the hydraulic losses: line friction (μ, d_p) and the valve.
    losses = [p for p in ("mu", "d_p", "R_v") if p in ratio.index]
    weakest = c.directions.iloc[:, -1]
    lead = weakest.abs().sort_values(ascending=False).index[:3]
    weak_text = ", ".join(f"{float(weakest[r]):+.2f} × ({r})" for r in lead)
    if float(weakest[lead[0]]) * float(weakest[lead[1]]) < 0:
        weak_text += f": the parameters can hardly move {lead[0]} against {lead[1]}"
    trade = a.tradeoff
    roll_only = trade[(trade["roll weight"] == 1.0) & (trade["hop-left-right weight"] < 1.0)]
    lr_only = trade[(trade["roll weight"] < 1.0) & (trade["hop-left-right weight"] == 1.0)]
    lr_alone = float(roll_only["hop-left-right error %"].iloc[-1])
    roll_at_lr = float(lr_only["roll error %"].abs().min())
    roll_alone = float(roll_only["roll error %"].iloc[-1])
    n["tradeoff_roll_met_roll_error_pct"] = roll_alone
    n["tradeoff_roll_met_lr_error_pct"] = lr_alone
    n["tradeoff_lr_met_smallest_roll_error_pct"] = roll_at_lr
    eta_text = "; ".join(
        f"{p} = {cell(vcs.parameters, p, 'estimate'):.4f} ± "
        f"{cell(vcs.parameters, p, 'std_error'):.3f} (MODEL.md {PARAMETERS[p].paper_value:g})"
        for p in vcs.free
    )
    section.intro = (
        "Identification of the parameters the paper does not give, from its Table 1 "
        "(kds.identify.fit_modes: least squares on log parameters; one unit of residual is 1 % "
        f"in f or 0.01 in ζ; VKDS from {len(vkds.starts)} start(s)). VCS, bar motion ratios "
        f"free: {eta_text}; worst frequency error {n['VCS_worst_error_pct']:.2f} %. VKDS, every "
        f"identified parameter free ({', '.join(vkds.free)}): cost "
        f"{n['VKDS_cost_start']:.1f} at the preset, {vkds.cost:.1f} fitted; roll "
        f"{n['VKDS_roll_start_error_pct']:+.2f} % → {n['VKDS_roll_fitted_error_pct']:+.2f} % "
        f"(ζ {n['VKDS_roll_fitted_zeta_error']:+.3f}), left–right hop "
        f"{n['VKDS_hop-left-right_start_error_pct']:+.2f} % → "
        f"{n['VKDS_hop-left-right_fitted_error_pct']:+.2f} % "
        f"(ζ {n['VKDS_hop-left-right_fitted_zeta_error']:+.3f}); the seven modes leave "
        f"{len(vkds.unidentifiable)} parameter combinations undetermined. Why roll and "
        "left–right hop are not met together: the KDS changes only the three anti-symmetric "
        "modes (roll, left–right and warp hop); the singular values of the sensitivities of "
        f"their f and ζ to the {len(c.jacobian.columns)} parameters that enter the modes are "
        + ", ".join(f"{s:.3g}" for s in c.singular_values)
        + ". Meeting Table 1 needs, along the last two directions, log-parameter steps of "
        f"{c.steps[-2]:.2g} and {c.steps[-1]:.2g} (2.3 is a factor 10): out of reach. The "
        f"weakest direction is {weak_text}. The hydraulic losses move both damping ratios the "
        "same way (dζ_left–right hop / dζ_roll: "
        + ", ".join(f"{p} {float(ratio[p]):.2f}" for p in losses)
        + "), while the paper has the roll more and the left–right hop less damped than the "
        "model: both modes stroke the two cylinders the same way and push fluid through the "
        "same lines. Weighting one mode against the other trades one error for the other: "
        f"roll met ({roll_alone:+.3f} %) leaves the left–right hop at {lr_alone:+.2f} %; with "
        f"the left–right hop weighted up, roll is off by at least {roll_at_lr:.2f} %."
    )
    section.tables += [
        Table(
            "paper_fit_vcs_modes",
            vcs.modes[_MODE_COLUMNS],
            "VCS: Table 1 and the fit.",
            index=False,
        ),
        Table("paper_fit_vcs_parameters", vcs.parameters, "VCS: fitted bar motion ratios."),
        Table(
            "paper_fit_vkds_modes",
            vkds.modes[_MODE_COLUMNS],
            "VKDS: Table 1, the preset (start) and the closest fit.",
            index=False,
        ),
        Table(
            "paper_fit_vkds_parameters",
            vkds.parameters,
            "VKDS: the closest fit's parameters (standard errors are infinite for the "
            "parameters in an undetermined combination).",
        ),
        Table(
            "paper_fit_sensitivities",
            c.jacobian,
            "d residual / d log parameter at the preset (residual units: 1 % in f, 0.01 in ζ).",
        ),
        Table(
            "paper_fit_directions",
            pd.concat(
                [
                    c.directions,
                    pd.DataFrame(
                        [c.singular_values, c.components, c.steps],
                        columns=c.directions.columns,
                        index=["singular value", "needed change along it", "log-parameter step"],
                    ),
                ]
            ),
            "Left singular vectors of the sensitivities (the combinations of the modes' f "
            "and ζ the parameters move, strongest first), their singular values, the change "
            "Table 1 needs along each and the log-parameter step that takes.",
        ),
        Table(
            "paper_fit_tradeoff",
            a.tradeoff,
            "Fits weighting roll against the left–right hop (weights per mode).",
            index=False,
        ),
    ]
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
