"""An NSGA-II search of 40 designs × 25 generations over the fishhook and the spectral ride.

    python benches/bench_design.py              # default executor (a worker thread per core)

Five free parameters (P_0, V_p, K_h_f, K_h_r, R_v), objectives the fishhook's peak roll and
the class C, 90 km/h Wk ride: 1000 evaluations, each one nonlinear RK4 fishhook (8 s) and one
spectral ride value, every population stored as a study. The script times one evaluation
directly, runs the search and reports its wall time against the target of 2 min on the
project's 2 cores, with the machine's load.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np

import kds
from kds import ride, scenarios
from kds.design import optimize
from kds.simulation import default_dt, simulate_batch

TARGET_S = 120.0
FREE = {
    "P_0": (22e5, 80e5),
    "V_p": (0.2e-3, 2.0e-3, "log"),
    "K_h_f": (5e3, 60e3, "log"),
    "K_h_r": (2e3, 30e3, "log"),
    "R_v": (1e8, 1e10, "log"),
}
OBJECTIVES = ["min fishhook.peak_roll_deg", "min ride.C.90.rms_Wk"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--population", type=int, default=40)
    parser.add_argument("--generations", type=int, default=25)
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args()
    v = kds.Vehicle.paper()
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        simulate_batch([(v, scenarios.fishhook())], dt=default_dt(v), threads=1)
        ride.rms_acceleration(v, "C", 90.0, "Wk")
        times.append(time.perf_counter() - t0)
    one = float(np.median(times))
    n = args.population * args.generations
    load = os.getloadavg()
    with tempfile.TemporaryDirectory() as store:
        t0 = time.perf_counter()
        r = optimize(
            v,
            FREE,
            OBJECTIVES,
            population=args.population,
            generations=args.generations,
            store=store,
            workers=args.workers,
        )
        wall = time.perf_counter() - t0
    cores = os.cpu_count() or 1
    print(f"load average before: {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} on {cores} cores")
    print(f"one evaluation (fishhook RK4 + spectral ride, one thread): median {one * 1e3:.0f} ms")
    print(
        f"NSGA-II {args.population} × {args.generations} = {len(r.evaluations)} evaluations "
        f"(+1 preset): {wall:.1f} s wall (target < {TARGET_S:.0f} s: "
        f"{'met' if wall < TARGET_S else 'NOT met'}); serial estimate {n * one:.0f} s, "
        f"ideal on {cores} cores {n * one / cores:.0f} s"
    )
    best = r.pareto["fishhook.peak_roll_deg"].min()
    print(
        f"Pareto set {len(r.pareto)}; peak roll {r.preset['fishhook.peak_roll_deg']:.2f}° "
        f"(preset) → {best:.2f}° (least in the set)"
    )
    print(f"load average after: {' '.join(f'{x:.1f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
