"""Random-road figures: input PSDs against the ISO 8608 class lines (the paper's Fig. 15) and
RMS acceleration against speed (its Fig. 16), with the ISO 2631-1 comfort bands on weighted
values."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from kds import road as _road
from kds._typing import VehicleLike
from kds.ride import COMFORT_BANDS

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["rms_vs_speed", "road_psd", "temporal_road_psd"]

_LABELS = {"conventional": "VCS", "kds": "VKDS"}


#: Line styles and markers by suspension that stay apart where the curves overlap.
_STYLE: dict[str, dict[str, Any]] = {
    "conventional": {"color": "tab:blue", "ls": "--", "marker": "o", "mfc": "none", "ms": 7},
    "kds": {"color": "tab:red", "ls": "-", "marker": "s", "ms": 4},
}
_WHEELS = {
    "z_gA": ("A (front left)", "-"),
    "z_gB": ("B (front right)", "--"),
    "z_gC": ("C (rear left)", "-."),
    "z_gD": ("D (rear right)", ":"),
}
#: Road class → the paper's name for it (MODEL.md §6).
ROAD_NAMES = {"A": "smooth", "B": "medium-smooth", "C": "medium-rough", "D": "rough"}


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
    for col, (name, ls) in _WHEELS.items():
        ax.loglog(n[band], df[col].to_numpy()[band], lw=0.8, ls=ls, label=name)
    grid = np.geomspace(_road.BAND[0], _road.BAND[1], 50)
    for c in classes:
        ax.loglog(
            grid, _road.spectrum(c)(grid), "k--" if c == road_class.upper()[:1] else "k:", lw=0.8
        )
        ax.text(grid[0], float(_road.spectrum(c)(grid[0])), f" {c}", fontsize=9, va="bottom")
    ax.set_xlabel("spatial frequency n (cycles/m)")
    ax.set_ylabel("displacement PSD G_d (m³)")
    ax.set_title(
        f"Road inputs, class {road_class}, {speed_kmh:g} km/h (Welch) and ISO 8608 classes"
    )
    ax.legend(fontsize=9)
    return fig


def temporal_road_psd(psds: Mapping[str, pd.DataFrame], speed_kmh: float) -> Figure:
    """The paper's Fig. 15: the temporal displacement PSD (m²/Hz) of the four wheel inputs,
    one panel per road class, with the ISO 8608 line and the synthesis band marked.

    Parameters
    ----------
    psds : mapping of road class to DataFrame
        From :func:`kds.road.input_psd` with ``spatial=False`` (index f in Hz, columns
        z_gA..z_gD and ``iso``).
    speed_kmh : float
        The speed of the roads (km/h): the synthesis band n_lo..n_hi is f = v n_lo..v n_hi.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    v = speed_kmh / 3.6
    f_lo, f_hi = v * _road.BAND[0], v * _road.BAND[1]
    ncols = 2 if len(psds) > 1 else 1
    nrows = -(-len(psds) // ncols)
    fig = Figure(figsize=(9.6, 3.5 * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex=True).ravel()
    for ax, (c, df) in zip(axes, psds.items(), strict=False):
        f = df.index.to_numpy()
        keep = f > 0
        for col, (name, ls) in _WHEELS.items():
            ax.loglog(f[keep], df[col].to_numpy()[keep], lw=0.9, ls=ls, label=name)
        iso = df["iso"].to_numpy()
        ax.loglog(f[keep], iso[keep], color="k", lw=1.6, label="ISO 8608 line")
        for edge in (f_lo, f_hi):
            ax.axvline(edge, color="0.3", ls=(0, (4, 3)), lw=1.0)
        ax.axvspan(f_lo, f_hi, color="0.9", alpha=0.5, lw=0, label="synthesis band")
        # Beyond the band the synthesized road has no content: show the band's decades only.
        in_band = keep & (f >= f_lo) & (f <= f_hi)
        if in_band.any():
            ax.set_ylim(float(iso[in_band].min()) / 30.0, float(iso[in_band].max()) * 10.0)
        ax.set_title(f"class {c} ({ROAD_NAMES.get(c, c)})", fontsize=11)
        ax.grid(alpha=0.3, which="both", lw=0.4)
        ax.tick_params(labelsize=10)
    for ax in axes[len(psds) :]:
        ax.set_visible(False)
    for ax in axes[-ncols:]:
        ax.set_xlabel("frequency f (Hz)", fontsize=10)
    for ax in axes[::ncols]:
        ax.set_ylabel("PSD of z_g (m²/Hz)", fontsize=10)
    axes[0].legend(fontsize=9, loc="lower left")
    fig.suptitle(
        f"Temporal displacement PSD of the wheel inputs at {speed_kmh:g} km/h (Welch); synthesis "
        f"band {_road.BAND[0]:g}–{_road.BAND[1]:g} cycles/m = {f_lo:.2f}–{f_hi:.1f} Hz",
        fontsize=11,
    )
    return fig


def _comfort_bands(ax: Axes, sub: pd.DataFrame, top: float) -> None:
    """Shade the ISO 2631-1 bands and name each at the end of the panel (slowest or fastest
    speed) where the curves do not pass through its label."""
    slow, fast = float(sub["speed_kmh"].min()), float(sub["speed_kmh"].max())
    at = {x: sub.loc[sub["speed_kmh"] == x, "spectral"].to_numpy(dtype=float) for x in (slow, fast)}
    height = 0.07 * 1.15 * top  # about one line of 9 pt text on the panel
    for j, (lo, hi, name) in enumerate(COMFORT_BANDS):
        if lo > 1.15 * top:
            break
        ax.axhspan(lo, min(hi, 10.0), color="0.5", alpha=0.05 + 0.03 * j, lw=0)
        clear = {x: not np.any((v > lo - 0.2 * height) & (v < lo + height)) for x, v in at.items()}
        x = slow if clear[slow] or not clear[fast] else fast
        ax.text(
            x,
            lo,
            f" {name} " if x == slow else f"{name} ",
            fontsize=9,
            ha="left" if x == slow else "right",
            va="bottom",
            color="0.25",
        )


def rms_vs_speed(
    df: pd.DataFrame,
    *,
    comfort_bands: bool | None = None,
    title: str | None = None,
    weighting: str | None = None,
    difference: bool = True,
) -> Figure:
    """RMS acceleration against speed, one panel per road class (the paper's Fig. 16): the
    spectral curve of each suspension, Monte-Carlo means with their confidence intervals, and
    beneath, the VKDS's difference from the VCS in %.

    Parameters
    ----------
    df : pandas.DataFrame
        From :func:`kds.ride.rms_vs_speed`.
    comfort_bands : bool, optional
        Shade the ISO 2631-1 comfort bands (default: only for a weighted table, since the
        bands are defined for weighted acceleration).
    title : str, optional
    weighting : {None, "Wk", "Wd"}
        The table's weighting, for the axis label and the default of ``comfort_bands``.
    difference : bool
        Add the row of VKDS − VCS differences (when the table has both).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    classes = list(dict.fromkeys(df["road_class"]))
    suspensions = list(dict.fromkeys(df["suspension"]))
    pair = difference and {"conventional", "kds"} <= set(suspensions)
    ncols = min(len(classes), 4)
    # 9.6 in is the page's width at the report's 110 dpi: the 9 pt text stays 9 pt there.
    fig = Figure(figsize=(min(9.6, 2.2 * ncols + 0.8), 5.6 if pair else 3.8), layout="constrained")
    grid = fig.subplots(
        2 if pair else 1,
        ncols,
        squeeze=False,
        sharex=True,
        gridspec_kw={"height_ratios": [3, 1.2]} if pair else None,
    )
    shade = weighting is not None if comfort_bands is None else comfort_bands
    measure = f"{weighting}-weighted" if weighting else "unweighted"
    for k, c in enumerate(classes[:ncols]):
        ax = grid[0, k]
        sub = df[df["road_class"] == c]
        top = 0.0
        for susp, part in sub.groupby("suspension", sort=False):
            part = part.sort_values("speed_kmh")
            style = _STYLE.get(str(susp), {})
            label = _LABELS.get(str(susp), str(susp))
            ax.plot(part["speed_kmh"], part["spectral"], label=f"{label} spectral", **style)
            if part["mc"].notna().any():
                err = np.vstack([part["mc"] - part["ci_low"], part["ci_high"] - part["mc"]])
                ax.errorbar(
                    part["speed_kmh"] + (0.8 if susp == "kds" else -0.8),
                    part["mc"],
                    yerr=err,
                    fmt="x",
                    ms=4,
                    capsize=2,
                    lw=0.8,
                    color=style.get("color"),
                    label=f"{label} Monte Carlo 95 % CI",
                )
            top = max(top, float(np.nanmax(part[["spectral", "ci_high"]].to_numpy(dtype=float))))
        ax.set_ylim(0, 1.15 * top)
        if shade:
            _comfort_bands(ax, sub, top)
        ax.set_title(f"class {c} ({ROAD_NAMES.get(c, c)})", fontsize=10)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=9)
        if pair:
            both = sub.pivot(index="speed_kmh", columns="suspension", values="spectral")
            change = 100.0 * (both["kds"] / both["conventional"] - 1.0)
            low = grid[1, k]
            low.axhline(0.0, color="0.4", lw=0.8)
            low.plot(change.index, change.to_numpy(), "k-", marker="s", ms=4)
            bound = max(1.0, 1.3 * float(np.max(np.abs(change.to_numpy()))))
            low.set_ylim(-bound, bound)
            low.grid(alpha=0.3)
            low.tick_params(labelsize=9)
            low.set_xlabel("speed (km/h)", fontsize=10)
        else:
            ax.set_xlabel("speed (km/h)", fontsize=10)
    grid[0, 0].set_ylabel(f"RMS body acceleration,\n{measure} (m/s²)", fontsize=10)
    if pair:
        grid[1, 0].set_ylabel("VKDS − VCS (%)", fontsize=10)
    handles, labels = grid[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=4, fontsize=9, frameon=False)
    if title:
        fig.suptitle(title, fontsize=11)
    return fig
