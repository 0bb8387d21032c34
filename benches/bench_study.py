"""Study engine throughput against calling the Rust batches directly, in one run.

    python benches/bench_study.py                 # all three comparisons
    python benches/bench_study.py --skip-dask     # without the Dask LocalCluster

1. A local study of 2,000 ride runs (100 designs × 20 road seeds, class C, 90 km/h, 20 s, Wk,
   time domain) against the Rust Monte-Carlo batch called directly on the same runs (same
   seeds, 2 threads): the study's share of the direct throughput (target ≥ 85 %), and the
   values compared bit for bit.
2. 1,000 nonlinear fishhook designs (RK4) as a local study (target < 60 s on 2 cores), beside
   ``simulate_batch`` on the same designs; and the same study by the error-controlled
   exponential method (``method = "exponential"``), its peak roll against RK4's.
3. The ride study of 1. on a 2-worker Dask LocalCluster: its share of the local study's
   throughput (target ≥ 70 %).
"""

from __future__ import annotations

import argparse
import copy
import os
import shutil
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

import kds
from kds import ride, scenarios, study
from kds.study.spec import Study, run_seed

RIDE_SPEC: dict[str, Any] = {
    "study": {"name": "bench-ride", "seed": 11},
    "factors": {"V_p": {"bounds": [0.4e-3, 0.9e-3]}},
    "sampling": {"method": "grid", "n": 100, "replicates": 20},
    "analysis": [
        {"kind": "ride", "road_class": "C", "speed_kmh": 90, "weighting": "Wk",
         "duration_s": 20.0}
    ],
}  # fmt: skip

FISHHOOK_SPEC: dict[str, Any] = {
    "study": {"name": "bench-fishhook", "seed": 12},
    "factors": {
        "P_0": {"bounds": [25e5, 45e5]},
        "V_p": {"bounds": [0.4e-3, 0.9e-3]},
        "K_h_f": {"bounds": [15e3, 25e3]},
    },
    "sampling": {"method": "lhs", "n": 1000, "replicates": 1},
    "analysis": [{"kind": "manoeuvre", "scenario": "fishhook"}],
}


def timed(work: Any) -> tuple[float, Any]:
    t0 = time.perf_counter()
    out = work()
    return time.perf_counter() - t0, out


def direct_ride(s: Study, threads: int) -> np.ndarray:
    designs = s.designs()
    values = []
    for d, row in designs.iterrows():
        vehicle = s.vehicle.replace(**row.to_dict())
        seeds = [run_seed(s.seed, int(d), r) for r in range(s.replicates)]  # type: ignore[call-overload]
        values.append(
            ride.per_seed_rms(vehicle, "C", 90, "Wk", seeds=seeds, duration=20.0, threads=threads)
        )
    return np.concatenate(values)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-dask", action="store_true")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    # Low precharges empty an accumulator in the fishhook: the study records it as a warning
    # row; the direct batch would print one warning per design.
    warnings.simplefilter("ignore", kds.simulation.SimulationWarning)
    cores = args.workers
    root = Path(tempfile.mkdtemp(prefix="kds-bench-study-"))
    print(f"kds {kds.__version__}, {cores} workers, load average {os.getloadavg()[0]:.2f}")
    try:
        s = Study.from_dict(RIDE_SPEC)
        t_direct, direct = timed(lambda: direct_ride(s, cores))
        t_local, frame = timed(lambda: s.run(root / "ride", workers=cores, progress=False))
        same = np.array_equal(frame["ride.C.90.rms_Wk"].to_numpy(), direct)
        print(
            f"ride, {s.n_runs} runs × 20 s: direct Rust batch {t_direct:.2f} s "
            f"({s.n_runs / t_direct:.1f} runs/s), local study {t_local:.2f} s "
            f"({s.n_runs / t_local:.1f} runs/s): {t_direct / t_local:.0%} of direct "
            f"(target ≥ 85 %); values identical: {same}"
        )

        f = Study.from_dict(FISHHOOK_SPEC)
        vehicles = [f.vehicle.replace(**row.to_dict()) for _, row in f.designs().iterrows()]
        # In batches of 100: all 1000 trajectories at once would exceed the memory limit.
        t_batch, _ = timed(
            lambda: [
                kds.simulation.simulate_batch(
                    [(v, scenarios.fishhook()) for v in vehicles[i : i + 100]], threads=cores
                )
                for i in range(0, len(vehicles), 100)
            ]
        )
        t_fish, fish = timed(lambda: f.run(root / "fishhook", workers=cores, progress=False))
        counts = fish["status"].value_counts().to_dict()
        print(
            f"fishhook, {f.n_runs} nonlinear RK4 designs: local study {t_fish:.1f} s "
            f"(target < 60 s; {counts}), simulate_batch alone {t_batch:.1f} s"
        )
        exp_spec = copy.deepcopy(FISHHOOK_SPEC)
        exp_spec["analysis"][0]["method"] = "exponential"
        fe = Study.from_dict(exp_spec)
        t_exp, fexp = timed(lambda: fe.run(root / "fishhook-exp", workers=cores, progress=False))
        rk4_roll = fish["fishhook.peak_roll_deg"].to_numpy()
        exp_roll = fexp["fishhook.peak_roll_deg"].to_numpy()
        print(
            f"fishhook, the same {fe.n_runs} designs by the error-controlled exponential method: "
            f"local study {t_exp:.1f} s; peak roll against RK4's within "
            f"{np.nanmax(np.abs(exp_roll / rk4_roll - 1)):.1e} (relative)"
        )

        if not args.skip_dask:
            from dask.distributed import Client, LocalCluster

            with (
                LocalCluster(
                    n_workers=cores, threads_per_worker=1, dashboard_address=None
                ) as cluster,
                Client(cluster) as client,
            ):  # type: ignore[no-untyped-call]
                client.run(lambda: __import__("kds.study"))  # workers import kds once, untimed
                t_dask, dframe = timed(
                    lambda: s.run(root / "ride-dask", executor=client, progress=False)
                )
            same = np.array_equal(dframe["ride.C.90.rms_Wk"].to_numpy(), direct)
            print(
                f"ride on a {cores}-worker Dask LocalCluster: {t_dask:.2f} s "
                f"({s.n_runs / t_dask:.1f} runs/s): {t_local / t_dask:.0%} of the local "
                f"study (target ≥ 70 %); values identical: {same}"
            )
        print(study.status(root / "ride"))
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
