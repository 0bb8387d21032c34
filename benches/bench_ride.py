"""Ride-comfort benchmark: kds against the baselines a user would otherwise write.

    python benches/bench_ride.py [--seeds 1000] [--duration 10] [--baseline-seeds 3] [--threads N]

Case: linear VKDS (32 states), ISO 8608 class C, 90 km/h, Wk-weighted RMS vertical
acceleration at the CG.

- kds time method: ``seeds`` × ``duration`` s (+ 2 s warm-up) Monte Carlo, dt = 2 ms, exact FOH
  discretization with the Wk filter appended, seeds in a rayon pool of ``--threads`` threads
  (default: RAYON_NUM_THREADS or all cores).
- baseline: ``scipy.signal.lsim`` (FOH) of the same 32-state model on the same wheel inputs
  plus ``scipy.signal.sosfilt`` of the bilinear Wk, for a few seeds, extrapolated.
- kds spectral method vs a NumPy loop of dense complex solves on 2000 log-spaced frequencies.

Not a test: prints timings and ratios. Targets: time method < 10 s, spectral < 50 ms.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from scipy.signal import lsim, sosfilt

import kds
from kds import ride, road


def best_of(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=1000)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--baseline-seeds", type=int, default=3)
    ap.add_argument("--threads", type=int, default=None, help="threads of the Monte Carlo")
    args = ap.parse_args()

    veh = kds.Vehicle.paper("kds")
    speed, cls, dt, warm = 90.0, "C", ride.DEFAULT_DT, ride.DEFAULT_WARMUP
    threads = args.threads or os.environ.get("RAYON_NUM_THREADS", f"all ({os.cpu_count()})")
    print(
        f"VKDS ({veh.n_states} states), class {cls}, {speed} km/h, Wk, dt = {dt} s, "
        f"threads: {threads}"
    )

    # --- time domain -------------------------------------------------------------------
    ride.rms_acceleration(
        veh, cls, speed, "Wk", "time", seeds=2, duration=1.0, threads=args.threads
    )  # warm caches
    t0, c0 = time.perf_counter(), time.process_time()
    mc = ride.rms_acceleration(
        veh,
        cls,
        speed,
        "Wk",
        "time",
        seeds=args.seeds,
        duration=args.duration,
        threads=args.threads,
    )
    t_kds, cpu_kds = time.perf_counter() - t0, time.process_time() - c0
    exact = ride.rms_acceleration(veh, cls, speed, "Wk").value
    print(
        f"kds time method: {args.seeds} seeds x {args.duration} s: {t_kds:.2f} s "
        f"wall ({cpu_kds:.2f} s CPU, {t_kds / args.seeds * 1e3:.2f} ms/seed); RMS {mc.value:.4f} "
        f"[{mc.ci_low:.4f}, {mc.ci_high:.4f}] m/s^2, spectral {exact:.4f}"
    )

    lin = veh.linearize()
    nq = 11
    c = lin.A[nq][None, :]
    d = lin.B[nq, :4][None, :]
    sos = ride.weighting_sos("Wk", 1 / dt)
    n_steps = round((args.duration + warm) / dt) + 1
    t_base, rms_base = 0.0, []
    for seed in range(args.baseline_seeds):
        inputs = road.wheel_inputs(veh, cls, speed, args.duration + warm, dt, seed)
        t = time.perf_counter()
        _, y, _ = lsim((lin.A, lin.B[:, :4], c, d), inputs.z, inputs.t, interp=True)
        yw = sosfilt(sos, y)
        t_base += time.perf_counter() - t
        rms_base.append(np.sqrt(np.mean(yw[round(warm / dt) :] ** 2)))
    per_seed = t_base / args.baseline_seeds
    t_base_all = per_seed * args.seeds
    print(
        f"baseline scipy.signal.lsim + sosfilt: {per_seed * 1e3:.1f} ms/seed ({n_steps} steps), "
        f"extrapolated to {args.seeds} seeds: {t_base_all:.1f} s; RMS of its seeds "
        f"{np.round(rms_base, 4).tolist()}"
    )
    print(f"  ratio lsim / kds time method: {t_base_all / t_kds:.1f}x (wall clock)")
    print(
        f"  (load average now: {', '.join(f'{x:.1f}' for x in os.getloadavg())}; other work on the "
        "machine inflates the wall clock)"
    )

    # --- spectral ------------------------------------------------------------------------
    t_spec = best_of(lambda: ride.rms_acceleration(veh, cls, speed, "Wk"), 7)
    v = speed / 3.6
    spec = road.spectrum(cls)
    f = np.geomspace(0.011 * v, 2.83 * v, 2000)
    eye = np.eye(lin.n_states)
    b4 = lin.B[:, :4]

    def numpy_spectral() -> float:
        w2 = np.abs(ride.weighting("Wk", f)) ** 2
        out = np.empty_like(f)
        for i, fi in enumerate(f):
            s = 2j * np.pi * fi
            h = (c @ np.linalg.solve(s * eye - lin.A, b4))[0] + d[0]
            e = np.exp(-s * (veh.a + veh.b) / v)
            hl, hr = h[0] + h[2] * e, h[1] + h[3] * e
            out[i] = abs(hl) ** 2 + abs(hr) ** 2
        return float(np.sqrt(np.trapezoid(w2 * spec(f / v) / v * out, f)))

    t_np = best_of(numpy_spectral, 2)
    print(
        f"kds spectral method: {t_spec * 1e3:.1f} ms (RMS {exact:.5f}); NumPy dense-solve loop "
        f"(2000 frequencies): {t_np * 1e3:.0f} ms (RMS {numpy_spectral():.5f}); "
        f"ratio {t_np / t_spec:.1f}x"
    )


if __name__ == "__main__":
    main()
