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

def simulate_one(
    model: Model,
    times: _F64,
    values: npt.NDArray[np.float64],
    *,
    method: str,
    dynamics: str,
    t_end: float,
    dt: float | None,
    sample_dt: float,
    rtol: float,
    atol: _F64 | None,
    max_steps: int,
    energy: bool,
    x0: _F64 | None,
) -> dict[str, Any]: ...
def simulate_batch(
    jobs: list[Any],
    *,
    method: str,
    dynamics: str,
    dt: float | None,
    sample_dt: float,
    rtol: float,
    atol: _F64 | None,
    max_steps: int,
    energy: bool,
) -> list[dict[str, Any]]: ...
def rk4_limit(model: Model) -> dict[str, float]: ...
