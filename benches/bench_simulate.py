"""Benchmark of the nonlinear runs against the strongest baselines, timed in the same run.

    python benches/bench_simulate.py [--repeat 5] [--batch 64] [--threads 2] [--slow]

Rows (min and median of ``--repeat`` calls each, after one untimed call):

1. The 8 s fishhook of the nonlinear paper VKDS, RK4 at dt = 1e-4 s (80 000 steps): kds
   against a Numba ``@njit`` port of the same RHS and loop and a plain C port (gcc -O3
   -march=native, no FMA contraction), both in ``benches/baselines/``. Their peak roll must
   equal kds' to 1e-12 rad (asserted; the difference is printed).
2. The same against SciPy's stiff solvers with the Numba RHS and its analytic Jacobian,
   ``solve_ivp(method="Radau" | "LSODA", rtol=1e-6)`` split at the input's break points, each
   row with its error in peak roll against a Richardson-extrapolated RK4 reference; and LSODA's
   default trap: with SciPy's defaults it steps over the whole manoeuvre and reports success.
3. ``--batch`` fishhooks with different parameters (P_0 × K_h,f on a grid) on ``--threads``
   threads: ``kds.simulation.simulate_batch`` against a Numba ``prange`` batch and the C port
   under OpenMP (results compared run by run).
4. One ``--long`` s nonlinear run (800 s, samples every 1 ms) and one of an hour (samples every
   10 ms): wall time and the peak resident memory of a child
   process that only runs it, against the size of the arrays it returns. No baseline.

``--slow`` adds the old baseline, SciPy RK45 on a pure-NumPy RHS (minutes). The Numba and C rows
are skipped with a message when numba (``pip install ".[bench]"``) or gcc is missing.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

import numpy as np
from _bench import c_baseline, header, load, numba_baseline, row, timed
from scipy.integrate import solve_ivp

import kds
from kds import scenarios

DT = 1e-4
SAMPLE_DT = 1e-3
RTOL_STIFF = 1e-6
#: How closely the ports must reproduce kds' peak roll (rad): they repeat its arithmetic.
PEAK_ROLL_MATCH = 1e-12


def peak_roll(roll: np.ndarray) -> float:
    return float(np.max(np.abs(roll)))


def port_inputs(
    vehicles: list[kds.Vehicle], scenario: scenarios.Scenario
) -> tuple[np.ndarray, ...]:
    """Constants (runs × 48), the shared input times, values and slopes (runs × samples × 5)
    and the initial states of the ports, from kds itself."""
    from baselines.model_constants import pack, signal_arrays

    signals = [signal_arrays(*scenario.inputs(v, dt=DT)) for v in vehicles]
    times = signals[0][0]
    if any(s[0].shape != times.shape or np.any(s[0] != times) for s in signals):
        raise ValueError("the batch's inputs need one time grid")
    return (
        np.array([pack(v) for v in vehicles]),
        times,
        np.array([s[1] for s in signals]),
        np.array([s[2] for s in signals]),
        np.array([v.equilibrium() for v in vehicles]),
    )


def fishhook_rows(vehicle: kds.Vehicle, scenario: scenarios.Scenario, repeat: int) -> None:
    from baselines.model_constants import fixed_step_grid

    print(f"\n1. 8 s fishhook, nonlinear VKDS, RK4 dt = {DT:g} s")
    kds_run = timed(lambda: vehicle.simulate(scenario, dt=DT), repeat)
    result = kds_run.result
    steps = result.stats["steps"]
    kds_peak = peak_roll(result["roll"])
    print(
        f"  kds: {kds_run} ({kds_run.best / steps * 1e9:.0f} ns/step), peak roll "
        f"{kds_peak:.15f} rad"
    )
    c, times, values, slopes, x0 = port_inputs([vehicle], scenario)
    steps, stride = fixed_step_grid(scenario.duration, DT, SAMPLE_DT)
    out = np.empty((steps // stride + 1, x0.shape[1]))
    ports = []
    nm = numba_baseline()
    if nm is not None:
        ports.append(("Numba @njit RK4", nm.rk4_run))
    cm = c_baseline()
    if cm is not None:
        ports.append(("C RK4 (gcc -O3 -march=native)", cm.rk4_run))
    for name, run in ports:
        t = timed(
            lambda run=run: run(c[0], times, values[0], slopes[0], DT, steps, stride, x0[0], out),
            repeat,
        )
        diff = abs(peak_roll(out[:, 2]) - kds_peak)
        assert diff <= PEAK_ROLL_MATCH, f"{name}: peak roll differs from kds' by {diff:.1e} rad"
        row(
            "fishhook RK4",
            kds_run,
            name,
            t,
            f"{t.best / steps * 1e9:.0f} ns/step; |peak roll - kds| = {diff:.1e} rad, "
            f"max |roll - kds| over the run {np.max(np.abs(out[:, 2] - result['roll'])):.1e}",
        )


def stiff_rows(vehicle: kds.Vehicle, repeat: int) -> None:
    print(f"\n2. the same fishhook: kds RK4 against SciPy's stiff solvers at rtol {RTOL_STIFF:g}")
    if numba_baseline() is None:
        return
    from baselines import work_precision as wp

    case = wp.fishhook_case(vehicle)
    # The analytic Jacobian at equilibrium is kds' linear A (derived from the energies).
    a = vehicle.linearize().A
    jac = wp.nm.jacobian(case.constants, vehicle.equilibrium())
    jac_err = float(np.max(np.abs(jac - a)) / np.max(np.abs(a)))
    assert jac_err <= 1e-12, f"the Numba Jacobian at equilibrium differs from A by {jac_err:.1e}"
    print(f"  Numba Jacobian at equilibrium = kds' linear A to {jac_err:.0e} (of max |A|)")
    ref = wp.reference(case, "richardson", 5e-5)
    print(
        f"  reference: Numba RK4 at dt 5e-5 and 2.5e-5, Richardson-extrapolated "
        f"({case.reference_seconds:.1f} s): peak roll {ref[0]:.15f} rad"
    )
    kds_run = timed(lambda: vehicle.simulate(case.scenario, dt=DT), repeat)
    kds_err = abs(peak_roll(kds_run.result["roll"]) - ref[0]) / ref[0]
    print(f"  kds RK4 dt {DT:g}: {kds_run}, peak roll error {kds_err:.1e} (relative)")
    for method in ("Radau", "LSODA"):
        # No warm-up call: Case.of compiled the Numba functions.
        t = timed(
            lambda method=method: wp.scipy_run(case, method, RTOL_STIFF), repeat, warmup=False
        )
        states, nfev, ok = t.result
        err = case.errors(states)[0] if ok else float("nan")
        row(
            f"fishhook at ~{RTOL_STIFF:g}",
            kds_run,
            f"SciPy {method} (Numba RHS + Jacobian, rtol {RTOL_STIFF:g})",
            t,
            f"{nfev} RHS evaluations, peak roll error {err:.1e}, success {ok}",
        )
    trap = wp.lsoda_default_trap(case)
    print(
        "  LSODA's default trap: solve_ivp(method='LSODA') with its defaults (rtol 1e-3, no "
        f"max_step, one span 0-8 s) reports success={trap['success']} after "
        f"{trap['rhs_evaluations']} RHS evaluations with a peak roll of {trap['peak_roll']:.3g} "
        f"rad (the true one: {ref[0]:.4f} rad): from rest its error estimate is zero and its "
        "step grows past the whole manoeuvre"
    )


def batch_vehicles(n: int) -> list[kds.Vehicle]:
    """n paper VKDS with P_0 and K_h,f on a grid (20 % above the precharge to 55 bar; 12–24 kN m
    /rad), all stable at dt = 1e-4 s."""
    side = int(np.ceil(np.sqrt(n)))
    grid = [(p, k) for p in np.linspace(25e5, 55e5, side) for k in np.linspace(12e3, 24e3, side)]
    return [kds.Vehicle.paper().replace(P_0=p, K_h_f=k) for p, k in grid[:n]]


def batch_rows(n: int, threads: int, repeat: int) -> None:
    from baselines.model_constants import fixed_step_grid

    print(f"\n3. {n} fishhooks with different parameters (P_0 x K_h_f), {threads} threads")
    scenario = scenarios.fishhook()
    vehicles = batch_vehicles(n)
    pairs = [(v, scenario) for v in vehicles]
    kds_run = timed(lambda: kds.simulation.simulate_batch(pairs, dt=DT, threads=threads), repeat)
    kds_peaks = np.array([peak_roll(r["roll"]) for r in kds_run.result])
    print(f"  kds simulate_batch: {kds_run}; peak roll {kds_peaks.min():.4f}-{kds_peaks.max():.4f}")
    c, times, values, slopes, x0 = port_inputs(vehicles, scenario)
    steps, stride = fixed_step_grid(scenario.duration, DT, SAMPLE_DT)
    out = np.empty((n, steps // stride + 1, x0.shape[1]))
    nm = numba_baseline()
    cm = c_baseline()
    ports = []
    if nm is not None:
        ports.append(
            (
                f"Numba prange ({threads} threads)",
                lambda: nm.rk4_batch(c, times, values, slopes, DT, steps, stride, x0, out),
            )
        )
    if cm is not None:
        ports.append(
            (
                f"C OpenMP ({threads} threads)",
                lambda: cm.rk4_batch(c, times, values, slopes, DT, steps, stride, x0, out, threads),
            )
        )
    for name, run in ports:
        t = timed(run, repeat)
        diff = float(np.max(np.abs(np.max(np.abs(out[:, :, 2]), axis=1) - kds_peaks)))
        assert diff <= PEAK_ROLL_MATCH, f"{name}: a peak roll differs from kds' by {diff:.1e} rad"
        row(f"{n} fishhooks", kds_run, name, t, f"max |peak roll - kds| {diff:.1e} rad")
    # The same batch at equal accuracy by another integrator: the error-controlled exponential
    # method (rtol 1e-6), its peak roll against the RK4 batch's, on the same samples.
    exp_run = timed(
        lambda: kds.simulation.simulate_batch(pairs, method="exponential", threads=threads), repeat
    )
    exp_peaks = np.array([peak_roll(r["roll"]) for r in exp_run.result])
    rel = float(np.max(np.abs(exp_peaks - kds_peaks) / kds_peaks))
    row(
        f"{n} fishhooks, exponential (rtol 1e-6)",
        exp_run,
        "kds simulate_batch RK4",
        kds_run,
        f"max relative |peak roll - RK4's| {rel:.1e}",
    )


LONG_RUN_CHILD = """
import sys, time
import kds
from kds import scenarios


