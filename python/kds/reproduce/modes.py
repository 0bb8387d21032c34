"""The modal section: the paper's Table 1 beside kds's, the mode shapes and Fig. 5's
``log|W(s)|`` landscape."""

from __future__ import annotations

import numpy as np
import pandas as pd

from kds import modal, paper
from kds.modal import ModalResult
from kds.paper import Verdict
from kds.plots import modal as modal_plots
from kds.report import Figure, Section, Table
from kds.reproduce.options import NAMES, Options, source_of
from kds.vehicle import Vehicle


def _table1_section_parts(
    section: Section, results: dict[str, ModalResult], paper_preset: bool
) -> pd.DataFrame:
    """The paper's Table 1 beside kds's (matched by label), into ``section``."""
    comparison = paper.compare_table1(results, paper_preset=paper_preset)
    shown = pd.DataFrame(
        {
            "vehicle": [NAMES[s] for s in comparison["suspension"]],
            "mode": comparison["mode"],
            "f paper (Hz)": comparison["paper_f_hz"],
            "f kds (Hz)": comparison["kds_f_hz"],
            "Δf (%)": comparison["f_diff_pct"],
            "ζ paper": comparison["paper_zeta"],
            "ζ kds": comparison["kds_zeta"],
            "Δζ": comparison["zeta_diff"],
        }
    )
    marked = set()
    for i, row in comparison.iterrows():
        position = int(str(i))
        if row["f_off"]:
            marked |= {(position, "f kds (Hz)"), (position, "Δf (%)")}
        if row["zeta_off"]:
            marked |= {(position, "ζ kds"), (position, "Δζ")}
    reasons = sorted({r for r in comparison["reason"] if r})
    notes = " ".join(
        f"Reason{'' if len(reasons) == 1 else ' ' + str(k + 1)}: {r}."
        for k, r in enumerate(reasons)
    )
    section.tables.append(
        Table(
            "table1_paper_vs_kds",
            shown,
            "The paper's Table 1 beside kds (eig, matched by label, in the paper's mode order); "
            f"highlighted: differences beyond {paper.FREQUENCY_TOLERANCE_PCT:g} % in frequency "
            f"or {paper.DAMPING_TOLERANCE:g} in damping ratio. " + notes,
            index=False,
            marked=marked,
            formats={
                "f paper (Hz)": ".3f",
                "f kds (Hz)": ".3f",
                "Δf (%)": "+.2f",
                "ζ paper": ".3f",
                "ζ kds": ".3f",
                "Δζ": "+.3f",
            },
        )
    )
    section.data["table1"] = comparison.to_dict(orient="records")
    section.data["table1_source"] = paper.source()
    return comparison


def _real_roots_table(results: dict[str, ModalResult]) -> Table | None:
    """The non-oscillatory roots with their time constants and what they are."""
    rows = [
        {
            "vehicle": NAMES[suspension],
            "label": m.label,
            "λ (1/s)": m.eigenvalue.real,
            "τ": modal.format_time_constant(m.time_constant_s),
            "what it is": modal.describe(m).split(", ", 1)[1],
        }
        for suspension, result in results.items()
        for m in result
        if not m.oscillatory
    ]
    if not rows:
        return None
    return Table(
        "real_roots",
        pd.DataFrame(rows),
        "Non-oscillatory roots (real λ): no frequency or damping ratio, a time constant "
        "τ = −1/λ in which they decay by 1/e.",
        index=False,
        formats={"λ (1/s)": ".4g"},
    )


