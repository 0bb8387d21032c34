"""Time-domain figures in the layout of the paper's Figs. 6–14.

Each function returns a :class:`matplotlib.figure.Figure` (Agg-safe, never shown). Results
come from :func:`kds.simulation.simulate` / :func:`~kds.simulation.pressure_sweep`; angles are
plotted in degrees, deflections in mm, forces in kN.

- Fig. 6: :func:`lateral_acceleration_inputs` (fishhook and slalom a_y);
- Figs. 7–8: :func:`roll_comparison` (roll angle and rate, VCS vs VKDS) per manoeuvre;
- Fig. 9: :func:`pressure_sweep_panels` of :func:`pressure_sweep_roll` (roll at three P_0,
  with the VCS for reference);
- Figs. 11–12: :func:`warp_response` (deflection at A and D, roll angle and rate, under warp);
- Figs. 13–14: :func:`bump_inputs` and :func:`tyre_forces` (the four dynamic tyre forces).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import cast

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from kds.scenarios import G, Scenario, fishhook, slalom
from kds.simulation import SimResult

__all__ = [
    "bump_inputs",
    "lateral_acceleration_inputs",
    "pressure_sweep_panels",
    "pressure_sweep_roll",
    "roll_comparison",
    "tyre_forces",
    "warp_response",
]

_LABEL = {"kds": "VKDS", "conventional": "VCS"}
_STYLE: dict[str, dict[str, str]] = {
    "conventional": {"color": "tab:blue", "ls": "--"},
    "kds": {"color": "tab:red", "ls": "-"},
}


def _label(r: SimResult) -> str:
    return _LABEL.get(r.vehicle.suspension, r.vehicle.suspension)


def lateral_acceleration_inputs(*manoeuvres: Scenario, t_end: float | None = None) -> Figure:
    """Fig. 6: the equivalent lateral accelerations (in g) of the given manoeuvres
    (default: the fishhook and the slalom of MODEL.md §6), one panel each."""
    if not manoeuvres:
        manoeuvres = (fishhook(), slalom())
    fig = Figure(figsize=(6.4, 2.6 * len(manoeuvres)), layout="constrained")
    axes = fig.subplots(len(manoeuvres), 1, squeeze=False)[:, 0]
    for ax, m, tag in zip(axes, manoeuvres, "abcdefgh"):
        t = np.linspace(0, t_end or m.duration, 2001)
        ax.plot(t, m.lateral_acceleration(t) / G, color="k")
        ax.set(xlabel="time (s)", ylabel="lateral acceleration (g)", title=f"({tag}) {m.name}")
        ax.grid(alpha=0.3)
    return fig


def roll_comparison(results: list[SimResult] | tuple[SimResult, ...], title: str = "") -> Figure:
    """Figs. 7–8: roll angle (deg) and roll rate (deg/s) of several runs (VCS vs VKDS)."""
    fig = Figure(figsize=(6.4, 5.2), layout="constrained")
    ax_angle, ax_rate = fig.subplots(2, 1, sharex=True)
    for r in results:
        style = _STYLE.get(r.vehicle.suspension, {})
        ax_angle.plot(r.t, np.degrees(r["roll"]), label=_label(r), **style)
        ax_rate.plot(r.t, np.degrees(r["roll_rate"]), label=_label(r), **style)
    ax_angle.set(ylabel="roll angle (deg)", title=title or "(a) roll angle")
    ax_rate.set(xlabel="time (s)", ylabel="roll rate (deg/s)", title="(b) roll rate")
    for ax in (ax_angle, ax_rate):
        ax.grid(alpha=0.3)
        ax.legend()
    return fig


def pressure_sweep_roll(
    sweep: Mapping[float, SimResult],
    title: str = "",
    reference: SimResult | None = None,
    ax: Axes | None = None,
) -> Figure:
    """Figs. 9–10: the VKDS roll angle (deg) at each oil pressure P_0 (legend in bar), with a
    reference run (the VCS, "anti-roll bar") in black when given; drawn on ``ax`` if given."""
    if ax is None:
        fig = Figure(figsize=(6.4, 3.4), layout="constrained")
        ax = fig.subplots()
    else:
        fig = cast(Figure, ax.figure)
    if reference is not None:
        ax.plot(
            reference.t,
            np.degrees(reference["roll"]),
            color="k",
            lw=2.2,
            alpha=0.45,
            label=f"{_label(reference)} (anti-roll bar)",
        )
    for (p0, r), ls in zip(sorted(sweep.items()), ("-", "--", "-.", ":") * 4):
        ax.plot(r.t, np.degrees(r["roll"]), ls=ls, label=f"VKDS, P_0 = {p0 / 1e5:g} bar")
    ax.set(
        xlabel="time (s)", ylabel="roll angle (deg)", title=title or "roll angle vs oil pressure"
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=9)
    return fig


def pressure_sweep_panels(
    sweeps: Mapping[str, Mapping[float, SimResult]],
    references: Mapping[str, SimResult] | None = None,
) -> Figure:
    """Fig. 9: one panel of :func:`pressure_sweep_roll` per manoeuvre ((a) fishhook, (b)
    slalom), each with its reference run (the VCS)."""
    fig = Figure(figsize=(6.4, 3.2 * len(sweeps)), layout="constrained")
    axes = fig.subplots(len(sweeps), 1, squeeze=False)[:, 0]
    for ax, (name, sweep), tag in zip(axes, sweeps.items(), "abcdefgh"):
        reference = (references or {}).get(name)
        pressure_sweep_roll(sweep, f"({tag}) {name}", reference, ax=ax)
    return fig


def warp_response(results: list[SimResult] | tuple[SimResult, ...], roll: bool = True) -> Figure:
    """Figs. 11–12: suspension deflection at A and D (mm) under warp, and (``roll=True``) the
    roll angle (deg) and roll rate (deg/s)."""
    panels = 4 if roll else 2
    fig = Figure(figsize=(6.4, 2.3 * panels), layout="constrained")
    axes = fig.subplots(panels, 1, sharex=True)
    channels = [
        ("deflection_A", 1e3, "deflection A (mm)", "(a) suspension deflection, front left"),
        ("deflection_D", 1e3, "deflection D (mm)", "(b) suspension deflection, rear right"),
        ("roll", np.degrees(1.0), "roll angle (deg)", "(c) roll angle"),
        ("roll_rate", np.degrees(1.0), "roll rate (deg/s)", "(d) roll velocity"),
    ][:panels]
    for ax, (channel, scale, ylabel, title) in zip(axes, channels, strict=True):
        for r in results:
            style = _STYLE.get(r.vehicle.suspension, {})
            ax.plot(r.t, scale * r[channel], label=_label(r), **style)
        ax.set(ylabel=ylabel, title=title)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=9)
    axes[-1].set_xlabel("time (s)")
    return fig


def bump_inputs(result: SimResult) -> Figure:
    """Fig. 13: the road heights under the four wheels (mm) of a run (e.g. the bump)."""
    fig = Figure(figsize=(6.4, 3.4), layout="constrained")
    ax = fig.subplots()
    for s, ls in zip("ABCD", ("-", "--", "-.", ":")):
        ax.plot(result.t, 1e3 * result[f"z_g_{s}"], ls=ls, label=f"wheel {s}")
    ax.set(xlabel="time (s)", ylabel="road height (mm)", title="road inputs")
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


def tyre_forces(results: list[SimResult] | tuple[SimResult, ...], ratio: bool = False) -> Figure:
    """Fig. 14: the dynamic tyre forces F_ti = k_t (z_gi − z_i) of the four wheels (kN), or
    with ``ratio=True`` their ratio to the static wheel load."""
    fig = Figure(figsize=(8.0, 5.6), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True).ravel()
    for ax, s, tag in zip(axes, "ABCD", "abcd"):
        for r in results:
            style = _STYLE.get(r.vehicle.suspension, {})
            y = r[f"tyre_load_ratio_{s}"] if ratio else 1e-3 * r[f"tyre_force_{s}"]
            ax.plot(r.t, y, label=_label(r), **style)
        ax.set(
            title=f"({tag}) wheel {s}",
            xlabel="time (s)",
            ylabel="F_t / static load" if ratio else "dynamic tyre force (kN)",
        )
        ax.grid(alpha=0.3)
        ax.legend()
    return fig
