"""Figures of the modal analysis: the log|W(s)| landscape (the paper's Fig. 5) and mode shapes.

Every function builds a :class:`matplotlib.figure.Figure` directly (no pyplot state), so it is
safe under the Agg backend, in threads and in tests.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, cast

import numpy as np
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
    panels = ["surface", "contour"] if kind == "both" else [kind]
    fig = Figure(figsize=(6.0 * len(panels), 5.0), layout="constrained")
    for k, panel in enumerate(panels, start=1):
        if panel == "surface":
            ax3 = cast("Axes3D", fig.add_subplot(1, len(panels), k, projection="3d"))
            ax3.plot_surface(RE, IM, Z, cmap="viridis", linewidth=0, antialiased=False)
            z_roots = (
                modal.log_abs_det(vehicle, roots, lines) / math.log(10)
                if roots.size
                else roots.real
            )
            z_roots = np.where(np.isfinite(z_roots), z_roots, Z.min())
            ax3.scatter(roots.real, roots.imag, z_roots, color="red", s=18, depthshade=False)
            ax3.set_zlabel("log10 |W(s)|")
            ax = ax3
        else:
            ax = fig.add_subplot(1, len(panels), k)
            cs = ax.contourf(RE, IM, Z, levels=40, cmap="viridis")
            fig.colorbar(cs, ax=ax, label="log10 |W(s)|")
            ax.plot(roots.real, roots.imag, "r+", ms=10, mew=1.5, label="roots")
            t = np.linspace(0, math.pi, 200)
            ax.plot(r * np.cos(t), r * np.sin(t), "w--", lw=0.8, label=f"|s| = 2π·{band[1]:g} Hz")
            ax.set_xlim(land.re[0], land.re[-1])
            ax.set_ylim(land.im[0], land.im[-1])
            ax.legend(loc="lower left", fontsize=8)
        ax.set_xlabel("Re s (1/s)")
        ax.set_ylabel("Im s (rad/s)")
    fig.suptitle(f"{vehicle.suspension} vehicle, {lines} lines: log|det(Â(s) − sI)|")
    return fig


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
    fig = Figure(figsize=(3.2 * ncols, 2.6 * nrows), layout="constrained")
    x = np.arange(len(SHAPE_SYMBOLS))
    for k, m in enumerate(chosen):
        ax = fig.add_subplot(nrows, ncols, k + 1)
        shape = np.asarray(m.shape)
        pivot = shape[np.argmax(np.abs(shape))]
        aligned = shape * (abs(pivot) / pivot if pivot != 0 else 1.0)
        ax.bar(x, aligned.real, color=["C0"] * 3 + ["C1"] * 4)
        ax.plot(x, np.abs(aligned), "k.", ms=5)
        ax.axhline(0, color="k", lw=0.6)
        ax.set_xticks(x, SHAPE_SYMBOLS)
        ax.set_ylim(-1.1, 1.1)
        ax.set_title(f"{m.label}: {m.frequency_hz:.2f} Hz, ζ = {m.damping_ratio:.2f}", fontsize=9)
    fig.suptitle(f"{result.suspension} vehicle, mode shapes ({result.method})")
    return fig
