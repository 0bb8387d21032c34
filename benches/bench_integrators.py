"""Benchmark: work–precision of the integrators on the nonlinear paper VKDS.

Two cases — the 8 s fishhook (error in the peak roll) and a 60 s class-C road at 90 km/h
(error in the RMS vertical body acceleration) — each against a tight reference: RK4 from kds
at dt and dt/2 (5e-5 and 2.5e-5 s), Richardson-extrapolated ((16 x_{h/2} − x_h) / 15, sample by
sample). Rows: kds' RK4 at several dt, the adaptive Dormand–Prince at several rtol and the
exponential integrator (ETDRK4) at several fixed steps and error-controlled (no ``dt``) at
several rtol; min and median wall time of the repeats, the
relative error, the steps taken. Not a test: run it by hand::

    python benches/bench_integrators.py [--repeat 5] [--sample-dt 0.001]

Every method records the same samples (``--sample-dt``), and the error is measured on them.
The time of a row is the run itself (the call that integrates and records the samples); the
case's quantity is read from the result after the timing, because deriving a channel of the
samples is the same work for every method at the same samples — its time is the row's ``read
ms``. Other baselines (Numba, SciPy) are rows of the
same :class:`Table`: give :meth:`Table.add` a callable that runs the solver and one that reads
the case's quantity and the steps from what it returned (:attr:`Case.quantity` of a result, or
the same number computed from another solver's samples).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np

import kds
from kds import road, scenarios
from kds.simulation import SimResult

Result = TypeVar("Result")

#: The reference steps of the Richardson extrapolation (s).
REFERENCE_DT = (5e-5, 2.5e-5)


@dataclass
class Case:
    """One run to compare on: a scenario, its output samples and the quantity measured."""

    name: str
    vehicle: kds.Vehicle
    scenario: scenarios.Scenario
    sample_dt: float
    #: The compared quantity from the channels of a run.
    quantity: Callable[[dict[str, np.ndarray]], float]
    #: The channels the quantity reads (extrapolated sample by sample for the reference).
    channels: tuple[str, ...]
    reference: float = float("nan")
    #: |Richardson − finest RK4| / |reference|: what the reference itself is good to.
    reference_spread: float = float("nan")

    def simulate(self, method: str, **options: float) -> SimResult:
        return self.vehicle.simulate(
            self.scenario, method=method, sample_dt=self.sample_dt, **options
        )

    def of(self, result: SimResult) -> float:
        return self.quantity({c: np.asarray(result[c]) for c in self.channels})

    def compute_reference(self) -> None:
        coarse, fine = (self.simulate("rk4", dt=dt) for dt in REFERENCE_DT)
        extrapolated = {
            c: (16.0 * np.asarray(fine[c]) - np.asarray(coarse[c])) / 15.0 for c in self.channels
        }
        self.reference = self.quantity(extrapolated)
        self.reference_spread = abs(self.of(fine) - self.reference) / abs(self.reference)


@dataclass
class Row:
    case: str
    solver: str
    setting: str
    times: list[float]
    value: float
    error: float
    steps: int
    #: Time to read the quantity from the result (s), not in ``times``.
    read: float


@dataclass
class Table:
    """The work–precision table: one row per (case, solver, setting)."""

    repeat: int = 5
    rows: list[Row] = field(default_factory=list)

    def add(
        self,
        case: Case,
        solver: str,
        setting: str,
        run: Callable[[], Result],
        read: Callable[[Result], tuple[float, int]],
    ) -> Row:
        """Time ``run`` ``repeat`` times after one warm-up, then ``read`` the case's quantity
        and the steps taken from its result (timed once, apart), and add the row."""
        result = run()
        times = []
        for _ in range(self.repeat):
            t0 = time.perf_counter()
            result = run()
            times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        value, steps = read(result)
        read_time = time.perf_counter() - t0
        error = abs(value - case.reference) / abs(case.reference)
        row = Row(case.name, solver, setting, times, value, error, steps, read_time)
        self.rows.append(row)
        return row

    def add_kds(
        self, case: Case, method: str, setting: str, solver: str = "", **options: float
    ) -> Row:
        """A row of a kds method on ``case`` (``solver``: the row's name, default the
        method's)."""

        def read(result: SimResult) -> tuple[float, int]:
            return case.of(result), int(result.stats["steps"])

        name = solver or f"kds {method}"
        return self.add(case, name, setting, lambda: case.simulate(method, **options), read)

    def print(self) -> None:
        head = f"{'case':<22} {'solver':<19} {'setting':<14} {'min ms':>9} {'median':>9}"
        print(head + f" {'rel. error':>10} {'steps':>8} {'read ms':>8}")
        for r in self.rows:
            print(
                f"{r.case:<22} {r.solver:<19} {r.setting:<14} {min(r.times) * 1e3:9.2f} "
                f"{statistics.median(r.times) * 1e3:9.2f} {r.error:10.1e} {r.steps:8d} "
                f"{r.read * 1e3:8.2f}"
            )

    def speedup(self, case: str, tolerance: float, baseline: str, candidate: str) -> None:
        """Print the fastest row of ``candidate`` and of ``baseline`` within ``tolerance`` on
        ``case``, and their ratio of min times."""
        best: dict[str, Row] = {}
        for r in self.rows:
            if r.case != case or r.error > tolerance or r.solver not in (baseline, candidate):
                continue
            if r.solver not in best or min(r.times) < min(best[r.solver].times):
                best[r.solver] = r
        if len(best) < 2:
            print(f"{case}: no pair of rows within {tolerance:g}")
            return
        b, c = best[baseline], best[candidate]
        print(
            f"{case}, error <= {tolerance:g}: {candidate} {c.setting} {min(c.times) * 1e3:.2f} ms "
            f"vs {baseline} {b.setting} {min(b.times) * 1e3:.2f} ms: "
            f"{min(b.times) / min(c.times):.1f}x"
        )


def peak_roll(ch: dict[str, np.ndarray]) -> float:
    return float(np.max(np.abs(ch["roll"])))


def rms_acceleration(ch: dict[str, np.ndarray]) -> float:
    return float(np.sqrt(np.mean(ch["bounce_acc"] ** 2)))


def fishhook_case(vehicle: kds.Vehicle, sample_dt: float) -> Case:
    return Case("fishhook 8 s", vehicle, scenarios.fishhook(), sample_dt, peak_roll, ("roll",))


def road_case(vehicle: kds.Vehicle, sample_dt: float, road_dt: float) -> Case:
    """60 s of class-C road at 90 km/h (seed 1), sampled every ``road_dt`` s."""
    wheels = road.wheel_inputs(vehicle, "C", 90.0, 60.0, road_dt, seed=1)
    scenario = scenarios.from_series(wheels.t, road=wheels.z, name="class C, 90 km/h")
    return Case(
        "class-C road 60 s", vehicle, scenario, sample_dt, rms_acceleration, ("bounce_acc",)
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--sample-dt", type=float, default=1e-3, help="output spacing (s)")
    ap.add_argument("--road-dt", type=float, default=2e-3, help="road sample spacing (s)")
    ap.add_argument("--skip-road", action="store_true")
    args = ap.parse_args()

    vehicle = kds.Vehicle.paper()
    cases = [fishhook_case(vehicle, args.sample_dt)]
    if not args.skip_road:
        cases.append(road_case(vehicle, args.sample_dt, args.road_dt))
    table = Table(repeat=args.repeat)
    for case in cases:
        case.compute_reference()
        print(
            f"{case.name}: reference {case.reference:.15g} (Richardson RK4 {REFERENCE_DT}; "
            f"finest RK4 within {case.reference_spread:.1e})"
        )
        # 2e-4 s: the coarsest step under the stability limit (2.66e-4 s) on the 1 ms grid.
        # 5e-5 s is the coarse run of the reference itself: its error is an estimate.
        for dt in (2e-4, 1e-4, 5e-5):
            table.add_kds(case, "rk4", f"dt={dt:g}", dt=dt)
        for rtol in (1e-4, 1e-6, 1e-8):
            table.add_kds(case, "adaptive", f"rtol={rtol:g}", rtol=rtol)
        for dt in (4e-2, 2.5e-2, 2e-2, 1e-2, 5e-3, 2e-3, 1e-3):
            table.add_kds(case, "exponential", f"dt={dt:g}", dt=dt)
        # Without dt: steps chosen by the error estimate.
        for rtol in (1e-3, 1e-4, 1e-5, 1e-6):
            table.add_kds(case, "exponential", f"rtol={rtol:g}", "kds exp. (control)", rtol=rtol)
    print(
        f"(host: {os.cpu_count()} logical CPUs, load average {os.getloadavg()[0]:.1f}; "
        f"{args.repeat} repeats; samples every {args.sample_dt:g} s)"
    )
    table.print()
    for case in cases:
        for tol in (1e-6, 1e-8):
            table.speedup(case.name, tol, "kds rk4", "kds exponential")
            table.speedup(case.name, tol, "kds rk4", "kds exp. (control)")


if __name__ == "__main__":
    main()
