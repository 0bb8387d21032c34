"""The paper's analysis, section by section, for ``kds reproduce``.

Every caption is built from the computed results; nothing is hard-coded but the scenario
definitions of MODEL.md §6.
"""

from __future__ import annotations

import html
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pandas as pd

from kds import modal, paper, ride, road, scenarios
from kds._typing import VehicleLike
from kds.identify.report import paper_section
from kds.modal import ModalResult
from kds.paper import Verdict
from kds.parameters import PARAMETERS, used_parameters
from kds.plots import modal as modal_plots
from kds.plots import ride as ride_plots
from kds.plots import time as time_plots
from kds.report import Figure, Report, Section, Table, number, percent, run_report
from kds.scenarios import Scenario
from kds.simulation import SimResult, SimulationWarning, pressure_sweep, simulate_batch
from kds.vehicle import Vehicle

__all__ = ["Options", "reproduce", "ASSUMPTIONS", "SECTIONS", "SectionSpec", "sweep_pressures"]

#: The model's assumptions, as the report states them.
ASSUMPTIONS = [
    "Small motions about static equilibrium: gravity drops out, angles are small, geometry is "
    "linear (MODEL.md §1–2).",
    "Linear springs, viscous dampers and point-contact tyres of stiffness k_t without damping; "
    "tyres never lift off (a dynamic tyre load ratio below −1 marks where a wheel would).",
    "Lateral manoeuvres enter as the equivalent roll moment M_x = m_s h a_y; no lateral, yaw or "
    "tyre-force dynamics.",
    "VKDS bars: each anti-roll bar is cut in the middle; a half-bar is a torsion spring K_h "
    "between the wheel arm (l_1) and the cylinder arm (l_2), with rotary inertia I_bar.",
    "Hydraulics: barotropic fluid of constant bulk modulus E in the chambers; lumped lines "
    "(inertance ρ l_p/A_p, laminar resistance 128 μ l_p/(π d_p⁴) plus a linear valve R_v, optional "
    "quadratic valve K_v); polytropic accumulators (index n) without the separator stop; "
    "cross-piston leakage 1/H.",
    "Where the paper and MODEL.md differ, MODEL.md is implemented: the paper's stiffness matrix "
    "(its eq. 6) is not symmetric and its hydraulic matrices are not given; its I_xx/I_yy labels "
    "are swapped (pitch 2381, roll 600 kg m²).",
]


@dataclass
class Options:
    """What ``kds reproduce`` was asked for."""

    out_dir: Path
    suspensions: tuple[str, ...] = ("conventional", "kds")
    toml: str | None = None
    quick: bool = False
    #: Threads of every parallel computation (None: all cores, or RAYON_NUM_THREADS).
    jobs: int | None = None
    progress: bool = True
    #: Parameters changed from the preset or the TOML file (``kds reproduce --set``).
    overrides: dict[str, float] = field(default_factory=dict)

    def vehicles(self) -> dict[str, Vehicle]:
        """The vehicles to analyse, by suspension."""
        if self.toml:
            base = Vehicle.from_toml(self.toml)
        else:
            base = Vehicle.paper()
        if self.overrides:
            base = base.replace(**self.overrides)
        out = {}
        for name in self.suspensions:
            out[name] = base if name == base.suspension else base.replace(suspension=name)
        return out


NAMES = {"conventional": "VCS", "kds": "VKDS"}
#: Relative difference below which two peaks are "nearly identical" (Fig. 9's 20 bar) and
#: above which one is "significantly" or "noticeably" smaller (Figs. 7, 8, 12).
NEARLY_EQUAL = 0.05
#: Largest relative difference of the VKDS and VCS ride values still "comparable" (Fig. 16).
COMPARABLE = 0.05


def _tag(vehicle: VehicleLike) -> str:
    return NAMES[vehicle.suspension]


def _peak(values: npt.ArrayLike) -> float:
    return float(np.max(np.abs(values)))


def _quantity(value: float, digits: int, unit: str) -> str:
    """``4.50°``, ``16.4 °/s``: a number with its unit (the degree sign without a space)."""
    return f"{number(value, digits)}{'' if unit == '°' else ' '}{unit}"


def _compare(
    numbers: dict[str, float], what: str, unit: str, by_tag: dict[str, float], digits: int
) -> str:
    """'VCS x unit, VKDS y unit (±z %)' with the numbers recorded under ``what_<tag>``."""
    for tag, value in by_tag.items():
        numbers[f"{what}_{tag}"] = value
    text = ", ".join(f"{tag} {_quantity(value, digits, unit)}" for tag, value in by_tag.items())
    if "VCS" in by_tag and "VKDS" in by_tag:
        text += f" ({percent(by_tag['VKDS'], by_tag['VCS'])})"
    return text


