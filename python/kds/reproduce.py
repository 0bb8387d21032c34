"""The paper's analysis, section by section, for ``kds reproduce``.

Every caption is built from the computed results; nothing is hard-coded but the scenario
definitions of MODEL.md §6.
"""

from __future__ import annotations

import html
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeVar

import numpy as np
import numpy.typing as npt
import pandas as pd

from kds import modal, ride, road, scenarios
from kds.identify.report import paper_section
from kds.parameters import PARAMETERS
from kds.plots import modal as modal_plots
from kds.plots import ride as ride_plots
from kds.plots import time as time_plots
from kds.report import Figure, Report, Section, Table, run_report
from kds.simulation import SimulationWarning, pressure_sweep, simulate_batch
from kds.vehicle import Vehicle

__all__ = ["Options", "reproduce", "ASSUMPTIONS"]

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


def _provenance_html(vehicle: Vehicle) -> str:
    rows = []
    for name, spec in PARAMETERS.items():
        if name not in vehicle.params:
            continue
        rows.append(
            "<tr>"
            + "".join(
                f"<td>{html.escape(str(c))}</td>"
                for c in (
                    name,
                    f"{vehicle.params[name]:.6g}",
                    spec.unit,
                    spec.provenance,
                    spec.used_by,
                    spec.description,
                )
            )
            + "</tr>"
        )
    head = "".join(
        f"<th>{h}</th>" for h in ("parameter", "value", "unit", "provenance", "used by", "meaning")
    )
    return f"<table><tr>{head}</tr>{''.join(rows)}</table>"


def _preamble(options: Options, vehicles: dict[str, Vehicle]) -> str:
    any_vehicle = next(iter(vehicles.values()))
    source = html.escape(options.toml) if options.toml else "the embedded paper preset"
    items = "".join(f"<li>{html.escape(a)}</li>" for a in ASSUMPTIONS)
    mode = "quick (fewer seeds, coarser grids)" if options.quick else "full"
    return (
        f"<p>Vehicle: {source}; suspensions: {', '.join(vehicles)}; run: {mode}. "
        "VCS = conventional springs, dampers and solid anti-roll bars; VKDS = kinetic dynamic "
        "suspension.</p>"
        f"<h2 id='assumptions'>Model assumptions</h2><ul>{items}</ul>"
        "<h2 id='parameters'>Parameters and their provenance</h2>"
        "<p>'paper': from the paper's parameter list. 'identified': not given by the paper; "
        "identified so that the model reproduces the paper's published natural frequencies and "
        "damping ratios (VCS within 0.2 %; VKDS body modes within 3 %, wheel modes within 7 %).</p>"
        + _provenance_html(any_vehicle)
    )


def _parameters_section(vehicles: dict[str, Vehicle]) -> Section:
    frame = pd.DataFrame(
        {name: pd.Series(dict(v.params)) for name, v in vehicles.items()}
    ).rename_axis("parameter")
    frame["unit"] = [PARAMETERS[n].unit for n in frame.index]
    frame["provenance"] = [PARAMETERS[n].provenance for n in frame.index]
    return Section(
        "parameters_table",
        "Vehicle parameters (CSV)",
        tables=[Table("parameters", frame, "Every parameter of the analysed vehicles, SI units.")],
    )


NAMES = {"conventional": "VCS", "kds": "VKDS"}


def _pct(new: float, old: float) -> str:
    return f"{100.0 * (new - old) / old:+.1f} %"


