"""What reading channels of a result costs: one channel, the study's manoeuvre metrics, every
channel — each on a fresh 8 s nonlinear VKDS fishhook result (RK4, default sample_dt: 8,001
samples), min and median of repeats.

    python benches/bench_channels.py [--repeats 20]
"""

from __future__ import annotations

import argparse
import copy
import os
import statistics
import time
from collections.abc import Callable

import kds
from kds import scenarios
from kds.simulation import SimResult
from kds.study.metrics import _manoeuvre_metrics


def per_result(result: SimResult, read: Callable[[SimResult], object], repeats: int) -> list[float]:
    """Seconds of ``read`` on a copy of ``result`` with nothing derived yet, per repeat."""
    times = []
    for _ in range(repeats):
        fresh = copy.copy(result)
        fresh.__setstate__(fresh.__getstate__())  # an empty channel cache
        t0 = time.perf_counter()
        read(fresh)
        times.append(time.perf_counter() - t0)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    result = kds.Vehicle.paper().simulate(scenarios.fishhook(duration=8.0))
    print(
        f"kds {kds.__version__}, fishhook 8 s, {len(result)} samples, "
        f"load average {os.getloadavg()[0]:.2f}"
    )
    reads: dict[str, Callable[[SimResult], object]] = {
        'result["roll"]': lambda r: r["roll"],
        'result["roll_acc"] (needs ẋ)': lambda r: r["roll_acc"],
        "study manoeuvre metrics (18 channels)": _manoeuvre_metrics,
        "every channel (to_frame)": lambda r: r.to_frame(),
    }
    for what, read in reads.items():
        t = per_result(result, read, args.repeats)
        print(f"{what:40s} min {1e3 * min(t):7.3f} ms  median {1e3 * statistics.median(t):7.3f} ms")


if __name__ == "__main__":
    main()
