"""Random-road figures: input PSDs against the ISO 8608 class lines (the paper's Fig. 15) and
RMS acceleration against speed with the ISO 2631-1 comfort bands (its Fig. 16)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from kds import road as _road
from kds._typing import VehicleLike
from kds.ride import COMFORT_BANDS

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

__all__ = ["rms_vs_speed", "road_psd"]

_COLORS = {"conventional": "tab:blue", "kds": "tab:red"}
_LABELS = {"conventional": "VCS", "kds": "VKDS"}


def road_psd(
    vehicle: VehicleLike | float,
    road_class: str = "C",
    speed_kmh: float = 72.0,
    *,
    duration_s: float = 60.0,
    dt_s: float = 0.005,
    seed: int = 0,
    classes: str = "ABCDEFGH",
    nperseg: int | None = None,
) -> Figure:
    """Welch PSD of the four wheel inputs (spatial, m³) over the ISO 8608 class lines.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    df = _road.input_psd(
        vehicle, road_class, speed_kmh, duration_s=duration_s, dt_s=dt_s, seed=seed, nperseg=nperseg
    )
    fig = Figure(figsize=(7, 5), layout="constrained")
    ax = fig.add_subplot()
    n = df.index.to_numpy()
    band = (n >= _road.BAND[0]) & (n <= _road.BAND[1])
    for col, name in zip(
        ["z_gA", "z_gB", "z_gC", "z_gD"],
        ["A (front left)", "B (front right)", "C (rear left)", "D (rear right)"],
        strict=True,
    ):
        ax.loglog(n[band], df[col].to_numpy()[band], lw=0.8, label=name)
    grid = np.geomspace(_road.BAND[0], _road.BAND[1], 50)
    for c in classes:
        ax.loglog(
            grid, _road.spectrum(c)(grid), "k--" if c == road_class.upper()[:1] else "k:", lw=0.8
        )
        ax.text(grid[0], float(_road.spectrum(c)(grid[0])), f" {c}", fontsize=8, va="bottom")
    ax.set_xlabel("spatial frequency n (cycles/m)")
    ax.set_ylabel("displacement PSD G_d (m³)")
    ax.set_title(
        f"Road inputs, class {road_class}, {speed_kmh:g} km/h (Welch) and ISO 8608 classes"
    )
    ax.legend(fontsize=8)
    return fig


def rms_vs_speed(
    df: pd.DataFrame, *, comfort_bands: bool | None = None, title: str | None = None
) -> Figure:
    """RMS acceleration against speed, one panel per road class: the spectral curve of each
    suspension, Monte-Carlo means with their confidence intervals as error bars, and (for a
    weighted table, or when asked) the ISO 2631-1 comfort bands.

    Parameters
    ----------
    df : pandas.DataFrame
        From :func:`kds.ride.rms_vs_speed`.
    comfort_bands : bool, optional
        Shade the ISO 2631-1 bands (default: yes).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    classes = list(dict.fromkeys(df["road_class"]))
    fig = Figure(figsize=(4 * len(classes), 4), layout="constrained")
    axes = fig.subplots(1, len(classes), squeeze=False)[0]
    shade = True if comfort_bands is None else comfort_bands
    for ax, c in zip(axes, classes, strict=False):
        sub = df[df["road_class"] == c]
        top = 0.0
        for susp, part in sub.groupby("suspension", sort=False):
            part = part.sort_values("speed_kmh")
            color = _COLORS.get(susp, None)
            label = _LABELS.get(susp, susp)
            ax.plot(
                part["speed_kmh"], part["spectral"], "-", color=color, label=f"{label} spectral"
            )
            if part["mc"].notna().any():
                err = np.vstack([part["mc"] - part["ci_low"], part["ci_high"] - part["mc"]])
                ax.errorbar(
                    part["speed_kmh"],
                    part["mc"],
                    yerr=err,
                    fmt="o",
                    ms=4,
                    capsize=3,
                    color=color,
                    label=f"{label} Monte Carlo",
                )
            top = max(top, float(np.nanmax(part[["spectral", "ci_high"]].to_numpy(dtype=float))))
        if shade:
            for k, (lo, hi, name) in enumerate(COMFORT_BANDS):
                if lo > 1.2 * top:
                    break
                ax.axhspan(lo, min(hi, 10.0), color="0.5", alpha=0.06 + 0.03 * k, lw=0)
                ax.text(
                    float(sub["speed_kmh"].min()),
                    lo,
                    f" {name}",
                    fontsize=6,
                    va="bottom",
                    color="0.3",
                )
        ax.set_ylim(0, 1.15 * top)
        ax.set_title(f"class {c}")
        ax.set_xlabel("speed (km/h)")
        ax.set_ylabel("RMS acceleration (m/s²)")
    axes[0].legend(fontsize=7)
    if title:
        fig.suptitle(title)
    return fig