def _both(by_tag: Mapping[str, float]) -> tuple[float, float] | None:
    """(VCS, VKDS) when both were analysed."""
    if "VCS" in by_tag and "VKDS" in by_tag:
        return by_tag["VCS"], by_tag["VKDS"]
    return None


_NEEDS_BOTH = "not evaluated: the claim compares the VCS and the VKDS, and only one was analysed"


def _smaller(by_tag: Mapping[str, float], what: str, unit: str, digits: int) -> tuple[bool, str]:
    """Whether the VKDS's value is smaller than the VCS's by more than NEARLY_EQUAL."""
    pair = _both(by_tag)
    if pair is None:
        raise ValueError("both vehicles are needed")  # callers check _both first
    vcs, vkds = pair
    return vkds < (1.0 - NEARLY_EQUAL) * vcs, (
        f"{what} {_quantity(vkds, digits, unit)} vs {_quantity(vcs, digits, unit)} "
        f"({percent(vkds, vcs)})"
    )


def _parameters_section(vehicles: dict[str, Vehicle]) -> Section:
    """The parameter table, once: a value column per analysed vehicle, for the parameters it
    uses ("—" for the others), with unit, provenance and meaning."""
    rows = []
    for name, spec in PARAMETERS.items():
        row: dict[str, object] = {"parameter": name}
        used = False
        for suspension, vehicle in vehicles.items():
            applies = name in used_parameters(suspension)
            used |= applies
            row[NAMES[suspension]] = float(vehicle.params[name]) if applies else math.nan
        if not used:
            continue
        row.update(unit=spec.unit, provenance=spec.provenance, meaning=spec.description)
        rows.append(row)
    frame = pd.DataFrame(rows).set_index("parameter")
    return Section(
        "parameters",
        "Vehicle parameters and their provenance",
        intro="'paper': from the paper's parameter list. 'identified': not given by the paper; "
        "identified so that the model reproduces the paper's Table 1 (how closely: the "
        "modal section). SI units; — where a vehicle does not use the parameter.",
        tables=[
            Table(
                "parameters",
                frame,
                "The parameters of the analysed vehicles.",
                formats={NAMES[s]: ".6g" for s in vehicles},
            )
        ],
    )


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


def _modal_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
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
                f"{tag} ({_source(options)}, linear model, eig): the shape of each mode below "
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


def _source(options: Options) -> str:
    return f"vehicle {options.toml}" if options.toml else "the paper preset"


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
        f"VKDS ({_source(options)}, lumped lines): log10|W(s)| = log10|det(Â(s) − sI)| over "
        f"the upper s-plane up to 30 Hz ({n} × {n} grid), shown relative to its smooth "
        "background (a moving average over an eighth of the grid) so that the dips at the "
        "roots stand out; colours clipped to the 1–99 % percentiles; red: the certified roots "
        "(on the surface: at its clipped floor); the bright bumps on the real axis are poles of "
        "the chamber admittance Y(s).",
        verdict,
    )


def _settling_after(result: SimResult, channel: str, t_input_end: float) -> float:
    """RMS of ``channel`` after the input has ended (how much is left to decay)."""
    after = result.t >= t_input_end
    values = np.asarray(result[channel])[after]
    return float(np.sqrt(np.mean(values**2))) if values.size else math.nan