def high_water_mark():
    # VmHWM: the peak resident set of this process image (ru_maxrss would keep the parent's
    # peak across fork and exec).
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    raise OSError("no VmHWM in /proc/self/status")


vehicle = kds.Vehicle.paper()
before = high_water_mark()
t0 = time.perf_counter()
r = vehicle.simulate(scenarios.fishhook(), t_end=float(sys.argv[1]), sample_dt=float(sys.argv[2]))
wall = time.perf_counter() - t0
# What the run returns (derivatives and channels are evaluated on request, not held).
data = sum(a.nbytes for a in (r.t, r.states, r.inputs, r.input_rates))
print(wall, data, before, high_water_mark(), r.stats["steps"])
"""


def long_run_row(t_end: float, sample_dt: float) -> None:
    """Time and peak memory of one long nonlinear run, in a child process of its own (its
    peak resident set is the run's, not this benchmark's)."""
    print(
        f"\n4. one {t_end:g} s nonlinear run (the fishhook, then rest), RK4 dt 1e-4 s, "
        f"samples every {sample_dt:g} s"
    )
    proc = subprocess.run(
        [sys.executable, "-c", LONG_RUN_CHILD, str(t_end), str(sample_dt)],
        capture_output=True,
        text=True,
        check=True,
    )
    wall, data, before, peak, steps = (float(v) for v in proc.stdout.split())
    print(
        f"  kds: {wall:.2f} s ({wall / steps * 1e9:.0f} ns/step), peak resident memory "
        f"{peak / 2**20:.0f} MB ({(peak - before) / 2**20:.0f} MB above the interpreter's "
        f"{before / 2**20:.0f} MB) for {data / 2**20:.0f} MB of returned arrays (t, states, "
        f"inputs, input rates): {(peak - before) / data:.2f}x"
    )


def numpy_rhs(vehicle: kds.Vehicle):
    """The VKDS right-hand side of MODEL.md §2–3 in NumPy (the old, slowest baseline)."""
    p = vehicle.params
    hc = vehicle.hydraulic_constants()
    sx = np.array([p["a"], p["a"], -p["b"], -p["b"]])
    sy = np.array([p["t_f"], -p["t_f"], p["t_r"], -p["t_r"]])
    ks = np.array([p["k_sf"], p["k_sf"], p["k_sr"], p["k_sr"]])
    cs = np.array([p["c_sf"], p["c_sf"], p["c_sr"], p["c_sr"]])
    kh = np.array([p["K_h_f"], p["K_h_f"], p["K_h_r"], p["K_h_r"]])
    masses = [p["m_s"], p["I_theta"], p["I_phi"], p["m_uf"], p["m_uf"], p["m_ur"], p["m_ur"]]
    inv_m = 1.0 / np.array(masses + [p["I_bar"]] * 4)
    l1, l2, kt = p["l_1"], p["l_2"], p["k_t"]
    at, ab, vc0, e = hc["area_top"], hc["area_bottom"], p["V_c0"], p["E"]
    p0, n, vg0 = p["P_0"], p["n"], hc["gas_volume"]
    r_line, k_v, ind, g_leak = hc["resistance"], p["K_v"], hc["inertance"], hc["leak_conductance"]
    top, bot, left, right = [0, 2], [1, 3], [7, 9], [8, 10]
    acc_of = [4, 5, 4, 5]

    def rhs(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        q, v, hs = x[:11], x[11:22], x[22:]
        delta = q[3:7] - (q[0] + sx * q[1] + sy * q[2])
        rate = v[3:7] - (v[0] + sx * v[1] + sy * v[2])
        tau = kh * (delta / l1 - q[7:11])
        station = ks * delta + cs * rate + tau / l1
        force = np.zeros(11)
        force[7:11] = tau
        stroke = l2 * (q[left] - q[right])
        stroke_rate = l2 * (v[left] - v[right])
        p_t, p_b = hs[top], hs[bot]
        f_cyl = (p_t - p0) * at - (p_b - p0) * ab
        force[left] -= l2 * f_cyl
        force[right] += l2 * f_cyl
        leak = (p_t - p_b) * g_leak
        flow = hs[6:10]
        dh = np.empty(10)
        dh[top] = e / (vc0 - at * stroke) * (at * stroke_rate - flow[top] - leak)
        dh[bot] = e / (vc0 + ab * stroke) * (-ab * stroke_rate - flow[bot] + leak)
        p_a = hs[4:6]
        dh[4:6] = n * p_a * (p_a / p0) ** (1 / n) / vg0 * (flow[[0, 1]] + flow[[2, 3]])
        dh[6:10] = (hs[0:4] - hs[acc_of] - r_line * flow - k_v * flow * np.abs(flow)) / ind
        force[0] += station.sum()
        force[1] += sx @ station
        force[2] += sy @ station + u[4]
        force[3:7] += -station + kt * (u[:4] - q[3:7])
        return np.concatenate([v, force * inv_m, dh])

    return rhs


def slow_rows(vehicle: kds.Vehicle, scenario: scenarios.Scenario) -> None:
    print("\n--slow: SciPy RK45 (rtol 1e-6) on a pure-NumPy RHS, one run")
    rhs = numpy_rhs(vehicle)
    t_in, u_in = scenario.inputs(vehicle)
    r = vehicle.simulate(scenario, dt=DT)

    def f(t: float, x: np.ndarray) -> np.ndarray:
        return rhs(x, np.array([np.interp(t, t_in, u_in[:, k]) for k in range(5)]))

    from baselines.work_precision import default_atol

    t0 = time.perf_counter()
    sol = solve_ivp(
        f,
        (0.0, scenario.duration),
        vehicle.equilibrium(),
        method="RK45",
        rtol=1e-6,
        atol=default_atol(vehicle, 1e-6),
        t_eval=r.t,
    )
    wall = time.perf_counter() - t0
    print(
        f"  SciPy RK45 on NumPy: {wall:.1f} s, {sol.nfev} RHS evaluations, max |roll - kds| "
        f"{np.max(np.abs(sol.y[2] - r['roll'])):.1e} rad"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="timed calls per row (>= 5)")
    ap.add_argument("--batch", type=int, default=64, help="runs in the batch row")
    ap.add_argument("--threads", type=int, default=2, help="threads of the batch row")
    ap.add_argument("--long", type=float, default=800.0, help="s of the memory row (0: skip)")
    ap.add_argument("--slow", action="store_true", help="add SciPy RK45 on a NumPy RHS")
    args = ap.parse_args()
    header("bench_simulate: nonlinear runs, kds against the strongest baselines")
    vehicle = kds.Vehicle.paper()
    scenario = scenarios.fishhook()
    fishhook_rows(vehicle, scenario, args.repeat)
    stiff_rows(vehicle, args.repeat)
    batch_rows(args.batch, args.threads, args.repeat)
    if args.long > 0:
        long_run_row(args.long, 1e-3)
        # The target: an hour with samples every 10 ms under 200 MB.
        long_run_row(3600.0, 1e-2)
    if args.slow:
        slow_rows(vehicle, scenario)
    print(f"\n{load()} at the end")


if __name__ == "__main__":
    main()
