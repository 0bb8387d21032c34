"""Work–precision rows of the baselines: error in peak roll, error in RMS acceleration, wall time.

For the lead's table (``benches/bench_integrators.py`` joins these rows with kds' own): the
Numba RK4 at several steps, SciPy LSODA and Radau (Numba RHS and analytic Jacobian) at several
rtol, against a tight reference — SciPy DOP853 at rtol 1e-12 on the Numba RHS. Two cases: the
8 s fishhook (:func:`fishhook_case`) and a 60 s nonlinear class-C road run (:func:`road_case`,
the road synthesized by kds itself).

The metrics are those of kds' channels: the peak of |roll| (``r["roll"]``) and the RMS of an
acceleration (the RHS at each sample): the body's vertical ``r["bounce_acc"]`` on the road,
``r["roll_acc"]`` in the fishhook (whose bounce is zero by symmetry), over the samples of a run
every ``SAMPLE_DT`` (1 ms); :meth:`Case.kds_metrics` takes them from a kds result. Errors are
relative to the reference. With few input samples (a manoeuvre) a SciPy run is split at them,
so that no step crosses one (:func:`lsoda_default_trap` shows why); with many (a road) it is
one span under SciPy's own step control. The reference of the road case is best the
Richardson-extrapolated RK4 (DOP853 at 1e-12 through SciPy takes ~11 s per simulated second;
the two agree to 6e-12 in peak roll and 7e-11 in RMS acceleration on a 5 s road).

Needs Numba (``pip install ".[bench]"``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

import kds
from kds import road, scenarios

from . import numba_model as nm
from .model_constants import fixed_step_grid, pack, signal_arrays
from .timing import Timing, timed

SAMPLE_DT = 1e-3
#: Inputs with at most this many samples are integrated segment by segment by SciPy.
SPLIT_BELOW = 1000
#: kds' default absolute tolerance per kind of state, times rtol (see ``kds.simulate``).
ATOL_SCALE = {"position": 1e-2, "velocity": 1e-1, "pressure": 1e5, "flow": 1e-5}
#: The acceleration channels a case may take the RMS of, by their coordinate in q.
ACCELERATIONS = {"bounce_acc": 0, "roll_acc": 2}


@dataclass
class Case:
    """One run to compare methods on: the vehicle, its inputs, the samples and the metrics'
    reference (filled by :func:`reference`)."""

    name: str
    vehicle: kds.Vehicle
    scenario: scenarios.Scenario
    t_end: float
    constants: np.ndarray = field(repr=False)
    signal: tuple[np.ndarray, ...] = field(repr=False)
    sample_t: np.ndarray = field(repr=False)
    #: The kds channel whose RMS is the second metric: "bounce_acc" (z̈_s) or "roll_acc" (φ̈).
    acceleration: str = "bounce_acc"
    reference: tuple[float, float] | None = None
    reference_seconds: float = float("nan")

    @classmethod
    def of(
        cls,
        name: str,
        vehicle: kds.Vehicle,
        scenario: scenarios.Scenario,
        acceleration: str = "bounce_acc",
    ) -> Case:
        times, values = scenario.inputs(vehicle)
        t_end = scenario.duration
        n = round(t_end / SAMPLE_DT)
        case = cls(
            name,
            vehicle,
            scenario,
            t_end,
            pack(vehicle),
            signal_arrays(times, values),
            np.arange(n + 1) * SAMPLE_DT,
            acceleration,
        )
        case.metrics(case.vehicle.equilibrium()[None, :].repeat(n + 1, 0))  # compile Numba
        nm.jacobian(case.constants, case.vehicle.equilibrium())
        return case

    def metrics(self, states: np.ndarray) -> tuple[float, float]:
        """(peak |roll| in rad, RMS of the ``acceleration`` channel) of states at the sample
        times."""
        times, values, _ = self.signal
        u = np.column_stack([np.interp(self.sample_t, times, values[:, k]) for k in range(5)])
        nq = 11 if self.vehicle.suspension == "kds" else 7
        row = nq + ACCELERATIONS[self.acceleration]
        acc = nm.rhs_many(self.constants, np.ascontiguousarray(states), u)[:, row]
        return float(np.max(np.abs(states[:, 2]))), float(np.sqrt(np.mean(acc**2)))

    def kds_metrics(self, result: kds.simulation.SimResult) -> tuple[float, float]:
        """The same two metrics of a kds run of this case (sampled every ``SAMPLE_DT``)."""
        acc = result[self.acceleration]
        return float(np.max(np.abs(result["roll"]))), float(np.sqrt(np.mean(acc**2)))

    def errors(self, states: np.ndarray) -> tuple[float, float]:
        """Relative errors of the two metrics against the reference."""
        if self.reference is None:
            raise ValueError(f"{self.name}: compute the reference first")
        got = self.metrics(states)
        return tuple(abs(g - r) / abs(r) for g, r in zip(got, self.reference))  # type: ignore[return-value]


def fishhook_case(vehicle: kds.Vehicle | None = None) -> Case:
    """The 8 s fishhook of the paper VKDS (MODEL.md §6); its bounce is zero by symmetry, so
    the acceleration metric is the roll acceleration."""
    v = vehicle or kds.Vehicle.paper()
    return Case.of("fishhook 8 s", v, scenarios.fishhook(), "roll_acc")


def road_scenario(
    vehicle: kds.Vehicle,
    duration: float = 60.0,
    road_class: str = "C",
    speed_kmh: float = 90.0,
    seed: int = 1,
    sample_dt: float = SAMPLE_DT,
) -> scenarios.Scenario:
    """An ISO 8608 road under the four wheels, synthesized by kds (``kds.road.wheel_inputs``),
    as a kds scenario: pass the same object to ``vehicle.simulate`` for kds' rows."""
    w = road.wheel_inputs(vehicle, road_class, speed_kmh, duration, sample_dt, seed)
    return scenarios.from_series(w.t, road=w.z, name=f"class {road_class} road")


