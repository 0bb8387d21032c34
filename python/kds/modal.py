"""Modal analysis of the linear model (MODEL.md §4).

Three ways to the modes of a vehicle:

``method="eig"``
    Eigenvalues and eigenvectors of the linear ``A`` (32×32 VKDS, 14×14 VCS), from faer in Rust
    (after diagonal balancing). Exact for lumped lines; every mode, at every frequency.
``method="det"``
    The paper's frequency-domain form: the roots of ``det(sI − Â(s))`` (the 26×26 matrix with the
    line and accumulator states eliminated into the chamber admittance ``Y(s)``). Seeds from the
    lumped eigenvalues and from minima of ``log|F|`` on a grid, where ``F = det · u²`` is
    ``det(sI − Â(s))`` with the poles of ``Y(s)`` multiplied out (entire; for lumped lines the
    characteristic polynomial of ``A``, so a root on a pole of ``Y`` — the lossless line's
    ``s = 0`` — is found too), Newton polish with Jacobi's formula, and an argument-principle
    certificate: each root's multiplicity is the winding of ``F`` on a small circle around it
    (double roots at 0 for zero springs, clusters of the two circuits' roots), and the winding
    number of ``det`` on the band's circle(s) ``|s| = 2π f`` (zeros minus poles) plus the poles
    of ``Y(s)`` inside must equal the number of roots found, with multiplicity. A circle that
    meets a root moves off it (outward at ``f_hi``, inward at ``f_lo``: the band's edges are
    inclusive; ``info["radii"]`` are the circles used). If the count still differs after finer
    landscapes: :class:`kds.errors.ConvergenceError`, naming the sub-band where roots are
    missing. Works with ``lines="distributed"`` (transmission lines, transcendental ``Y(s)``)
    as well. For lumped lines the roots are the eigenvalues of ``A`` in the band.
``method="paper"``
    Nelder–Mead (:func:`scipy.optimize.minimize`) on ``log|W(s)|``, ``W = |det(Â(s) − sI)|``,
    started from the grid minima, as the paper did with MATLAB's ``fminsearch``; the roots it
    does not reach are listed in :attr:`ModalResult.missed` (compared against ``det``). Its modes
    carry the Nelder–Mead eigenvalue with the shape and label of the matching certified root.

Distributed lines: each line chamber → accumulator is a uniform transmission line (MODEL.md §4)
with the damper valve ``R_v`` lumped at its chamber end, i.e. the transmission matrix
``[[1, R_v], [0, 1]] · [[cosh Γ, Z_c sinh Γ], [sinh Γ/Z_c, cosh Γ]]``; the two lines of a circuit
meet at the accumulator node (admittance ``C_a s``). Its ``Y(s)`` has infinitely many poles (the
zeros of ``b (2a + b C_a s)``, ``[a b; c d]`` the line's transmission matrix); the certificate
counts those inside the band by the winding number of that entire function. The lumped model
leaves out the line's own fluid compliance ``A_p l_p / E`` (2.4 × a chamber's on the preset), so
the two differ for 3 m lines and agree as ``l_p`` shrinks.

A "band" is a natural-frequency range: the roots with ``f_lo ≤ |s|/2π ≤ f_hi`` (the disk or
annulus of the s-plane, which is what the certificate's contour encloses).

Labels (:data:`LABELS`, meanings in :data:`MEANINGS`): a real root is ``leakage`` when fluid
crosses the pistons from one circuit to the other (the accumulator pressures move against each
other, the slow equalisation through the leakage resistance ``H``), else ``non-oscillatory``
(the root at exactly 0, fluid-volume conservation, among them); a pair whose stored energy is
mostly in the bars and the fluid is ``bar`` or ``hydraulic``, whichever holds more; otherwise body
modes (body kinetic energy ≥ wheels') are ``bounce``, ``pitch`` or ``roll`` by the shares of
``m_s|ż_s|², I_θ|θ̇|², I_φ|φ̇|²`` (the inertias act as the lever arms), and wheel modes by the
sign patterns on [A, B, C, D] they project on. Within each group the labels are one-to-one:
among the modes of a result they go to the modes whose shapes fit them best in total, so a
design sweep never names two modes ``hop-left-right`` and none ``hop-warp``. A real root reads
best as its time constant ``τ = −1/Re λ`` (:attr:`Mode.time_constant_s`, ``inf`` at 0), which
:meth:`ModalResult.to_frame` and :func:`describe` show instead of ``f`` and ``ζ``.
"""

