"""The random-road sections: the ISO 8608 road inputs (Fig. 15) and ride comfort
against speed (Fig. 16)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from kds import ride, road
from kds.paper import Verdict
from kds.plots import ride as ride_plots
from kds.report import Figure, Section, Table, number, percent
from kds.reproduce.options import NEEDS_BOTH, Options, source_of
from kds.vehicle import Vehicle

#: Largest relative difference of the VKDS and VCS ride values still "comparable" (Fig. 16).
COMPARABLE = 0.05

#: The paper's Fig. 15 speed (km/h).
ROAD_SPEED_KMH = 90.0
ROAD_CLASSES = ("A", "B", "C", "D")


def road_psd_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
    """Fig. 15: the PSD of the synthesized wheel inputs of classes A–D against the ISO line."""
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


def ride_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
    """Fig. 16: RMS body acceleration against speed, spectral and Monte Carlo, unweighted and Wk."""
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
            f"RMS body acceleration at the CG ({tag}, m/s²; {source_of(options)}, linear model, "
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
            verdict = Verdict(16, None, NEEDS_BOTH)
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
