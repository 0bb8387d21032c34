"""Type stubs of the Rust extension ``kds._core`` (checked by ``python -m mypy.stubtest``)."""

from collections.abc import Callable, Sequence
from typing import final

import numpy as np
import numpy.typing as npt

# Every name the extension exports (PyO3 builds the runtime __all__ from them).
__all__ = [
    "DEFAULT_MAX_STEPS",
    "DEFAULT_MEMORY_LIMIT",
    "DEFAULT_RTOL",
    "DEFAULT_SAMPLE_DT",
    "DYNAMICS",
    "ENERGY_CHANNELS",
    "ENERGY_SHARES",
    "GRAVITY",
    "INPUT_NAMES",
    "LANDSCAPE_MAX_GRID",
    "LINE_MODELS",
    "METHODS",
    "MODE_LABELS",
    "Mode",
    "Model",
    "MonteCarloOptions",
    "ParameterSpec",
    "RIDE_DEFAULT_DT",
    "RIDE_DEFAULT_DURATION",
    "RIDE_DEFAULT_WARMUP",
    "RIDE_MAX_SAMPLES",
    "RIDE_SPECTRAL_PANELS",
    "RIDE_WEIGHTINGS",
    "RK4_STEPS",
    "ROAD_BAND",
    "ROAD_CLASSES",
    "ROAD_COMPONENT_LIMIT",
    "ROAD_DEFAULT_COMPONENTS",
    "ROAD_N0",
    "ROAD_WAVINESS",
    "Road",
    "RoadSpectrum",
    "SEARCH_BAND_HZ",
    "SEARCH_GRID",
    "SEARCH_MIN_GRID",
    "SHAPE_DOFS",
    "SHAPE_SYMBOLS",
    "SUSPENSIONS",
    "SearchResult",
    "SimOptions",
    "StabilityLimit",
    "Tracks",
    "Trajectory",
    "channel_names",
    "default_dt",
    "modal_a_hat",
    "modal_dlog_det",
    "modal_eig",
    "modal_landscape",
    "modal_log_abs_det",
    "modal_lumped_poles",
    "modal_search",
    "memory_limit",
    "parameter_spec",
    "parameter_specs",
    "reserve",
    "trajectory_bytes",
    "ride_monte_carlo",
    "ride_output_psd",
    "ride_slowest_decay_time",
    "ride_spectral_rms",
    "rk4_limit",
    "road_tracks",
    "set_memory_limit",
    "simulate_batch",
    "simulate_one",
    "weighting_response",
    "weighting_sections",
    "__version__",
]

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
    def wheelbase(self) -> float: ...
    def roll_moment(self, a_y: _F64) -> _F64: ...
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
    def __reduce__(self) -> tuple[Callable[[str], ParameterSpec], tuple[str]]: ...

def parameter_specs() -> list[ParameterSpec]: ...
def parameter_spec(name: str) -> ParameterSpec: ...

DEFAULT_MEMORY_LIMIT: int

def memory_limit() -> int: ...
def set_memory_limit(limit: int | str | None) -> None: ...
def trajectory_bytes(model: Model, options: SimOptions, t_end: float | None = None) -> float: ...
def reserve(what: str, count: float, bytes_each: int) -> int: ...

# ---- modal analysis (rust/src/python/modal.rs) ------------------------------------------------

MODE_LABELS: list[str]
SHAPE_DOFS: list[str]
SHAPE_SYMBOLS: list[str]
ENERGY_SHARES: list[str]
LINE_MODELS: list[str]
SEARCH_GRID: int
SEARCH_MIN_GRID: int
SEARCH_BAND_HZ: tuple[float, float]
LANDSCAPE_MAX_GRID: int

@final
class Mode:
    def __new__(
        cls,
        eigenvalue: complex,
        shape: list[complex] | _C128,
        label: str,
        energy: dict[str, float],
    ) -> Mode: ...
    @property
    def eigenvalue(self) -> complex: ...
    @property
    def frequency_hz(self) -> float: ...
    @property
    def damping_ratio(self) -> float: ...
    @property
    def shape(self) -> _C128: ...
    @property
    def label(self) -> str: ...
    @property
    def energy(self) -> dict[str, float]: ...
    @property
    def oscillatory(self) -> bool: ...
    @property
    def time_constant_s(self) -> float: ...
    def with_eigenvalue(self, eigenvalue: complex) -> Mode: ...
    def __reduce__(
        self,
    ) -> tuple[type[Mode], tuple[complex, _C128, str, dict[str, float]]]: ...

@final
class SearchResult:
    def __new__(
        cls,
        modes: list[Mode],
        roots: list[complex] | _C128,
        winding: int,
        poles: int,
        radii: tuple[float, float],
        newton_iterations: int,
    ) -> SearchResult: ...
    @property
    def modes(self) -> list[Mode]: ...
    @property
    def roots(self) -> _C128: ...
    @property
    def winding(self) -> int: ...
    @property
    def poles(self) -> int: ...
    @property
    def radii(self) -> tuple[float, float]: ...
    @property
    def newton_iterations(self) -> int: ...
    def __reduce__(
        self,
    ) -> tuple[
        type[SearchResult], tuple[list[Mode], _C128, int, int, tuple[float, float], int]
    ]: ...

