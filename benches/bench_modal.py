"""Benchmark of the modal analysis against the NumPy baseline a user would otherwise write.

    python benches/bench_modal.py            (RAYON_NUM_THREADS caps kds' threads)

1. log|det(sI − Â(s))| on a 200 × 200 grid of the s-plane: ``kds.modal.log_abs_det`` (Rust,
   rayon, GIL released) against a Python loop of ``numpy.linalg.slogdet`` on the 26×26 matrices,
   built in NumPy from the same formula (constant blocks precomputed, only Y(s) filled per point).
2. The complete certified root search of the VKDS in 0–30 Hz (seeds, Newton, argument principle).

Not a test: prints the timings and ratios. Targets: ≥ 20× for (1), < 20 ms for (2).
"""

from __future__ import annotations

import os
import statistics
import time

import numpy as np

import kds
from kds import _core, modal


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def numpy_loop(vehicle: kds.Vehicle, points: np.ndarray) -> np.ndarray:
    """The baseline: Â(s) in NumPy (MODEL.md §4), slogdet per point."""
    base = modal.a_hat(vehicle, 1.0 + 0.0j)  # the core's Â; only its Y(s) block is refilled
    n = base.shape[0]
    nq = (n - 4) // 2
    h = vehicle.hydraulic_constants()
    e_tilde = vehicle.params["E"] / vehicle.params["V_c0"]
    H_l = vehicle.linearize().H_l
    L, R, Ca = h["inertance"], h["resistance"], h["compliance"]
    eye = np.eye(n)
    ones = np.ones((2, 2))
    out = np.empty(points.size)
    work = base.copy()
    Y = np.zeros((4, 4), dtype=complex)
    for k, s in enumerate(points.ravel()):
        y_p = 1.0 / (L * s + R)
        circuit = y_p * np.eye(2) - y_p**2 / (2 * y_p + Ca * s) * ones
        Y[np.ix_([0, 2], [0, 2])] = circuit
        Y[np.ix_([1, 3], [1, 3])] = circuit
        work[2 * nq :, 2 * nq :] = -e_tilde * (Y + H_l)
        out[k] = np.linalg.slogdet(s * eye - work)[1]
    return out.reshape(points.shape)


def main() -> None:
    vkds = kds.Vehicle.paper("kds")
    axes = modal.landscape(vkds, 30.0, n=8)  # the core's grid geometry, at 200 x 200 below
    r = axes.radius
    re = np.linspace(axes.re[0], axes.re[-1], 200)
    im = np.linspace(0.0, r, 200)
    grid = re[:, None] + 1j * im[None, :]
    threads = os.environ.get("RAYON_NUM_THREADS", f"default ({os.cpu_count()} cpus)")
    print(f"kds {kds.__version__}, numpy {np.__version__}, RAYON_NUM_THREADS={threads}")

    fast = modal.log_abs_det(vkds, grid)
    t_kds = best_of(lambda: modal.log_abs_det(vkds, grid), 5)
    t0 = time.perf_counter()
    slow = numpy_loop(vkds, grid)
    t_np = time.perf_counter() - t0
    err = np.max(np.abs(fast - slow))
    print(
        f"log|det| on 200x200 grid: kds {t_kds * 1e3:8.2f} ms   "
        f"numpy slogdet loop {t_np * 1e3:8.1f} ms"
        f"   ratio {t_np / t_kds:6.1f}x   (max |difference| {err:.1e})"
    )

    t_land = best_of(lambda: modal.landscape(vkds, 30.0, n=200), 5)
    print(f"  the same grid through kds.modal.landscape: {t_land * 1e3:8.2f} ms")

    _core.modal_search(vkds.core, 0.0, 30.0, "lumped", modal.GRID)
    runs = []
    for _ in range(30):
        t0 = time.perf_counter()
        res = _core.modal_search(vkds.core, 0.0, 30.0, "lumped", modal.GRID)
        runs.append(time.perf_counter() - t0)
    print(
        f"certified det search, VKDS 0-30 Hz ({len(res.roots)} roots, winding {res.winding} "
        f"+ {res.poles} poles): median {statistics.median(runs) * 1e3:.2f} ms, "
        f"best {min(runs) * 1e3:.2f} ms"
    )
    full = []
    for _ in range(10):
        t0 = time.perf_counter()
        vkds.modes("det")
        full.append(time.perf_counter() - t0)
    print(f"  the same through Vehicle.modes('det'): median {statistics.median(full) * 1e3:.2f} ms")
    t_eig = best_of(lambda: vkds.modes("eig"), 10)
    t_np_eig = best_of(lambda: np.linalg.eig(vkds.linearize().A), 10)
    print(
        f"Vehicle.modes('eig') (faer, labels, energies): {t_eig * 1e3:.2f} ms; "
        f"numpy.linalg.eig of A alone {t_np_eig * 1e3:.2f} ms"
    )
    t_dist = best_of(lambda: vkds.modes("det", lines="distributed"), 5)
    print(f"certified search, distributed lines: {t_dist * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
