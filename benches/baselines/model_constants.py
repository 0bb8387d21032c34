"""The vehicle's constants as one float64 array, the layout the Numba and C ports share.

Every value is taken from kds itself (its parameters and the core's derived hydraulic
constants), combined exactly as ``rust/src/model/mod.rs`` combines them, so that the ports
repeat the core's arithmetic operation for operation.
"""

from __future__ import annotations

import numpy as np

import kds

# Offsets into the packed array (keep in step with c_model.c).
STATION_X = 0  # 4 values
STATION_Y = 4
SPRING_RATE = 8
DAMPING = 12
HALF_BAR_STIFFNESS = 16
INVERSE_MASS = 20  # 11 values
TYRE_RATE = 31
BAR_RATE = 32  # 2 values (VCS)
INV_L_1 = 34
L_2 = 35
AREA_TOP = 36
AREA_BOTTOM = 37
BULK_MODULUS = 38
CHAMBER_VOLUME = 39
RESISTANCE = 40
QUADRATIC_LOSS = 41
LEAK_CONDUCTANCE = 42
INV_N = 43
GAS_SCALE = 44
INV_INERTANCE = 45
MEAN_PRESSURE = 46
IS_KDS = 47
N_CONSTANTS = 48


def pack(vehicle: kds.Vehicle) -> np.ndarray:
    """The constants of ``vehicle`` (VKDS or VCS) in the shared layout."""
    p = vehicle.params
    c = np.zeros(N_CONSTANTS)
    c[STATION_X : STATION_X + 4] = [p["a"], p["a"], -p["b"], -p["b"]]
    c[STATION_Y : STATION_Y + 4] = [p["t_f"], -p["t_f"], p["t_r"], -p["t_r"]]
    c[SPRING_RATE : SPRING_RATE + 4] = [p["k_sf"], p["k_sf"], p["k_sr"], p["k_sr"]]
    c[DAMPING : DAMPING + 4] = [p["c_sf"], p["c_sf"], p["c_sr"], p["c_sr"]]
    masses = [p["m_s"], p["I_theta"], p["I_phi"], p["m_uf"], p["m_uf"], p["m_ur"], p["m_ur"]]
    c[TYRE_RATE] = p["k_t"]
    c[BAR_RATE : BAR_RATE + 2] = [
        p["eta_f"] * p["eta_f"] * p["k_arb_f"],
        p["eta_r"] * p["eta_r"] * p["k_arb_r"],
    ]
    kds_vehicle = vehicle.suspension == "kds"
    if kds_vehicle:
        masses += [p["I_bar"]] * 4
        hc = vehicle.hydraulic_constants()
        c[HALF_BAR_STIFFNESS : HALF_BAR_STIFFNESS + 4] = [
            p["K_h_f"],
            p["K_h_f"],
            p["K_h_r"],
            p["K_h_r"],
        ]
        c[INV_L_1] = 1.0 / p["l_1"]
        c[L_2] = p["l_2"]
        c[AREA_TOP] = hc["area_top"]
        c[AREA_BOTTOM] = hc["area_bottom"]
        c[BULK_MODULUS] = p["E"]
        c[CHAMBER_VOLUME] = p["V_c0"]
        c[RESISTANCE] = hc["resistance"]
        c[QUADRATIC_LOSS] = p["K_v"]
        c[LEAK_CONDUCTANCE] = hc["leak_conductance"]
        c[INV_N] = 1.0 / p["n"]
        c[GAS_SCALE] = p["n"] / hc["gas_volume"]
        c[INV_INERTANCE] = 1.0 / hc["inertance"]
        c[MEAN_PRESSURE] = p["P_0"]
        c[IS_KDS] = 1.0
    c[INVERSE_MASS : INVERSE_MASS + len(masses)] = 1.0 / np.array(masses)
    return c


def signal_arrays(times: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, ...]:
    """The input as ``rust/src/signal.rs`` holds it: times, values (n × 5) and the slope of
    each segment (the last row zero), computed as the core computes them."""
    # Writable copies: Numba compiles (for ~30 s) another specialization for read-only arrays,
    # which kds' series scenarios hand out.
    times = np.array(times, dtype=float, order="C")
    values = np.array(values, dtype=float, order="C")
    slopes = np.zeros_like(values)
    slopes[:-1] = (values[1:] - values[:-1]) / (times[1:] - times[:-1])[:, None]
    return times, values, slopes


def fixed_step_grid(t_end: float, dt: float, sample_dt: float) -> tuple[int, int]:
    """Steps and steps per sample of a fixed-step run, as the core rounds them."""
    return round(t_end / dt), max(1, round(sample_dt / dt))