def modal_eig(model: Model) -> list[Mode]: ...
def modal_log_abs_det(model: Model, s: _C128, lines: str, threads: int | None = None) -> _F64: ...
def modal_dlog_det(model: Model, s: _C128, lines: str, threads: int | None = None) -> _C128: ...
def modal_landscape(
    model: Model, f_hi: float, n: int, lines: str, threads: int | None = None
) -> tuple[_F64, _F64, _F64]: ...
def modal_search(
    model: Model, f_lo: float, f_hi: float, lines: str, grid: int = ...
) -> SearchResult: ...
def modal_a_hat(model: Model, s: complex, lines: str) -> _C128: ...
def modal_lumped_poles(model: Model) -> _C128: ...

# ---- roads and ride comfort (rust/src/python/ride.rs) ----------------------------------------

ROAD_CLASSES: dict[str, float]
ROAD_N0: float
ROAD_BAND: tuple[float, float]
ROAD_WAVINESS: float
ROAD_DEFAULT_COMPONENTS: int
ROAD_COMPONENT_LIMIT: int
RIDE_DEFAULT_DT: float
RIDE_DEFAULT_DURATION: float
RIDE_DEFAULT_WARMUP: float
RIDE_SPECTRAL_PANELS: int
RIDE_MAX_SAMPLES: int
RIDE_WEIGHTINGS: list[str]

_Coherence = tuple[_F64, _F64] | None

@final
class RoadSpectrum:
    def __new__(cls, gd0: float, n0: float = ..., waviness: float = ...) -> RoadSpectrum: ...
    @staticmethod
    def iso(road_class: str) -> RoadSpectrum: ...
    @property
    def gd0(self) -> float: ...
    @property
    def n0(self) -> float: ...
    @property
    def waviness(self) -> float: ...
    def __call__(self, n: _F64) -> _F64: ...
    def temporal(self, f: _F64, speed: float) -> _F64: ...
    def integral(self, a: float, b: float) -> float: ...
    def __reduce__(self) -> tuple[type[RoadSpectrum], tuple[float, float, float]]: ...

@final
class Road:
    def __new__(
        cls,
        spectrum: RoadSpectrum,
        speed: float,
        band: tuple[float, float] = ...,
        coherence: _Coherence = None,
    ) -> Road: ...
    @property
    def spectrum(self) -> RoadSpectrum: ...
    @property
    def speed(self) -> float: ...
    @property
    def band(self) -> tuple[float, float]: ...
    @property
    def coherence(self) -> _Coherence: ...
    def __reduce__(
        self,
    ) -> tuple[type[Road], tuple[RoadSpectrum, float, tuple[float, float], _Coherence]]: ...

@final
class MonteCarloOptions:
    def __new__(
        cls, dt: float = ..., duration: float = ..., warmup: float = ...
    ) -> MonteCarloOptions: ...
    @property
    def dt(self) -> float: ...
    @property
    def duration(self) -> float: ...
    @property
    def warmup(self) -> float: ...
    def __reduce__(self) -> tuple[type[MonteCarloOptions], tuple[float, float, float]]: ...

@final
class Tracks:
    def __new__(
        cls, freq_left: _F64, amp_left: _C128, freq_right: _F64, amp_right: _C128
    ) -> Tracks: ...
    @property
    def freq_left(self) -> _F64: ...
    @property
    def amp_left(self) -> _C128: ...
    @property
    def freq_right(self) -> _F64: ...
    @property
    def amp_right(self) -> _C128: ...
    def sample(self, offsets: list[float], x0: float, dx: float, n_samples: int) -> _F64: ...
    def at(self, x: _F64, side: str = "left") -> _F64: ...
    def __reduce__(self) -> tuple[type[Tracks], tuple[_F64, _C128, _F64, _C128]]: ...

def road_tracks(
    spectrum: RoadSpectrum,
    band: tuple[float, float],
    seed: int,
    *,
    components: int = ...,
    coherence: _Coherence = None,
    period: float | None = None,
) -> Tracks: ...
def weighting_response(name: str, f: _F64) -> _C128: ...
def weighting_sections(name: str) -> list[tuple[list[float], list[float]]]: ...
def ride_spectral_rms(
    model: Model,
    road: Road,
    *,
    weighting: str | None = None,
    point: tuple[float, float] | None = None,
    panels: int = ...,
) -> float: ...
def ride_output_psd(
    model: Model,
    road: Road,
    f: _F64,
    *,
    weighting: str | None = None,
    point: tuple[float, float] | None = None,
) -> _F64: ...
def ride_monte_carlo(
    model: Model,
    road: Road,
    seeds: list[int],
    options: MonteCarloOptions | None = None,
    *,
    weighting: str | None = None,
    point: tuple[float, float] | None = None,
    threads: int | None = None,
) -> _F64: ...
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
        max_step: float | None = None,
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
    def max_step(self) -> float | None: ...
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
        inputs: _F64,
        input_rates: _F64,
        energy: _EnergyArrays | None,
        warnings: list[tuple[float, str]],
        stats: _Stats,
        stability: StabilityLimit | None,
        dynamics: str,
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
    def dynamics(self) -> str: ...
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
    def channels(self, names: Sequence[str] | None = None) -> dict[str, _F64]: ...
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