from __future__ import annotations

import json
import math
import numbers
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import numpy.typing as npt

from kds import _core
from kds._validation import choice, finite, integer, vector
from kds._validation import threads as _threads
from kds.errors import InvalidInputError

if TYPE_CHECKING:
    import pandas as pd

    from kds._typing import VehicleLike

__all__ = [
    "Mode",
    "SearchResult",
    "ModalResult",
    "Landscape",
    "LABELS",
    "SHAPE_DOFS",
    "SHAPE_SYMBOLS",
    "ENERGY_SHARES",
    "METHODS",
    "LINES",
    "GRID",
    "BAND_HZ",
    "modes",
    "band",
    "landscape",
    "log_abs_det",
    "dlog_det",
    "lumped_poles",
    "a_hat",
    "format_complex",
    "describe",
    "format_time_constant",
    "MEANINGS",
]

_F64 = npt.NDArray[np.float64]
_C128 = npt.NDArray[np.complex128]

#: One mode (the core's class): ``eigenvalue`` (1/s, ``Im λ ≥ 0``, exactly 0 for the
#: fluid-volume root), ``frequency_hz``, ``damping_ratio`` (always finite: 1 for λ = 0, as for
#: every decaying real root), ``shape`` (complex, on :data:`SHAPE_DOFS`, 1 at the
#: largest-magnitude entry), ``label`` (one of :data:`LABELS`),
#: ``energy`` (shares of the stored energy by :data:`ENERGY_SHARES` name, sum 1),
#: ``oscillatory`` and ``time_constant_s`` (−1/Re λ: a real root's 1/e time, inf for λ = 0).
#: It pickles; ``Mode(eigenvalue, shape, label, energy)`` rebuilds one.
Mode = _core.Mode
#: The certified search's raw result (the core's class): ``modes``, ``roots``, ``winding``,
#: ``poles``, ``radii`` (rad/s) and ``newton_iterations``.
SearchResult = _core.SearchResult

#: Every label a mode can get.
LABELS: tuple[str, ...] = tuple(_core.MODE_LABELS)
#: What each label means, as the report and :func:`describe` say it.
MEANINGS: dict[str, str] = {
    "bounce": "body bounce",
    "pitch": "body pitch",
    "roll": "body roll",
    "hop-sync": "wheel hop, all four in phase",
    "hop-front-rear": "wheel hop, front against rear",
    "hop-left-right": "wheel hop, left against right",
    "hop-warp": "wheel hop, diagonals against each other (warp)",
    "bar": "half-bar mode: the energy is in the bars' torsion and inertia",
    "hydraulic": "hydraulic mode: the energy is in the fluid and the gas",
    "leakage": "pressure equalisation of the two circuits through the cross-piston leakage",
    "non-oscillatory": "a real root: a relaxation without oscillation",
}
if set(MEANINGS) != set(LABELS):  # pragma: no cover - the core and this table must agree
    raise ImportError(f"kds.modal.MEANINGS does not cover the core's labels {LABELS}")