def _manoeuvre_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
    manoeuvres = {"fishhook": scenarios.fishhook(), "slalom": scenarios.slalom()}
    section = Section(
        "manoeuvres",
        "Fishhook and slalom: roll of VCS and VKDS (the paper's Figs. 6–8)",
        intro="Equivalent lateral acceleration entering as the roll moment M_x = m_s h a_y; "
        "nonlinear model, fixed-step RK4 (the paper's integrator) below the stability limit "
        "the code computes from the linear spectrum.",
    )
    fishhook, slalom = manoeuvres.values()
    section.figures.append(
        Figure(
            "lateral_acceleration_inputs",
            time_plots.lateral_acceleration_inputs(fishhook, slalom),
            f"Inputs: {_inputs(fishhook)}; {_inputs(slalom)}; a_y in g.",
            Verdict(
                6,
                None,
                f"fishhook ±{fishhook.parameters['amplitude'] / scenarios.G:.2f} g, slalom "
                f"{slalom.parameters['amplitude'] / scenarios.G:.2f} g at "
                f"{slalom.parameters['frequency']:g} Hz, {slalom.parameters['cycles']:g} "
                "periods, as MODEL.md §6",
            ),
        )
    )
    pairs = [(v, sc) for sc in manoeuvres.values() for v in vehicles.values()]
    results = simulate_batch(pairs, threads=options.jobs)
    roll_damping = {
        _tag(v): v.modes("eig", band_hz=modal.BAND_HZ).by_label("roll")[0].damping_ratio
        for v in vehicles.values()
    }
    for figure_number, (name, scenario) in zip((7, 8), manoeuvres.items(), strict=True):
        runs = results[: len(vehicles)]
        results = results[len(vehicles) :]
        tags = [_tag(r.vehicle) for r in runs]
        roll = {t: math.degrees(_peak(r["roll"])) for t, r in zip(tags, runs, strict=True)}
        rate = {t: math.degrees(_peak(r["roll_rate"])) for t, r in zip(tags, runs, strict=True)}
        end = _input_end(scenario)
        residual = {
            t: math.degrees(_settling_after(r, "roll_rate", end))
            for t, r in zip(tags, runs, strict=True)
        }
        caption = (
            f"{name.capitalize()} ({_inputs(scenario)}; {_source(options)}, nonlinear, RK4): "
            "roll angle "
            "and roll rate. Peak roll angle "
            + _compare(section.numbers, f"{name}_peak_roll_deg", "°", roll, 2)
            + "; peak roll rate "
            + _compare(section.numbers, f"{name}_peak_roll_rate_deg_s", "°/s", rate, 1)
            + f"; RMS roll rate after the input ends (t ≥ {end:.1f} s) "
            + _compare(section.numbers, f"{name}_residual_roll_rate_deg_s", "°/s", residual, 2)
            + "."
        )
        if _both(roll) is None:
            verdict = Verdict(figure_number, None, _NEEDS_BOTH)
        else:
            ok_roll, text_roll = _smaller(roll, "peak roll", "°", 2)
            ok_rate, text_rate = _smaller(rate, "peak roll rate", "°/s", 1)
            evidence = f"{text_roll}; {text_rate}"
            ok = ok_roll and ok_rate
            if figure_number == 7:
                vcs_zeta, vkds_zeta = roll_damping["VCS"], roll_damping["VKDS"]
                decays = residual["VKDS"] < residual["VCS"] and vkds_zeta > vcs_zeta
                ok = ok and decays
                evidence += (
                    f"; decays faster: roll-mode ζ {vkds_zeta:.3f} vs {vcs_zeta:.3f}, RMS roll "
                    f"rate after the input {number(residual['VKDS'], 2)} vs "
                    f"{number(residual['VCS'], 2)} °/s"
                )
            verdict = Verdict(figure_number, ok, evidence)
        section.figures.append(
            Figure(
                f"{name}_roll",
                time_plots.roll_comparison(runs, title=f"(a) {name}: roll angle"),
                caption,
                verdict,
            )
        )
    return section


def _inputs(scenario: Scenario) -> str:
    """A scenario's defining numbers as a reader wants them (MODEL.md §6)."""
    p = scenario.parameters
    kind = scenario.kind or scenario.name
    if kind == "fishhook":
        text = f"fishhook ±{p['amplitude'] / scenarios.G:.2f} g"
    elif kind == "slalom":
        text = (
            f"slalom {p['amplitude'] / scenarios.G:.2f} g at {p['frequency']:g} Hz, "
            f"{p['cycles']:g} periods"
        )
    elif kind == "warp":
        text = f"warp ±{1e3 * p['amplitude']:g} mm at {p['frequency']:g} Hz"
    elif kind == "bump":
        text = (
            f"bump H = {p['height']:g} m, l = {p['length']:g} m at {p['speed_kmh']:g} km/h, "
            f"{p['side']} wheels"
        )
    else:
        text = str(scenario)
    return f"{text}, {scenario.duration:g} s"


def _input_end(scenario: Scenario) -> float:
    """The last time the manoeuvre's lateral acceleration is not zero."""
    t = np.linspace(0.0, scenario.duration, 20001)
    active = np.nonzero(np.abs(scenario.lateral_acceleration(t)) > 0.0)[0]
    return float(t[active[-1]]) if active.size else 0.0