def modal_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
    """The paper's Table 1 and Fig. 5: eig and det roots, mode shapes, the landscape."""
    section = Section(
        "modes",
        "Modal analysis: the paper's Table 1 and Fig. 5",
        intro="Natural frequencies, damping ratios and mode shapes below 30 Hz, from the "
        "eigenvalues of the linear model (eig) and from the certified roots of "
        "det(sI − Â(s)) (det, the paper's formulation); the two must agree. Labels are given "
        "one-to-one by shape (kds.modal); a real root is shown by its time constant.",
    )
    eig_results: dict[str, ModalResult] = {}
    for name, vehicle in vehicles.items():
        tag = NAMES[name]
        eig = vehicle.modes("eig", band_hz=modal.BAND_HZ)
        det = vehicle.modes("det", band_hz=modal.BAND_HZ)
        nelder_mead = vehicle.modes("paper", band_hz=modal.BAND_HZ, threads=options.jobs)
        eig_results[name] = eig
        pairs = [m.eigenvalue for m in eig if m.oscillatory]
        found = [m.eigenvalue for m in det if m.oscillatory]
        mismatch = max(
            (min(abs(z - w) / abs(z) for w in found) for z in pairs), default=float("nan")
        )
        section.numbers[f"{tag}_eig_det_max_rel_diff"] = float(mismatch)
        section.numbers[f"{tag}_det_roots"] = float(len(det.roots))
        section.numbers[f"{tag}_paper_missed"] = float(len(nelder_mead.missed))
        for m in eig:
            if (
                m.label in ("bounce", "pitch", "roll")
                and f"{tag}_{m.label}_hz" not in section.numbers
            ):
                section.numbers[f"{tag}_{m.label}_hz"] = m.frequency_hz
                section.numbers[f"{tag}_{m.label}_zeta"] = m.damping_ratio
        oscillatory = [m for m in eig if m.oscillatory]
        section.tables.append(
            Table(
                f"modes_{name}",
                eig.to_frame(),
                f"{tag}: every mode below 30 Hz with its complex shape, the paper's Table 1 "
                f"layout (CSV only): {len(oscillatory)} pairs from "
                f"{min(m.frequency_hz for m in oscillatory):.3f} to "
                f"{max(m.frequency_hz for m in oscillatory):.3f} Hz and "
                f"{len(eig) - len(oscillatory)} real roots. The det search found "
                f"{len(det.roots)} roots in 0–30 Hz, certified by the argument principle "
                f"(winding {det.winding} + {det.poles} poles of Y(s)); largest relative "
                f"difference of eig and det roots {mismatch:.1e}. Nelder–Mead on |W(s)| as in the "
                f"paper missed {len(nelder_mead.missed)} of the certified modes.",
                in_page=False,
            )
        )
        fig = modal_plots.mode_shapes(eig, which=[i for i, m in enumerate(eig) if m.oscillatory])
        section.figures.append(
            Figure(
                f"mode_shapes_{name}",
                fig,
                f"{tag} ({source_of(options)}, linear model, eig): the shape of each mode below "
                "30 Hz on [z_s, θ, φ, z_A..z_D], turned so that its largest entry is +1; bars are "
                "the real parts (the in-phase motion: blue the body, orange the wheels), dots "
                "the magnitudes (an entry whose dot lies far from its bar moves out of phase).",
            )
        )
    comparison = _table1_section_parts(section, eig_results, options.toml is None)
    section.data["accuracy"] = paper.accuracy_sentence(comparison)
    roots = _real_roots_table(eig_results)
    if roots is not None:
        section.tables.append(roots)
    if "kds" in vehicles:
        section.figures.append(_landscape_figure(vehicles["kds"], options, section))
    return section


def _landscape_figure(vkds: Vehicle, options: Options, section: Section) -> Figure:
    """Fig. 5: the log|W(s)| landscape of the VKDS with its certified roots."""
    det = vkds.modes("det", band_hz=modal.BAND_HZ)
    n = 60 if options.quick else 160
    fig = modal_plots.landscape(
        vkds, band_hz=modal.BAND_HZ[1], n=n, result=det, threads=options.jobs
    )
    lam = np.array([m.eigenvalue for m in det if m.oscillatory])
    eig = np.linalg.eigvals(vkds.linearize().A)
    # |det| vanishes at an eigenvalue of A: every certified root must be one.
    distance = max(float(np.min(np.abs(eig - z)) / abs(z)) for z in lam)
    section.numbers["landscape_roots_max_rel_distance_to_eig"] = distance
    verdict = Verdict(
        5,
        distance < 1e-6,
        f"the {len(lam)} oscillatory roots of det(sI − Â(s)) in 0–30 Hz (from "
        f"{np.abs(lam).min() / (2 * np.pi):.3f} to {np.abs(lam).max() / (2 * np.pi):.3f} Hz) "
        f"are eigenvalues of A to {distance:.1e} (relative); the dips of the landscape sit there",
    )
    return Figure(
        "landscape_vkds",
        fig,
        f"VKDS ({source_of(options)}, lumped lines): log10|W(s)| = log10|det(Â(s) − sI)| over "
        f"the upper s-plane up to 30 Hz ({n} × {n} grid), shown relative to its smooth "
        "background (a moving average over an eighth of the grid) so that the dips at the "
        "roots stand out; colours clipped to the 1–99 % percentiles; red: the certified roots "
        "(on the surface: at its clipped floor); the bright bumps on the real axis are poles of "
        "the chamber admittance Y(s).",
        verdict,
    )