def road_case(vehicle: kds.Vehicle | None = None, duration: float = 60.0) -> Case:
    """A nonlinear run of ``duration`` s on a class-C road at 90 km/h (seed 1)."""
    v = vehicle or kds.Vehicle.paper()
    return Case.of(f"class C road {duration:g} s", v, road_scenario(v, duration))


def default_atol(vehicle: kds.Vehicle, rtol: float) -> np.ndarray:
    """kds' default absolute tolerance per state (positions, velocities, pressures, flows)."""
    nq = 11 if vehicle.suspension == "kds" else 7
    scale = [ATOL_SCALE["position"]] * nq + [ATOL_SCALE["velocity"]] * nq
    if vehicle.suspension == "kds":
        scale += [ATOL_SCALE["pressure"]] * 6 + [ATOL_SCALE["flow"]] * 4
    return rtol * np.array(scale)


def scipy_run(
    case: Case, method: str, rtol: float, *, split: bool | None = None, **options: object
) -> tuple[np.ndarray, int, bool]:
    """``solve_ivp`` of the case with the Numba RHS (and its Jacobian for the implicit
    methods). Returns the states at the sample times, the RHS evaluations and ``success``.

    ``split`` (default: the input has at most ``SPLIT_BELOW`` samples) integrates between
    consecutive input samples: from rest, nothing else keeps a solver from stepping over a
    manoeuvre (:func:`lsoda_default_trap`). A road excites every state from t = 0, so a run on
    one is one span with SciPy's step control (``max_step`` in ``options`` bounds it)."""
    times, values, slopes = case.signal
    c = case.constants

    def fun(t: float, x: np.ndarray) -> np.ndarray:
        return nm.rhs_at(t, x, c, times, values, slopes)

    def jac(t: float, x: np.ndarray) -> np.ndarray:
        return nm.jacobian(c, x)

    kwargs: dict[str, object] = {"method": method, "rtol": rtol}
    kwargs["atol"] = options.pop("atol", default_atol(case.vehicle, rtol))
    if method in ("Radau", "BDF", "LSODA"):
        kwargs["jac"] = jac
    kwargs.update(options)
    split = times.size <= SPLIT_BELOW if split is None else split
    inner = times[(times > 0) & (times < case.t_end)]
    edges = np.concatenate([[0.0], inner, [case.t_end]]) if split else np.array([0.0, case.t_end])
    x = case.vehicle.equilibrium()
    out = np.empty((case.sample_t.size, x.size))
    nfev, success, filled = 0, True, 0
    eps = 1e-9 * case.t_end  # a sample this close to a segment's end belongs to the next
    for a, b in zip(edges[:-1], edges[1:]):
        hi = int(np.searchsorted(case.sample_t, b - eps, "right"))
        # The segment's samples, then its end (the next segment's start state).
        t_eval = np.append(np.maximum(case.sample_t[filled:hi], a), b)
        sol = solve_ivp(fun, (a, b), x, t_eval=t_eval, **kwargs)  # type: ignore[call-overload]
        nfev += sol.nfev
        success &= bool(sol.success)
        if not sol.success:
            break
        out[filled:hi] = sol.y[:, :-1].T
        filled, x = hi, sol.y[:, -1]
    out[filled:] = x  # the sample at t_end
    return out, nfev, success