def _modal_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
    section = Section(
        "modes",
        "Modal analysis (the paper's Table 1)",
        intro="Natural frequencies, damping ratios and mode shapes below 30 Hz, from the "
        "eigenvalues of the linear model (eig) and from the certified roots of "
        "det(sI − Â(s)) (det, the paper's formulation); the two must agree.",
    )
    body = {}
    for name, vehicle in vehicles.items():
        tag = NAMES[name]
        eig = vehicle.modes("eig", band_hz=modal.BAND_HZ)
        det = vehicle.modes("det", band_hz=modal.BAND_HZ)
        paper = vehicle.modes("paper", band_hz=modal.BAND_HZ, threads=options.jobs)
        pairs = [m.eigenvalue for m in eig if m.oscillatory]
        found = [m.eigenvalue for m in det if m.oscillatory]
        mismatch = max(
            (min(abs(z - w) / abs(z) for w in found) for z in pairs), default=float("nan")
        )
        section.numbers[f"{tag}_eig_det_max_rel_diff"] = float(mismatch)
        section.numbers[f"{tag}_det_roots"] = float(len(det.roots))
        section.numbers[f"{tag}_paper_missed"] = float(len(paper.missed))
        section.tables.append(
            Table(
                f"modes_{name}",
                eig.to_frame(),
                f"{tag}: modes below 30 Hz (eig). The det search found {len(det.roots)} roots in "
                f"0–30 Hz, certified by the argument principle (winding {det.winding} + "
                f"{det.poles} poles of Y(s)); largest relative difference of eig and det "
                f"roots {mismatch:.1e}. Nelder–Mead on |W(s)| as in the paper missed "
                f"{len(paper.missed)} of the certified modes.",
            )
        )
        for label in ("bounce", "pitch", "roll"):
            found_modes = eig.by_label(label)
            if found_modes:
                m = found_modes[0]
                body[(tag, label)] = m
                section.numbers[f"{tag}_{label}_hz"] = m.frequency_hz
                section.numbers[f"{tag}_{label}_zeta"] = m.damping_ratio
        fig = modal_plots.mode_shapes(eig, which=[i for i, m in enumerate(eig) if m.oscillatory])
        section.figures.append(
            Figure(
                f"mode_shapes_{name}",
                fig,
                f"{tag}: mode shapes on [z_s, θ, φ, z_A..z_D], normalized to 1 at the largest "
                "entry (real parts; the table gives the complex values).",
            )
        )
    if len(vehicles) == 2:
        sentences = []
        for label in ("bounce", "pitch", "roll"):
            if ("VCS", label) in body and ("VKDS", label) in body:
                a, b = body[("VCS", label)], body[("VKDS", label)]
                sentences.append(
                    f"{label}: VCS {a.frequency_hz:.3f} Hz (ζ = {a.damping_ratio:.3f}), VKDS "
                    f"{b.frequency_hz:.3f} Hz (ζ = {b.damping_ratio:.3f}), "
                    f"{_pct(b.frequency_hz, a.frequency_hz)} in frequency"
                )
        section.intro += " Body modes — " + "; ".join(sentences) + "."
    if "kds" in vehicles:
        vkds = vehicles["kds"]
        det = vkds.modes("det", band_hz=modal.BAND_HZ)
        n = 60 if options.quick else 160
        fig = modal_plots.landscape(
            vkds, band_hz=modal.BAND_HZ[1], n=n, result=det, threads=options.jobs
        )
        lam = np.array([m.eigenvalue for m in det if m.oscillatory])
        section.figures.append(
            Figure(
                "landscape_vkds",
                fig,
                f"VKDS: log10|W(s)| = log10|det(Â(s) − sI)| over the upper s-plane up to 30 Hz "
                f"({n} × {n} grid), the paper's Fig. 5; its {len(lam)} oscillatory roots "
                f"(from {np.abs(lam).min() / (2 * np.pi):.2f} to "
                f"{np.abs(lam).max() / (2 * np.pi):.2f} Hz) are marked.",
            )
        )
    return section


def _peak(values: npt.ArrayLike) -> float:
    return float(np.max(np.abs(values)))


def _compare(numbers: dict[str, float], what: str, unit: str, by_tag: dict[str, float]) -> str:
    """'what: VCS x unit, VKDS y unit (±z %)' with the numbers recorded."""
    for tag, value in by_tag.items():
        numbers[f"{what}_{tag}"] = value
    text = ", ".join(f"{tag} {value:.3g} {unit}" for tag, value in by_tag.items())
    if "VCS" in by_tag and "VKDS" in by_tag:
        text += f" ({_pct(by_tag['VKDS'], by_tag['VCS'])})"
    return text