def sweep_pressures(vehicle: Vehicle) -> tuple[float, ...]:
    """The oil pressures of the paper's sweep for ``vehicle`` (Pa): from its precharge P_p to
    its own P_0 in three steps — the paper's 20, 30, 40 bar for the preset; upwards from P_0
    when P_0 equals P_p."""
    p_p, p_0 = vehicle.params["P_p"], vehicle.params["P_0"]
    if p_0 > p_p:
        return (p_p, 0.5 * (p_p + p_0), p_0)
    return (p_0, 1.25 * p_0, 1.5 * p_0)


def _pressure_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
    vkds = vehicles["kds"]
    pressures = sweep_pressures(vkds)
    bars = ", ".join(f"{p / 1e5:g}" for p in pressures)
    section = Section(
        "pressure",
        f"Oil-pressure sweep: roll of the VKDS at {bars} bar (the paper's Fig. 9)",
        intro=f"Mean pressure P_0 varied from the precharge P_p = {pressures[0] / 1e5:g} bar to "
        f"the vehicle's own P_0 with P_p fixed; the gas is stiffer at higher P_0 "
        "(C_a = V_p P_p / (n P_0²)). The VCS (solid anti-roll bars) is the reference.",
    )
    vcs = vehicles.get("conventional", vkds.replace(suspension="conventional"))
    manoeuvres = {"fishhook": scenarios.fishhook(), "slalom": scenarios.slalom()}
    references = dict(
        zip(
            manoeuvres,
            simulate_batch([(vcs, sc) for sc in manoeuvres.values()], threads=options.jobs),
            strict=True,
        )
    )
    sweeps = {
        name: pressure_sweep(vkds, scenario, pressures, threads=options.jobs)
        for name, scenario in manoeuvres.items()
    }
    texts, caveats, claims = [], [], []
    for name, sweep in sweeps.items():
        peaks = {p: math.degrees(_peak(r["roll"])) for p, r in sweep.items()}
        reference = math.degrees(_peak(references[name]["roll"]))
        section.numbers[f"{name}_peak_roll_deg_VCS"] = reference
        for p, value in peaks.items():
            section.numbers[f"{name}_peak_roll_deg_{p / 1e5:g}bar"] = value
        texts.append(
            f"{name}: "
            + ", ".join(f"{p / 1e5:g} bar {number(v, 2)}°" for p, v in peaks.items())
            + f", VCS {number(reference, 2)}°"
        )
        warned = [f"{name} at {p / 1e5:g} bar: {m}" for p, r in sweep.items() for m in r.warnings]
        section.numbers[f"{name}_precharge_warnings"] = float(len(warned))
        caveats += warned
        values = [peaks[p] for p in sorted(peaks)]
        lowest, highest = values[0], values[-1]
        claims.append(
            (
                highest < reference,
                abs(lowest / reference - 1.0) <= NEARLY_EQUAL,
                all(a > b for a, b in zip(values, values[1:], strict=False)),
                f"{name}: {pressures[-1] / 1e5:g} bar {number(highest, 2)}° vs VCS "
                f"{number(reference, 2)}°, {pressures[0] / 1e5:g} bar {number(lowest, 2)}° "
                f"({percent(lowest, reference)} from the VCS)",
            )
        )
    caption = (
        f"VKDS roll angle at P_0 = {bars} bar with the VCS for reference ({_source(options)}, "
        f"nonlinear, RK4; {_inputs(manoeuvres['fishhook'])}; {_inputs(manoeuvres['slalom'])}); "
        "peak roll " + "; ".join(texts) + "."
    )
    if caveats:
        caption += " Caveat (MODEL.md §3): " + "; ".join(caveats) + "."
    ok = all(a and b and c for a, b, c, _ in claims)
    evidence = "; ".join(text for *_, text in claims) + (
        "; peak roll falls as P_0 rises"
        if all(c for _, _, c, _ in claims)
        else "; peak roll does not fall with P_0 everywhere"
    )
    section.figures.append(
        Figure(
            "pressure_sweep",
            time_plots.pressure_sweep_panels(sweeps, references),
            caption,
            Verdict(9, ok, evidence),
        )
    )
    return section


