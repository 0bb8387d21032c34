"""Frequency-domain and Monte-Carlo ride benchmark (issue 14, items 3 and 4).

    python benches/bench_freq_mc.py [--repeat 7] [--seeds 1000] [--threads N]

Each row times kds and the strongest NumPy baseline in the same run (min and median of
``--repeat`` runs) and prints their agreement:

1. Spectral ride RMS, VKDS, class C, 90 km/h, Wk: kds (modal residue sum on one
   eigen-decomposition; through ``ride.rms_acceleration`` and the core call alone) against
   NumPy ``eig(A)`` + modal superposition at the same 2048 Gauss–Legendre nodes, vectorized
   over the nodes (``baselines/numpy_freq.py``: BLAS matmul and einsum), all timed in turn.
2. log|det(sI − Â(s))| on a 200 × 200 grid, lumped lines: kds (Σ log|s − λ| − Σ log|s − p|,
   2 threads and 1) against NumPy: eigenvalues of A once, then the same sums vectorized.
3. Certified det search, VKDS 0–30 Hz, against ``numpy.linalg.eig(A)`` (uncertified).
4. Monte-Carlo ride, ``--seeds`` seeds × 10 s (+ 2 s warm-up), class C, 90 km/h, Wk, dt 2 ms.

Not a test: prints timings, ratios and the load average. The machine may be shared: the load
is printed with every row.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable

import numpy as np
from baselines import numpy_freq as nf
from baselines.timing import Timing

import kds
from kds import _core, modal, ride, road


def timings(fn: Callable[[], object], repeat: int) -> tuple[float, float]:
    """Min and median wall time (s) of ``repeat`` calls."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times)


def load() -> str:
    return "load " + ", ".join(f"{x:.1f}" for x in os.getloadavg())


def row(name: str, kds_t: tuple[float, float], base_t: tuple[float, float], note: str) -> None:
    print(
        f"{name}: kds {kds_t[0] * 1e3:.2f} ms (median {kds_t[1] * 1e3:.2f}), baseline "
        f"{base_t[0] * 1e3:.2f} ms (median {base_t[1] * 1e3:.2f}); baseline / kds "
        f"{base_t[0] / kds_t[0]:.1f}x (min), {base_t[1] / kds_t[1]:.1f}x (median); {note}; "
        f"{load()}"
    )


def interleaved(fns: dict[str, Callable[[], float]], repeat: int) -> dict[str, Timing]:
    """Min and median of ``repeat`` calls of each function, taken in turn (one call of each a
    round, after an untimed round), so that a change in the machine's load falls on all alike."""
    times: dict[str, list[float]] = {name: [] for name in fns}
    results = {name: fn() for name, fn in fns.items()}
    for _ in range(repeat):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            results[name] = fn()
            times[name].append(time.perf_counter() - t0)
    return {
        name: Timing(min(t), statistics.median(t), repeat, results[name])
        for name, t in times.items()
    }


def spectral_row(vehicle: kds.Vehicle, repeat: int) -> None:
    """kds against NumPy's eig + modal superposition at kds' 2048 nodes: with the nodes'
    weighting, road PSD and delay computed outside the timed call (the strongest: only the
    vehicle-dependent work is timed), two ways of the (nodes × modes) @ (modes × inputs)
    product, and with everything inside; all timed in turn, the values compared."""
    speed = 90.0
    linear = nf.LinearVehicle.of(vehicle)
    road_c = road.at_speed("C", speed)
    nodes = nf.SpectralNodes.of(linear, "C", speed, "Wk")
    fns: dict[str, Callable[[], float]] = {
        "kds ride.rms_acceleration": lambda: ride.rms_acceleration(vehicle, "C", speed, "Wk").value,
        "kds core (_core.ride_spectral_rms)": lambda: _core.ride_spectral_rms(
            vehicle.core, road_c, weighting="Wk"
        ),
        "NumPy eig + BLAS matmul, node factors ready": lambda: nf.spectral_rms_at(
            linear, nodes, "matmul"
        ),
        "NumPy eig + einsum, node factors ready": lambda: nf.spectral_rms_at(
            linear, nodes, "einsum"
        ),
        "NumPy eig + BLAS matmul, all of it": lambda: nf.spectral_rms(linear, "C", speed, "Wk"),
    }
    timings_ = interleaved(fns, max(repeat, 5))
    kds_t = timings_["kds ride.rms_acceleration"]
    print(
        f"spectral ride RMS (C, 90 km/h, Wk, 2048 nodes), {timings_[next(iter(fns))].repeat} "
        f"rounds in turn; {load()}"
    )
    for name, t in timings_.items():
        diff = abs(t.result / kds_t.result - 1)
        print(
            f"  {name}: min {t.best * 1e3:.3f} ms, median {t.median * 1e3:.3f} ms; "
            f"/ kds {t.best / kds_t.best:.2f} (min), {t.median / kds_t.median:.2f} (median); "
            f"RMS {t.result:.12f} (relative difference {diff:.1e})"
        )


