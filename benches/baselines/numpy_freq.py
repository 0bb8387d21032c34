"""NumPy baselines of the frequency-domain jobs, each built on one eigen-decomposition of A.

- :func:`spectral_rms`: the ride RMS by modal superposition, H(s) = d + Σ_k (c v_k)(w_k B)/(s − λ_k)
  with A = V Λ V⁻¹, at the frequency nodes kds uses (``RIDE_SPECTRAL_PANELS`` log-spaced panels of
  8 Gauss–Legendre nodes over the road band); :func:`spectral_rms_at` the same on nodes whose
  weighting, road PSD and delay are computed beforehand (:class:`SpectralNodes`).
- :func:`log_abs_det`: the lumped landscape log|det(sI − Â(s))| = Σ log|s − λ_k(A)| −
  Σ log|s − p_j|. Eliminating the line flows and accumulator pressures from the 32×32 A (a Schur
  complement) gives det(sI − A) = det(sI − A_ll) · det(sI − Â(s)), A_ll the 6×6 block of those
  states; its eigenvalues p_j are, per circuit (MODEL.md §3–4), L s + R = 0 (the two lines'
  difference flow) and L C_a s² + R C_a s + 2 = 0 (their sum against the accumulator), the poles
  of Y(s) that ``rust/src/modal/characteristic.rs`` divides out. The VCS has none (Â = A).
- :func:`eigenvalues`: ``numpy.linalg.eig(A)``, the uncertified mode search.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import kds
from kds import _core, ride, road

GAUSS_LEGENDRE_NODES = 8
#: Distances multiplied before each log in :func:`log_abs_det`.
GROUP = 8


def spectral_nodes(
    speed_kmh: float, band: tuple[float, float] = road.BAND
) -> tuple[np.ndarray, ...]:
    """Frequencies (Hz) and weights of kds' spectral integral ∫ S(f) df = ∫ S(e^u) e^u du."""
    v = speed_kmh / 3.6
    u_lo, u_hi = np.log(band[0] * v), np.log(band[1] * v)
    panels = _core.RIDE_SPECTRAL_PANELS
    du = (u_hi - u_lo) / panels
    xi, wi = np.polynomial.legendre.leggauss(GAUSS_LEGENDRE_NODES)
    mid = u_lo + (np.arange(panels) + 0.5) * du
    f = np.exp(mid[:, None] + 0.5 * du * xi[None, :]).ravel()
    weights = np.tile(wi * 0.5 * du, panels) * f
    return f, weights


@dataclass(frozen=True)
class LinearVehicle:
    """What the baselines take of a vehicle, computed once outside the timed calls (A from
    kds: the baselines time the numerical work only, which favours them)."""

    a: np.ndarray
    b: np.ndarray
    n_q: int
    wheelbase: float
    poles: np.ndarray

    @classmethod
    def of(cls, vehicle: kds.Vehicle) -> LinearVehicle:
        lin = vehicle.linearize()
        poles = line_poles(vehicle) if vehicle.suspension == "kds" else np.empty(0, complex)
        wheelbase = vehicle.params["a"] + vehicle.params["b"]
        return cls(lin.A, lin.B, lin.M.shape[0], wheelbase, poles)


@dataclass(frozen=True)
class SpectralNodes:
    """What the spectral integrand needs at each node and does not take from the vehicle's
    modes: frequencies f (Hz), quadrature weights, s = j2πf, the rear delay e^{−sτ}, and
    |W|² G_t (weighting times road PSD). Computed once, a study's many vehicles reuse it."""

    f: np.ndarray
    weights: np.ndarray
    s: np.ndarray
    delay: np.ndarray
    road_weighted: np.ndarray

    @classmethod
    def of(
        cls,
        vehicle: LinearVehicle,
        road_class: str,
        speed_kmh: float,
        weighting: str | None = "Wk",
    ) -> SpectralNodes:
        f, weights = spectral_nodes(speed_kmh)
        s = 2j * np.pi * f
        v = speed_kmh / 3.6
        gd0, n0, w = road.CLASSES[road_class], road.N0, _core.ROAD_WAVINESS
        g_t = gd0 * (f / v / n0) ** (-w) / v
        w2 = np.ones_like(f) if weighting is None else np.abs(ride.weighting(weighting, f)) ** 2
        return cls(f, weights, s, np.exp(-s * vehicle.wheelbase / v), w2 * g_t)