def _warp_bump_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
    section = Section(
        "warp_bump",
        "Warp (articulation) and one-sided bump (the paper's Figs. 10–14)",
        intro="Warp: road inputs ±0.03 m at 1 Hz, diagonally opposite (A and D up while B and C "
        "go down). Bump: a 6 cm, 2 m long cosine bump under the left wheels at 3.6 km/h, the "
        "rear wheel meeting it (a + b)/v later.",
    )
    warp, bump = scenarios.warp(), scenarios.bump(side="left")
    vs = list(vehicles.values())
    tags = [_tag(v) for v in vs]
    results = simulate_batch([(v, sc) for sc in (warp, bump) for v in vs], threads=options.jobs)
    warp_runs, bump_runs = results[: len(vs)], results[len(vs) :]
    inputs = f"{_source(options)}, nonlinear, RK4"
    section.figures.append(
        Figure(
            "warp_inputs",
            time_plots.bump_inputs(warp_runs[0]),
            f"Warp inputs ({_inputs(warp)}): road heights under the four wheels.",
            Verdict(
                10,
                None,
                f"A and D {1e3 * warp.parameters['amplitude']:g} mm up while B and C go down, at "
                f"{warp.parameters['frequency']:g} Hz (MODEL.md §6, eq. 27)",
            ),
        )
    )
    defl_a = {t: 1e3 * _peak(r["deflection_A"]) for t, r in zip(tags, warp_runs, strict=True)}
    defl_d = {t: 1e3 * _peak(r["deflection_D"]) for t, r in zip(tags, warp_runs, strict=True)}
    pair_a, pair_d = _both(defl_a), _both(defl_d)
    if pair_a is None or pair_d is None:
        verdict11 = Verdict(11, None, _NEEDS_BOTH)
    else:
        verdict11 = Verdict(
            11,
            pair_a[0] < pair_a[1] and pair_d[0] > pair_d[1],
            f"front left: VCS {number(pair_a[0], 1)} mm vs VKDS {number(pair_a[1], 1)} mm; rear "
            f"right: VCS {number(pair_d[0], 1)} mm vs VKDS {number(pair_d[1], 1)} mm",
        )
    section.figures.append(
        Figure(
            "warp_deflection",
            time_plots.warp_response(warp_runs, roll=False),
            f"Warp ({_inputs(warp)}; {inputs}): suspension deflection at A and D. Peak at A "
            + _compare(section.numbers, "warp_peak_deflection_A_mm", "mm", defl_a, 1)
            + "; at D "
            + _compare(section.numbers, "warp_peak_deflection_D_mm", "mm", defl_d, 1)
            + ".",
            verdict11,
        )
    )
    roll = {t: math.degrees(_peak(r["roll"])) for t, r in zip(tags, warp_runs, strict=True)}
    rate = {t: math.degrees(_peak(r["roll_rate"])) for t, r in zip(tags, warp_runs, strict=True)}
    if _both(roll) is None:
        verdict12 = Verdict(12, None, _NEEDS_BOTH)
    else:
        ok_roll, text_roll = _smaller(roll, "peak roll", "°", 2)
        ok_rate, text_rate = _smaller(rate, "peak roll rate", "°/s", 1)
        verdict12 = Verdict(12, ok_roll and ok_rate, f"{text_roll}; {text_rate}")
    section.figures.append(
        Figure(
            "warp_roll",
            time_plots.roll_comparison(warp_runs, title="(a) warp: roll angle"),
            f"Warp ({_inputs(warp)}; {inputs}): roll angle and roll velocity. Peak roll "
            + _compare(section.numbers, "warp_peak_roll_deg", "°", roll, 2)
            + "; peak roll rate "
            + _compare(section.numbers, "warp_peak_roll_rate_deg_s", "°/s", rate, 1)
            + ". The soft warp path of the KDS lets the wheels follow the road without "
            "rolling the body.",
            verdict12,
        )
    )
    section.figures.append(
        Figure(
            "bump_inputs",
            time_plots.bump_inputs(bump_runs[0]),
            f"Bump inputs ({_inputs(bump)}): under the left wheels (A, then C), the right "
            "wheels on flat road.",
            Verdict(
                13,
                None,
                f"H = {bump.parameters['height']:g} m, l = {bump.parameters['length']:g} m, "
                f"v = {bump.parameters['speed_kmh']:g} km/h, the rear wheel (a + b)/v later",
            ),
        )
    )
    parts, peaks_by_wheel = [], {}
    for wheel in "ABCD":
        peaks = {t: _peak(r[f"tyre_force_{wheel}"]) for t, r in zip(tags, bump_runs, strict=True)}
        peaks_by_wheel[wheel] = peaks
        parts.append(
            f"{wheel}: "
            + _compare(section.numbers, f"bump_peak_tyre_force_{wheel}_N", "N", peaks, 0)
        )
    lowest = {
        t: float(np.min([np.min(r[f"tyre_load_ratio_{w}"]) for w in "ABCD"]))
        for t, r in zip(tags, bump_runs, strict=True)
    }
    for t, v in lowest.items():
        section.numbers[f"bump_min_tyre_load_ratio_{t}"] = v
    if _both(lowest) is None:
        verdict14 = Verdict(14, None, _NEEDS_BOTH)
    else:
        smaller = [w for w, p in peaks_by_wheel.items() if p["VKDS"] < p["VCS"]]
        verdict14 = Verdict(
            14,
            len(smaller) == 4,
            f"peak |F_t| smaller for the VKDS at {len(smaller)} of 4 wheels ("
            + ", ".join(f"{w} {percent(p['VKDS'], p['VCS'])}" for w, p in peaks_by_wheel.items())
            + ")",
        )
    section.figures.append(
        Figure(
            "bump_tyre_forces",
            time_plots.tyre_forces(bump_runs),
            f"Dynamic tyre forces of the four wheels over the left-side bump ({_inputs(bump)}; "
            f"{inputs}); peak |F_t| "
            + "; ".join(parts)
            + ". Lowest dynamic load ratio (−1 would lift a wheel): "
            + ", ".join(f"{t} {number(v, 3)}" for t, v in lowest.items())
            + ".",
            verdict14,
        )
    )
    return section