#: The coordinates of a mode shape (m, rad, rad, m, m, m, m).
SHAPE_DOFS: tuple[str, ...] = tuple(_core.SHAPE_DOFS)
#: The same coordinates as the paper's Table 1 prints them (rows of :meth:`ModalResult.to_frame`).
SHAPE_SYMBOLS: tuple[str, ...] = tuple(_core.SHAPE_SYMBOLS)
#: The parts of a mode's stored energy (the keys of :attr:`Mode.energy`): ``body`` (body kinetic
#: and suspension springs), ``wheels`` (wheel kinetic and tyres), ``bars`` (bar kinetic and
#: torsion), ``fluid`` (chambers, accumulator gas and line inertia).
ENERGY_SHARES: tuple[str, ...] = tuple(_core.ENERGY_SHARES)
#: The methods of :func:`modes` (``paper`` runs here, in SciPy; the others in the core).
METHODS: tuple[str, ...] = ("eig", "det", "paper")
#: The line models of the core.
LINES: tuple[str, ...] = tuple(_core.LINE_MODELS)
#: Points per side of the ``log|det|`` landscape that seeds the search, by default.
GRID: int = _core.SEARCH_GRID
#: The band searched by ``det`` and ``paper`` when none is given (Hz).
BAND_HZ: tuple[float, float] = _core.SEARCH_BAND_HZ


@dataclass(frozen=True, eq=False)
class ModalResult:
    """The modes of one vehicle by one method.

    Attributes
    ----------
    modes : tuple of Mode
        Sorted by natural frequency.
    method : str
        One of :data:`METHODS`.
    lines : str
        One of :data:`LINES`.
    band_hz : tuple of float or None
        The natural-frequency band searched (None: every eigenvalue, ``method="eig"``).
    suspension : str
        ``"kds"`` or ``"conventional"``.
    roots : ndarray of complex
        Every root in the band, both members of each pair (``det``/``paper``; ``eig``: every
        eigenvalue kept).
    winding, poles : int or None
        The certificate (``det``): winding number of ``det(sI − Â(s))`` on the band contour
        (zeros minus poles) and the number of poles of ``Y(s)`` inside; their sum is the root count.
    missed : tuple of complex
        ``method="paper"``: the certified roots (upper half-plane) Nelder–Mead did not reach.
    info : dict
        ``det``: contour ``radii`` (rad/s) and ``newton_iterations``; ``paper``: ``starts``,
        ``spurious`` minima and ``max_error`` against the certified roots.
    """

    modes: tuple[Mode, ...]
    method: str
    lines: str
    band_hz: tuple[float, float] | None
    suspension: str
    roots: _C128
    winding: int | None = None
    poles: int | None = None
    missed: tuple[complex, ...] = ()
    info: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.modes)

    def __iter__(self) -> Iterator[Mode]:
        return iter(self.modes)

    def __getitem__(self, i: int) -> Mode:
        return self.modes[i]

    @property
    def eigenvalues(self) -> _C128:
        """λ of every mode (upper half-plane), 1/s."""
        return np.array([m.eigenvalue for m in self.modes], dtype=complex)

    @property
    def frequencies_hz(self) -> _F64:
        """Natural frequency of every mode (Hz)."""
        return np.array([m.frequency_hz for m in self.modes])

    @property
    def labels(self) -> list[str]:
        """The label of every mode."""
        return [m.label for m in self.modes]

    def by_label(self, label: str) -> list[Mode]:
        """The modes with ``label`` (one of :data:`LABELS`)."""
        label = choice("label", label, LABELS)
        return [m for m in self.modes if m.label == label]

    def _column_names(self) -> list[str]:
        seen: dict[str, int] = {}
        names = []
        for m in self.modes:
            seen[m.label] = seen.get(m.label, 0) + 1
            names.append(m.label if seen[m.label] == 1 else f"{m.label} {seen[m.label]}")
        return names

    def to_frame(self, numeric: bool = False, digits: int = 2) -> pd.DataFrame:
        """A table laid out like the paper's Table 1: one column per mode, rows ``f (Hz)``,
        ``ζ``, ``τ (s)`` and the seven shape entries (:data:`SHAPE_SYMBOLS`).

        A real root has no frequency or damping ratio to speak of: it prints its time constant
        ``τ = −1/Re λ`` (``∞`` for λ = 0) and "—" for ``f`` and ``ζ``; a pair prints "—" for
        ``τ``.

        Parameters
        ----------
        numeric : bool
            Keep numbers (complex shapes; ``τ`` of every mode, the envelope's for a pair)
            instead of the paper's printed form ``0.56 − 0.21i``.
        digits : int
            Decimals of the shape entries when printing.

        Returns
        -------
        pandas.DataFrame
        """
        import pandas as pd

        rows = ["f (Hz)", "ζ", "τ (s)", *SHAPE_SYMBOLS]
        data = {}
        for name, m in zip(self._column_names(), self.modes, strict=True):
            if numeric:
                col: list[Any] = [m.frequency_hz, m.damping_ratio, m.time_constant_s, *m.shape]
            else:
                shape = [format_complex(c, digits) for c in m.shape]
                if m.oscillatory:
                    col = [f"{m.frequency_hz:.3f}", f"{m.damping_ratio:.3f}", "—", *shape]
                else:
                    col = ["—", "—", format_time_constant(m.time_constant_s), *shape]
            data[name] = col
        return pd.DataFrame(data, index=pd.Index(rows, name="mode"))

    def to_records(self) -> list[dict[str, Any]]:
        """One JSON-ready dict per mode (complex numbers as ``[re, im]``)."""
        out = []
        for m in self.modes:
            out.append(
                {
                    "label": m.label,
                    "oscillatory": m.oscillatory,
                    "eigenvalue": [m.eigenvalue.real, m.eigenvalue.imag],
                    "frequency_hz": m.frequency_hz,
                    "damping_ratio": m.damping_ratio,
                    # JSON has no infinity: the never-decaying root at 0 has none.
                    "time_constant_s": (
                        m.time_constant_s if math.isfinite(m.time_constant_s) else None
                    ),
                    "shape": {
                        d: [c.real, c.imag] for d, c in zip(SHAPE_DOFS, m.shape, strict=True)
                    },
                    "energy": m.energy,
                }
            )
        return out

    def to_json(self) -> str:
        """The result as JSON: method, band, certificate, missed roots and the modes."""
        doc = {
            "suspension": self.suspension,
            "method": self.method,
            "lines": self.lines,
            "band_hz": self.band_hz,
            "winding": self.winding,
            "poles": self.poles,
            "missed": [[z.real, z.imag] for z in self.missed],
            "modes": self.to_records(),
        }
        return json.dumps(doc, indent=2)