def landscape_row(vehicle: kds.Vehicle, repeat: int) -> None:
    axes = modal.landscape(vehicle, 30.0, n=8)
    re = np.linspace(axes.re[0], axes.re[-1], 200)
    im = np.linspace(0.0, axes.radius, 200)
    grid = re[:, None] + 1j * im[None, :]
    poles = modal.lumped_poles(vehicle)

    def numpy_sums() -> np.ndarray:
        lam = np.linalg.eigvals(vehicle.linearize().A)
        s = grid.ravel()[:, None]
        zeros = np.log(np.abs(s - lam[None, :])).sum(axis=1)
        return (zeros - np.log(np.abs(s - poles[None, :])).sum(axis=1)).reshape(grid.shape)

    diff = np.max(np.abs(modal.log_abs_det(vehicle, grid) - numpy_sums()))
    base = timings(numpy_sums, repeat)
    for threads in (2, 1):
        row(
            f"log|det| 200x200 grid, lumped, {threads} thread(s)",
            timings(lambda n=threads: modal.log_abs_det(vehicle, grid, threads=n), repeat),
            base,
            f"max |difference| {diff:.1e}",
        )


def search_row(vehicle: kds.Vehicle, repeat: int) -> None:
    def search() -> object:
        return _core.modal_search(vehicle.core, 0.0, 30.0, "lumped", modal.GRID)

    res = search()
    row(
        "certified det search, VKDS 0-30 Hz",
        timings(search, 3 * repeat),
        timings(lambda: np.linalg.eig(vehicle.linearize().A), 3 * repeat),
        f"{len(res.roots)} roots certified (winding {res.winding} + {res.poles} poles); "
        "baseline numpy.linalg.eig of A, uncertified",
    )


def monte_carlo_row(vehicle: kds.Vehicle, seeds: int, threads: int | None) -> None:
    ride.rms_acceleration(vehicle, "C", 90.0, "Wk", "time", seeds=2, duration=1.0)
    runs = []
    for _ in range(3):
        t0 = time.perf_counter()
        mc = ride.rms_acceleration(
            vehicle, "C", 90.0, "Wk", "time", seeds=seeds, duration=10.0, threads=threads
        )
        runs.append(time.perf_counter() - t0)
    exact = ride.rms_acceleration(vehicle, "C", 90.0, "Wk").value
    print(
        f"Monte-Carlo ride, {seeds} seeds x 10 s (C, 90 km/h, Wk), threads "
        f"{threads or 'all'}: min {min(runs):.3f} s, median {statistics.median(runs):.3f} s; "
        f"RMS {mc.value:.4f} [{mc.ci_low:.4f}, {mc.ci_high:.4f}], spectral {exact:.4f}; {load()}"
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--seeds", type=int, default=1000)
    ap.add_argument("--threads", type=int, default=None, help="threads of the Monte Carlo")
    args = ap.parse_args()
    vehicle = kds.Vehicle.paper("kds")
    print(f"kds {kds.__version__}, numpy {np.__version__}, {os.cpu_count()} cpus, {load()}")
    spectral_row(vehicle, args.repeat)
    landscape_row(vehicle, args.repeat)
    search_row(vehicle, args.repeat)
    monte_carlo_row(vehicle, args.seeds, args.threads)


if __name__ == "__main__":
    main()
