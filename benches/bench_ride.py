"""Ride-comfort benchmark: kds against the strongest baselines, timed in the same run.

    python benches/bench_ride.py [--repeat 5] [--seeds 1000] [--threads N] [--slow]

Case: linear VKDS (32 states), ISO 8608 class C, 90 km/h, Wk-weighted RMS vertical
acceleration at the CG. Rows (min and median of ``--repeat`` calls, after one untimed call):

1. Spectral (exact) RMS: ``kds.ride.rms_acceleration`` against NumPy: one
   ``numpy.linalg.eig(A)``, then modal superposition of the four wheel responses at the same
   frequency nodes kds integrates on (``benches/baselines/numpy_freq.py``); values compared.
2. Monte Carlo: ``--seeds`` seeds × 10 s (+ 2 s warm-up) at dt = 2 ms, in a pool of
   ``--threads`` threads (default: RAYON_NUM_THREADS or every core), against NumPy FFT roads and
   the exact FOH step (modal) in a Numba ``prange`` over seeds, the bilinear Wk in the loop
   (``benches/baselines/numba_ride.py``; its roads are other random draws, so the RMS agrees
   within the interval, not digit for digit). ``--slow`` adds 10 000 seeds and
   ``scipy.signal.lsim`` + ``sosfilt`` on a few seeds, extrapolated.
"""

from __future__ import annotations

import argparse
import os
import time
from types import ModuleType

import numpy as np
from _bench import Timing, header, load, numba_baseline, row, timed
from baselines import numpy_freq as nf
from scipy.signal import lsim, sosfilt

import kds
from kds import ride, road

ROAD_CLASS, SPEED_KMH, WEIGHTING = "C", 90.0, "Wk"
#: Agreement of the NumPy spectral RMS with kds' (relative; both integrate the same nodes).
SPECTRAL_MATCH = 1e-9


def spectral_rows(vehicle: kds.Vehicle, repeat: int) -> None:
    print(f"\n1. spectral RMS, class {ROAD_CLASS}, {SPEED_KMH:g} km/h, {WEIGHTING}")
    linear = nf.LinearVehicle.of(vehicle)
    nodes = nf.spectral_nodes(SPEED_KMH)[0].size
    k = timed(lambda: ride.rms_acceleration(vehicle, ROAD_CLASS, SPEED_KMH, WEIGHTING), repeat)
    base = timed(lambda: nf.spectral_rms(linear, ROAD_CLASS, SPEED_KMH, WEIGHTING), repeat)
    value = k.result.value
    diff = abs(base.result - value) / value
    assert diff <= SPECTRAL_MATCH, f"NumPy spectral RMS differs from kds' by {diff:.1e}"
    row(
        "spectral ride RMS",
        k,
        f"NumPy eig + modal superposition ({nodes} nodes)",
        base,
        f"RMS {value:.6f} m/s^2, relative difference {diff:.1e}",
    )


