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


def modal_step(a: np.ndarray, b: np.ndarray, c: np.ndarray, dt: float) -> tuple[np.ndarray, ...]:
    """The FOH step in modal coordinates z = V⁻¹ x (A = V Λ V⁻¹), one member of each complex
    pair: z_{k+1} = μ z_k + P u_k + Q u_{k+1}, y = Re(w · z) + d u, with w = c V (doubled for
    the pairs, whose other member is the conjugate). μ, P, Q, w as [..., (real, imag)]."""
    phi, g0, g1 = discretize(a, b, dt)
    lam, vecs = np.linalg.eig(a)
    keep = lam.imag >= 0
    inv = np.linalg.inv(vecs)
    mu = np.exp(lam[keep] * dt)
    weight = np.where(lam[keep].imag > 0, 2.0, 1.0) * (c @ vecs)[keep]
    parts = (mu, (inv @ g0)[keep], (inv @ g1)[keep], weight)
    return tuple(np.ascontiguousarray(np.stack([a.real, a.imag], axis=-1)) for a in parts)


@njit(cache=True)
def _weighted_rms(
    mu: np.ndarray,
    p: np.ndarray,
    q: np.ndarray,
    w: np.ndarray,
    d: np.ndarray,
    sos: np.ndarray,
    road: np.ndarray,
    warm: int,
) -> float:
    """The RMS of the weighted output over the samples from ``warm`` on, for one road
    (steps × 4), from equilibrium (z = 0). Complex quantities as (real, imaginary) pairs in the
    last axis: real arithmetic, which LLVM vectorizes (complex multiplies check for inf)."""
    m, steps = mu.shape[0], road.shape[0]
    z_re, z_im = np.zeros(m), np.zeros(m)
    zi = np.zeros((sos.shape[0], 2))
    total = 0.0
    for i in range(steps):
        y = 0.0
        for k in range(4):
            y += d[k] * road[i, k]
        for j in range(m):
            y += w[j, 0] * z_re[j] - w[j, 1] * z_im[j]
        for s in range(sos.shape[0]):  # Wk, direct form II transposed
            v = sos[s, 0] * y + zi[s, 0]
            zi[s, 0] = sos[s, 1] * y - sos[s, 4] * v + zi[s, 1]
            zi[s, 1] = sos[s, 2] * y - sos[s, 5] * v
            y = v
        if i >= warm:
            total += y * y
        if i + 1 < steps:
            u0, u1 = road[i], road[i + 1]
            for j in range(m):
                re = mu[j, 0] * z_re[j] - mu[j, 1] * z_im[j]
                im = mu[j, 0] * z_im[j] + mu[j, 1] * z_re[j]
                for k in range(4):
                    re += p[j, k, 0] * u0[k] + q[j, k, 0] * u1[k]
                    im += p[j, k, 1] * u0[k] + q[j, k, 1] * u1[k]
                z_re[j], z_im[j] = re, im
    return np.sqrt(total / (steps - warm))


@njit(cache=True, parallel=True)
def _step_all(
    mu: np.ndarray,
    p: np.ndarray,
    q: np.ndarray,
    w: np.ndarray,
    d: np.ndarray,
    sos: np.ndarray,
    roads: np.ndarray,
    warm: int,
    out: np.ndarray,
) -> None:
    for k in prange(roads.shape[0]):
        out[k] = _weighted_rms(mu, p, q, w, d, sos, roads[k], warm)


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
    modal = modal_step(lin.A, lin.B[:, :4], lin.A[nq], dt)
    d = np.ascontiguousarray(lin.B[nq, :4])
    sos = np.ascontiguousarray(ride.weighting_sos(weighting, 1 / dt))
    steps = round((duration + warmup) / dt) + 1
    v = speed_kmh / 3.6
    wheelbase = vehicle.params["a"] + vehicle.params["b"]
    out = np.empty(seeds)
    for start in range(0, seeds, CHUNK):
        stop = min(seeds, start + CHUNK)
        roads = _roads(np.arange(start, stop), road_class, v, wheelbase, dt, steps)
        _step_all(*modal, d, sos, roads, round(warmup / dt), out[start:stop])
    return out
