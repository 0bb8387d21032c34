"""Type stubs of the Rust extension ``kds._core`` (checked by ``python -m mypy.stubtest``)."""

from typing import Any, final

import numpy as np
import numpy.typing as npt

# ---- vehicle model and parameter catalogue (rust/src/python/mod.rs) ---------------------------

__version__: str
SUSPENSIONS: list[str]
INPUT_NAMES: list[str]

_F64 = npt.NDArray[np.float64]
_C128 = npt.NDArray[np.complex128]

@final
class Model:
    def __new__(cls, suspension: str, params: dict[str, float]) -> Model: ...
    def __reduce__(self) -> tuple[type[Model], tuple[str, dict[str, float]]]: ...
    @property
    def parameters(self) -> dict[str, float]: ...
    @property
    def suspension(self) -> str: ...
    @property
    def n_states(self) -> int: ...
    @property
    def n_dof(self) -> int: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def input_names(self) -> list[str]: ...
    def equilibrium(self) -> _F64: ...
    def rhs(self, x: _F64, u: _F64) -> _F64: ...
    def linearize(self) -> dict[str, _F64]: ...
    def hydraulic_constants(self) -> dict[str, float]: ...
    def energy(self, x: _F64, u: _F64) -> dict[str, float]: ...
    def power_balance(self, x: _F64, u: _F64, u_rate: _F64) -> dict[str, float]: ...

@final
class ParameterSpec:
    @property
    def name(self) -> str: ...
    @property
    def unit(self) -> str: ...
    @property
    def section(self) -> str: ...
    @property
    def used_by(self) -> str: ...
    @property
    def bound(self) -> str: ...
    @property
    def plausible(self) -> tuple[float, float]: ...
    @property
    def provenance(self) -> str: ...
    @property
    def paper_value(self) -> float: ...
    @property
    def description(self) -> str: ...
    def used_for(self, suspension: str) -> bool: ...
    def __reduce__(self) -> tuple[Any, tuple[str]]: ...

def parameter_specs() -> list[ParameterSpec]: ...
def parameter_spec(name: str) -> ParameterSpec: ...

# ---- modal analysis (rust/src/python/modal.rs) ------------------------------------------------

def modal_eig(model: Model) -> list[dict[str, Any]]: ...
def modal_log_abs_det(model: Model, s: _C128, lines: str) -> _F64: ...
def modal_dlog_det(model: Model, s: _C128, lines: str) -> _C128: ...
def modal_search(
    model: Model, f_lo: float, f_hi: float, lines: str, grid: int = 48
) -> dict[str, Any]: ...
def modal_lumped_poles(model: Model) -> _C128: ...

# ---- roads and ride comfort (rust/src/python/ride.rs) ----------------------------------------

_Coherence = tuple[_F64, _F64] | None

def road_tracks(
    gd0: float,
    n0: float,
    waviness: float,
    band_lo: float,
    band_hi: float,
    components: int,
    seed: int,
    coherence: _Coherence = None,
    period: float | None = None,
) -> Any: ...
def sample_tracks(
    tracks: list[tuple[_F64, _C128]], offsets: list[float], x0: float, dx: float, n_samples: int
) -> _F64: ...
def weighting_response(name: str, f: _F64) -> _C128: ...
def weighting_sections(name: str) -> list[tuple[list[float], list[float]]]: ...
def ride_spectral_rms(
    model: Model,
    gd0: float,
    n0: float,
    waviness: float,
    band: tuple[float, float],
    speed: float,
    weighting: str | None = None,
    point: tuple[float, float] | None = None,
    coherence: _Coherence = None,
    panels: int = ...,
) -> float: ...
def ride_output_psd(
    model: Model,
    gd0: float,
    n0: float,
    waviness: float,
    band: tuple[float, float],
    speed: float,
    f: _F64,
    weighting: str | None = None,
    point: tuple[float, float] | None = None,
    coherence: _Coherence = None,
) -> _F64: ...
def ride_monte_carlo(
    model: Model,
    gd0: float,
    n0: float,
    waviness: float,
    band: tuple[float, float],
    speed: float,
    seeds: list[int],
    dt: float,
    duration: float,
    warmup: float,
    weighting: str | None = None,
    point: tuple[float, float] | None = None,
    coherence: _Coherence = None,
) -> Any: ...
def ride_slowest_decay_time(model: Model) -> float: ...

