"""Time-domain simulation: :func:`simulate`, :class:`SimResult`, batches and the oil-pressure
sweep.

The integration runs in the Rust core (``kds._core``), the GIL released:

- ``method="rk4"``: fixed-step classical Runge–Kutta. Before the run the step is checked
  against the RK4 stability limit computed from the linear spectrum (the exact boundary
  ``|R(dt λ)| = 1`` along each eigenvalue's ray); a larger ``dt`` is refused with
  :class:`~kds.errors.IntegrationError`. The paper VKDS allows about 2.6e-4 s (1.70 kHz
  hydraulic/bar modes).
- ``method="adaptive"``: Dormand–Prince 5(4), local error ≤ ``atol + rtol |x|`` per state,
  output from its 4th-order dense interpolant. No step crosses a sample of the input series
  (nor ``max_step``, when given), so the input's pulses and kinks are always seen.
- ``method="exact"``: exact discretization of the linear model (``dynamics="linear"`` only),
  first-order hold of the inputs sampled every ``dt`` (exact for the input interpolant when its
  break points lie on that grid).
- ``method="exponential"``: ETDRK4 (Cox & Matthews 2002) for the nonlinear model: the linear
  part about equilibrium — where the stiff, nearly undamped 1.7 kHz modes are — and the
  piecewise-linear input integrated exactly (matrix exponential and φ-functions), only the
  small nonlinear remainder by the Runge–Kutta stages, so the step is set by the mechanical
  time scale, not the RK4 stability limit. Without ``dt`` the step is error-controlled: the
  local error estimate (the difference to the second-order exponential method from the same
  stages) ≤ ``atol + rtol |x|`` per state, steps a power of two times a rung near 1 ms that
  divides ``sample_dt``, at most ``max_step``; with ``dt``, fixed steps of ``dt``. Either way
  every sample of the input ends a step (none is stepped over, even from rest where the
  estimate is zero); output samples inside a step come from its dense output (the exact
  solution with the step's remainder fitted by a quadratic, order 3). Work and accuracy
  against RK4: ``benches/bench_integrators.py``. ``dynamics="nonlinear"`` only.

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

Inputs: ``M_x`` (N m), ``lateral_acceleration`` M_x / (m_s h) (m/s², NaN when h = 0). Every
raw state is a channel too (``z_s``, ``phi_dot``, ``q_ft`` ...). With ``energy=True``
(nonlinear only):
``energy_stored``, ``work_input``, ``work_dissipated``, ``work_compressibility`` (J, integrated
with the run's own integrator) and ``energy_residual`` = ΔE − W_in + W_diss + W_comp.

The channels are derived by the core (``kds._core.Trajectory.channels``, on first use, only
those asked for); this module only names, caches and tabulates them.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from kds import _core
from kds._typing import VehicleLike
from kds._validation import choice, integer, positive, reserve
from kds._validation import threads as check_threads
from kds.errors import InvalidInputError
from kds.scenarios import Scenario

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "DYNAMICS",
    "METHODS",
    "SAMPLE_DT",
    "SimResult",
    "SimulationWarning",
    "default_dt",
    "pressure_sweep",
    "rk4_stability_limit",
    "simulate",
    "simulate_batch",
]

#: The integrators (``method=``), from the core.
METHODS: tuple[str, ...] = tuple(_core.METHODS)
#: The equations integrated (``dynamics=``), from the core.
DYNAMICS: tuple[str, ...] = tuple(_core.DYNAMICS)
#: Default output spacing (s).
SAMPLE_DT: float = _core.DEFAULT_SAMPLE_DT
#: Default cap on the steps of one run.
MAX_STEPS: int = _core.DEFAULT_MAX_STEPS

_F64 = npt.NDArray[np.float64]


class SimulationWarning(UserWarning):
    """A run finished but left the model's physical range (e.g. an accumulator fell below its
    precharge)."""


def rk4_stability_limit(vehicle: VehicleLike) -> _core.StabilityLimit:
    """The largest stable RK4 step of ``vehicle``'s linear model.

    Returns
    -------
    kds._core.StabilityLimit
        ``dt_max`` (s), ``fastest_hz`` (``|λ|/2π`` of the limiting mode, Hz), ``eigenvalue``
        (complex, 1/s).
    """
    return _core.rk4_limit(vehicle.core)


def default_dt(vehicle: VehicleLike, sample_dt: float = SAMPLE_DT) -> float:
    """The RK4 step used when none is given: the largest of ``kds._core.RK4_STEPS`` (1e-3,
    5e-4, 2.5e-4, 2e-4, 1e-4 ... s) at most half the stability limit that divides
    ``sample_dt`` (1e-4 s for the paper VKDS)."""
    return _core.default_dt(vehicle.core, positive("sample_dt", sample_dt, "s"))


class SimResult:
    """A simulated history: ``.t`` (s) and channels by name (see the module docstring).

    ``result["roll"]`` is an array over ``result.t``, derived on first use (only what that
    channel needs); :meth:`select` derives several in one call; ``result.channels`` lists the
    names; :meth:`to_frame` gives a pandas DataFrame indexed by time. Pickles (the core
    trajectory travels, the derived channels are derived again on first use).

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
    stability : kds._core.StabilityLimit or None
        The RK4 stability limit checked before a fixed-step run.
    trajectory : kds._core.Trajectory
        The core's record of the run.
    options : kds._core.SimOptions or None
        The options the core ran with, every default resolved (``dt``, ``sample_dt``): two runs
        with equal options and inputs took the same path through the core.
    vehicle, scenario, method, dynamics
        What was run.
    """

    #: Class default: a result pickled before results carried their options unpickles with None.
    options: _core.SimOptions | None = None

    def __init__(
        self,
        vehicle: VehicleLike,
        scenario: Scenario | None,
        method: str,
        dynamics: str,
        trajectory: _core.Trajectory,
        options: _core.SimOptions | None = None,
    ) -> None:
        self.vehicle = vehicle
        self.scenario = scenario
        self.method = method
        self.dynamics = dynamics
        self.trajectory = trajectory
        self.options = options
        self.t: _F64 = trajectory.t
        # The run's own read-only arrays (moved, not copied, out of the core).
        self.states: _F64 = trajectory.states
        self.inputs: _F64 = trajectory.inputs
        self.input_rates: _F64 = trajectory.input_rates
        self.state_names: list[str] = trajectory.state_names
        self.stats: dict[str, float] = trajectory.stats
        self.stability: _core.StabilityLimit | None = trajectory.stability
        raised = trajectory.warnings
        self.warnings: list[str] = [msg for _, msg in raised]
        self.warning_times: list[float] = [t for t, _ in raised]
        # Channels derived so far, read-only, by name (each derived once, on first use).
        self._derived: dict[str, _F64] = {}

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_derived"] = {}  # derived again on first use
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._derived = {}  # also for results pickled when the cache was None until first use

    @property
    def derivatives(self) -> _F64:
        """ẋ at the samples (the integrated equations at each sample; computed on request,
        not stored by the run)."""
        return self.trajectory.derivatives

    @property
    def channels(self) -> list[str]:
        """Names of every channel (listed without deriving any)."""
        return self.trajectory.channel_names

    def select(self, names: Iterable[str]) -> dict[str, _F64]:
        """Several channels at once, derived in one call of the core, which computes only what
        they need (ẋ only for an acceleration, the energy residual only when asked for).

        Parameters
        ----------
        names : iterable of str
            Channel names (see the module docstring); repeats are returned once.

        Returns
        -------
        dict
            {name: read-only array over ``t``}, in the order asked. Cached: ``result[name]``
            and later calls return the same arrays.

        Raises
        ------
        UnknownChannelError
            A name that is not a channel of this result (a ``KeyError`` too), with the close
            matches and the available channels.
        """
        if isinstance(names, str):
            raise InvalidInputError.of(
                "names", f"must be channel names, got the single string {names!r} (use [{names!r}])"
            )
        wanted = list(dict.fromkeys(names))
        missing = [name for name in wanted if name not in self._derived]
        if missing:
            for name, array in self.trajectory.channels(missing).items():
                array.setflags(write=False)
                self._derived[name] = array
        return {name: self._derived[name] for name in wanted}

    def __getitem__(self, name: str) -> _F64:
        derived = self._derived.get(name)
        return derived if derived is not None else self.select([name])[name]

    def __contains__(self, name: object) -> bool:
        return name in self.channels

    def __iter__(self) -> Iterator[str]:
        return iter(self.channels)

    def __len__(self) -> int:
        return int(self.t.size)

    def __repr__(self) -> str:
        what = self.scenario.name if self.scenario is not None else "?"
        return (
            f"SimResult({self.vehicle.suspension}, {what}, {self.method}/{self.dynamics}, "
            f"{self.t.size} samples to {self.t[-1]:g} s)"
        )

    def to_frame(self, channels: Sequence[str] | None = None) -> pd.DataFrame:
        """The channels (all by default) as a DataFrame indexed by time ``t`` (s)."""
        import pandas as pd

        names = self.channels if channels is None else list(channels)
        reserve("frame cells", len(names) * self.t.size, 8)  # pandas copies every column
        return pd.DataFrame(self.select(names), index=pd.Index(self.t, name="t"))


def _resolve(
    vehicle: VehicleLike,
    scenario: Scenario,
    t_end: float | None,
    dt: float | None,
    method: str,
    dynamics: str,
    sample_dt: float | None,
) -> tuple[float, float | None, float]:
    choice("method", method, METHODS)
    choice("dynamics", dynamics, DYNAMICS)
    if method == "exponential" and dynamics != "nonlinear":
        raise InvalidInputError.of(
            "method",
            "'exponential' integrates the nonlinear model about its linearization; the linear "
            "model itself is solved exactly by method='exact'",
        )
    if method == "exact" and dynamics != "linear":
        raise InvalidInputError.of(
            "method",
            "'exact' discretizes the linear model only: pass dynamics='linear', or use "
            "method='rk4' or 'adaptive' for the nonlinear model",
        )
    if not isinstance(scenario, Scenario):
        raise InvalidInputError.of(
            "scenario", f"must be a kds.scenarios.Scenario, got {type(scenario).__name__}"
        )
    end = scenario.duration if t_end is None else positive("t_end", t_end, "s")
    step = None if dt is None else positive("dt", dt, "s")
    if sample_dt is None:
        sample = SAMPLE_DT if step is None else max(SAMPLE_DT, step)
        if step is not None and method in ("rk4", "exact"):
            # A whole number of steps per sample.
            sample = step * max(1, round(sample / step))
    else:
        sample = positive("sample_dt", sample_dt, "s")
    if step is None:
        if method == "rk4":
            step = default_dt(vehicle, sample)
        elif method == "exact":
            step = sample
    return end, step, sample


def _reads_inputs_at(method: str, step: float | None) -> float | None:
    """The step at which ``method`` reads the input (for the check that a series is not
    sampled needlessly finer), or None: the exponential method ends a step at every sample."""
    return None if method == "exponential" else step


def _atol(atol: float | npt.ArrayLike | None) -> list[float] | None:
    if atol is None:
        return None
    return [float(a) for a in np.atleast_1d(np.asarray(atol, dtype=float)).ravel()]


def _options(
    method: str,
    dynamics: str,
    t_end: float | None,
    dt: float | None,
    sample_dt: float,
    rtol: float,
    atol: float | npt.ArrayLike | None,
    max_steps: int,
    energy: bool,
    x0: npt.ArrayLike | None = None,
    max_step: float | None = None,
) -> _core.SimOptions:
    return _core.SimOptions(
        method=method,
        dynamics=dynamics,
        t_end=t_end,
        dt=dt,
        sample_dt=sample_dt,
        rtol=positive("rtol", rtol),
        atol=_atol(atol),
        max_steps=integer("max_steps", max_steps, 1),
        energy=bool(energy),
        x0=None if x0 is None else [float(v) for v in np.asarray(x0, dtype=float).ravel()],
        max_step=None if max_step is None else positive("max_step", max_step, "s"),
    )


def _reserve_trajectories(
    what: str, jobs: Iterable[tuple[VehicleLike, float]], options: _core.SimOptions
) -> None:
    """Refuse, before any input is built, runs whose trajectories (held at once, with their
    NumPy copies) exceed the memory limit (``t_end=1e5`` at 1 ms samples is ~120 GB)."""
    total = sum(_core.trajectory_bytes(v.core, options, end) for v, end in jobs)
    reserve(what, total, 1)


def _emit(result: SimResult) -> SimResult:
    for message in result.warnings:
        warnings.warn(message, SimulationWarning, stacklevel=3)
    return result


def simulate(
    vehicle: VehicleLike,
    scenario: Scenario,
    t_end: float | None = None,
    dt: float | None = None,
    method: str = "rk4",
    dynamics: str = "nonlinear",
    sample_dt: float | None = None,
    *,
    rtol: float = _core.DEFAULT_RTOL,
    atol: float | npt.ArrayLike | None = None,
    x0: npt.ArrayLike | None = None,
    energy: bool = False,
    max_steps: int = MAX_STEPS,
    max_step: float | None = None,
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
        ``exact`` (default ``sample_dt``); the first step guess of ``adaptive``; the fixed
        step of ``exponential`` (default: none, steps chosen by ``rtol``/``atol``; steps also
        end at every input sample, output samples inside a step come from its dense output).
    method : {"rk4", "adaptive", "exact", "exponential"}
    dynamics : {"nonlinear", "linear"}
        The equations integrated: MODEL.md's nonlinear model, or its linearization about
        static equilibrium (``exact`` requires ``"linear"``).
    sample_dt : float, optional
        Output spacing (s), default 1e-3 s (a multiple of ``dt`` for rk4/exact).
    rtol, atol : float or array
        Tolerances of ``adaptive`` and of ``exponential`` without ``dt``. ``atol`` scalar or
        per state; the default scales it to
        each kind of state (1e-2 m / rad, 1e-1 m/s, 1e5 Pa, 1e-5 m³/s, all times ``rtol``).
    x0 : array, optional
        Initial absolute state (default: equilibrium).
    energy : bool
        Integrate the power balance along the run (nonlinear only): adds the energy channels.
    max_steps : int
        Cap on steps (fixed-step runs needing more are refused up front).
    max_step : float, optional
        Largest step of ``adaptive`` and error-controlled ``exponential`` (s). Without it the
        step is still bounded by the input: no step crosses a sample of the scenario's input
        series, so a pulse or a kink is never jumped over, even from rest where the error
        estimate is zero.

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
    end, step, sample = _resolve(vehicle, scenario, t_end, dt, method, dynamics, sample_dt)
    options = _options(
        method, dynamics, end, step, sample, rtol, atol, max_steps, energy, x0, max_step
    )
    _reserve_trajectories("trajectory samples", [(vehicle, end)], options)
    times, values = scenario.inputs(vehicle, end, dt=_reads_inputs_at(method, step))
    trajectory = _core.simulate_one(vehicle.core, times, values, options)
    return _emit(SimResult(vehicle, scenario, method, dynamics, trajectory, options))


def simulate_batch(
    pairs: Iterable[tuple[VehicleLike, Scenario]],
    t_end: float | None = None,
    dt: float | None = None,
    method: str = "rk4",
    dynamics: str = "nonlinear",
    sample_dt: float | None = None,
    *,
    rtol: float = _core.DEFAULT_RTOL,
    atol: float | npt.ArrayLike | None = None,
    energy: bool = False,
    max_steps: int = MAX_STEPS,
    max_step: float | None = None,
    threads: int | None = None,
) -> list[SimResult]:
    """Simulate many (vehicle, scenario) pairs in parallel in the Rust core, the GIL released.
    Options as :func:`simulate` and shared; ``dt`` defaults to the smallest default step of
    the vehicles, ``t_end`` to each scenario's duration.

    Parameters
    ----------
    threads : int, optional
        Threads of this call's own pool (default: ``RAYON_NUM_THREADS`` or every core). The
        results do not depend on it.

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
    n_threads = check_threads(threads)
    if not pairs:
        return []
    resolved = [_resolve(v, s, t_end, dt, method, dynamics, sample_dt) for v, s in pairs]
    sample = resolved[0][2]
    if any(abs(r[2] - sample) > 1e-12 for r in resolved):
        raise InvalidInputError.of("simulate_batch", "the jobs need one common sample_dt")
    steps = [r[1] for r in resolved if r[1] is not None]
    step = positive("dt", dt, "s") if dt is not None else (min(steps) if steps else None)
    options = _options(
        method, dynamics, None, step, sample, rtol, atol, max_steps, energy, max_step=max_step
    )
    ends = [r[0] for r in resolved]
    _reserve_trajectories("batch trajectories", zip([v for v, _ in pairs], ends), options)
    jobs = []
    for (vehicle, scenario), (end, _, _) in zip(pairs, resolved):
        times, values = scenario.inputs(vehicle, end, dt=_reads_inputs_at(method, step))
        jobs.append((vehicle.core, times, values, end))
    runs = _core.simulate_batch(jobs, options, threads=n_threads)
    results = []
    for (vehicle, scenario), run in zip(pairs, runs):
        if isinstance(run, tuple):
            index, exc = run
            exc.add_note(f"in simulate_batch job {index} ({vehicle!r}, {scenario})")
            raise exc
        results.append(_emit(SimResult(vehicle, scenario, method, dynamics, run, options)))
    return results


def pressure_sweep(
    vehicle: VehicleLike,
    scenario: Scenario,
    pressures: Sequence[float] = (20e5, 30e5, 40e5),
    *,
    threads: int | None = None,
    **options: Any,
) -> dict[float, SimResult]:
    """The oil-pressure sweep of the paper: the VKDS at each mean pressure P_0 (Pa), the
    precharge P_p left as it is (20 bar in the preset), run as one parallel batch.

    Parameters
    ----------
    threads : int, optional
        Threads of the batch's own pool (see :func:`simulate_batch`).
    **options
        Passed to :func:`simulate_batch`.

    Returns
    -------
    dict
        {P_0 (Pa): SimResult}.
    """
    if vehicle.suspension != "kds":
        raise InvalidInputError.of(
            "pressure_sweep", "needs a KDS vehicle (P_0 is its oil pressure)"
        )
    values = [positive("pressures", p, "Pa") for p in pressures]
    vehicles = [vehicle.replace(P_0=p) for p in values]
    results = simulate_batch([(v, scenario) for v in vehicles], threads=threads, **options)
    return dict(zip(values, results))