class Landscape(NamedTuple):
    """``log|det(sI − Â(s))|`` on the core's grid over the upper s-plane: ``Re s`` from
    ``−r`` to ``0.05 r``, ``Im s`` from 0 to ``r``, ``r = 2π f_hi``.

    Attributes
    ----------
    re : ndarray of float, shape (n,)
        ``Re s`` of the rows (1/s).
    im : ndarray of float, shape (n,)
        ``Im s`` of the columns (rad/s).
    log_abs_det : ndarray of float, shape (n, n)
        ``log|det|`` at ``re[i] + 1j * im[j]`` (``−inf`` at an exact root).
    """

    re: _F64
    im: _F64
    log_abs_det: _F64

    @property
    def radius(self) -> float:
        """``r = 2π f_hi`` (rad/s), the top of the ``Im s`` axis."""
        return float(self.im[-1])


def format_time_constant(seconds: float) -> str:
    """A time constant as the reader wants it: ``∞``, ``237 s (4.0 min)``, ``0.013 s``."""
    if math.isinf(seconds):
        return "∞"
    if seconds >= 60.0:
        return f"{seconds:.0f} s ({seconds / 60.0:.1f} min)"
    return f"{seconds:.3g} s"


def describe(mode: Mode) -> str:
    """What a mode is, in words: the frequency and damping of a pair, the time constant and
    meaning of a real root (``leakage: τ = 237 s (4.0 min), pressure equalisation ...``)."""
    if mode.oscillatory:
        return (
            f"{mode.label}: {mode.frequency_hz:.3f} Hz, ζ = {mode.damping_ratio:.3f} "
            f"({MEANINGS[mode.label]})"
        )
    if mode.eigenvalue == 0:
        meaning = "the neutral root: the fluid volume is conserved, so it never decays"
    else:
        meaning = MEANINGS[mode.label]
    return f"{mode.label}: τ = {format_time_constant(mode.time_constant_s)}, {meaning}"