#: The paper's Fig. 15 speed (km/h).
ROAD_SPEED_KMH = 90.0
ROAD_CLASSES = ("A", "B", "C", "D")


def _road_psd_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
    vehicle = next(iter(vehicles.values()))
    speed = ROAD_SPEED_KMH
    # Four classes of these lengths cost what one class did when it was estimated twice.
    duration = 15.0 if options.quick else 60.0
    section = Section(
        "road_psd",
        "Random road inputs (the paper's Fig. 15)",
        intro="ISO 8608 roads synthesized by a sum of cosines, left and right tracks "
        "independent, rear wheels delayed by (a + b)/v exactly; the paper's smooth, "
        "medium-smooth, medium-rough and rough roads are classes A–D.",
    )
    psds = {
        c: road.input_psd(vehicle, c, speed, duration_s=duration, spatial=False)
        for c in ROAD_CLASSES
    }
    v = speed / 3.6
    f_lo, f_hi = v * road.BAND[0], v * road.BAND[1]
    ratios = {}
    for c, psd in psds.items():
        f = psd.index.to_numpy()
        # Inside the band with a margin: Welch's window leaks at the band's sharp edges.
        inside = (f >= 2 * f_lo) & (f <= 0.5 * f_hi)
        ratio = (
            psd.loc[inside, list(_WHEEL_COLUMNS)].to_numpy() / psd.loc[inside, ["iso"]].to_numpy()
        )
        ratios[c] = float(np.exp(np.mean(np.log(ratio))))
        section.numbers[f"{c}_psd_over_iso_geomean"] = ratios[c]
    table = pd.concat([psd.add_prefix(f"{c}_") for c, psd in psds.items()], axis=1)
    table.index.name = "f_hz"
    summary = ", ".join(f"{c} {ratios[c]:.2f}" for c in ROAD_CLASSES)
    wheelbase = vehicle.params["a"] + vehicle.params["b"]
    section.tables.append(
        Table(
            "road_psd_90kmh",
            table,
            f"Welch PSD (m²/Hz) of the four wheel inputs of each class and the ISO line, "
            f"{len(table)} frequencies (CSV only).",
            in_page=False,
        )
    )
    section.figures.append(
        Figure(
            "road_psd_90kmh",
            ride_plots.temporal_road_psd(psds, speed),
            f"Temporal displacement PSD of the four wheel inputs at {speed:g} km/h, classes A–D "
            f"({duration:g} s of road each, wheelbase a + b = {wheelbase:g} m, seed 0, Welch), "
            "with "
            f"the ISO 8608 line G_d(f/v)/v and the synthesis band {road.BAND[0]:g}–"
            f"{road.BAND[1]:g} cycles/m ({f_lo:.2f}–{f_hi:.1f} Hz) shaded; each rear wheel runs "
            "in its front wheel's track, so C lies on A and D on B. Over "
            f"{2 * f_lo:.2f}–{0.5 * f_hi:.1f} Hz the estimate is on average (geometric mean) "
            f"this multiple of the ISO line: {summary}.",
            Verdict(
                15,
                None,
                "the synthesized roads follow their ISO 8608 lines (geometric-mean ratio "
                f"{summary}) at {speed:g} km/h",
            ),
        )
    )
    return section


_WHEEL_COLUMNS = ("z_gA", "z_gB", "z_gC", "z_gD")