def _manoeuvre_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
    manoeuvres = {"fishhook": scenarios.fishhook(), "slalom": scenarios.slalom()}
    section = Section(
        "manoeuvres",
        "Fishhook and slalom: roll of VCS and VKDS (the paper's Figs. 6–8)",
        intro="Equivalent lateral acceleration entering as the roll moment M_x = m_s h a_y; "
        "nonlinear model, fixed-step RK4 (the paper's integrator) below the stability limit "
        "the code computes from the linear spectrum.",
    )
    section.figures.append(
        Figure(
            "lateral_acceleration_inputs",
            time_plots.lateral_acceleration_inputs(*manoeuvres.values()),
            "The two lateral-acceleration inputs: fishhook (±0.5 g) and slalom (0.4 g, 0.5 Hz, "
            "3 periods).",
        )
    )
    pairs = [(v, sc) for sc in manoeuvres.values() for v in vehicles.values()]
    results = simulate_batch(pairs, threads=options.jobs)
    k = 0
    for name in manoeuvres:
        runs = results[k : k + len(vehicles)]
        k += len(vehicles)
        tags = [NAMES[v.suspension] for v in vehicles.values()]
        roll = {t: math.degrees(_peak(r["roll"])) for t, r in zip(tags, runs, strict=True)}
        rate = {t: math.degrees(_peak(r["roll_rate"])) for t, r in zip(tags, runs, strict=True)}
        caption = (
            f"{name.capitalize()}: roll angle and roll rate. Peak roll angle "
            + _compare(section.numbers, f"{name}_peak_roll_deg", "°", roll)
            + "; peak roll rate "
            + _compare(section.numbers, f"{name}_peak_roll_rate_deg_s", "°/s", rate)
            + "."
        )
        section.figures.append(
            Figure(f"{name}_roll", time_plots.roll_comparison(runs, title=name), caption)
        )
    return section


def _pressure_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
    section = Section(
        "pressure",
        "Oil-pressure sweep: roll of the VKDS at 20, 30 and 40 bar (the paper's Figs. 9–10)",
        intro="Mean pressure P_0 varied with the accumulator precharge P_p fixed; the gas is "
        "stiffer at higher P_0 (C_a = V_p P_p / (n P_0²)).",
    )
    vkds = vehicles["kds"]
    for name, scenario in (("fishhook", scenarios.fishhook()), ("slalom", scenarios.slalom())):
        sweep = pressure_sweep(vkds, scenario, threads=options.jobs)
        peaks = {f"{p / 1e5:g} bar": math.degrees(_peak(r["roll"])) for p, r in sweep.items()}
        for label, value in peaks.items():
            section.numbers[f"{name}_peak_roll_deg_{label.replace(' ', '')}"] = value
        text = ", ".join(f"{label}: {value:.3f}°" for label, value in peaks.items())
        caveats = [
            f"at {p / 1e5:g} bar {message}" for p, r in sweep.items() for message in r.warnings
        ]
        section.numbers[f"{name}_precharge_warnings"] = float(len(caveats))
        caption = f"{name.capitalize()}: VKDS roll angle at three oil pressures; peak roll {text}."
        if caveats:
            caption += " Caveat (MODEL.md §3): " + "; ".join(caveats) + "."
        section.figures.append(
            Figure(
                f"pressure_sweep_{name}", time_plots.pressure_sweep_roll(sweep, title=name), caption
            )
        )
    return section