def format_complex(z: complex, digits: int = 2) -> str:
    """``0.56 − 0.21i`` (the paper's form; a real number prints without the imaginary part)."""
    re, im = round(z.real, digits), round(z.imag, digits)
    re = 0.0 if re == 0 else re  # no "-0.00"
    if im == 0:
        return f"{re:.{digits}f}"
    sign = "−" if im < 0 else "+"
    return f"{re:.{digits}f} {sign} {abs(im):.{digits}f}i"


# ---- inputs ---------------------------------------------------------------------------------


def band(band_hz: float | Sequence[float]) -> tuple[float, float]:
    """A natural-frequency band ``f_hi`` or ``(f_lo, f_hi)`` (Hz) as ``(f_lo, f_hi)``.

    Raises
    ------
    InvalidInputError
        Not one or two finite numbers with ``0 <= f_lo < f_hi``.
    """
    if isinstance(band_hz, numbers.Real):
        lo, hi = 0.0, finite("band_hz", band_hz, "Hz")
    else:
        values = list(band_hz) if isinstance(band_hz, Iterable) else []
        if len(values) != 2 or isinstance(band_hz, (str, bytes)):
            raise InvalidInputError.of(
                "band_hz", f"must be f_hi or (f_lo, f_hi) in Hz, got {band_hz!r}"
            )
        lo, hi = (finite("band_hz", v, "Hz") for v in values)
    if lo < 0 or hi <= lo:
        raise InvalidInputError.of(
            "band_hz", f"must be finite with 0 <= f_lo < f_hi (Hz), got ({lo}, {hi})"
        )
    return (lo, hi)


def _lines(lines: str) -> str:
    return choice("lines", lines, LINES)


def _points(s: npt.ArrayLike) -> tuple[_C128, tuple[int, ...]]:
    """Points of the s-plane as a flat, finite complex array, and the shape to give back."""
    return vector("s", np.ravel(s), dtype=np.complex128), np.shape(s)


# ---- public functions -----------------------------------------------------------------------


def log_abs_det(
    vehicle: VehicleLike, s: npt.ArrayLike, lines: str = "lumped", threads: int | None = None
) -> _F64:
    """``log|det(sI − Â(s))|`` of the 26×26 matrix (14×14 ``sI − A`` for the VCS).

    Evaluated in Rust, in a pool of ``threads`` threads with the GIL released.

    Parameters
    ----------
    vehicle : Vehicle
    s : complex array_like, any shape
        Points of the s-plane (1/s).
    lines : {"lumped", "distributed"}
    threads : int, optional
        Threads of the call (default: ``RAYON_NUM_THREADS``, else every core).

    Returns
    -------
    ndarray of float, the shape of ``s``
        ``−inf`` where the matrix is exactly singular.
    """
    flat, shape = _points(s)
    out = _core.modal_log_abs_det(vehicle.core, flat, _lines(lines), _threads(threads))
    return np.asarray(out).reshape(shape)


def dlog_det(
    vehicle: VehicleLike, s: npt.ArrayLike, lines: str = "lumped", threads: int | None = None
) -> _C128:
    """``d/ds log det(sI − Â(s)) = tr(T⁻¹ T′)`` (Jacobi's formula), the shape of ``s``.

    Parameters and threads as :func:`log_abs_det`.
    """
    flat, shape = _points(s)
    out = _core.modal_dlog_det(vehicle.core, flat, _lines(lines), _threads(threads))
    return np.asarray(out).reshape(shape)


