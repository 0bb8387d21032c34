"""The time-domain sections: fishhook and slalom (Figs. 6–8), the oil-pressure sweep
(Fig. 9), warp and the one-sided bump (Figs. 10–14)."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import numpy.typing as npt

from kds import modal, scenarios
from kds._typing import VehicleLike
from kds.paper import Verdict
from kds.plots import time as time_plots
from kds.report import Figure, Section, number, percent
from kds.reproduce.options import NAMES, NEEDS_BOTH, Options, source_of
from kds.scenarios import Scenario
from kds.simulation import SimResult, pressure_sweep, simulate_batch
from kds.vehicle import Vehicle

#: Relative difference below which two peaks are "nearly identical" (Fig. 9's 20 bar) and
#: above which one is "significantly" or "noticeably" smaller (Figs. 7, 8, 12).
NEARLY_EQUAL = 0.05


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


def _settling_after(result: SimResult, channel: str, t_input_end: float) -> float:
    """RMS of ``channel`` after the input has ended (how much is left to decay)."""
    after = result.t >= t_input_end
    values = np.asarray(result[channel])[after]
    return float(np.sqrt(np.mean(values**2))) if values.size else math.nan


def manoeuvre_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
    """Figs. 6–8: the fishhook and slalom inputs and the roll of each vehicle."""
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
            f"{name.capitalize()} ({_inputs(scenario)}; {source_of(options)}, nonlinear, RK4): "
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
            verdict = Verdict(figure_number, None, NEEDS_BOTH)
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


def pressure_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
    """Fig. 9: the VKDS's roll in both manoeuvres at three mean oil pressures, the VCS beside."""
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
        f"VKDS roll angle at P_0 = {bars} bar with the VCS for reference ({source_of(options)}, "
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


def warp_bump_section(vehicles: dict[str, Vehicle], options: Options) -> Section:
    """Figs. 10–14: warp (deflections, roll) and the left-side bump (tyre forces)."""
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
    inputs = f"{source_of(options)}, nonlinear, RK4"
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
        verdict11 = Verdict(11, None, NEEDS_BOTH)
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
        verdict12 = Verdict(12, None, NEEDS_BOTH)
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
        verdict14 = Verdict(14, None, NEEDS_BOTH)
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
