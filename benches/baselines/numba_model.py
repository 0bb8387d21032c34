"""The strongest pure-Python-ecosystem baseline of the nonlinear runs: a Numba ``@njit`` port.

The right-hand side of MODEL.md §2–3 for the VCS (14 states) and the VKDS (32 states), written
operation for operation as ``Model::rhs`` in ``rust/src/model/mod.rs``; the classical RK4 loop
of ``rust/src/integrate/rk4.rs`` with the same input handling (the piecewise-linear input of
``rust/src/signal.rs`` evaluated at t, t + dt/2 and t + dt, sampled every ``stride`` steps);
a ``prange`` batch of runs with different parameters; the analytic Jacobian for SciPy's stiff
solvers. What the port leaves out, as a speed-minded user would: the per-step health check.

Numba is an optional benchmark dependency (``pip install ".[bench]"``); importing this module
without it raises ImportError, which the benches turn into a skip message.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .model_constants import (
    AREA_BOTTOM,
    AREA_TOP,
    BAR_RATE,
    BULK_MODULUS,
    CHAMBER_VOLUME,
    DAMPING,
    GAS_SCALE,
    HALF_BAR_STIFFNESS,
    INV_INERTANCE,
    INV_L_1,
    INV_N,
    INVERSE_MASS,
    IS_KDS,
    L_2,
    LEAK_CONDUCTANCE,
    MEAN_PRESSURE,
    QUADRATIC_LOSS,
    RESISTANCE,
    SPRING_RATE,
    STATION_X,
    STATION_Y,
    TYRE_RATE,
)

N_INPUTS = 5
#: Scratch entries of `rhs`: generalized forces (11), compressions (4), station forces (4).
WORK = 19
WHEEL, BETA = 3, 7


@njit(cache=True, inline="always")
def _n_q(c: np.ndarray) -> int:
    return 11 if c[IS_KDS] != 0.0 else 7


@njit(cache=True)
def n_states(c: np.ndarray) -> int:
    """14 (VCS) or 32 (VKDS)."""
    return 32 if c[IS_KDS] != 0.0 else 14


@njit(cache=True, inline="always")
def rhs(c: np.ndarray, x: np.ndarray, u: np.ndarray, dx: np.ndarray, work: np.ndarray) -> None:
    """dx = f(x, u), the nonlinear model (``Model::rhs``, same order of operations). ``work``
    is scratch of ``WORK`` entries (a heap array per call would cost more than the RHS)."""
    nq = _n_q(c)
    for j in range(nq):
        dx[j] = x[nq + j]
    force, delta, station = work[:11], work[11:15], work[15:19]
    force[:] = 0.0
    for i in range(4):
        sx, sy = c[STATION_X + i], c[STATION_Y + i]
        delta[i] = x[WHEEL + i] - (x[0] + sx * x[1] + sy * x[2])
        rate = x[nq + WHEEL + i] - (x[nq] + sx * x[nq + 1] + sy * x[nq + 2])
        station[i] = c[SPRING_RATE + i] * delta[i] + c[DAMPING + i] * rate
    if c[IS_KDS] == 0.0:
        for axle in range(2):
            left, right = 2 * axle, 2 * axle + 1
            w = c[BAR_RATE + axle] * (delta[left] - delta[right])
            station[left] += w
            station[right] -= w
    else:
        inv_l_1 = c[INV_L_1]
        for i in range(4):
            tau = c[HALF_BAR_STIFFNESS + i] * (delta[i] * inv_l_1 - x[BETA + i])
            station[i] += tau * inv_l_1
            force[BETA + i] += tau
        _hydraulic_rhs(c, x, force, dx)
    for i in range(4):
        force[0] += station[i]
        force[1] += c[STATION_X + i] * station[i]
        force[2] += c[STATION_Y + i] * station[i]
        force[WHEEL + i] += -station[i] + c[TYRE_RATE] * (u[i] - x[WHEEL + i])
    force[2] += u[4]
    for j in range(nq):
        dx[nq + j] = force[j] * c[INVERSE_MASS + j]


@njit(cache=True, inline="always")
def _hydraulic_rhs(c: np.ndarray, x: np.ndarray, force: np.ndarray, dx: np.ndarray) -> None:
    h = 22
    l_2, p_0 = c[L_2], c[MEAN_PRESSURE]
    e, v_0 = c[BULK_MODULUS], c[CHAMBER_VOLUME]
    a_t, a_b = c[AREA_TOP], c[AREA_BOTTOM]
    for axle in range(2):
        bl, br = BETA + 2 * axle, BETA + 2 * axle + 1
        stroke = l_2 * (x[bl] - x[br])
        stroke_rate = l_2 * (x[11 + bl] - x[11 + br])
        top, bottom = 2 * axle, 2 * axle + 1
        p_top, p_bottom = x[h + top], x[h + bottom]
        f = (p_top - p_0) * a_t - (p_bottom - p_0) * a_b
        force[bl] -= l_2 * f
        force[br] += l_2 * f
        v_top, v_bottom = v_0 - a_t * stroke, v_0 + a_b * stroke
        leak = (p_top - p_bottom) * c[LEAK_CONDUCTANCE]
        dx[h + top] = e / v_top * (a_t * stroke_rate - x[h + 6 + top] - leak)
        dx[h + bottom] = e / v_bottom * (-a_b * stroke_rate - x[h + 6 + bottom] + leak)
    for acc in range(2):
        p_a = x[h + 4 + acc]
        inflow = x[h + 6 + acc] + x[h + 8 + acc]
        volume_ratio = math.exp(math.log(p_a / p_0) * c[INV_N])
        dx[h + 4 + acc] = c[GAS_SCALE] * p_a * volume_ratio * inflow
    for j in range(4):
        flow = x[h + 6 + j]
        drop = x[h + j] - x[h + 4 + j % 2]
        dx[h + 6 + j] = (drop - c[RESISTANCE] * flow - c[QUADRATIC_LOSS] * flow * abs(flow)) * c[
            INV_INERTANCE
        ]


@njit(cache=True)
def jacobian(c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """∂f/∂x at x (the RHS is affine in the input, so u does not enter), analytic."""
    nq = _n_q(c)
    n = n_states(c)
    jac = np.zeros((n, n))
    for j in range(nq):
        jac[j, nq + j] = 1.0
    # Gradients (over x) of the four station forces, the half-bar torques and generalized forces.
    g = np.zeros((4, n))
    for i in range(4):
        sx, sy = c[STATION_X + i], c[STATION_Y + i]
        for off, k in ((0, c[SPRING_RATE + i]), (nq, c[DAMPING + i])):
            g[i, off + WHEEL + i] += k
            g[i, off] -= k
            g[i, off + 1] -= k * sx
            g[i, off + 2] -= k * sy
    force = np.zeros((11, n))
    if c[IS_KDS] == 0.0:
        for axle in range(2):
            left, right = 2 * axle, 2 * axle + 1
            k = c[BAR_RATE + axle]
            w = np.zeros(n)
            for side, sign in ((left, 1.0), (right, -1.0)):
                sx, sy = c[STATION_X + side], c[STATION_Y + side]
                w[WHEEL + side] += sign * k
                w[0] -= sign * k
                w[1] -= sign * k * sx
                w[2] -= sign * k * sy
            g[left] += w
            g[right] -= w
    else:
        inv_l_1 = c[INV_L_1]
        for i in range(4):
            kh = c[HALF_BAR_STIFFNESS + i]
            sx, sy = c[STATION_X + i], c[STATION_Y + i]
            tau = np.zeros(n)
            tau[WHEEL + i] += kh * inv_l_1
            tau[0] -= kh * inv_l_1
            tau[1] -= kh * inv_l_1 * sx
            tau[2] -= kh * inv_l_1 * sy
            tau[BETA + i] -= kh
            g[i] += tau * inv_l_1
            force[BETA + i] += tau
        _hydraulic_jacobian(c, x, force, jac)
    for i in range(4):
        force[0] += g[i]
        force[1] += c[STATION_X + i] * g[i]
        force[2] += c[STATION_Y + i] * g[i]
        force[WHEEL + i] -= g[i]
        force[WHEEL + i, WHEEL + i] -= c[TYRE_RATE]
    for j in range(nq):
        jac[nq + j] = force[j] * c[INVERSE_MASS + j]
    return jac


@njit(cache=True)
def _hydraulic_jacobian(c: np.ndarray, x: np.ndarray, force: np.ndarray, jac: np.ndarray) -> None:
    h = 22
    l_2, p_0 = c[L_2], c[MEAN_PRESSURE]
    e, v_0 = c[BULK_MODULUS], c[CHAMBER_VOLUME]
    a_t, a_b, g_leak = c[AREA_TOP], c[AREA_BOTTOM], c[LEAK_CONDUCTANCE]
    for axle in range(2):
        bl, br = BETA + 2 * axle, BETA + 2 * axle + 1
        top, bottom = 2 * axle, 2 * axle + 1
        pt, pb = h + top, h + bottom
        # Cylinder force (p_t − P_0) A_t − (p_b − P_0) A_b on the two half-bars.
        force[bl, pt] -= l_2 * a_t
        force[bl, pb] += l_2 * a_b
        force[br, pt] += l_2 * a_t
        force[br, pb] -= l_2 * a_b
        stroke = l_2 * (x[bl] - x[br])
        stroke_rate = l_2 * (x[11 + bl] - x[11 + br])
        v_top, v_bottom = v_0 - a_t * stroke, v_0 + a_b * stroke
        leak = (x[pt] - x[pb]) * g_leak
        net_top = a_t * stroke_rate - x[h + 6 + top] - leak
        net_bottom = -a_b * stroke_rate - x[h + 6 + bottom] + leak
        for row, volume, net, d_volume, area in (
            (pt, v_top, net_top, -a_t, a_t),
            (pb, v_bottom, net_bottom, a_b, -a_b),
        ):
            k = e / volume
            d_stroke = -k * net * d_volume / volume
            jac[row, bl] += d_stroke * l_2
            jac[row, br] -= d_stroke * l_2
            jac[row, 11 + bl] += k * area * l_2
            jac[row, 11 + br] -= k * area * l_2
            jac[row, row + 6] -= k  # the chamber's own line flow
            sign = -1.0 if row == pt else 1.0
            jac[row, pt] += sign * k * g_leak
            jac[row, pb] -= sign * k * g_leak
    for acc in range(2):
        row = h + 4 + acc
        p_a = x[row]
        inflow = x[h + 6 + acc] + x[h + 8 + acc]
        ratio = math.exp(math.log(p_a / p_0) * c[INV_N])
        jac[row, row] = c[GAS_SCALE] * inflow * ratio * (1.0 + c[INV_N])
        jac[row, h + 6 + acc] = c[GAS_SCALE] * p_a * ratio
        jac[row, h + 8 + acc] = c[GAS_SCALE] * p_a * ratio
    for j in range(4):
        row = h + 6 + j
        inv_l = c[INV_INERTANCE]
        jac[row, h + j] += inv_l
        jac[row, h + 4 + j % 2] -= inv_l
        jac[row, row] = (-c[RESISTANCE] - 2.0 * c[QUADRATIC_LOSS] * abs(x[row])) * inv_l


@njit(cache=True, inline="always")
def _segment(times: np.ndarray, segment: int, t: float) -> int:
    """The segment holding t, searched from ``segment`` (``Cursor::seek``); −1 before the
    first sample (value held)."""
    if t < times[0]:
        return -1
    segment = max(segment, 0)
    last = times.size - 1
    while segment > 0 and t < times[segment]:
        segment -= 1
    while segment < last and t >= times[segment + 1]:
        segment += 1
    return segment


@njit(cache=True, inline="always")
def _input(
    times: np.ndarray,
    values: np.ndarray,
    slopes: np.ndarray,
    segment: int,
    t: float,
    u: np.ndarray,
) -> None:
    if segment < 0:
        for k in range(N_INPUTS):
            u[k] = values[0, k]
        return
    dt = t - times[segment]
    for k in range(N_INPUTS):
        u[k] = values[segment, k] + dt * slopes[segment, k]


@njit(cache=True)
def rk4_run(
    c: np.ndarray,
    times: np.ndarray,
    values: np.ndarray,
    slopes: np.ndarray,
    dt: float,
    steps: int,
    stride: int,
    x0: np.ndarray,
    out: np.ndarray,
) -> None:
    """Fixed-step RK4 from t = 0; ``out`` (samples × n) receives the state at t = 0, every
    ``stride`` steps and at the end, as kds records it."""
    n = n_states(c)
    x = x0.copy()
    k1, k2, k3, k4, stage = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    u0, uh, u1 = np.empty(N_INPUTS), np.empty(N_INPUTS), np.empty(N_INPUTS)
    work = np.empty(WORK)
    out[0, :n] = x
    row, segment = 1, 0
    for step in range(steps):
        t = step * dt
        tm, t1 = t + 0.5 * dt, (step + 1) * dt
        segment = _segment(times, segment, t)
        _input(times, values, slopes, segment, t, u0)
        segment = _segment(times, segment, tm)
        _input(times, values, slopes, segment, tm, uh)
        segment = _segment(times, segment, t1)
        _input(times, values, slopes, segment, t1, u1)
        rhs(c, x, u0, k1, work)
        for i in range(n):
            stage[i] = x[i] + 0.5 * dt * k1[i]
        rhs(c, stage, uh, k2, work)
        for i in range(n):
            stage[i] = x[i] + 0.5 * dt * k2[i]
        rhs(c, stage, uh, k3, work)
        for i in range(n):
            stage[i] = x[i] + dt * k3[i]
        rhs(c, stage, u1, k4, work)
        for i in range(n):
            x[i] += dt / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
        if (step + 1) % stride == 0 or step + 1 == steps:
            out[row, :n] = x
            row += 1


@njit(cache=True, parallel=True)
def rk4_batch(
    c: np.ndarray,
    times: np.ndarray,
    values: np.ndarray,
    slopes: np.ndarray,
    dt: float,
    steps: int,
    stride: int,
    x0: np.ndarray,
    out: np.ndarray,
) -> None:
    """``rk4_run`` of each row of ``c`` (runs × constants) with its own input ``values[k]``
    (runs × samples × 5, on the shared ``times``) and ``x0[k]``, in a ``prange`` over runs."""
    for k in prange(c.shape[0]):
        rk4_run(c[k], times, values[k], slopes[k], dt, steps, stride, x0[k], out[k])


@njit(cache=True)
def rhs_at(
    t: float,
    x: np.ndarray,
    c: np.ndarray,
    times: np.ndarray,
    values: np.ndarray,
    slopes: np.ndarray,
) -> np.ndarray:
    """f(x, u(t)) for SciPy's ``solve_ivp`` (the input's segment by binary search)."""
    segment = -1 if t < times[0] else min(np.searchsorted(times, t, "right") - 1, times.size - 1)
    u = np.empty(N_INPUTS)
    _input(times, values, slopes, segment, t, u)
    dx = np.empty(x.size)
    rhs(c, x, u, dx, np.empty(WORK))
    return dx


@njit(cache=True)
def rhs_many(c: np.ndarray, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """f at each row of x (samples × n) with the inputs u (samples × 5)."""
    dx = np.empty_like(x)
    work = np.empty(WORK)
    for k in range(x.shape[0]):
        rhs(c, x[k], u[k], dx[k], work)
    return dx