def landscape(
    vehicle: VehicleLike,
    band_hz: float | Sequence[float] = BAND_HZ[1],
    n: int = GRID,
    lines: str = "lumped",
    threads: int | None = None,
) -> Landscape:
    """``log|det(sI − Â(s))|`` on the core's ``n × n`` grid up to the band's ``f_hi``: the
    landscape whose minima seed the search (and the paper's Fig. 5).

    Parameters
    ----------
    vehicle : Vehicle
    band_hz : float or (float, float)
        The band; its top ``f_hi`` sets the grid's radius ``2π f_hi``.
    n : int
        Points per side (2 to ``LANDSCAPE_MAX_GRID``).
    lines : {"lumped", "distributed"}
    threads : int, optional
        Threads of the call (default: ``RAYON_NUM_THREADS``, else every core).

    Returns
    -------
    Landscape
    """
    f_hi = band(band_hz)[1]
    n = integer("n", n, 2, _core.LANDSCAPE_MAX_GRID)
    re, im, values = _core.modal_landscape(vehicle.core, f_hi, n, _lines(lines), _threads(threads))
    return Landscape(np.asarray(re), np.asarray(im), np.asarray(values))


def a_hat(vehicle: VehicleLike, s: complex, lines: str = "lumped") -> _C128:
    """The paper's ``Â(s)`` from the core: 26×26 for the VKDS (the linear ``A`` without the
    line flows and accumulator pressures, whose effect is the chamber admittance ``Y(s)`` of
    ``lines``), the 14×14 ``A`` for the VCS.

    Parameters
    ----------
    vehicle : Vehicle
    s : complex
        A point of the s-plane (1/s).
    lines : {"lumped", "distributed"}

    Returns
    -------
    ndarray of complex, shape (n, n)
    """
    return np.asarray(_core.modal_a_hat(vehicle.core, s, _lines(lines)))


def lumped_poles(vehicle: VehicleLike) -> _C128:
    """Poles of ``det(sI − Â(s))`` for lumped lines: per circuit ``L s + R = 0`` (``y_p = ∞``)
    and ``C_a s (L s + R) + 2 = 0`` (``2 y_p + y_a = 0``), each once per circuit (6 in all; none
    for the VCS)."""
    return np.asarray(_core.modal_lumped_poles(vehicle.core))


def _both_members(upper: Sequence[complex]) -> _C128:
    """Roots of upper-half-plane modes with the conjugate of each pair added, sorted by |λ|."""
    roots = list(upper) + [z.conjugate() for z in upper if z.imag > 0]
    return np.array(sorted(roots, key=abs), dtype=complex)


def modes(
    vehicle: VehicleLike,
    method: str = "eig",
    band_hz: float | Sequence[float] | None = None,
    lines: str = "lumped",
    grid: int = GRID,
    threads: int | None = None,
) -> ModalResult:
    """The modes of ``vehicle``; see the module docstring for the methods.

    Parameters
    ----------
    vehicle : Vehicle
    method : {"eig", "det", "paper"}
    band_hz : float or (float, float), optional
        Natural-frequency band (Hz): ``f_hi`` or ``(f_lo, f_hi)``. Default: every eigenvalue
        for ``eig``, :data:`BAND_HZ` for ``det`` and ``paper``.
    lines : {"lumped", "distributed"}
        Line model (``det`` and ``paper``; ``eig`` is the lumped 32-state model).
    grid : int
        Points per side of the ``log|det|`` landscape that seeds the search.
    threads : int, optional
        Threads of the ``paper`` method's landscape (the ``det`` search runs on one thread).

    Returns
    -------
    ModalResult

    Raises
    ------
    InvalidInputError
        Unknown method or lines, a bad band or grid.
    ConvergenceError
        ``det``: the argument principle counts a different number of roots than were found
        (the message names the sub-band; a larger ``grid``, another band or lumped lines may
        certify it).
    """
    method = choice("method", method, METHODS)
    lines = _lines(lines)
    threads = _threads(threads)
    if method == "eig":
        if lines != "lumped":
            raise InvalidInputError.of(
                "lines", "'distributed' has no state-space form; use method='det' or 'paper'"
            )
        chosen = None if band_hz is None else band(band_hz)
        found = list(_core.modal_eig(vehicle.core))
        if chosen is not None:
            found = [m for m in found if chosen[0] <= m.frequency_hz <= chosen[1]]
        return ModalResult(
            modes=tuple(found),
            method="eig",
            lines=lines,
            band_hz=chosen,
            suspension=vehicle.suspension,
            roots=_both_members([m.eigenvalue for m in found]),
        )
    searched = BAND_HZ if band_hz is None else band(band_hz)
    grid = integer("grid", grid, _core.SEARCH_MIN_GRID)
    res = _core.modal_search(vehicle.core, searched[0], searched[1], lines, grid)
    det = ModalResult(
        modes=tuple(res.modes),
        method="det",
        lines=lines,
        band_hz=searched,
        suspension=vehicle.suspension,
        roots=np.asarray(res.roots),
        winding=res.winding,
        poles=res.poles,
        info={"radii": res.radii, "newton_iterations": res.newton_iterations},
    )
    if method == "det":
        return det
    return _paper(vehicle, det, searched, lines, grid, threads)


