"""Benchmark of the modal analysis against the strongest NumPy baselines, timed in the same run.

    python benches/bench_modal.py [--repeat 10] [--n 200] [--slow]

Rows (min and median of ``--repeat`` calls each, after one untimed call):

1. The lumped log|det(sI − Â(s))| landscape of the paper VKDS on an n × n grid (the core's
   geometry, 0–30 Hz): ``kds.modal.landscape`` on 2 threads and on 1, against NumPy on one
   thread: the eigenvalues of A once, then Σ log|s − λ| − Σ log|s − pole| with the six line
   poles of MODEL.md §4 (``benches/baselines/numpy_freq.py``; the poles are checked against the
   eigenvalues of A's line block, the values against kds to 1e-10).
2. The certified root search of det(sI − Â(s)) in 0–30 Hz (``Vehicle.modes("det")``) against
   ``numpy.linalg.eig(A)`` with eigenvectors (uncertified: it neither proves the band complete
   nor handles distributed lines).

``--slow`` adds the weaker baselines: batched ``numpy.linalg.slogdet`` of the 26×26 Â(s) over the
grid (in chunks), which also checks the landscape formula independently of eigenvalues.
"""

from __future__ import annotations

import argparse

import numpy as np
from _bench import header, load, row, timed
from baselines import numpy_freq as nf

import kds
from kds import modal

F_HI = 30.0
#: Agreement of the NumPy landscape with kds' (absolute, in log|det|, values up to ~200).
LANDSCAPE_MATCH = 1e-10


def landscape_rows(vehicle: kds.Vehicle, n: int, repeat: int) -> None:
    print(f"\n1. log|det(sI - A_hat(s))| landscape, lumped lines, {n} x {n} grid, 0-{F_HI:g} Hz")
    linear = nf.LinearVehicle.of(vehicle)
    poles = np.sort_complex(linear.poles)
    block = np.sort_complex(nf.line_block_eigenvalues(vehicle))
    pole_err = float(np.max(np.abs(poles - block) / np.abs(block)))
    assert pole_err < 1e-9, f"line poles differ from A's line-block eigenvalues by {pole_err:.1e}"
    print(
        f"  poles (per circuit -R/L and the roots of L C_a s^2 + R C_a s + 2): "
        f"{np.unique(poles.real.round(4)).tolist()} 1/s, equal to the eigenvalues of A's "
        f"line block to {pole_err:.0e}"
    )
    grid = nf.landscape_grid(F_HI, n)
    base = timed(lambda: nf.log_abs_det(linear, grid), repeat)
    for threads in (2, 1):
        k = timed(
            lambda threads=threads: modal.landscape(vehicle, F_HI, n=n, threads=threads), repeat
        )
        values = k.result.log_abs_det
        diff = float(np.max(np.abs(values - base.result)))
        assert diff <= LANDSCAPE_MATCH, f"landscape differs from the NumPy one by {diff:.1e}"
        row(
            f"landscape ({threads} thread{'s' if threads > 1 else ''})",
            k,
            "NumPy eig + sum of logs (1 thread)",
            base,
            f"max |difference| {diff:.1e} of values up to {np.max(np.abs(values)):.0f}",
        )


def search_rows(vehicle: kds.Vehicle, repeat: int) -> None:
    print(f"\n2. modes in 0-{F_HI:g} Hz")
    linear = nf.LinearVehicle.of(vehicle)
    certified = timed(lambda: vehicle.modes("det"), repeat)
    eig = timed(lambda: nf.eigenvalues(linear), repeat)
    res = certified.result
    lam = eig.result
    in_band = lam[(np.abs(lam) / (2 * np.pi) <= F_HI)]
    row(
        "certified det search",
        certified,
        "numpy.linalg.eig(A) (uncertified)",
        eig,
        f"{len(res.roots)} certified roots (winding {res.winding} + {res.poles} poles); eig: "
        f"{in_band.size} eigenvalues with |lambda|/2pi <= {F_HI:g} Hz",
    )
    kds_eig = timed(lambda: vehicle.modes("eig"), repeat)
    row("Vehicle.modes('eig') (labels, shapes, energies)", kds_eig, "numpy.linalg.eig(A)", eig)


def slow_rows(vehicle: kds.Vehicle, n: int) -> None:
    print("\n--slow: batched numpy.linalg.slogdet of the 26x26 A_hat(s) over the grid")
    grid = nf.landscape_grid(F_HI, n).ravel()
    base = modal.a_hat(vehicle, 1.0 + 0.0j)  # only its Y(s) block depends on s
    nq = (base.shape[0] - 4) // 2
    hc = vehicle.hydraulic_constants()
    e_tilde = vehicle.params["E"] / vehicle.params["V_c0"]
    h_l = vehicle.linearize().H_l
    big_l, r, c_a = hc["inertance"], hc["resistance"], hc["compliance"]
    eye = np.eye(base.shape[0])

    def slogdet_all() -> np.ndarray:
        out = np.empty(grid.size)
        for start in range(0, grid.size, 2000):
            s = grid[start : start + 2000]
            y_p = 1.0 / (big_l * s + r)
            beta = y_p**2 / (2 * y_p + c_a * s)
            y = np.zeros((s.size, 4, 4), dtype=complex)
            for i in range(4):
                for j in range(4):
                    y[:, i, j] = (y_p if i == j else 0.0) - (beta if i % 2 == j % 2 else 0.0)
            m = np.broadcast_to(base, (s.size, *base.shape)).copy()
            m[:, 2 * nq :, 2 * nq :] = -e_tilde * (y + h_l)
            out[start : start + s.size] = np.linalg.slogdet(s[:, None, None] * eye - m)[1]
        return out

    t = timed(slogdet_all, 1, warmup=False)
    k = timed(lambda: modal.log_abs_det(vehicle, grid, threads=1), 3)
    diff = float(np.max(np.abs(t.result - k.result)))
    row("landscape (1 thread)", k, "batched slogdet", t, f"max |difference| {diff:.1e}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=10, help="timed calls per row (>= 5)")
    ap.add_argument("--n", type=int, default=200, help="landscape points per side")
    ap.add_argument("--slow", action="store_true", help="add batched slogdet")
    args = ap.parse_args()
    header("bench_modal: modal analysis, kds against the strongest NumPy baselines")
    vehicle = kds.Vehicle.paper("kds")
    landscape_rows(vehicle, args.n, args.repeat)
    search_rows(vehicle, args.repeat)
    if args.slow:
        slow_rows(vehicle, args.n)
    print(f"\n{load()} at the end")


if __name__ == "__main__":
    main()
