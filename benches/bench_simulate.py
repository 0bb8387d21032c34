"""Benchmark: the 8 s fishhook of the nonlinear paper VKDS.

kds (Rust RK4, dt = 1e-4 s, 80 000 steps) against SciPy ``solve_ivp(method="RK45",
rtol=1e-6)`` on a pure-NumPy implementation of the same right-hand side (below; checked
against the Rust RHS first). Not a test: run it by hand::

    python benches/bench_simulate.py [--repeat 5] [--skip-scipy]

It prints wall times, the ratio, steps per second and floating-point operations per step, so
the distance to the machine's limit shows.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from scipy.integrate import solve_ivp

import kds
from kds import scenarios

# Floating-point operations of one VKDS right-hand side, counted from rust/src/model.rs:
# compressions 2 × 4 × 5, station forces 4 × 3, half-bars 4 × 5, cylinders 2 × 22 (force,
# volumes, leak, two pressure rates), accumulators 2 × 6 + 2 powf (~20 flop each),
# lines 4 × 6, body/wheel sums 4 × 9 + 1, accelerations 11.
RHS_FLOPS = 40 + 12 + 20 + 44 + 12 + 40 + 24 + 37 + 11
# RK4: 4 RHS, 3 stage updates (2 flop × 32) and the combination (6 flop × 32).
STEP_FLOPS = 4 * RHS_FLOPS + 3 * 2 * 32 + 6 * 32


def numpy_rhs(vehicle: kds.Vehicle):
    """The VKDS right-hand side of MODEL.md §2–3 in NumPy (state as in kds)."""
    p = vehicle.params
    hc = vehicle.hydraulic_constants()
    sx = np.array([p["a"], p["a"], -p["b"], -p["b"]])
    sy = np.array([p["t_f"], -p["t_f"], p["t_r"], -p["t_r"]])
    ks = np.array([p["k_sf"], p["k_sf"], p["k_sr"], p["k_sr"]])
    cs = np.array([p["c_sf"], p["c_sf"], p["c_sr"], p["c_sr"]])
    kh = np.array([p["K_h_f"], p["K_h_f"], p["K_h_r"], p["K_h_r"]])
    inv_m = 1.0 / np.array(
        [
            p["m_s"],
            p["I_theta"],
            p["I_phi"],
            p["m_uf"],
            p["m_uf"],
            p["m_ur"],
            p["m_ur"],
            *[p["I_bar"]] * 4,
        ]
    )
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


def check_rhs(vehicle: kds.Vehicle, rhs) -> float:
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(20):
        x = vehicle.equilibrium() + np.concatenate(
            [rng.normal(0, 1e-2, 22), rng.normal(0, 2e5, 6), rng.normal(0, 1e-4, 4)]
        )
        u = np.concatenate([rng.normal(0, 1e-2, 4), rng.normal(0, 3e3, 1)])
        ref = vehicle.rhs(x, u)
        worst = max(
            worst,
            float(
                np.max(
                    np.abs(rhs(x, u) - ref) / (np.abs(ref) + 1e-300 + np.max(np.abs(ref)) * 1e-12)
                )
            ),
        )
    return worst


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--skip-scipy", action="store_true")
    args = ap.parse_args()

    vehicle = kds.Vehicle.paper()
    scen = scenarios.fishhook()
    rhs = numpy_rhs(vehicle)
    err = check_rhs(vehicle, rhs)
    print(f"NumPy RHS vs Rust RHS: max relative difference {err:.1e} over 20 random states")
    assert err < 1e-9

    vehicle.simulate(scen)  # warm-up
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        r = vehicle.simulate(scen, dt=1e-4)
        times.append(time.perf_counter() - t0)
    best = min(times)
    steps = r.stats["steps"]
    print(
        f"kds   RK4 dt=1e-4 s: {steps} steps, best {best * 1e3:.1f} ms of {args.repeat} "
        f"(median {np.median(times) * 1e3:.1f} ms), {steps / best:.3g} steps/s, "
        f"{r.stats['rhs_evaluations']} RHS evaluations"
    )
    print(
        f"      ~{STEP_FLOPS} flop per RK4 step ({RHS_FLOPS} per RHS): "
        f"{STEP_FLOPS * steps / best / 1e9:.2f} GFLOP/s achieved"
    )
    print(f"      (host: {os.cpu_count()} logical CPUs, load average {os.getloadavg()[0]:.1f})")
    if args.skip_scipy:
        return

    t_in, u_in = scen.inputs(vehicle)
    nq = 11
    atol = np.concatenate(
        [np.full(nq, 1e-8), np.full(nq, 1e-7), np.full(6, 1e-1), np.full(4, 1e-11)]
    )

    def f(t: float, x: np.ndarray) -> np.ndarray:
        u = np.array([np.interp(t, t_in, u_in[:, k]) for k in range(5)])
        return rhs(x, u)

    t0 = time.perf_counter()
    sol = solve_ivp(
        f, (0.0, 8.0), vehicle.equilibrium(), method="RK45", rtol=1e-6, atol=atol, t_eval=r.t
    )
    t_scipy = time.perf_counter() - t0
    diff = np.max(np.abs(sol.y[2] - r["roll"]))
    print(
        f"SciPy solve_ivp RK45 rtol=1e-6 (kds' default atol per state): {t_scipy:.2f} s, "
        f"{sol.nfev} RHS evaluations, {sol.t.size} outputs; max |roll difference| to kds "
        f"{diff:.1e} rad of {np.max(np.abs(r['roll'])):.3f}"
    )
    print(f"ratio SciPy / kds: {t_scipy / best:.0f}x")


if __name__ == "__main__":
    main()