def _nelder_mead_roots(
    vehicle: VehicleLike, land: Landscape, band_hz: tuple[float, float], lines: str
) -> tuple[list[complex], int]:
    """Nelder–Mead on log|W(s)| from every interior minimum of the landscape (as the paper's
    ``fminsearch``): the distinct minima it reaches in the band, and the number of starts."""
    from scipy.optimize import minimize  # type: ignore[import-untyped, unused-ignore]

    W = land.log_abs_det
    S = land.re[:, None] + 1j * land.im[None, :]
    n = len(land.re)
    starts = [
        S[i, j]
        for i in range(1, n - 1)
        for j in range(1, n - 1)
        if W[i, j] <= W[i - 1 : i + 2, j - 1 : j + 2].min()
    ]
    scale = land.radius
    core = vehicle.core

    def objective(x: _F64) -> float:
        # The core directly, one point on the calling thread: thousands of calls.
        point = np.array([complex(x[0], x[1]) * scale])
        value = float(_core.modal_log_abs_det(core, point, lines, 1)[0])
        # −inf at an exact root (the best value), +inf at a pole of Y (the worst).
        return value if math.isfinite(value) else math.copysign(1e300, value)

    lo, hi = 2 * math.pi * band_hz[0], 2 * math.pi * band_hz[1]
    found: list[complex] = []
    for s0 in starts:
        x0 = np.array([s0.real, s0.imag]) / scale
        opt = minimize(
            objective,
            x0,
            method="Nelder-Mead",
            options={"xatol": 1e-10, "fatol": 1e-10, "maxiter": 2000},
        )
        z = complex(opt.x[0], opt.x[1]) * scale
        if abs(z.imag) < 1e-6 * scale:
            z = complex(z.real, 0.0)
        if z.imag >= 0 and lo <= abs(z) <= hi and not any(abs(z - f) < 1e-6 * scale for f in found):
            found.append(z)
    return found, len(starts)


def _paper(
    vehicle: VehicleLike,
    det: ModalResult,
    band_hz: tuple[float, float],
    lines: str,
    grid: int,
    threads: int | None,
) -> ModalResult:
    """Nelder–Mead from the grid minima of log|W(s)|, compared with the certified roots."""
    land = landscape(vehicle, band_hz[1], grid, lines, threads)
    found, starts = _nelder_mead_roots(vehicle, land, band_hz, lines)
    tol = 1e-4 * land.radius
    upper = [m.eigenvalue for m in det.modes]
    missed = tuple(z for z in upper if not any(abs(z - f) < tol for f in found))
    matched = [m for m in det.modes if m.eigenvalue not in missed]
    spurious = [f for f in found if not any(abs(f - z) < tol for z in upper)]
    modes_found = [
        m.with_eigenvalue(min(found, key=lambda f: abs(f - m.eigenvalue))) for m in matched
    ]
    return ModalResult(
        modes=tuple(modes_found),
        method="paper",
        lines=lines,
        band_hz=band_hz,
        suspension=vehicle.suspension,
        roots=_both_members([m.eigenvalue for m in modes_found]),
        missed=missed,
        info={
            "starts": starts,
            "spurious": spurious,
            "max_error": max(
                (
                    abs(a.eigenvalue - b.eigenvalue) / max(abs(b.eigenvalue), 1.0)
                    for a, b in zip(modes_found, matched, strict=True)
                ),
                default=0.0,
            ),
        },
    )
