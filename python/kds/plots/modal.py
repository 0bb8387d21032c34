"""Figures of the modal analysis: the log|W(s)| landscape (the paper's Fig. 5) and mode shapes.

Every function builds a :class:`matplotlib.figure.Figure` directly (no pyplot state), so it is
safe under the Agg backend, in threads and in tests.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, cast

import numpy as np
import numpy.typing as npt
from matplotlib.figure import Figure

from kds import _core, modal
from kds._validation import choice, integer
from kds.errors import InvalidInputError
from kds.modal import SHAPE_SYMBOLS, ModalResult

if TYPE_CHECKING:
    from mpl_toolkits.mplot3d.axes3d import Axes3D  # type: ignore[import-untyped, unused-ignore]

    from kds._typing import VehicleLike

__all__ = ["landscape", "mode_shapes"]

#: The panels :func:`landscape` can draw.
KINDS = ("both", "surface", "contour")


def landscape(
    vehicle: VehicleLike,
    band_hz: float | Sequence[float] = modal.BAND_HZ[1],
    n: int = 160,
    lines: str = "lumped",
    result: ModalResult | None = None,
    kind: str = "both",
    threads: int | None = None,
) -> Figure:
    """``log10|W(s)|``, ``W = |det(Â(s) − sI)|``, over the upper s-plane, with the roots marked.

    The values are shown relative to their smooth background (a moving average over an eighth
    of the grid) and clipped to their 1–99 % percentiles: the growth of ``|W|`` towards large
    ``|s|`` spans tens of decades and would hide the dips at the roots. The imaginary axis is
    in Hz (``Im s / 2π``).

    Parameters
    ----------
    vehicle : Vehicle
    band_hz : float or (float, float)
        The plot spans the core's landscape grid up to ``f_hi`` (see
        :func:`kds.modal.landscape`): ``Re s ∈ [−2π f_hi, 0.05 · 2π f_hi]``,
        ``Im s ∈ [0, 2π f_hi]``.
    n : int
        Grid points per side (at least 8).
    lines : {"lumped", "distributed"}
    result : ModalResult, optional
        Roots to mark (default: a certified ``det`` search of the band).
    kind : {"both", "surface", "contour"}
    threads : int, optional
        Threads of the landscape's evaluation.

    Returns
    -------
    matplotlib.figure.Figure
    """
    kind = choice("kind", kind, KINDS)
    n = integer("n", n, 8, _core.LANDSCAPE_MAX_GRID)
    band = modal.band(band_hz)
    if result is None:
        result = modal.modes(vehicle, "det", band_hz=band, lines=lines)
    land = modal.landscape(vehicle, band[1], n, lines, threads)
    RE, IM = np.meshgrid(land.re, land.im)
    # The landscape is indexed [Re, Im]; the mesh [Im, Re].
    Z = land.log_abs_det.T / math.log(10)
    Z = np.where(np.isfinite(Z), Z, np.nanmin(Z[np.isfinite(Z)]))
    roots = np.array([m.eigenvalue for m in result.modes], dtype=complex)
    r = land.radius
    # log|W| grows by tens of decades towards |s| = r and hides the dips at the roots: show it
    # relative to its smooth background (a wide moving average over the grid), clipped to the
    # percentiles where the dips are.
    relative = Z - _smooth(Z, max(2, n // 8))
    lo, hi = np.percentile(relative, [1.0, 99.0])
    shown = np.clip(relative, lo, hi)
    hz = 1.0 / (2 * math.pi)
    panels = ["surface", "contour"] if kind == "both" else [kind]
    fig = Figure(figsize=(4.8 * len(panels), 4.4), layout="constrained")
    for k, panel in enumerate(panels, start=1):
        if panel == "surface":
            ax3 = cast("Axes3D", fig.add_subplot(1, len(panels), k, projection="3d"))
            ax3.plot_surface(
                RE, IM * hz, shown, cmap="viridis", vmin=lo, vmax=hi, linewidth=0, rstride=1
            )
            # The surface's value at each root is its clipped floor: mark them there.
            ax3.scatter(
                roots.real,
                roots.imag * hz,
                np.full(roots.shape, lo),
                color="red",
                s=22,
                depthshade=False,
                label="certified roots",
            )
            ax3.set_title("(a) surface (the colour scale of (b))", fontsize=10)
            ax3.locator_params(nbins=5)
            # From the stable side (Re s > 0 behind): the dips open towards the viewer.
            ax3.view_init(elev=40, azim=-120)
            ax = ax3
        else:
            ax = fig.add_subplot(1, len(panels), k)
            cs = ax.contourf(RE, IM * hz, shown, levels=30, cmap="viridis", vmin=lo, vmax=hi)
            fig.colorbar(cs, ax=ax, label="log10|W(s)| − smooth background")
            ax.plot(roots.real, roots.imag * hz, "r+", ms=11, mew=1.8, label="certified roots")
            t = np.linspace(0, math.pi, 200)
            ax.plot(
                r * np.cos(t),
                r * np.sin(t) * hz,
                "w--",
                lw=0.9,
                label=f"band edge |s| = 2π·{band[1]:g} Hz",
            )
            ax.set_xlim(land.re[0], land.re[-1])
            ax.set_ylim(land.im[0] * hz, land.im[-1] * hz)
            ax.legend(loc="upper left", fontsize=9)
            ax.set_title("(b) contour map", fontsize=10)
        ax.tick_params(labelsize=9)
        ax.set_xlabel("Re s (1/s)", fontsize=10)
        ax.set_ylabel("Im s / 2π (Hz)", fontsize=10)
    fig.suptitle(
        f"{vehicle.suspension} vehicle, {lines} lines: log10|det(Â(s) − sI)| on a {n} × {n} grid "
        f"(relative to its smooth background)",
        fontsize=11,
    )
    return fig


def _smooth(z: npt.NDArray[np.float64], half: int) -> npt.NDArray[np.float64]:
    """A moving average of ``z`` over (2 half + 1)² points (edges: the points inside)."""
    from scipy.ndimage import uniform_filter  # type: ignore[import-untyped, unused-ignore]

    return np.asarray(uniform_filter(z, size=2 * half + 1, mode="nearest"), dtype=float)


def mode_shapes(result: ModalResult, which: Sequence[int] | None = None, ncols: int = 4) -> Figure:
    """Bar charts of the seven mechanical coordinates of each mode.

    Each shape is turned so its largest entry is real and positive; bars show the real part
    (the in-phase motion) and dots the magnitude.

    Parameters
    ----------
    result : ModalResult
    which : sequence of int, optional
        Indices of the modes to draw (default: every oscillatory mode).
    ncols : int
        Panels per row.

    Returns
    -------
    matplotlib.figure.Figure
    """
    modes = list(result.modes)
    if which is None:
        chosen = [m for m in modes if m.oscillatory]
    else:
        try:
            chosen = [modes[i] for i in which]
        except (IndexError, TypeError):
            raise InvalidInputError.of(
                "which", f"must be indices into the {len(modes)} modes, got {which!r}"
            ) from None
    if not chosen:
        raise InvalidInputError.of("which", "selects no mode to draw")
    ncols = max(1, min(ncols, len(chosen)))
    nrows = math.ceil(len(chosen) / ncols)
    fig = Figure(figsize=(2.4 * ncols, 2.3 * nrows + 0.7), layout="constrained")
    x = np.arange(len(SHAPE_SYMBOLS))
    body, wheels = "tab:blue", "tab:orange"
    for k, m in enumerate(chosen):
        ax = fig.add_subplot(nrows, ncols, k + 1)
        shape = np.asarray(m.shape)
        pivot = shape[np.argmax(np.abs(shape))]
        aligned = shape * (abs(pivot) / pivot if pivot != 0 else 1.0)
        ax.bar(x, aligned.real, color=[body] * 3 + [wheels] * 4)
        ax.plot(x, np.abs(aligned), "k.", ms=5)
        ax.axhline(0, color="k", lw=0.6)
        ax.set_xticks(x, SHAPE_SYMBOLS, fontsize=9)
        ax.tick_params(axis="y", labelsize=8)
        ax.set_ylim(-1.1, 1.1)
        ax.set_title(f"{m.label}\n{m.frequency_hz:.2f} Hz, ζ = {m.damping_ratio:.2f}", fontsize=9)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig.legend(
        handles=[
            Patch(color=body, label="body: z_s (m), pitch θ, roll φ (rad)"),
            Patch(color=wheels, label="wheels z_A..z_D (m): A, B front, C, D rear; A, C left"),
            Line2D([], [], color="k", marker=".", ls="none", label="|entry| (magnitude)"),
        ],
        loc="outside lower center",
        ncols=3,
        fontsize=8,
        frameon=False,
    )
    fig.suptitle(
        f"{result.suspension} vehicle, mode shapes ({result.method}): real part of each entry "
        "(bars), shape turned so its largest entry is +1",
        fontsize=10,
    )
    return fig