def _ride_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
    seeds = 8 if options.quick else 200
    section = Section(
        "ride",
        "Ride comfort against speed (the paper's Fig. 16)",
        intro="RMS vertical acceleration of the sprung mass at its CG on ISO 8608 classes A–D "
        "(the paper's smooth, medium-smooth, medium-rough and rough), 50–90 km/h: exact spectral "
        f"value (lines) and Monte-Carlo simulation ({seeds} seeds × 10 s, 95 % confidence "
        "intervals). The paper's measure is unweighted; the ISO 2631-1 comfort bands apply to "
        "the Wk-weighted value, so they are drawn on its companion figure only.",
    )
    vs = list(vehicles.values())
    for weighting in (None, "Wk"):
        tag = weighting or "unweighted"
        df = ride.rms_vs_speed(
            vs,
            ROAD_CLASSES,
            (50, 60, 70, 80, 90),
            weighting,
            seeds=seeds,
            duration=10.0,
            threads=options.jobs,
            progress=options.progress,
        )
        deviation = float(np.max(np.abs(df["mc"] / df["spectral"] - 1.0)))
        half_width = float(np.median((df["ci_high"] - df["ci_low"]) / (2.0 * df["spectral"])))
        section.numbers[f"{tag}_mc_max_rel_deviation"] = deviation
        section.numbers[f"{tag}_mc_median_rel_ci_half_width"] = half_width
        caption = (
            f"RMS body acceleration at the CG ({tag}, m/s²; {_source(options)}, linear model, "
            f"classes A–D at 50–90 km/h, {seeds} seeds × 10 s). Monte Carlo and the exact "
            f"spectral value differ by at most {100 * deviation:.1f} % (median 95 % half-width "
            f"{100 * half_width:.1f} %; the same seeds serve every class and speed, so the "
            "deviations are correlated)."
        )
        verdict = None
        if len(vehicles) == 2:
            both = df.pivot_table(
                index=["road_class", "speed_kmh"], columns="suspension", values="spectral"
            )
            change = both["kds"] / both["conventional"] - 1.0
            worst = float(np.max(np.abs(change)))
            section.numbers[f"{tag}_max_rel_diff_VKDS_VCS"] = worst
            a = float(both.loc[("C", 90), "conventional"])  # type: ignore[arg-type]
            b = float(both.loc[("C", 90), "kds"])  # type: ignore[arg-type]
            section.numbers[f"{tag}_C90_VCS"] = a
            section.numbers[f"{tag}_C90_VKDS"] = b
            caption += (
                f" Class C at 90 km/h: VCS {number(a, 3)}, VKDS {number(b, 3)} m/s² "
                f"({percent(b, a)}); over all classes and speeds the VKDS differs from the VCS "
                f"by at most {100 * worst:.2f} %: at the CG the interconnection acts in roll and "
                "warp, not bounce."
            )
            if weighting is None:
                verdict = Verdict(
                    16,
                    worst <= COMPARABLE,
                    f"unweighted RMS of VKDS and VCS within {100 * worst:.2f} % of each other over "
                    f"classes A–D and 50–90 km/h (class C, 90 km/h: {number(b, 3)} vs "
                    f"{number(a, 3)} m/s²)",
                )
        elif weighting is None:
            verdict = Verdict(16, None, _NEEDS_BOTH)
        title = (
            "Unweighted RMS body acceleration (the paper's Fig. 16)"
            if weighting is None
            else f"{weighting}-weighted RMS body acceleration with the ISO 2631-1 comfort bands"
        )
        section.figures.append(
            Figure(
                f"rms_vs_speed_{tag}",
                ride_plots.rms_vs_speed(df, title=title, weighting=weighting),
                caption,
                verdict,
            )
        )
        section.tables.append(
            Table(
                f"rms_vs_speed_{tag}",
                df,
                f"RMS body acceleration ({tag}), every class, speed and suspension: spectral, "
                "Monte Carlo with its interval, comfort level (CSV only).",
                index=False,
                in_page=False,
            )
        )
    if len(vehicles) == 2:
        point = (0.0, vehicles["kds"].t_f)
        values = {
            name: ride.rms_acceleration(v, "C", 90.0, weighting="Wk", point=point).value
            for name, v in vehicles.items()
        }
        section.numbers["Wk_C90_side_VCS"] = values["conventional"]
        section.numbers["Wk_C90_side_VKDS"] = values["kds"]
        section.intro += (
            f" Beside the CG, at the body side (x, y) = (0, {point[1]:g}) m, roll contributes: "
            f"class C, 90 km/h, Wk-weighted, VCS {number(values['conventional'], 3)} and VKDS "
            f"{number(values['kds'], 3)} m/s² ({percent(values['kds'], values['conventional'])})."
        )
    return section


