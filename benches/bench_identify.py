"""The 16-start VKDS fit to the paper's Table 1 (every identified parameter free).

    python benches/bench_identify.py            # default executor (a process per core)
    python benches/bench_identify.py --workers 1

Modal evaluations (the eigen-decomposition of the 32-state A, the pairing and the residuals)
are the inner loop: the script times one, counts the fit's, and reports the wall time of the
whole fit against the target of 30 s on the project's 2 cores, with the machine's load.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import kds
from kds.identify import fit_modes
from kds.identify.fit import _bounds, _Problem
from kds.identify.paper import identified_free, paper_targets

TARGET_S = 30.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=None, help="processes (default: cores)")
    parser.add_argument("--starts", type=int, default=16)
    args = parser.parse_args()
    vehicle = kds.Vehicle.paper()
    free = identified_free("kds")
    targets = paper_targets("kds")
    lower, upper = _bounds(vehicle, free, None)
    problem = _Problem(vehicle, targets, tuple(free), lower, upper, (100.0, 100.0, 20.0))
    x = np.log([vehicle.params[n] for n in free])
    times = []
    for _ in range(200):
        t0 = time.perf_counter()
        problem.residuals(x)
        times.append(time.perf_counter() - t0)
    one = float(np.median(times))
    load = os.getloadavg()
    t0 = time.perf_counter()
    fit = fit_modes(vehicle, targets, free, starts=args.starts, workers=args.workers)
    wall = time.perf_counter() - t0
    cores = os.cpu_count() or 1
    print(f"load average before: {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} on {cores} cores")
    print(f"one modal evaluation (eig + pairing + residuals): median {one * 1e3:.2f} ms of 200")
    print(
        f"{args.starts}-start fit of {len(free)} parameters: {fit.evaluations} evaluations, "
        f"{wall:.1f} s wall (target < {TARGET_S:.0f} s: {'met' if wall < TARGET_S else 'NOT met'});"
        f" evaluations × median = {fit.evaluations * one:.1f} s of one core"
    )
    print(
        f"best cost {fit.cost:.2f} (preset {fit.start_cost:.2f}); "
        f"{fit.best_start_share:.0%} of starts at the best optimum"
    )
    print(f"load average after: {' '.join(f'{v:.1f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