def spectral_rms(
    vehicle: LinearVehicle,
    road_class: str,
    speed_kmh: float,
    weighting: str | None = "Wk",
    product: str = "matmul",
) -> float:
    """RMS vertical acceleration (m/s²) of the CG on an ISO 8608 road, left and right tracks
    independent: the nodes' factors (:class:`SpectralNodes`), then :func:`spectral_rms_at`."""
    nodes = SpectralNodes.of(vehicle, road_class, speed_kmh, weighting)
    return spectral_rms_at(vehicle, nodes, product)


def spectral_rms_at(vehicle: LinearVehicle, nodes: SpectralNodes, product: str = "matmul") -> float:
    """The RMS on nodes whose vehicle-independent factors are ready: one ``eig(A)``, then the
    four frequency responses at every node at once.

    ``product`` is how the (nodes × modes) matrix of 1/(s − λ) meets the (modes × 4) residues:
    ``"matmul"`` (BLAS zgemm, the faster here) or ``"einsum"`` (NumPy's own loop)."""
    nq, a, b = vehicle.n_q, vehicle.a, vehicle.b[:, :4]
    c, d = a[nq], vehicle.b[nq, :4]  # z̈_s = A[z̈_s] x + B[z̈_s] u
    lam, vecs = np.linalg.eig(a)
    c_modal = c @ vecs
    b_modal = np.linalg.solve(vecs, b)
    resolvent, residues = 1.0 / (nodes.s[:, None] - lam[None, :]), c_modal[:, None] * b_modal
    if product == "matmul":
        h = resolvent @ residues
    elif product == "einsum":
        h = np.einsum("fk,kj->fj", resolvent, residues)
    else:
        raise ValueError(f"product must be 'matmul' or 'einsum', got {product!r}")
    h += d[None, :]
    h_left, h_right = h[:, 0] + h[:, 2] * nodes.delay, h[:, 1] + h[:, 3] * nodes.delay
    psd = nodes.road_weighted * (np.abs(h_left) ** 2 + np.abs(h_right) ** 2)
    return float(np.sqrt(np.sum(nodes.weights * psd)))


def line_poles(vehicle: kds.Vehicle) -> np.ndarray:
    """The six poles of det(sI − Â(s)) of a VKDS with lumped lines (three per circuit)."""
    hc = vehicle.hydraulic_constants()
    big_l, r, c_a = hc["inertance"], hc["resistance"], hc["compliance"]
    one_circuit = [-r / big_l, *np.roots([big_l * c_a, r * c_a, 2.0])]
    return np.array(one_circuit * 2, dtype=complex)


def line_block_eigenvalues(vehicle: kds.Vehicle) -> np.ndarray:
    """Eigenvalues of A's block of the accumulator pressures and line flows (the last 6
    states): what :func:`line_poles` must equal."""
    a = vehicle.linearize().A
    return np.linalg.eigvals(a[-6:, -6:])


def log_abs_det(vehicle: LinearVehicle, s: np.ndarray) -> np.ndarray:
    """log|det(sI − Â(s))| at the points ``s`` (lumped lines) from the eigenvalues of A.

    Squared distances in real arithmetic, multiplied ``GROUP`` at a time before one log (the
    eigenvalues of A lie within 1e5 of the grid, so a group cannot overflow)."""
    lam = np.linalg.eigvals(vehicle.a)
    flat = np.ravel(s)
    re, im = flat.real, flat.imag
    total = np.zeros(flat.shape)
    for roots, sign in ((lam, 0.5), (vehicle.poles, -0.5)):
        for start in range(0, roots.size, GROUP):
            product = np.ones(flat.shape)
            for root in roots[start : start + GROUP]:
                product *= (re - root.real) ** 2 + (im - root.imag) ** 2
            total += sign * np.log(product)
    return total.reshape(np.shape(s))


def landscape_grid(f_hi: float, n: int) -> np.ndarray:
    """The landscape grid of ``rust/src/modal/landscape.rs`` (n × n, row = Re): Re s from −r
    to 0.05 r, Im s from 0 to r, r = 2π f_hi."""
    r = 2 * np.pi * f_hi
    t = np.arange(n) / (n - 1)
    return (-r + 1.05 * r * t)[:, None] + 1j * (r * t)[None, :]


def eigenvalues(vehicle: LinearVehicle) -> np.ndarray:
    """``numpy.linalg.eig`` of the linear A (eigenvectors included): the modes, uncertified."""
    return np.linalg.eig(vehicle.a).eigenvalues