def monte_carlo_rows(
    vehicle: kds.Vehicle, seeds: list[int], threads: int | None, repeat: int
) -> dict[int, Timing]:
    print(
        f"\n2. Monte-Carlo RMS, {ride.DEFAULT_DURATION:g} s (+ {ride.DEFAULT_WARMUP:g} s warm-up) "
        f"per seed, dt = {ride.DEFAULT_DT:g} s, threads: "
        f"{threads or os.environ.get('RAYON_NUM_THREADS', f'all ({os.cpu_count()})')}"
    )
    exact = ride.rms_acceleration(vehicle, ROAD_CLASS, SPEED_KMH, WEIGHTING).value
    numba_ride = numba_ride_baseline()
    if numba_ride is not None and threads is not None:
        import numba

        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    out = {}
    for n in seeds:
        runs = repeat if n <= 1000 else 1
        t = timed(
            lambda n=n: ride.rms_acceleration(
                vehicle, ROAD_CLASS, SPEED_KMH, WEIGHTING, "time", seeds=n, threads=threads
            ),
            runs,
            warmup=n <= 1000,
        )
        mc = t.result
        note = (
            f"{t.best / n * 1e3:.2f} ms/seed; RMS {mc.value:.4f} [{mc.ci_low:.4f}, "
            f"{mc.ci_high:.4f}] m/s^2, spectral {exact:.4f}"
        )
        base = None
        if numba_ride is not None:
            base = timed(
                lambda n=n: numba_ride.monte_carlo_rms(
                    vehicle, ROAD_CLASS, SPEED_KMH, n, WEIGHTING
                ),
                runs,
                warmup=n <= 1000,
            )
            ms = base.result**2
            note += f"; baseline RMS {np.sqrt(ms.mean()):.4f} (other roads)"
        row(
            f"Monte Carlo, {n} seeds",
            t,
            "NumPy FFT roads + Numba modal FOH prange + Wk",
            base,
            note,
        )
        out[n] = t
    return out


def numba_ride_baseline() -> ModuleType | None:
    """``baselines.numba_ride`` if Numba is installed (the message comes from _bench)."""
    if numba_baseline() is None:
        return None
    from baselines import numba_ride

    return numba_ride


def lsim_rows(vehicle: kds.Vehicle, kds_runs: dict[int, Timing], baseline_seeds: int) -> None:
    print(f"\n--slow: scipy.signal.lsim (FOH) + sosfilt, {baseline_seeds} seeds, extrapolated")
    lin = vehicle.linearize()
    nq = lin.M.shape[0]
    dt, warm, duration = ride.DEFAULT_DT, ride.DEFAULT_WARMUP, ride.DEFAULT_DURATION
    c, d = lin.A[nq][None, :], lin.B[nq, :4][None, :]
    sos = ride.weighting_sos(WEIGHTING, 1 / dt)
    spent, values = 0.0, []
    for seed in range(baseline_seeds):
        inputs = road.wheel_inputs(vehicle, ROAD_CLASS, SPEED_KMH, duration + warm, dt, seed)
        t0 = time.perf_counter()
        _, y, _ = lsim((lin.A, lin.B[:, :4], c, d), inputs.z, inputs.t, interp=True)
        weighted = sosfilt(sos, y)
        spent += time.perf_counter() - t0
        values.append(float(np.sqrt(np.mean(weighted[round(warm / dt) :] ** 2))))
    per_seed = spent / baseline_seeds
    for n, t in kds_runs.items():
        print(
            f"  {n} seeds: kds {t.best:.2f} s | lsim + sosfilt {per_seed * 1e3:.1f} ms/seed "
            f"(road synthesis not counted) x {n} = {per_seed * n:.1f} s | kds / baseline "
            f"{t.best / (per_seed * n):.3f}"
        )
    print(f"  RMS of the baseline's seeds: {np.round(values, 4).tolist()}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="timed calls per row (>= 5)")
    ap.add_argument("--seeds", type=int, default=1000, help="Monte-Carlo seeds")
    ap.add_argument("--threads", type=int, default=None, help="threads of the Monte Carlo")
    ap.add_argument("--slow", action="store_true", help="add 10 000 seeds and lsim")
    ap.add_argument("--baseline-seeds", type=int, default=3, help="seeds of the lsim row")
    args = ap.parse_args()
    header("bench_ride: ride comfort, kds against the strongest baselines")
    vehicle = kds.Vehicle.paper("kds")
    spectral_rows(vehicle, max(args.repeat, 10))
    seeds = [args.seeds] + ([10_000] if args.slow and args.seeds != 10_000 else [])
    runs = monte_carlo_rows(vehicle, seeds, args.threads, args.repeat)
    if args.slow:
        lsim_rows(vehicle, runs, args.baseline_seeds)
    print(f"\n{load()} at the end")


if __name__ == "__main__":
    main()