def _warp_bump_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
    section = Section(
        "warp_bump",
        "Warp (articulation) and one-sided bump (the paper's Figs. 11–14)",
        intro="Warp: road inputs ±0.03 m at 1 Hz, diagonally opposite (A and D up while B and C "
        "go down). Bump: a 6 cm, 2 m long cosine bump under the left wheels at 3.6 km/h, the "
        "rear wheel meeting it (a + b)/v later.",
    )
    warp, bump = scenarios.warp(), scenarios.bump(side="left")
    vs = list(vehicles.values())
    tags = [NAMES[v.suspension] for v in vs]
    results = simulate_batch([(v, sc) for sc in (warp, bump) for v in vs], threads=options.jobs)
    warp_runs, bump_runs = results[: len(vs)], results[len(vs) :]
    defl_a = {t: 1e3 * _peak(r["deflection_A"]) for t, r in zip(tags, warp_runs, strict=True)}
    defl_d = {t: 1e3 * _peak(r["deflection_D"]) for t, r in zip(tags, warp_runs, strict=True)}
    roll = {t: math.degrees(_peak(r["roll"])) for t, r in zip(tags, warp_runs, strict=True)}
    section.figures.append(
        Figure(
            "warp_response",
            time_plots.warp_response(warp_runs),
            "Warp: suspension deflection at A and D and roll angle. Peak deflection at A "
            + _compare(section.numbers, "warp_peak_deflection_A_mm", "mm", defl_a)
            + "; at D "
            + _compare(section.numbers, "warp_peak_deflection_D_mm", "mm", defl_d)
            + "; peak roll "
            + _compare(section.numbers, "warp_peak_roll_deg", "°", roll)
            + ". The soft warp path of the KDS lets the wheels follow the road.",
        )
    )
    section.figures.append(
        Figure(
            "bump_inputs",
            time_plots.bump_inputs(bump_runs[0]),
            "Bump inputs under the left wheels (A, then C), the right wheels on flat road.",
        )
    )
    parts = []
    for wheel in "ABCD":
        peaks = {t: _peak(r[f"tyre_force_{wheel}"]) for t, r in zip(tags, bump_runs, strict=True)}
        parts.append(
            f"{wheel}: " + _compare(section.numbers, f"bump_peak_tyre_force_{wheel}_N", "N", peaks)
        )
    lowest = {
        t: float(np.min([np.min(r[f"tyre_load_ratio_{w}"]) for w in "ABCD"]))
        for t, r in zip(tags, bump_runs, strict=True)
    }
    for t, v in lowest.items():
        section.numbers[f"bump_min_tyre_load_ratio_{t}"] = v
    section.figures.append(
        Figure(
            "bump_tyre_forces",
            time_plots.tyre_forces(bump_runs),
            "Dynamic tyre forces of the four wheels over the left-side bump; peak |F_t| "
            + "; ".join(parts)
            + ". Lowest dynamic load ratio (−1 would lift a wheel): "
            + ", ".join(f"{t} {v:.3f}" for t, v in lowest.items())
            + ".",
        )
    )
    return section


def _road_psd_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
    vehicle = next(iter(vehicles.values()))
    speed = 72.0
    duration = 30.0 if options.quick else 120.0
    section = Section(
        "road_psd",
        "Random road inputs (the paper's Fig. 15)",
        intro="ISO 8608 class-C road synthesized by a sum of cosines, left and right tracks "
        "independent, rear wheels delayed by (a + b)/v exactly; Welch PSD of the four wheel "
        f"inputs at {speed:g} km/h against the class lines.",
    )
    psd = road.input_psd(vehicle, "C", speed, duration_s=duration)
    n = psd.index.to_numpy()
    spec = road.spectrum("C")
    band = (n >= 0.05) & (n <= 2.0)
    ratio = psd.loc[band, ["z_gA", "z_gB", "z_gC", "z_gD"]].to_numpy() / spec(n[band])[:, None]
    mean_ratio = float(np.exp(np.mean(np.log(ratio))))
    section.numbers["C_psd_over_class_line_geomean"] = mean_ratio
    fig = ride_plots.road_psd(vehicle, "C", speed, duration_s=duration)
    section.figures.append(
        Figure(
            "road_psd_C",
            fig,
            f"Displacement PSD of the four wheel inputs (class C, {speed:g} km/h, "
            f"{duration:g} s): over 0.05–2 cycles/m the estimate is on average "
            f"{mean_ratio:.2f} × the ISO 8608 line G_d(n).",
        )
    )
    section.tables.append(Table("road_psd_C", psd, "Welch PSD of the wheel inputs (m³)."))
    return section


