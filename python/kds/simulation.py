"""Time-domain simulation: :func:`simulate`, :class:`SimResult`, batches and the oil-pressure
sweep.

The integration runs in the Rust core (``kds._core``), the GIL released:

- ``method="rk4"``: fixed-step classical Runge–Kutta. Before the run the step is checked
  against the RK4 stability limit computed from the linear spectrum (the exact boundary
  ``|R(dt λ)| = 1`` along each eigenvalue's ray); a larger ``dt`` is refused with
  :class:`~kds.errors.IntegrationError`. The paper VKDS allows about 2.6e-4 s (1.70 kHz
  hydraulic/bar modes).
- ``method="adaptive"``: Dormand–Prince 5(4), local error ≤ ``atol + rtol |x|`` per state,
  output from its 4th-order dense interpolant.
- ``method="exact"``: exact discretization of the linear model (``dynamics="linear"`` only),
  first-order hold of the inputs sampled every ``dt`` (exact for the input interpolant when its
  break points lie on that grid).

Every run reports NaN/Inf, an emptied chamber, a non-positive pressure or a collapsed step
with the time and the cause; a nonlinear VKDS run in which an accumulator falls below its
precharge P_p says so (``SimResult.warnings`` and a :class:`SimulationWarning`), because a real
accumulator would be empty there (MODEL.md §3).

Channels of :class:`SimResult` (SI, angles in rad, compression positive)
-------------------------------------------------------------------------
Body: ``bounce`` (m), ``pitch``, ``roll`` (rad), their ``*_rate`` and ``*_acc``.
Per station i ∈ A, B, C, D: ``deflection_i`` δ_i = z_i − z_bi (m, compression +),
``deflection_rate_i``, ``spring_force_i`` k_s δ, ``damper_force_i`` c_s δ̇, ``bar_force_i``
(the bar's vertical force at the wheel: VCS ±k_a (δ_l − δ_r), VKDS τ_i / l_1; N),
``tyre_force_i`` dynamic tyre force F_ti = k_t (z_gi − z_i) (N) and ``tyre_load_ratio_i``
F_ti over the static wheel load (MODEL.md §7; below −1 the wheel lifts), ``z_g_i`` road (m).
VKDS only: ``half_bar_torque_i`` τ_i = K_h (δ_i / l_1 − β_i) (N m), ``stroke_front``,
``stroke_rear`` (m), ``P_ft, P_fb, P_rt, P_rb, P_a1, P_a2`` absolute pressures (Pa),
``force_cylinder_front/rear`` (P_t − P_0) A_t − (P_b − P_0) A_b (N), ``M_h``.
Roll moments on the body about the x axis (N m, positive in the roll sense, left side up; a
restoring moment is negative when the roll is positive):

- ``M_spring`` = Σ y_i k_s δ_i, ``M_damper`` = Σ y_i c_s δ̇_i;
- ``M_bar`` = Σ y_i F_bar,i, the moment the (half-)bars put on the body (the paper's
  M_anti-roll);
- ``M_h`` (VKDS) = 2 (l_2 / l_1) (t_f F_f + t_r F_r), the cylinder forces' moment passed to
  the body through the half-bars when their inertia is neglected (the paper's M_h; with the
  small I_bar it equals M_bar up to I_bar β̈ terms);
- ``warp_moment`` = ½ [t_f (F_A − F_B) − t_r (F_C − F_D)] with F_i the whole suspension
  force (spring + damper + bar) at station i: half the difference of the front and rear axle
  roll moments, i.e. the twisting moment the body carries between the axles.

Inputs: ``M_x`` (N m), ``lateral_acceleration`` M_x / (m_s h) (m/s²). Every raw state is a
channel too (``z_s``, ``phi_dot``, ``q_ft`` ...). With ``energy=True`` (nonlinear only):
``energy_stored``, ``work_input``, ``work_dissipated``, ``work_compressibility`` (J, integrated
with the run's own integrator) and ``energy_residual`` = ΔE − W_in + W_diss + W_comp.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from kds import _core
from kds.errors import InvalidInputError
from kds.scenarios import G, Scenario

if TYPE_CHECKING:
    import pandas as pd

    from kds._typing import VehicleLike as Vehicle

__all__ = [
    "SimResult",
    "SimulationWarning",
    "default_dt",
    "pressure_sweep",
    "rk4_stability_limit",
    "simulate",
    "simulate_batch",
]

METHODS = ("rk4", "adaptive", "exact")
DYNAMICS = ("nonlinear", "linear")
#: Default output spacing (s).
SAMPLE_DT = 1e-3
_STEPS = (1e-3, 5e-4, 2.5e-4, 2e-4, 1e-4, 5e-5, 2.5e-5, 2e-5, 1e-5, 5e-6, 2.5e-6, 1e-6)


class SimulationWarning(UserWarning):
    """A run finished but left the model's physical range (e.g. an accumulator fell below its
    precharge)."""


def rk4_stability_limit(vehicle: Vehicle) -> dict[str, float]:
    """The largest stable RK4 step of ``vehicle``'s linear model.

    Returns
    -------
    dict
        ``dt_max`` (s), ``fastest_hz`` (|λ|/2π of the limiting mode, Hz), ``eigenvalue_re``,
        ``eigenvalue_im`` (1/s).
    """
    return dict(_core.rk4_limit(vehicle.core))


def default_dt(vehicle: Vehicle, sample_dt: float = SAMPLE_DT) -> float:
    """The RK4 step used when none is given: the largest of 1e-3, 5e-4, 2.5e-4, 2e-4, 1e-4 ... s
    at most half the stability limit that divides ``sample_dt`` (1e-4 s for the paper VKDS)."""
    limit = rk4_stability_limit(vehicle)["dt_max"]
    for step in _STEPS:
        ratio = sample_dt / step
        if step <= 0.5 * limit and abs(ratio - round(ratio)) < 1e-9 * ratio:
            return step
    raise InvalidInputError(
        f"no default RK4 step for sample_dt = {sample_dt} s and stability limit {limit:.2e} s; "
        "give dt"
    )


class SimResult:
    """A simulated history: ``.t`` (s) and channels by name (see the module docstring).

    ``result["roll"]`` is an array over ``result.t``; ``result.channels`` lists the names;
    :meth:`to_frame` gives a pandas DataFrame indexed by time.

    Attributes
    ----------
    t : ndarray
        Sample times (s).
    states : ndarray
        Absolute states, one row per sample (pressures in Pa absolute).
    state_names : list of str
    inputs : ndarray
        u = [z_gA, z_gB, z_gC, z_gD, M_x] at the samples.
    warnings : list of str
        Things that did not stop the run but matter (accumulator below precharge, with time).
    stats : dict
        steps, rejected, rhs_evaluations, dt_min, dt_max.
    stability : dict or None
        The RK4 stability limit checked before a fixed-step run.
    vehicle, scenario, method, dynamics
        What was run.
    """

    def __init__(
        self,
        vehicle: Vehicle,
        scenario: Scenario | None,
        method: str,
        dynamics: str,
        raw: dict[str, Any],
    ) -> None:
        self.vehicle = vehicle
        self.scenario = scenario
        self.method = method
        self.dynamics = dynamics
        self.t: np.ndarray = raw["t"]
        self.states: np.ndarray = raw["states"]
        self.derivatives: np.ndarray = raw["derivatives"]
        self.inputs: np.ndarray = raw["inputs"]
        self.input_rates: np.ndarray = raw["input_rates"]
        self.state_names: list[str] = vehicle.state_names
        self.stats: dict[str, float] = dict(raw["stats"])
        self.stability: dict[str, float] | None = raw["stability"]
        self.warnings: list[str] = [msg for _, msg in raw["warnings"]]
        self.warning_times: list[float] = [t for t, _ in raw["warnings"]]
        self._energy = raw.get("energy")
        self._derived: dict[str, np.ndarray] | None = None

    @property
    def _channels(self) -> dict[str, np.ndarray]:
        # Derived on first use (vectorized over the samples), then cached read-only.
        if self._derived is None:
            ch = _derive(self.vehicle, self.states, self.derivatives, self.inputs)
            if self._energy is not None:
                stored = np.asarray(self._energy["stored"])
                ch["energy_stored"] = stored
                for key in ("work_input", "work_dissipated", "work_compressibility"):
                    ch[key] = np.asarray(self._energy[key])
                ch["energy_residual"] = (
                    stored
                    - stored[0]
                    - ch["work_input"]
                    + ch["work_dissipated"]
                    + ch["work_compressibility"]
                )
            for array in ch.values():
                array.setflags(write=False)
            self._derived = ch
        return self._derived

    @property
    def channels(self) -> list[str]:
        """Names of every channel."""
        return list(self._channels)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._channels[name]
        except KeyError:
            hint = ""
            if self.vehicle.suspension == "conventional" and name in _HYDRAULIC:
                hint = " (a hydraulic channel: the conventional vehicle has no KDS circuits)"
            raise KeyError(
                f"no channel {name!r}{hint}; available: {', '.join(self._channels)}"
            ) from None

    def __contains__(self, name: object) -> bool:
        return name in self._channels

    def __iter__(self) -> Iterator[str]:
        return iter(self._channels)

    def __len__(self) -> int:
        return self.t.size

    def __repr__(self) -> str:
        what = self.scenario.name if self.scenario is not None else "?"
        return (
            f"SimResult({self.vehicle.suspension}, {what}, {self.method}/{self.dynamics}, "
            f"{self.t.size} samples to {self.t[-1]:g} s)"
        )

    def to_frame(self, channels: Sequence[str] | None = None) -> pd.DataFrame:
        """The channels (all by default) as a DataFrame indexed by time ``t`` (s)."""
        import pandas as pd

        names = list(self._channels) if channels is None else list(channels)
        data = {name: self[name] for name in names}
        return pd.DataFrame(data, index=pd.Index(self.t, name="t"))


_HYDRAULIC = {
    "stroke_front",
    "stroke_rear",
    "P_ft",
    "P_fb",
    "P_rt",
    "P_rb",
    "P_a1",
    "P_a2",
    "force_cylinder_front",
    "force_cylinder_rear",
    "M_h",
    "q_ft",
    "q_fb",
    "q_rt",
    "q_rb",
    *(f"half_bar_torque_{s}" for s in "ABCD"),
}


def _derive(
    vehicle: Vehicle, x: np.ndarray, dx: np.ndarray, u: np.ndarray
) -> dict[str, np.ndarray]:
    """Every derived channel, vectorized over the samples (one place for all of them)."""
    p = vehicle.params
    kds = vehicle.suspension == "kds"
    nq = 11 if kds else 7
    q, v, acc = x[:, :nq], x[:, nq : 2 * nq], dx[:, nq : 2 * nq]
    sx = np.array([p["a"], p["a"], -p["b"], -p["b"]])
    sy = np.array([p["t_f"], -p["t_f"], p["t_r"], -p["t_r"]])
    k_s = np.array([p["k_sf"], p["k_sf"], p["k_sr"], p["k_sr"]])
    c_s = np.array([p["c_sf"], p["c_sf"], p["c_sr"], p["c_sr"]])
    delta = q[:, 3:7] - (q[:, [0]] + q[:, [1]] * sx + q[:, [2]] * sy)
    delta_rate = v[:, 3:7] - (v[:, [0]] + v[:, [1]] * sx + v[:, [2]] * sy)
    spring, damper = k_s * delta, c_s * delta_rate
    ch: dict[str, np.ndarray] = {}
    for name, i in (("bounce", 0), ("pitch", 1), ("roll", 2)):
        ch[name] = q[:, i].copy()
        ch[f"{name}_rate"] = v[:, i].copy()
        ch[f"{name}_acc"] = acc[:, i].copy()
    if kds:
        l_1, l_2 = p["l_1"], p["l_2"]
        k_h = np.array([p["K_h_f"], p["K_h_f"], p["K_h_r"], p["K_h_r"]])
        tau = k_h * (delta / l_1 - q[:, 7:11])
        bar = tau / l_1
    else:
        k_a = [p["eta_f"] ** 2 * p["k_arb_f"], p["eta_r"] ** 2 * p["k_arb_r"]]
        bar = np.zeros_like(delta)
        for axle in range(2):
            w = k_a[axle] * (delta[:, 2 * axle] - delta[:, 2 * axle + 1])
            bar[:, 2 * axle], bar[:, 2 * axle + 1] = w, -w
    m_s, g = p["m_s"], G
    static = np.array(
        [m_s * g * p["b"] / (p["a"] + p["b"]) / 2 + p["m_uf"] * g] * 2
        + [m_s * g * p["a"] / (p["a"] + p["b"]) / 2 + p["m_ur"] * g] * 2
    )
    tyre = p["k_t"] * (u[:, :4] - q[:, 3:7])
    for i, s in enumerate("ABCD"):
        ch[f"deflection_{s}"] = delta[:, i]
        ch[f"deflection_rate_{s}"] = delta_rate[:, i]
        ch[f"spring_force_{s}"] = spring[:, i]
        ch[f"damper_force_{s}"] = damper[:, i]
        ch[f"bar_force_{s}"] = bar[:, i]
        ch[f"tyre_force_{s}"] = tyre[:, i]
        ch[f"tyre_load_ratio_{s}"] = tyre[:, i] / static[i]
        ch[f"z_g_{s}"] = u[:, i].copy()
    total = spring + damper + bar
    ch["M_spring"] = spring @ sy
    ch["M_damper"] = damper @ sy
    ch["M_bar"] = bar @ sy
    ch["warp_moment"] = 0.5 * (
        p["t_f"] * (total[:, 0] - total[:, 1]) - p["t_r"] * (total[:, 2] - total[:, 3])
    )
    ch["M_x"] = u[:, 4].copy()
    ch["lateral_acceleration"] = (
        u[:, 4] / (m_s * p["h"]) if p["h"] != 0 else np.full(len(u), np.nan)
    )
    if kds:
        for i, s in enumerate("ABCD"):
            ch[f"half_bar_torque_{s}"] = tau[:, i]
        h = 2 * nq
        names = ("P_ft", "P_fb", "P_rt", "P_rb", "P_a1", "P_a2")
        for k, name in enumerate(names):
            ch[name] = x[:, h + k].copy()
        ch["stroke_front"] = l_2 * (q[:, 7] - q[:, 8])
        ch["stroke_rear"] = l_2 * (q[:, 9] - q[:, 10])
        hc = vehicle.hydraulic_constants()
        a_t, a_b, p_0 = hc["area_top"], hc["area_bottom"], p["P_0"]
        f_f = (ch["P_ft"] - p_0) * a_t - (ch["P_fb"] - p_0) * a_b
        f_r = (ch["P_rt"] - p_0) * a_t - (ch["P_rb"] - p_0) * a_b
        ch["force_cylinder_front"], ch["force_cylinder_rear"] = f_f, f_r
        ch["M_h"] = 2 * (l_2 / l_1) * (p["t_f"] * f_f + p["t_r"] * f_r)
    for k, name in enumerate(vehicle.state_names):
        ch.setdefault(name, x[:, k].copy())
    return ch


def _resolve(
    vehicle: Vehicle,
    scenario: Scenario,
    t_end: float | None,
    dt: float | None,
    method: str,
    dynamics: str,
    sample_dt: float | None,
) -> tuple[float, float | None, float]:
    if method not in METHODS:
        raise InvalidInputError.of("method", f"must be one of {METHODS}, got {method!r}")
    if dynamics not in DYNAMICS:
        raise InvalidInputError.of("dynamics", f"must be one of {DYNAMICS}, got {dynamics!r}")
    if method == "exact" and dynamics != "linear":
        raise InvalidInputError.of(
            "method",
            "'exact' discretizes the linear model only: pass dynamics='linear', or use "
            "method='rk4' or 'adaptive' for the nonlinear model",
        )
    if not isinstance(scenario, Scenario):
        raise InvalidInputError(
            f"scenario must be a kds.scenarios.Scenario, got {type(scenario).__name__}"
        )
    t_end = scenario.duration if t_end is None else float(t_end)
    if sample_dt is None:
        sample_dt = SAMPLE_DT if dt is None else max(SAMPLE_DT, float(dt))
        if dt is not None and method != "adaptive":
            # A whole number of steps per sample.
            sample_dt = float(dt) * max(1, round(sample_dt / float(dt)))
    sample_dt = float(sample_dt)
    if dt is None:
        if method == "rk4":
            dt = default_dt(vehicle, sample_dt)
        elif method == "exact":
            dt = sample_dt
    return t_end, (None if dt is None else float(dt)), sample_dt


def _atol(atol: float | np.ndarray | None) -> np.ndarray | None:
    if atol is None:
        return None
    return np.ascontiguousarray(np.atleast_1d(np.asarray(atol, dtype=float)).ravel())


def _emit(result: SimResult) -> SimResult:
    for message in result.warnings:
        warnings.warn(message, SimulationWarning, stacklevel=3)
    return result


def simulate(
    vehicle: Vehicle,
    scenario: Scenario,
    t_end: float | None = None,
    dt: float | None = None,
    method: str = "rk4",
    dynamics: str = "nonlinear",
    sample_dt: float | None = None,
    *,
    rtol: float = 1e-6,
    atol: float | np.ndarray | None = None,
    x0: np.ndarray | None = None,
    energy: bool = False,
    max_steps: int = 50_000_000,
) -> SimResult:
    """Simulate ``vehicle`` under ``scenario`` from static equilibrium (or ``x0``) at t = 0.

    Parameters
    ----------
    vehicle : Vehicle
    scenario : Scenario
        From :mod:`kds.scenarios`.
    t_end : float, optional
        End time (s); default the scenario's duration.
    dt : float, optional
        Step (s) of ``rk4`` (default: :func:`default_dt`, 1e-4 s for the paper VKDS) and
        ``exact`` (default ``sample_dt``); the first step guess of ``adaptive``.
    method : {"rk4", "adaptive", "exact"}
    dynamics : {"nonlinear", "linear"}
        The equations integrated: MODEL.md's nonlinear model, or its linearization about
        static equilibrium (``exact`` requires ``"linear"``).
    sample_dt : float, optional
        Output spacing (s), default 1e-3 s (a multiple of ``dt`` for rk4/exact).
    rtol, atol : float or array
        Tolerances of ``adaptive``. ``atol`` scalar or per state; the default scales it to
        each kind of state (1e-2 m / rad, 1e-1 m/s, 1e5 Pa, 1e-5 m³/s, all times ``rtol``).
    x0 : array, optional
        Initial absolute state (default: equilibrium).
    energy : bool
        Integrate the power balance along the run (nonlinear only): adds the energy channels.
    max_steps : int
        Cap on steps (fixed-step runs needing more are refused up front).

    Returns
    -------
    SimResult

    Raises
    ------
    IntegrationError
        dt above the RK4 stability limit, NaN/Inf, an emptied chamber, a pressure ≤ 0, a
        collapsed step, max_steps reached (each with the time and the cause).
    InvalidInputError
        Bad options or inputs.
    """
    t_end, dt, sample_dt = _resolve(vehicle, scenario, t_end, dt, method, dynamics, sample_dt)
    times, values = scenario.inputs(vehicle, t_end)
    raw = _core.simulate_one(
        vehicle.core,
        times,
        values,
        method=method,
        dynamics=dynamics,
        t_end=t_end,
        dt=dt,
        sample_dt=sample_dt,
        rtol=float(rtol),
        atol=_atol(atol),
        max_steps=int(max_steps),
        energy=bool(energy),
        x0=None if x0 is None else np.ascontiguousarray(x0, dtype=float).ravel(),
    )
    return _emit(SimResult(vehicle, scenario, method, dynamics, raw))


def simulate_batch(
    pairs: Iterable[tuple[Vehicle, Scenario]],
    t_end: float | None = None,
    dt: float | None = None,
    method: str = "rk4",
    dynamics: str = "nonlinear",
    sample_dt: float | None = None,
    *,
    rtol: float = 1e-6,
    atol: float | np.ndarray | None = None,
    energy: bool = False,
    max_steps: int = 50_000_000,
) -> list[SimResult]:
    """Simulate many (vehicle, scenario) pairs in parallel in the Rust core (rayon threads, the
    GIL released; ``RAYON_NUM_THREADS`` limits them). Options as :func:`simulate` and shared;
    ``dt`` defaults to the smallest default step of the vehicles, ``t_end`` to each scenario's
    duration.

    Returns
    -------
    list of SimResult
        In the order of ``pairs``.

    Raises
    ------
    KdsError
        The first failing job's error, with a note naming its index.
    """
    pairs = list(pairs)
    if not pairs:
        return []
    resolved = [_resolve(v, s, t_end, dt, method, dynamics, sample_dt) for v, s in pairs]
    sample = resolved[0][2]
    if any(abs(r[2] - sample) > 1e-12 for r in resolved):
        raise InvalidInputError("simulate_batch: the jobs need one common sample_dt")
    steps = [r[1] for r in resolved if r[1] is not None]
    step = dt if dt is not None else (min(steps) if steps else None)
    jobs = []
    for (vehicle, scenario), (end, _, _) in zip(pairs, resolved):
        times, values = scenario.inputs(vehicle, end)
        jobs.append((vehicle.core, times, values, end))
    raws = _core.simulate_batch(
        jobs,
        method=method,
        dynamics=dynamics,
        dt=step,
        sample_dt=sample,
        rtol=float(rtol),
        atol=_atol(atol),
        max_steps=int(max_steps),
        energy=bool(energy),
    )
    results = []
    for (vehicle, scenario), raw in zip(pairs, raws):
        if isinstance(raw, tuple):
            index, exc = raw
            exc.add_note(f"in simulate_batch job {index} ({vehicle!r}, {scenario})")
            raise exc
        results.append(_emit(SimResult(vehicle, scenario, method, dynamics, raw)))
    return results


def pressure_sweep(
    vehicle: Vehicle,
    scenario: Scenario,
    pressures: Sequence[float] = (20e5, 30e5, 40e5),
    **options: Any,
) -> dict[float, SimResult]:
    """The oil-pressure sweep of the paper: the VKDS at each mean pressure P_0 (Pa), the
    precharge P_p left as it is (20 bar in the preset), run as one parallel batch.

    Returns
    -------
    dict
        {P_0 (Pa): SimResult}.
    """
    if vehicle.suspension != "kds":
        raise InvalidInputError("pressure_sweep needs a KDS vehicle (P_0 is its oil pressure)")
    for p in pressures:
        if not (math.isfinite(p) and p > 0):
            raise InvalidInputError(f"pressures must be finite and > 0 Pa, got {p}")
    vehicles = [vehicle.replace(P_0=float(p)) for p in pressures]
    results = simulate_batch([(v, scenario) for v in vehicles], **options)
    return {float(p): r for p, r in zip(pressures, results)}