def _preamble(options: Options, vehicles: dict[str, Vehicle], sections: Sequence[Section]) -> str:
    """The page's opening: what was run, the paper comparison at a glance, the assumptions."""
    source = html.escape(options.toml) if options.toml else "the embedded paper preset"
    items = "".join(f"<li>{html.escape(a)}</li>" for a in ASSUMPTIONS)
    mode = "quick (fewer seeds, coarser grids)" if options.quick else "full"
    by_key = {s.key: s for s in sections}
    parts = [
        f"<p>Vehicle: {source}; suspensions: {', '.join(vehicles)}; run: {mode}. "
        "VCS = conventional springs, dampers and solid anti-roll bars; VKDS = kinetic dynamic "
        "suspension. Paper: " + html.escape(paper.source()) + ".</p>",
        "<h2 id='paper'>The paper beside kds</h2>",
    ]
    if "modes" in by_key and "accuracy" in by_key["modes"].data:
        identified = (
            "The parameters the paper does not give were identified (MODEL.md §5); with them "
            if options.toml is None
            else "For this vehicle (not the paper's preset) "
        )
        parts.append(
            f"<p>Table 1 (<a href='#modes'>modal section</a>): {identified}kds reproduces the "
            "paper's natural frequencies and damping ratios as follows — "
            + html.escape(by_key["modes"].data["accuracy"])
            + ".</p>"
        )
    verdicts = [v for s in sections for v in s.verdicts]
    if verdicts:
        claims = paper.figures()
        rows = "".join(
            f"<tr><td>{v.figure}</td>"
            f"<td class='text'>{html.escape(claims[v.figure].claim or '(inputs only)')}</td>"
            f"<td class='text'><span class='{v.answer}'>{v.answer}</span></td>"
            f"<td class='text'>{html.escape(v.evidence)}</td></tr>"
            for v in sorted(verdicts, key=lambda v: v.figure)
        )
        parts.append(
            "<table><tr><th>Fig.</th><th>the paper's claim</th><th>kds</th>"
            f"<th>computed</th></tr>{rows}</table>"
        )
    parts.append(f"<h2 id='assumptions'>Model assumptions</h2><ul>{items}</ul>")
    return "".join(parts)


def _always(options: Options) -> bool:
    return True


@dataclass(frozen=True)
class SectionSpec:
    """One section of ``kds reproduce``: its name, its builder, the suspensions it needs and
    when it applies (e.g. ``lambda options: options.toml is None`` for the preset only).

    To add a section, append one to :data:`SECTIONS`.
    """

    name: str
    build: Callable[[dict[str, Vehicle], Options], Section]
    needs: tuple[str, ...] = ()
    when: Callable[[Options], bool] = _always


#: The sections of the report, in page order.
SECTIONS: list[SectionSpec] = [
    SectionSpec("parameters", lambda vehicles, _: _parameters_section(vehicles)),
    SectionSpec("modes", _modal_section),
    SectionSpec("manoeuvres", _manoeuvre_section),
    SectionSpec("pressure", _pressure_section, needs=("kds",)),
    SectionSpec("warp_bump", _warp_bump_section),
    SectionSpec("road", _road_psd_section),
    SectionSpec("ride", _ride_section),
    # Identification against Table 1 (issue 13): about the paper's presets only.
    SectionSpec(
        "paper_fit",
        lambda _vehicles, options: paper_section(options.quick),
        when=lambda options: options.toml is None,
    ),
]


def _builder(
    spec: SectionSpec, vehicles: dict[str, Vehicle], options: Options
) -> Callable[[], Section]:
    def build() -> Section:
        return spec.build(vehicles, options)

    build.__name__ = spec.name
    return build


def reproduce(options: Options) -> Report:
    """Run the whole analysis and write the report; see :func:`kds.report.run_report`."""
    vehicles = options.vehicles()
    builders = [
        _builder(spec, vehicles, options)
        for spec in SECTIONS
        if all(n in vehicles for n in spec.needs) and spec.when(options)
    ]
    with warnings.catch_warnings():
        # Simulation warnings (an accumulator below its precharge) are quoted in the captions.
        warnings.simplefilter("ignore", SimulationWarning)
        return run_report(
            "kds: modal and dynamic analysis of a vehicle with kinetic dynamic suspension",
            builders,
            options.out_dir,
            preamble_html=lambda sections: _preamble(options, vehicles, sections),
            progress=options.progress,
        )
