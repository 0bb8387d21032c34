"""Modal analysis of the linear model (MODEL.md §4).

Three ways to the modes of a vehicle:

``method="eig"``
    Eigenvalues and eigenvectors of the linear ``A`` (32×32 VKDS, 14×14 VCS), from faer in Rust
    (after diagonal balancing). Exact for lumped lines; every mode, at every frequency.
``method="det"``
    The paper's frequency-domain form: the roots of ``det(sI − Â(s))`` (the 26×26 matrix with the
    line and accumulator states eliminated into the chamber admittance ``Y(s)``). Seeds from the
    lumped eigenvalues and from minima of ``log|det|`` on a grid, Newton polish with Jacobi's
    formula, and an argument-principle certificate: the winding number of ``det`` on the band's
    circle(s) ``|s| = 2π f`` (zeros minus poles) plus the poles of ``Y(s)`` inside must equal the
    number of roots found, else :class:`kds.errors.ConvergenceError`. Works with
    ``lines="distributed"`` (transmission lines, transcendental ``Y(s)``) as well.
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

Labels (:data:`LABELS`): real roots are ``non-oscillatory`` (the root at exactly 0, fluid volume
conservation, among them); a mode whose stored energy is mostly in the bars and the fluid is
``hydraulic``; otherwise body modes (body kinetic energy ≥ wheels') are ``bounce``, ``pitch`` or
``roll`` by the largest of ``m_s|ż_s|², I_θ|θ̇|², I_φ|φ̇|²`` (the inertias act as the lever arms),
and wheel modes take the sign pattern on [A, B, C, D] they project on most.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from kds import _core
from kds.errors import InvalidInputError

if TYPE_CHECKING:
    import pandas as pd

    from kds._typing import VehicleLike as Vehicle

__all__ = [
    "Mode",
    "ModalResult",
    "LABELS",
    "SHAPE_DOFS",
    "modes",
    "log_abs_det",
    "dlog_det",
    "lumped_poles",
    "a_hat",
    "format_complex",
]

#: Every label a mode can get.
LABELS = (
    "bounce",
    "pitch",
    "roll",
    "hop-sync",
    "hop-front-rear",
    "hop-left-right",
    "hop-warp",
    "hydraulic",
    "non-oscillatory",
)
#: The coordinates of a mode shape (m, rad, rad, m, m, m, m).
SHAPE_DOFS = ("z_s", "theta", "phi", "z_A", "z_B", "z_C", "z_D")
_SHAPE_ROWS = ("z_s", "θ", "φ", "z_A", "z_B", "z_C", "z_D")
METHODS = ("eig", "det", "paper")
LINES = ("lumped", "distributed")


@dataclass(frozen=True, eq=False)
class Mode:
    """One mode: a complex pair (upper member) or a real root.

    Attributes
    ----------
    eigenvalue : complex
        λ (1/s), ``Im λ ≥ 0``; exactly 0 for the fluid-volume root.
    frequency_hz : float
        Natural frequency ``|λ|/2π`` (Hz).
    damping_ratio : float
        ``−Re λ/|λ|`` (1 for a decaying real root, NaN for λ = 0).
    shape : ndarray of complex, shape (7,)
        The mode on ``[z_s, θ, φ, z_A, z_B, z_C, z_D]`` (m, rad), 1 at the largest-magnitude entry.
    label : str
        One of :data:`LABELS`.
    energy : dict of str to float
        Shares of the stored energy (sum 1): ``body`` (body kinetic and suspension springs),
        ``wheels`` (wheel kinetic and tyres), ``bars`` (bar kinetic and torsion), ``fluid``
        (chambers, accumulator gas and line inertia).
    """

    eigenvalue: complex
    frequency_hz: float
    damping_ratio: float
    shape: np.ndarray
    label: str
    energy: dict[str, float]

    @property
    def oscillatory(self) -> bool:
        """True for a complex pair."""
        return self.label != "non-oscillatory"

    @classmethod
    def _from_core(cls, d: dict[str, Any]) -> Mode:
        shape = np.asarray(d["shape"], dtype=complex)
        shape.setflags(write=False)
        return cls(
            eigenvalue=complex(d["eigenvalue"]),
            frequency_hz=float(d["frequency_hz"]),
            damping_ratio=float(d["damping_ratio"]),
            shape=shape,
            label=str(d["label"]),
            energy={k: float(v) for k, v in d["energy"].items()},
        )


@dataclass(frozen=True, eq=False)
class ModalResult:
    """The modes of one vehicle by one method.

    Attributes
    ----------
    modes : tuple of Mode
        Sorted by natural frequency.
    method : str
        ``"eig"``, ``"det"`` or ``"paper"``.
    lines : str
        ``"lumped"`` or ``"distributed"``.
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
    """

    modes: tuple[Mode, ...]
    method: str
    lines: str
    band_hz: tuple[float, float] | None
    suspension: str
    roots: np.ndarray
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
    def eigenvalues(self) -> np.ndarray:
        """λ of every mode (upper half-plane), 1/s."""
        return np.array([m.eigenvalue for m in self.modes], dtype=complex)

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.array([m.frequency_hz for m in self.modes])

    @property
    def labels(self) -> list[str]:
        return [m.label for m in self.modes]

    def by_label(self, label: str) -> list[Mode]:
        """The modes with ``label``."""
        if label not in LABELS:
            raise InvalidInputError(f"unknown mode label {label!r}; labels are {', '.join(LABELS)}")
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
        ``ζ`` and the seven shape entries.

        Parameters
        ----------
        numeric : bool
            Keep numbers (complex shapes) instead of the paper's printed form ``0.56 − 0.21i``.
        digits : int
            Decimals of the shape entries when printing.
        """
        import pandas as pd

        rows = ["f (Hz)", "ζ", *_SHAPE_ROWS]
        data = {}
        for name, m in zip(self._column_names(), self.modes, strict=True):
            if numeric:
                col: list[Any] = [m.frequency_hz, m.damping_ratio, *m.shape]
            else:
                col = [
                    f"{m.frequency_hz:.3f}",
                    "nan" if math.isnan(m.damping_ratio) else f"{m.damping_ratio:.3f}",
                    *(format_complex(c, digits) for c in m.shape),
                ]
            data[name] = col
        return pd.DataFrame(data, index=pd.Index(rows, name="mode"))

    def to_records(self) -> list[dict[str, Any]]:
        """One JSON-ready dict per mode (complex numbers as ``[re, im]``)."""
        out = []
        for m in self.modes:
            out.append(
                {
                    "label": m.label,
                    "eigenvalue": [m.eigenvalue.real, m.eigenvalue.imag],
                    "frequency_hz": m.frequency_hz,
                    "damping_ratio": None if math.isnan(m.damping_ratio) else m.damping_ratio,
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


def format_complex(z: complex, digits: int = 2) -> str:
    """``0.56 − 0.21i`` (the paper's form; a real number prints without the imaginary part)."""
    re, im = round(z.real, digits), round(z.imag, digits)
    re = 0.0 if re == 0 else re  # no "-0.00"
    if im == 0:
        return f"{re:.{digits}f}"
    sign = "−" if im < 0 else "+"
    return f"{re:.{digits}f} {sign} {abs(im):.{digits}f}i"


# ---- band, inputs ---------------------------------------------------------------------------


def _band(band_hz: float | Sequence[float] | None, default: tuple[float, float] | None):
    if band_hz is None:
        return default
    if np.isscalar(band_hz):
        lo, hi = 0.0, float(band_hz)  # type: ignore[arg-type]
    else:
        values = [float(v) for v in band_hz]  # type: ignore[union-attr]
        if len(values) != 2:
            raise InvalidInputError(f"band_hz must be f_hi or (f_lo, f_hi), got {band_hz!r}")
        lo, hi = values
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0 or hi <= lo:
        raise InvalidInputError(
            f"band_hz: must be finite with 0 <= f_lo < f_hi (Hz), got ({lo}, {hi})"
        )
    return (lo, hi)


def _lines(lines: str) -> str:
    if lines not in LINES:
        raise InvalidInputError(f"lines must be one of {LINES}, got {lines!r}")
    return lines


def _points(s: Any) -> tuple[np.ndarray, tuple[int, ...]]:
    try:
        arr = np.asarray(s, dtype=complex)
    except (TypeError, ValueError):
        raise InvalidInputError(f"s must be complex numbers, got {type(s).__name__}") from None
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError("s: every point must be finite (no NaN or inf)")
    return np.ascontiguousarray(arr.ravel()), arr.shape


# ---- public functions -----------------------------------------------------------------------


def log_abs_det(vehicle: Vehicle, s: Any, lines: str = "lumped") -> np.ndarray:
    """``log|det(sI − Â(s))|`` of the 26×26 matrix (14×14 ``sI − A`` for the VCS).

    Evaluated in Rust, in parallel (rayon; ``RAYON_NUM_THREADS`` caps the threads) with the GIL
    released.

    Parameters
    ----------
    vehicle : Vehicle
    s : complex array_like, any shape
        Points of the s-plane (1/s).
    lines : {"lumped", "distributed"}

    Returns
    -------
    ndarray of float, the shape of ``s``
        ``−inf`` where the matrix is exactly singular.
    """
    flat, shape = _points(s)
    out = _core.modal_log_abs_det(vehicle.core, flat, _lines(lines))
    return np.asarray(out).reshape(shape)


def dlog_det(vehicle: Vehicle, s: Any, lines: str = "lumped") -> np.ndarray:
    """``d/ds log det(sI − Â(s)) = tr(T⁻¹ T′)`` (Jacobi's formula), the shape of ``s``."""
    flat, shape = _points(s)
    return np.asarray(_core.modal_dlog_det(vehicle.core, flat, _lines(lines))).reshape(shape)


def a_hat(vehicle: Vehicle, s: complex) -> np.ndarray:
    """The paper's ``Â(s)`` (26×26; the 14×14 ``A`` for the VCS) built in NumPy from the linear
    model and the lumped-line admittance ``Y(s)`` — the reference the Rust evaluation is checked
    (and benchmarked) against.

    Parameters
    ----------
    vehicle : Vehicle
    s : complex
        A point of the s-plane (1/s).

    Returns
    -------
    ndarray of complex
    """
    lin = vehicle.linearize()
    nq = lin.M.shape[0]
    if vehicle.suspension != "kds":
        return lin.A.astype(complex)
    h = vehicle.hydraulic_constants()
    e_tilde = vehicle.params["E"] / vehicle.params["V_c0"]
    y_p = 1.0 / (h["inertance"] * s + h["resistance"])
    y_a = h["compliance"] * s
    circuit = y_p * np.eye(2) - y_p**2 / (2 * y_p + y_a) * np.ones((2, 2))
    Y = np.zeros((4, 4), dtype=complex)
    for idx in ([0, 2], [1, 3]):  # (ft, rt) and (fb, rb)
        Y[np.ix_(idx, idx)] = circuit
    Minv = np.diag(1.0 / np.diag(lin.M))
    out = np.zeros((2 * nq + 4, 2 * nq + 4), dtype=complex)
    out[:nq, nq : 2 * nq] = np.eye(nq)
    out[nq : 2 * nq, :nq] = -Minv @ lin.K
    out[nq : 2 * nq, nq : 2 * nq] = -Minv @ lin.C
    out[nq : 2 * nq, 2 * nq :] = Minv @ lin.G
    out[2 * nq :, nq : 2 * nq] = e_tilde * lin.S
    out[2 * nq :, 2 * nq :] = -e_tilde * (Y + lin.H_l)
    return out


def lumped_poles(vehicle: Vehicle) -> np.ndarray:
    """Poles of ``det(sI − Â(s))`` for lumped lines: per circuit ``L s + R = 0`` (``y_p = ∞``)
    and ``C_a s (L s + R) + 2 = 0`` (``2 y_p + y_a = 0``), each once per circuit (6 in all; none
    for the VCS)."""
    return np.asarray(_core.modal_lumped_poles(vehicle.core))


def _both_members(upper: Sequence[complex]) -> np.ndarray:
    """Roots of upper-half-plane modes with the conjugate of each pair added, sorted by |λ|."""
    roots = list(upper) + [z.conjugate() for z in upper if z.imag > 0]
    return np.array(sorted(roots, key=abs), dtype=complex)


def modes(
    vehicle: Vehicle,
    method: str = "eig",
    band_hz: float | Sequence[float] | None = None,
    lines: str = "lumped",
    grid: int = 48,
) -> ModalResult:
    """The modes of ``vehicle``; see the module docstring for the methods.

    Parameters
    ----------
    vehicle : Vehicle
    method : {"eig", "det", "paper"}
    band_hz : float or (float, float), optional
        Natural-frequency band (Hz): ``f_hi`` or ``(f_lo, f_hi)``. Default: every eigenvalue
        for ``eig``, ``(0, 30)`` for ``det`` and ``paper``.
    lines : {"lumped", "distributed"}
        Line model (``det`` and ``paper``; ``eig`` is the lumped 32-state model).
    grid : int
        Points per side of the ``log|det|`` landscape that seeds the search.

    Returns
    -------
    ModalResult

    Raises
    ------
    InvalidInputError
        Unknown method or lines, a bad band.
    ConvergenceError
        ``det``: the argument principle counts a different number of roots than were found.
    """
    if method not in METHODS:
        raise InvalidInputError(f"method must be one of {METHODS}, got {method!r}")
    lines = _lines(lines)
    if method == "eig":
        if lines != "lumped":
            raise InvalidInputError(
                "lines='distributed' has no state-space form; use method='det' or 'paper'"
            )
        band = _band(band_hz, None)
        found = [Mode._from_core(d) for d in _core.modal_eig(vehicle.core)]
        if band is not None:
            found = [m for m in found if band[0] <= m.frequency_hz <= band[1]]
        roots = _both_members([m.eigenvalue for m in found])
        return ModalResult(
            modes=tuple(found),
            method="eig",
            lines=lines,
            band_hz=band,
            suspension=vehicle.suspension,
            roots=roots,
        )
    band = _band(band_hz, (0.0, 30.0))
    if int(grid) < 8:
        raise InvalidInputError(f"grid must be >= 8 points per side, got {grid}")
    res = _core.modal_search(vehicle.core, band[0], band[1], lines, int(grid))
    det = ModalResult(
        modes=tuple(Mode._from_core(d) for d in res["modes"]),
        method="det",
        lines=lines,
        band_hz=band,
        suspension=vehicle.suspension,
        roots=np.asarray(res["roots"], dtype=complex),
        winding=int(res["winding"]),
        poles=int(res["poles"]),
        info={"radii": tuple(res["radii"]), "newton_iterations": int(res["newton_iterations"])},
    )
    if method == "det":
        return det
    return _paper(vehicle, det, band, lines, grid)


def _paper(
    vehicle: Vehicle, det: ModalResult, band: tuple[float, float], lines: str, grid: int
) -> ModalResult:
    """Nelder–Mead from the grid minima of log|W(s)|, compared with the certified roots."""
    from scipy.optimize import minimize

    r = 2 * math.pi * band[1]
    re = np.linspace(-r, 0.05 * r, grid)
    im = np.linspace(0.0, r, grid)
    S = re[:, None] + 1j * im[None, :]
    W = log_abs_det(vehicle, S, lines)
    starts = []
    for i in range(1, grid - 1):
        for j in range(1, grid - 1):
            if W[i, j] <= W[i - 1 : i + 2, j - 1 : j + 2].min():
                starts.append(S[i, j])
    scale = r

    def objective(x: np.ndarray) -> float:
        value = float(log_abs_det(vehicle, complex(x[0], x[1]) * scale, lines))
        return value if math.isfinite(value) else -1e300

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
        lo, hi = 2 * math.pi * band[0], 2 * math.pi * band[1]
        if z.imag >= 0 and lo <= abs(z) <= hi and not any(abs(z - f) < 1e-6 * scale for f in found):
            found.append(z)
    tol = 1e-4 * scale
    upper = [m.eigenvalue for m in det.modes]
    missed = tuple(z for z in upper if not any(abs(z - f) < tol for f in found))
    matched = [m for m in det.modes if m.eigenvalue not in missed]
    spurious = [f for f in found if not any(abs(f - z) < tol for z in upper)]
    modes_found = []
    for m in matched:
        z = min(found, key=lambda f: abs(f - m.eigenvalue))
        modes_found.append(
            Mode(
                eigenvalue=z,
                frequency_hz=abs(z) / (2 * math.pi),
                damping_ratio=-z.real / abs(z) if z != 0 else float("nan"),
                shape=m.shape,
                label=m.label,
                energy=m.energy,
            )
        )
    roots = _both_members([m.eigenvalue for m in modes_found])
    return ModalResult(
        modes=tuple(modes_found),
        method="paper",
        lines=lines,
        band_hz=band,
        suspension=vehicle.suspension,
        roots=roots,
        missed=missed,
        info={
            "starts": len(starts),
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