# ---- time-domain simulation (rust/src/python/simulate.rs) -------------------------------------

METHODS: list[str]
DYNAMICS: list[str]
DEFAULT_MAX_STEPS: int
DEFAULT_SAMPLE_DT: float
DEFAULT_RTOL: float
RK4_STEPS: list[float]
GRAVITY: float
ENERGY_CHANNELS: list[str]

@final
class SimOptions:
    def __new__(
        cls,
        method: str = "rk4",
        dynamics: str = "nonlinear",
        t_end: float | None = None,
        dt: float | None = None,
        sample_dt: float = ...,
        rtol: float = ...,
        atol: list[float] | None = None,
        max_steps: int = ...,
        energy: bool = False,
        x0: list[float] | None = None,
    ) -> SimOptions: ...
    @property
    def method(self) -> str: ...
    @property
    def dynamics(self) -> str: ...
    @property
    def t_end(self) -> float | None: ...
    @property
    def dt(self) -> float | None: ...
    @property
    def sample_dt(self) -> float: ...
    @property
    def rtol(self) -> float: ...
    @property
    def atol(self) -> _F64 | None: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def energy(self) -> bool: ...
    @property
    def x0(self) -> _F64 | None: ...
    def __reduce__(
        self,
    ) -> tuple[
        type[SimOptions],
        tuple[
            str,
            str,
            float | None,
            float | None,
            float,
            float,
            list[float] | None,
            int,
            bool,
            list[float] | None,
        ],
    ]: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class StabilityLimit:
    def __new__(cls, dt_max: float, fastest_hz: float, eigenvalue: complex) -> StabilityLimit: ...
    @property
    def dt_max(self) -> float: ...
    @property
    def fastest_hz(self) -> float: ...
    @property
    def eigenvalue(self) -> complex: ...
    def __reduce__(self) -> tuple[type[StabilityLimit], tuple[float, float, complex]]: ...
    def __eq__(self, value: object, /) -> bool: ...

_EnergyArrays = tuple[_F64, _F64, _F64, _F64]
_Stats = tuple[int, int, int, float, float]

@final
class Trajectory:
    def __new__(
        cls,
        model: Model,
        t: _F64,
        states: _F64,
        derivatives: _F64,
        inputs: _F64,
        input_rates: _F64,
        energy: _EnergyArrays | None,
        warnings: list[tuple[float, str]],
        stats: _Stats,
        stability: StabilityLimit | None,
    ) -> Trajectory: ...
    @property
    def t(self) -> _F64: ...
    @property
    def states(self) -> _F64: ...
    @property
    def derivatives(self) -> _F64: ...
    @property
    def inputs(self) -> _F64: ...
    @property
    def input_rates(self) -> _F64: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def energy(self) -> dict[str, _F64] | None: ...
    @property
    def warnings(self) -> list[tuple[float, str]]: ...
    @property
    def stats(self) -> dict[str, float]: ...
    @property
    def stability(self) -> StabilityLimit | None: ...
    @property
    def channel_names(self) -> list[str]: ...
    def channels(self) -> dict[str, _F64]: ...
    def __len__(self) -> int: ...
    def __reduce__(
        self,
    ) -> tuple[
        type[Trajectory],
        tuple[
            Model,
            _F64,
            _F64,
            _F64,
            _F64,
            _F64,
            _EnergyArrays | None,
            list[tuple[float, str]],
            _Stats,
            StabilityLimit | None,
        ],
    ]: ...

def simulate_one(model: Model, times: _F64, values: _F64, options: SimOptions) -> Trajectory: ...
def simulate_batch(
    jobs: list[tuple[Model, _F64, _F64, float]],
    options: SimOptions,
    threads: int | None = None,
) -> list[Trajectory | tuple[int, Exception]]: ...
def rk4_limit(model: Model) -> StabilityLimit: ...
def default_dt(model: Model, sample_dt: float = ...) -> float: ...
def channel_names(suspension: str) -> list[str]: ...