def reference(case: Case, method: str = "DOP853", tol: float = 1e-12) -> tuple[float, float]:
    """The case's reference metrics: SciPy ``DOP853`` at rtol ``tol`` (atol = tol × kds' scale)
    on the Numba RHS, or ``"richardson"``: the Numba RK4 at dt = ``tol`` and ``tol``/2,
    Richardson-extrapolated (y = y_½ + (y_½ − y₁)/15), far cheaper on a long road run."""
    t0 = time.perf_counter()
    if method == "DOP853":
        states, _, ok = scipy_run(case, "DOP853", tol)
        if not ok:
            raise RuntimeError(f"{case.name}: the DOP853 reference failed")
    elif method == "richardson":
        coarse, fine = numba_rk4_states(case, tol), numba_rk4_states(case, tol / 2)
        states = fine + (fine - coarse) / 15.0
    else:
        raise ValueError(f"reference method must be 'DOP853' or 'richardson', got {method!r}")
    case.reference_seconds = time.perf_counter() - t0
    case.reference = case.metrics(states)
    return case.reference


def numba_rk4_states(case: Case, dt: float) -> np.ndarray:
    """The states at the sample times of a Numba RK4 run of the case at step ``dt``."""
    times, values, slopes = case.signal
    x0 = case.vehicle.equilibrium()
    steps, stride = fixed_step_grid(case.t_end, dt, SAMPLE_DT)
    out = np.empty((steps // stride + 1, x0.size))
    nm.rk4_run(case.constants, times, values, slopes, dt, steps, stride, x0, out)
    return out


def numba_rk4_rows(case: Case, dts: Sequence[float], repeat: int = 5) -> list[dict[str, object]]:
    """Rows of the Numba RK4 at each step (wall time: min and median of ``repeat`` runs)."""
    times, values, slopes = case.signal
    x0 = case.vehicle.equilibrium()
    rows = []
    for dt in dts:
        steps, stride = fixed_step_grid(case.t_end, dt, SAMPLE_DT)
        out = np.empty((steps // stride + 1, x0.size))
        t = timed(
            lambda dt=dt, steps=steps, stride=stride, out=out: nm.rk4_run(
                case.constants, times, values, slopes, dt, steps, stride, x0, out
            ),
            repeat,
            warmup=False,  # compiled by Case.of
        )
        rows.append(_row(case, "Numba RK4", f"dt={dt:g}", out, t, 4 * steps))
    return rows


def scipy_rows(
    case: Case, method: str, rtols: Sequence[float], repeat: int = 5
) -> list[dict[str, object]]:
    """Rows of ``solve_ivp(method)`` with the Numba RHS (and Jacobian) at each rtol."""
    rows = []
    for rtol in rtols:
        t = timed(lambda rtol=rtol: scipy_run(case, method, rtol), repeat, warmup=False)
        states, nfev, ok = t.result
        label = f"SciPy {method} (Numba RHS{' + Jacobian' if method != 'DOP853' else ''})"
        rows.append(_row(case, label, f"rtol={rtol:g}", states, t, nfev, ok))
    return rows


def _row(
    case: Case,
    method: str,
    setting: str,
    states: np.ndarray,
    timing: Timing,
    rhs_evaluations: int,
    success: bool = True,
) -> dict[str, object]:
    roll_err, acc_err = case.errors(states) if success else (float("nan"), float("nan"))
    return {
        "case": case.name,
        "method": method,
        "setting": setting,
        "peak_roll_error": roll_err,
        "rms_acc_error": acc_err,
        "wall_s": timing.best,
        "wall_median_s": timing.median,
        "repeats": timing.repeat,
        "rhs_evaluations": rhs_evaluations,
    }


def lsoda_default_trap(case: Case) -> dict[str, object]:
    """LSODA exactly as ``solve_ivp(fun, (0, t_end), x0, method="LSODA")`` with its defaults
    (rtol 1e-3, atol 1e-6, no max_step): from rest its error estimate is zero, the step grows
    past the whole manoeuvre, and it reports success with (almost) no roll."""
    states, nfev, ok = scipy_run(
        case, "LSODA", 1e-3, split=False, atol=1e-6, max_step=np.inf, jac=None
    )
    peak, _ = case.metrics(states)
    return {"success": ok, "peak_roll": peak, "rhs_evaluations": nfev}


def baseline_rows(
    case: Case,
    rk4_dts: Sequence[float] = (2.5e-4, 2e-4, 1e-4, 5e-5),
    rtols: Sequence[float] = (1e-4, 1e-6, 1e-8),
    methods: Sequence[str] = ("LSODA", "Radau"),
    repeat: int = 5,
) -> list[dict[str, object]]:
    """Every baseline row of one case (its reference computed first if missing): the Numba
    RK4 at ``rk4_dts`` (a step above the stability limit gives non-finite errors), then each
    SciPy method at each rtol. ``pandas.DataFrame(rows)`` makes the table."""
    if case.reference is None:
        reference(case, "richardson" if case.signal[0].size > SPLIT_BELOW else "DOP853")
    rows = numba_rk4_rows(case, rk4_dts, repeat)
    for method in methods:
        rows += scipy_rows(case, method, rtols, repeat)
    return rows
