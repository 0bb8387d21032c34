"""A Monte-Carlo ride baseline a speed-minded user would write with NumPy, SciPy and Numba.

Per seed: the two ISO 8608 tracks by one inverse FFT each on a grid of the run's length
(random phases, amplitudes sqrt(2 G_d(n) Δn) in the road band), the rear wheels the same
spectra delayed exactly by (a + b)/v in the frequency domain; the linear model stepped by its
exact first-order-hold discretization (``scipy.linalg.expm`` of the augmented matrix, once);
the CG's vertical acceleration weighted by the bilinear Wk (``kds.ride.weighting_sos``) in the
same loop; the RMS after the warm-up. The seeds run in a Numba ``prange``.

Its roads are not kds' (other random numbers): the results agree statistically, not run by run.
"""

from __future__ import annotations

import numpy as np
import scipy.fft
import scipy.linalg
from numba import njit, prange

import kds
from kds import _core, ride, road

#: Seeds whose roads are held at once (4 tracks × samples each).
CHUNK = 64


def discretize(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, ...]:
    """Φ, Γ₀, Γ₁ of x_{k+1} = Φ x_k + Γ₀ u_k + Γ₁ u_{k+1} (input linear between samples)."""
    n, m = b.shape
    aug = np.zeros((n + 2 * m, n + 2 * m))
    aug[:n, :n] = a * dt
    aug[:n, n : n + m] = b * dt
    aug[n : n + m, n + m :] = np.eye(m)
    e = scipy.linalg.expm(aug)
    phi, g1, g2 = e[:n, :n], e[:n, n : n + m], e[:n, n + m :]
    return phi, g1 - g2, g2


@njit(cache=True)
def _weighted_rms(
    phi_t: np.ndarray,
    g0_t: np.ndarray,
    g1_t: np.ndarray,
    c: np.ndarray,
    d: np.ndarray,
    sos: np.ndarray,
    road: np.ndarray,
    warm: int,
) -> float:
    """The RMS of the weighted output over the samples from ``warm`` on, for one road
    (steps × 4), from equilibrium; the matrices transposed (Φᵀ, Γ₀ᵀ, Γ₁ᵀ, C-contiguous)."""
    n, steps = phi_t.shape[0], road.shape[0]
    x = np.zeros(n)
    nxt = np.empty(n)
    zi = np.zeros((sos.shape[0], 2))
    total = 0.0
    for i in range(steps):
        y = 0.0
        for q in range(4):
            y += d[q] * road[i, q]
        for j in range(n):
            y += c[j] * x[j]
        for s in range(sos.shape[0]):  # Wk, direct form II transposed
            w = sos[s, 0] * y + zi[s, 0]
            zi[s, 0] = sos[s, 1] * y - sos[s, 4] * w + zi[s, 1]
            zi[s, 1] = sos[s, 2] * y - sos[s, 5] * w
            y = w
        if i >= warm:
            total += y * y
        if i + 1 < steps:
            # Column by column (axpy): independent sums per row vectorize, a dot product per
            # row would be one serial chain of additions.
            nxt[:] = 0.0
            for j in range(n):
                xj = x[j]
                for r in range(n):
                    nxt[r] += phi_t[j, r] * xj
            for q in range(4):
                u0, u1 = road[i, q], road[i + 1, q]
                for r in range(n):
                    nxt[r] += g0_t[q, r] * u0 + g1_t[q, r] * u1
            x[:] = nxt
    return np.sqrt(total / (steps - warm))


@njit(cache=True, parallel=True)
def _step_all(
    phi_t: np.ndarray,
    g0_t: np.ndarray,
    g1_t: np.ndarray,
    c: np.ndarray,
    d: np.ndarray,
    sos: np.ndarray,
    roads: np.ndarray,
    warm: int,
    out: np.ndarray,
) -> None:
    for k in prange(roads.shape[0]):
        out[k] = _weighted_rms(phi_t, g0_t, g1_t, c, d, sos, roads[k], warm)


def _roads(
    seeds: np.ndarray, road_class: str, v: float, wheelbase: float, dt: float, steps: int
) -> np.ndarray:
    """(seeds, steps, 4) wheel heights: [A, B] the left and right tracks, [C, D] delayed."""
    size = scipy.fft.next_fast_len(steps, real=True)
    dx = v * dt
    n = np.fft.rfftfreq(size, dx)  # cycles/m
    lo, hi = road.BAND
    band = (n >= lo) & (n <= hi)
    gd0, n0, w = road.CLASSES[road_class], road.N0, _core.ROAD_WAVINESS
    amplitude = np.zeros(n.size)
    amplitude[band] = np.sqrt(2 * gd0 * (n[band] / n0) ** (-w) / (size * dx)) * size / 2
    delay = np.exp(-2j * np.pi * n * wheelbase)
    spectra = np.empty((seeds.size, 4, n.size), dtype=complex)
    for i, seed in enumerate(seeds):
        phases = np.random.default_rng(int(seed)).uniform(0, 2 * np.pi, (2, n.size))
        front = amplitude * np.exp(1j * phases)
        spectra[i, :2] = front
        spectra[i, 2:] = front * delay
    heights = scipy.fft.irfft(spectra, size, axis=2)[:, :, :steps]
    return np.ascontiguousarray(heights.transpose(0, 2, 1))


def monte_carlo_rms(
    vehicle: kds.Vehicle,
    road_class: str,
    speed_kmh: float,
    seeds: int,
    weighting: str = "Wk",
    duration: float = ride.DEFAULT_DURATION,
    warmup: float = ride.DEFAULT_WARMUP,
    dt: float = ride.DEFAULT_DT,
) -> np.ndarray:
    """The weighted RMS vertical acceleration (m/s²) of the CG, one per seed 0..seeds−1."""
    lin = vehicle.linearize()
    nq = lin.M.shape[0]
    phi_t, g0_t, g1_t = (np.ascontiguousarray(m.T) for m in discretize(lin.A, lin.B[:, :4], dt))
    c, d = np.ascontiguousarray(lin.A[nq]), np.ascontiguousarray(lin.B[nq, :4])
    sos = np.ascontiguousarray(ride.weighting_sos(weighting, 1 / dt))
    steps = round((duration + warmup) / dt) + 1
    v = speed_kmh / 3.6
    wheelbase = vehicle.params["a"] + vehicle.params["b"]
    out = np.empty(seeds)
    for start in range(0, seeds, CHUNK):
        stop = min(seeds, start + CHUNK)
        roads = _roads(np.arange(start, stop), road_class, v, wheelbase, dt, steps)
        _step_all(phi_t, g0_t, g1_t, c, d, sos, roads, round(warmup / dt), out[start:stop])
    return out
