"""Ride comfort on random roads: RMS (weighted) vertical acceleration of the body.

Two methods, the same answer for the linear model:

``"spectral"`` (exact)
    ``S_y(f) = |W(f)|² G_t(f) (|h_L|² + |h_R|² + 2 γ Re(h_L h_R*))`` with
    ``h_L = H_A + H_C e^{−jωτ}``, ``h_R = H_B + H_D e^{−jωτ}`` (H_i the acceleration response to
    wheel i, τ = (a + b)/v the rear delay), ``G_t(f) = G_d(f / v) / v`` the temporal PSD of each
    track and γ the left/right coherence; integrated over the band [v n_lo, v n_hi] by
    Gauss–Legendre on log-spaced panels (converged to < 1e-9).
``"time"`` (Monte Carlo)
    Per seed, a road on the FFT grid of the run (``kds.road.Tracks.synthesize(...,
    period_m=M v dt)``, M the power of two ≥ the samples, so nothing repeats within a run) is
    sampled by inverse FFT, the rear wheels exactly delayed, and drives the linear model
    discretized exactly
    with a first-order hold, the weighting filter's states appended (so the filter is exact
    too), stepped in the modal coordinates of the discrete transition matrix (checked against
    the dense step at set-up; the dense step is the fallback); seeds run in parallel in Rust
    with the GIL released. Each seed starts at equilibrium and a warm-up (default 2 s, > 4.5
    times the slowest body/wheel decay time, 0.43 s) is discarded. (The VKDS also has a real
    circuit root with a 25 min time constant — pressure equalization through the piston
    leakage — which the road hardly excites: Monte Carlo with 1000 seeds agrees with the
    spectral value to 0.3 %.) The default step, 2 ms, samples the band's top
    (2.83 cycles/m = 70 Hz at 90 km/h) 7 times a period; the linear interpolation then loses
    < 6 % of amplitude at 70 Hz, where the body acceleration is already small: halving dt to
    1 ms changes the Wk RMS of the VKDS at 90 km/h by +0.08 % (400 seeds), well inside the
    Monte-Carlo uncertainty. ``threads`` sizes the pool the seeds run in (None: the
    ``RAYON_NUM_THREADS`` or all cores); the results do not depend on it.

Weightings follow ISO 2631-1 in the ISO 8041 analog form (:func:`weighting`).

>>> import kds, kds.ride
>>> r = kds.ride.rms_acceleration(kds.Vehicle.paper(), "C", 90.0, weighting="Wk")
>>> round(r.value, 2) > 0
True
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import numpy.typing as npt
from scipy.special import stdtrit  # scipy.stats: far more

from kds import _core, road
from kds import _validation as check
from kds._progress import bar, check_progress
from kds._typing import VehicleLike
from kds.errors import InvalidInputError
from kds.road import Coherence, RoadSpectrum
from kds.vehicle import Vehicle

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "per_seed_rms",
    "COMFORT_BANDS",
    "DEFAULT_DT",
    "DEFAULT_DURATION",
    "DEFAULT_WARMUP",
    "MAX_SPEED_KMH",
    "WEIGHTINGS",
    "RideResult",
    "acceleration_psd",
    "comfort_level",
    "rms_acceleration",
    "rms_vs_speed",
    "weighting",
    "weighting_sos",
]

_F64 = npt.NDArray[np.float64]

#: Default Monte-Carlo time step (s), see the module docstring (from the core).
DEFAULT_DT: float = _core.RIDE_DEFAULT_DT
#: Default recorded time per Monte-Carlo seed (s).
DEFAULT_DURATION: float = _core.RIDE_DEFAULT_DURATION
#: Default discarded warm-up (s).
DEFAULT_WARMUP: float = _core.RIDE_DEFAULT_WARMUP
#: The ISO 2631-1 weightings the core implements.
WEIGHTINGS: tuple[str, ...] = tuple(_core.RIDE_WEIGHTINGS)
_BY_LOWER = {w.lower(): w for w in WEIGHTINGS}
#: The fastest speed (km/h) a ride is computed at: beyond any road vehicle (the ISO 8608 band
#: then reaches 786 Hz), and it keeps the temporal band far from overflow.
MAX_SPEED_KMH = 1000.0
#: How far from the CG (m) a body point of :func:`rms_acceleration` may lie: the plausible
#: half-length of the largest vehicle (a, b <= 20 m) with room to spare.
MAX_POINT_M = 100.0
#: The two methods of :func:`rms_acceleration`.
_METHODS = ("spectral", "time")

#: ISO 2631-1 (Annex C) comfort reactions to the weighted RMS acceleration (m/s²): the bands
#: overlap in the standard.
COMFORT_BANDS: tuple[tuple[float, float, str], ...] = (
    (0.0, 0.315, "not uncomfortable"),
    (0.315, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"),
    (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"),
    (2.0, math.inf, "extremely uncomfortable"),
)


def _weighting_name(w: object) -> str | None:
    if w is None or (isinstance(w, str) and w.lower() == "none"):
        return None
    if isinstance(w, str) and w.lower() in _BY_LOWER:
        return _BY_LOWER[w.lower()]
    listed = ", ".join(repr(n) for n in WEIGHTINGS)
    raise InvalidInputError.of("weighting", f"unknown weighting {w!r}; use None, {listed}")


def _named_weighting(name: object) -> str:
    w = _weighting_name(name)
    if w is None:
        listed = " or ".join(repr(n) for n in WEIGHTINGS)
        raise InvalidInputError.of("weighting", f"name must be {listed}")
    return w


def weighting(name: str, f: npt.ArrayLike) -> npt.NDArray[np.complex128]:
    """ISO 2631-1 frequency weighting W(j 2π f), complex, ISO 8041 analog form.

    Band limits: 2nd-order Butterworth high-pass at 0.4 Hz and low-pass at 100 Hz;
    acceleration–velocity transition ``(1 + s/ω3)/(1 + s/(ω4 Q4) + s²/ω4²)``; for Wk the upward
    step ``(1 + s/(ω5 Q5) + s²/ω5²)/(1 + s/(ω6 Q6) + s²/ω6²) (f5/f6)²``.
    Wk: f3 = f4 = 12.5 Hz, Q4 = 0.63, f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91.
    Wd: f3 = f4 = 2.0 Hz, Q4 = 0.63, no step.

    Parameters
    ----------
    name : {"Wk", "Wd"}
    f : array_like
        Frequencies, Hz (> 0).

    Returns
    -------
    ndarray of complex
        |Wk| at 10^0.8 = 6.3096 Hz is 1.05436 (ISO 2631-1 Table 3: 1.054).
    """
    w = _named_weighting(name)
    try:
        fa = np.asarray(f, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError.of("f", f"must be an array of numbers (Hz), got {f!r}") from None
    bad = ~(np.isfinite(fa) & (fa > 0))
    if np.any(bad):
        raise InvalidInputError.of("f", f"must be finite and > 0 Hz, got {fa[bad].flat[0]}")
    response = _core.weighting_response(w, np.ascontiguousarray(fa.ravel())).reshape(fa.shape)
    overflow = ~np.isfinite(response)
    if np.any(overflow):
        raise InvalidInputError.of(
            "f", f"the weighting overflows a float at {fa[overflow].flat[0]:g} Hz"
        )
    return response


def weighting_sos(name: str, fs: float) -> _F64:
    """The weighting as a digital filter at sampling rate ``fs`` (Hz): second-order sections
    for ``scipy.signal.sosfilt``, by the plain bilinear transform (no pre-warping) of the same
    analog sections; accurate well below fs/2. The Monte-Carlo method does not use it: there
    the filter's states join the vehicle's and are discretized exactly."""
    from scipy.signal import bilinear

    w = _named_weighting(name)
    rate = check.positive("fs", fs, "Hz")
    rows = []
    for num, den in _core.weighting_sections(w):
        b, a = bilinear(num, den, rate)
        rows.append(np.concatenate([b / a[0], a / a[0]]))
    return np.array(rows)


def comfort_level(rms: float) -> str:
    """ISO 2631-1 reaction for a weighted RMS acceleration (m/s²); where bands overlap, the
    milder and the harsher are joined ("fairly uncomfortable / uncomfortable")."""
    value = check.nonnegative("rms", rms, "m/s^2")
    return " / ".join(name for lo, hi, name in COMFORT_BANDS if lo <= value < hi)


@dataclass(frozen=True)
class RideResult:
    """An RMS acceleration (m/s²) and its uncertainty.

    Attributes
    ----------
    value : float
        The spectral value, or the Monte-Carlo ensemble RMS ``sqrt(mean(per_seed**2))``.
    ci_low, ci_high : float
        Confidence interval of the Monte-Carlo value (Student t × the delta-method standard
        error, level ``confidence``); equal to ``value`` for the spectral method.
    per_seed : ndarray
        Per-seed RMS (Monte Carlo), empty for the spectral method.
    n_seeds : int
    method : str
    weighting : str or None
    speed_kmh : float
    confidence : float
    """

    value: float
    ci_low: float
    ci_high: float
    per_seed: _F64 = field(repr=False)
    n_seeds: int
    method: str
    weighting: str | None
    speed_kmh: float
    confidence: float = 0.95

    def __float__(self) -> float:
        return self.value

    @property
    def standard_error(self) -> float:
        """Standard error of the Monte-Carlo value (0 for the spectral method)."""
        return _ensemble_rms(self.per_seed)[1] if self.n_seeds >= 2 else 0.0

    @property
    def comfort(self) -> str:
        """ISO 2631-1 reaction (meaningful for a Wk-weighted value)."""
        return comfort_level(self.value)


def _point(point: object) -> tuple[float, float] | None:
    if point is None:
        return None
    try:
        x_any, y_any = cast(Iterable[Any], point)
    except (TypeError, ValueError):
        raise InvalidInputError.of(
            "point", f"must be (x, y) in m from the CG, got {point!r}"
        ) from None
    out = check.finite("point x", x_any, "m"), check.finite("point y", y_any, "m")
    for axis, value in zip("xy", out):
        if abs(value) > MAX_POINT_M:
            raise InvalidInputError.of(
                f"point {axis}",
                f"must be within {MAX_POINT_M:g} m of the CG (a point of the body), "
                f"got {value:g} m",
            )
    return out


def _seed_list(seeds: int | Iterable[int]) -> list[int]:
    """A count (seeds 0..n−1) or the seeds themselves; at least 2, for a confidence interval."""
    if not isinstance(seeds, Iterable) or isinstance(seeds, (bool, np.bool_)):
        count = check.integer("seeds", seeds, 2, check.SEED_LIMIT)
        # A Python int in a list costs ~36 bytes.
        return list(range(check.reserve("seeds", count, bytes_each=36)))
    out = check.seeds(seeds)
    if len(out) < 2:
        raise InvalidInputError.of(
            "seeds", f"need at least 2 seeds for a confidence interval, got {len(out)}"
        )
    return out


def _speed(speed_kmh: float, what: str = "speed_kmh") -> float:
    """A driving speed (km/h) in (0, MAX_SPEED_KMH]."""
    v = check.positive(what, speed_kmh, "km/h")
    if v > MAX_SPEED_KMH:
        raise InvalidInputError.of(
            what,
            f"must be at most {MAX_SPEED_KMH:g} km/h (a road vehicle), got {v:g} km/h",
        )
    return v


def _options(dt: float, duration: float, warmup: float) -> _core.MonteCarloOptions:
    return _core.MonteCarloOptions(
        check.positive("dt", dt, "s"),
        check.positive("duration", duration, "s"),
        check.nonnegative("warmup", warmup, "s"),
    )


def rms_acceleration(
    vehicle: VehicleLike,
    road_class: str | RoadSpectrum,
    speed_kmh: float,
    weighting: str | None = None,
    method: str = "spectral",
    seeds: int | Sequence[int] = 32,
    duration: float = DEFAULT_DURATION,
    point: tuple[float, float] | None = None,
    *,
    dt: float = DEFAULT_DT,
    warmup: float = DEFAULT_WARMUP,
    band: tuple[float, float] | None = None,
    coherence: Coherence = None,
    confidence: float = 0.95,
    threads: int | None = None,
    progress: bool = True,
) -> RideResult:
    """RMS vertical acceleration (m/s²) of the body on an ISO 8608 road at constant speed.

    Parameters
    ----------
    vehicle : kds.Vehicle
        VKDS or VCS (its linear model is used).
    road_class : str or RoadSpectrum
        "A".."H" or "smooth", "medium-smooth", "medium-rough", "rough" (= A..D).
    speed_kmh : float
        Speed, km/h, in (0, :data:`MAX_SPEED_KMH`].
    weighting : None, "Wk" or "Wd"
        ISO 2631-1 weighting of the acceleration (None: unweighted, as the paper).
    method : {"spectral", "time"}
        Exact frequency-domain integral, or Monte Carlo over ``seeds``.
    seeds : int or sequence of int
        Monte Carlo: a count (seeds 0..n−1) or the seeds themselves (distinct).
    duration : float
        Monte Carlo: recorded time per seed, s (after ``warmup``).
    point : (float, float), optional
        Body point (x forward, y left, m from the CG); default the CG. Pitch and roll add
        ``x θ̈ + y φ̈``.
    dt : float
        Monte Carlo time step, s (default 2 ms).
    warmup : float
        Monte Carlo discarded start, s (default 2 s).
    band : (float, float), optional
        Spatial band, cycles/m (default 0.011–2.83).
    coherence : None, "default" or callable
        Left/right coherence γ(n) (see :func:`kds.road.wheel_inputs`).
    confidence : float
        Level of the Monte-Carlo interval.
    threads : int, optional
        Monte Carlo: threads of the pool the seeds run in (None: ``RAYON_NUM_THREADS`` or all
        cores). The results do not depend on it.
    progress : bool
        Monte Carlo: a tqdm bar over the seeds on a terminal (never when False or when
        standard error is not a terminal). The results do not depend on it.

    Returns
    -------
    RideResult

    Raises
    ------
    InvalidInputError
        Unknown class, method or weighting; a non-positive or non-finite speed, duration,
        dt; fewer than 2 seeds.
    """
    r = road.at_speed(road_class, _speed(speed_kmh), band=band, coherence=coherence)
    w = _weighting_name(weighting)
    p = _point(point)
    kind = check.choice("method", method, _METHODS)
    show = check_progress(progress)
    speed = float(speed_kmh)
    level = check.finite("confidence", confidence)
    if not 0 < level < 1:
        raise InvalidInputError.of("confidence", f"must be in (0, 1), got {level}")
    if kind == "spectral":
        value = _core.ride_spectral_rms(vehicle.core, r, weighting=w, point=p)
        return RideResult(value, value, value, np.empty(0), 0, "spectral", w, speed, level)
    seed_list = _seed_list(seeds)
    per_seed = _monte_carlo(vehicle, r, w, p, seed_list, duration, dt, warmup, threads, show)
    n = len(per_seed)
    value, se = _ensemble_rms(per_seed)
    half = float(stdtrit(n - 1, 0.5 + level / 2) * se)
    return RideResult(value, value - half, value + half, per_seed, n, "time", w, speed, level)


def _monte_carlo(
    vehicle: VehicleLike,
    spectrum: _core.Road,
    weighting: str | None,
    point: tuple[float, float] | None,
    seeds: list[int],
    duration: float,
    dt: float,
    warmup: float,
    threads: int | None,
    progress: bool = False,
) -> _F64:
    options = _options(dt, duration, warmup)
    pool = check.threads(threads)

    def run(chunk: list[int]) -> _F64:
        return _core.ride_monte_carlo(
            vehicle.core, spectrum, chunk, options, weighting=weighting, point=point, threads=pool
        )

    seeds_bar = bar(total=len(seeds), progress=progress, desc="Monte-Carlo ride", unit="seed")
    if seeds_bar.disable:
        return run(seeds)
    # A seed's value depends on that seed alone, so the seeds may run in chunks for the bar;
    # a chunk keeps every thread busy and there are about 50 of them.
    width = max(4 * (pool or os.cpu_count() or 1), math.ceil(len(seeds) / 50))
    parts = []
    with seeds_bar:
        for start in range(0, len(seeds), width):
            parts.append(run(seeds[start : start + width]))
            seeds_bar.update(len(parts[-1]))
    return np.concatenate(parts)


def per_seed_rms(
    vehicle: VehicleLike,
    road_class: str | RoadSpectrum,
    speed_kmh: float,
    weighting: str | None = None,
    seeds: Sequence[int] = (0,),
    duration: float = DEFAULT_DURATION,
    point: tuple[float, float] | None = None,
    *,
    dt: float = DEFAULT_DT,
    warmup: float = DEFAULT_WARMUP,
    band: tuple[float, float] | None = None,
    coherence: Coherence = None,
    threads: int | None = None,
) -> _F64:
    """The Monte-Carlo RMS acceleration (m/s²) of each seed's road, as
    :func:`rms_acceleration` with ``method="time"`` computes them, for any number of seeds
    (one is allowed: no confidence interval is formed). A seed's value depends on that seed
    alone, not on the others or the threads — what a study needs for one row per seed."""
    r = road.at_speed(road_class, _speed(speed_kmh), band=band, coherence=coherence)
    seed_list = check.seeds(seeds)
    if not seed_list:
        raise InvalidInputError.of("seeds", "need at least one seed")
    w = _weighting_name(weighting)
    return _monte_carlo(vehicle, r, w, _point(point), seed_list, duration, dt, warmup, threads)


def _ensemble_rms(per_seed: _F64) -> tuple[float, float]:
    """sqrt(mean of the per-seed mean squares) and its standard error (delta method:
    se(ms) / (2 rms)). The mean of per-seed RMS values would be biased low by Jensen's
    inequality (about −0.15 % for 10 s records), visible at 1000 seeds."""
    ms = np.asarray(per_seed) ** 2
    value = float(np.sqrt(ms.mean()))
    if len(ms) < 2 or value == 0:
        return value, 0.0
    return value, float(ms.std(ddof=1) / np.sqrt(len(ms)) / (2 * value))


def acceleration_psd(
    vehicle: VehicleLike,
    road_class: str | RoadSpectrum,
    speed_kmh: float,
    f: npt.ArrayLike,
    weighting: str | None = None,
    point: tuple[float, float] | None = None,
    *,
    band: tuple[float, float] | None = None,
    coherence: Coherence = None,
) -> _F64:
    """Exact one-sided PSD (m²/s⁴/Hz) of the (weighted) body acceleration at f (Hz), the
    integrand of the spectral method (zero outside the band is not applied: evaluate within)."""
    r = road.at_speed(road_class, _speed(speed_kmh), band=band, coherence=coherence)
    freq = check.vector("f", np.atleast_1d(f) if np.ndim(f) == 0 else f)
    return _core.ride_output_psd(
        vehicle.core, r, freq, weighting=_weighting_name(weighting), point=_point(point)
    )


#: The keyword options :func:`rms_vs_speed` passes on to :func:`rms_acceleration`.
_MONTE_CARLO_OPTIONS = frozenset({"dt", "warmup", "band", "coherence", "confidence"})


def _fleet(vehicles: Iterable[VehicleLike] | None) -> list[VehicleLike]:
    if vehicles is None:
        return [Vehicle.paper("conventional"), Vehicle.paper("kds")]
    if isinstance(vehicles, Vehicle):
        return [vehicles]
    fleet = list(vehicles)
    for i, v in enumerate(fleet):
        if not isinstance(v, Vehicle):
            raise InvalidInputError.of(
                "vehicles", f"must be kds.Vehicle objects, got {v!r} at index {i}"
            )
    if not fleet:
        raise InvalidInputError.of("vehicles", "is empty")
    return fleet


def _road_classes(road_classes: Iterable[str] | str) -> list[str]:
    # One class may be given alone; "AB" is then one (unknown) class, never "A" and "B".
    classes = [road_classes] if isinstance(road_classes, str) else list(road_classes)
    if not classes:
        raise InvalidInputError.of("road_classes", "is empty")
    for c in classes:
        road.spectrum(c)
    return classes


def _speeds(speeds_kmh: Iterable[float] | float) -> list[float]:
    values: Iterable[Any] = (
        [speeds_kmh] if isinstance(speeds_kmh, numbers.Real) else cast(Iterable[Any], speeds_kmh)
    )
    if isinstance(values, (str, bytes)):
        raise InvalidInputError.of("speeds_kmh", f"must be numbers, got the string {values!r}")
    speeds = [_speed(s, "speeds_kmh") for s in values]
    if not speeds:
        raise InvalidInputError.of("speeds_kmh", "is empty")
    return speeds


def rms_vs_speed(
    vehicles: Iterable[VehicleLike] | None = None,
    road_classes: Iterable[str] | str = ("A", "B", "C", "D"),
    speeds_kmh: Iterable[float] | float = (50, 60, 70, 80, 90),
    weighting: str | None = None,
    *,
    monte_carlo: bool = True,
    seeds: int | Sequence[int] = 32,
    duration: float = DEFAULT_DURATION,
    point: tuple[float, float] | None = None,
    progress: bool = True,
    threads: int | None = None,
    **options: Any,
) -> pd.DataFrame:
    """RMS acceleration against speed for vehicles and road classes (the paper's Fig. 16).

    Parameters
    ----------
    vehicles : iterable of Vehicle, optional
        Default: the paper's VCS and VKDS.
    road_classes : str or iterable of str
        One class, or several.
    speeds_kmh : float or iterable of float
        km/h, each finite and > 0.
    weighting : None, "Wk" or "Wd"
    monte_carlo : bool
        Also run the time method (columns mc, ci_low, ci_high); else those are NaN.
    seeds, duration, point, **options
        As :func:`rms_acceleration`.
    progress : bool
        A tqdm bar over the rows on a terminal (never when False or when standard error is
        not a terminal).
    threads : int, optional
        Threads of each Monte-Carlo call (see :func:`rms_acceleration`).

    Returns
    -------
    pandas.DataFrame
        One row per (suspension, road_class, speed_kmh): spectral, mc, ci_low, ci_high,
        n_seeds (m/s²), and comfort (ISO 2631-1 reaction to the spectral value).
    """
    import pandas as pd

    fleet = _fleet(vehicles)
    classes = _road_classes(road_classes)
    speeds = _speeds(speeds_kmh)
    if not isinstance(monte_carlo, (bool, np.bool_)):
        raise InvalidInputError.of("monte_carlo", f"must be True or False, got {monte_carlo!r}")
    check_progress(progress)
    if monte_carlo:  # before any row is computed
        seeds = _seed_list(seeds)
        check.positive("duration", duration, "s")
    unknown = sorted(set(options) - _MONTE_CARLO_OPTIONS)
    if unknown:
        listed = ", ".join(sorted(_MONTE_CARLO_OPTIONS))
        raise InvalidInputError.of(
            unknown[0], f"is not an option of rms_vs_speed; the options are {listed}"
        )
    jobs = [(veh, c, s) for veh in fleet for c in classes for s in speeds]
    # Nested in another bar (kds reproduce's sections), this one leaves no line behind.
    rows_bar = bar(jobs, progress=progress, desc="ride RMS", unit="row", leave=False)
    spectral_options = {k: v for k, v in options.items() if k in ("band", "coherence")}
    rows = []
    for veh, c, s in rows_bar:
        exact = rms_acceleration(veh, c, s, weighting, "spectral", point=point, **spectral_options)
        row: dict[str, Any] = {
            "suspension": veh.suspension,
            "road_class": c,
            "speed_kmh": s,
            "spectral": exact.value,
            "mc": np.nan,
            "ci_low": np.nan,
            "ci_high": np.nan,
            "n_seeds": 0,
        }
        if monte_carlo:
            mc = rms_acceleration(
                veh,
                c,
                s,
                weighting,
                "time",
                seeds,
                duration,
                point,
                threads=threads,
                progress=False,
                **options,
            )
            row.update(mc=mc.value, ci_low=mc.ci_low, ci_high=mc.ci_high, n_seeds=mc.n_seeds)
        row["comfort"] = comfort_level(exact.value)
        rows.append(row)
    return pd.DataFrame(rows)
