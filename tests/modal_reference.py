"""An independent NumPy reference of the paper's Â(s) for lumped lines (MODEL.md §4), built
from the linear model's matrices and the line admittance ``y_p = 1/(L s + R)``, the accumulator
admittance ``C_a s`` and the circuit's two-line node — the check of the core's ``a_hat``."""

from __future__ import annotations

import numpy as np


def a_hat_reference(vehicle, s: complex) -> np.ndarray:
    """Â(s) (26×26; the 14×14 A for the VCS) in NumPy."""
    lin = vehicle.linearize()
    nq = lin.M.shape[0]
    if vehicle.suspension != "kds":
        return lin.A.astype(complex)
    h = vehicle.hydraulic_constants()
    e_tilde = vehicle.params["E"] / vehicle.params["V_c0"]
    y_p = 1.0 / (h["inertance"] * s + h["resistance"])
    y_a = h["compliance"] * s
    circuit = y_p * np.eye(2) - y_p**2 / (2 * y_p + y_a) * np.ones((2, 2))
    Y = np.zeros((4, 4), dtype=complex)
    for idx in ([0, 2], [1, 3]):  # (ft, rt) and (fb, rb)
        Y[np.ix_(idx, idx)] = circuit
    Minv = np.diag(1.0 / np.diag(lin.M))
    out = np.zeros((2 * nq + 4, 2 * nq + 4), dtype=complex)
    out[:nq, nq : 2 * nq] = np.eye(nq)
    out[nq : 2 * nq, :nq] = -Minv @ lin.K
    out[nq : 2 * nq, nq : 2 * nq] = -Minv @ lin.C
    out[nq : 2 * nq, 2 * nq :] = Minv @ lin.G
    out[2 * nq :, nq : 2 * nq] = e_tilde * lin.S
    out[2 * nq :, 2 * nq :] = -e_tilde * (Y + lin.H_l)
    return out