def _ride_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
    seeds = 8 if options.quick else 200
    section = Section(
        "ride",
        "Ride comfort against speed (the paper's Fig. 16)",
        intro="RMS vertical acceleration of the sprung mass at its CG on ISO 8608 classes A–D "
        "(the paper's smooth, medium-smooth, medium-rough and rough), 50–90 km/h: exact spectral "
        f"value (lines) and Monte-Carlo simulation ({seeds} seeds × 10 s, points with 95 % "
        "confidence intervals).",
    )
    vs = list(vehicles.values())
    for weighting in (None, "Wk"):
        tag = weighting or "unweighted"
        df = ride.rms_vs_speed(
            vs,
            ("A", "B", "C", "D"),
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
            f"RMS body acceleration ({tag}, m/s²). Monte Carlo and the exact spectral value differ "
            f"by at most {100 * deviation:.1f} % (median 95 % half-width {100 * half_width:.1f} %; "
            "the same seeds serve every class and speed, so the deviations are correlated)."
        )
        if len(vehicles) == 2:
            pick = df[(df.road_class == "C") & (df.speed_kmh == 90)].set_index("suspension")
            spectral = pick["spectral"].astype(float).to_dict()
            a, b = float(spectral["conventional"]), float(spectral["kds"])
            section.numbers[f"{tag}_C90_VCS"] = a
            section.numbers[f"{tag}_C90_VKDS"] = b
            caption += (
                f" Class C at 90 km/h: VCS {a:.3f}, VKDS {b:.3f} m/s² ({_pct(b, a)}); at the CG "
                "the two differ little: the interconnection acts in roll and warp, not bounce."
            )
        section.figures.append(Figure(f"rms_vs_speed_{tag}", ride_plots.rms_vs_speed(df), caption))
        section.tables.append(Table(f"rms_vs_speed_{tag}", df, caption, index=False))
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
            f"class C, 90 km/h, Wk-weighted, VCS {values['conventional']:.3f} and VKDS "
            f"{values['kds']:.3f} m/s² ({_pct(values['kds'], values['conventional'])})."
        )
    return section


_Build = TypeVar("_Build", bound=Callable[[], Section])


def _named(name: str, build: _Build) -> _Build:
    build.__name__ = name
    return build


def reproduce(options: Options) -> Report:
    """Run the whole analysis and write the report; see :func:`kds.report.run_report`."""
    vehicles = options.vehicles()
    builders = [
        _named("parameters", lambda: _parameters_section(vehicles)),
        _named("modes", lambda: _modal_section(vehicles, options)),
        _named("manoeuvres", lambda: _manoeuvre_section(vehicles, options)),
        *(
            [_named("pressure", lambda: _pressure_section(vehicles, options))]
            if "kds" in vehicles
            else []
        ),
        _named("warp_bump", lambda: _warp_bump_section(vehicles, options)),
        _named("road", lambda: _road_psd_section(vehicles, options)),
        _named("ride", lambda: _ride_section(vehicles, options)),
        # Identification against Table 1 (issue 13): about the paper's presets only.
        *([_named("paper_fit", lambda: paper_section(options.quick))] if not options.toml else []),
    ]
    with warnings.catch_warnings():
        # Simulation warnings (an accumulator below its precharge) are quoted in the captions.
        warnings.simplefilter("ignore", SimulationWarning)
        return run_report(
            "kds: modal and dynamic analysis of a vehicle with kinetic dynamic suspension",
            builders,
            options.out_dir,
            preamble_html=_preamble(options, vehicles),
            progress=options.progress,
        )
