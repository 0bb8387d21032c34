"""Driving scenarios of MODEL.md §6: the inputs ``u(t) = [z_gA, z_gB, z_gC, z_gD, M_x]``.

A scenario knows its default duration and produces its input series *given a vehicle*: the
roll moment of a lateral acceleration is ``M_x = m_s h a_y`` and a road bump reaches the rear
wheels ``(a + b) / v`` after the front ones. Between samples the inputs are interpolated
linearly (that interpolant is what the integrators see; its derivative gives the road
velocities of the energy balance).

Units: s, m, m/s², N m; speeds in km/h where the argument says so.

>>> import kds
>>> from kds import scenarios
>>> t, u = scenarios.fishhook().inputs(kds.Vehicle.paper())
>>> u.shape[1]
5
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from kds.errors import InvalidInputError

if TYPE_CHECKING:
    from kds._typing import VehicleLike as Vehicle

__all__ = ["G", "Scenario", "bump", "fishhook", "from_series", "slalom", "warp"]

#: Standard gravity (m/s²).
G = 9.80665

#: Default spacing of sampled inputs (s).
INPUT_DT = 1e-3


@dataclass(frozen=True)
class Scenario:
    """A named input history generator.

    Attributes
    ----------
    name : str
        Short name (``"fishhook"``, ``"slalom"``, ``"warp"``, ``"bump"``, ``"series"``).
    duration : float
        Default simulated time (s).
    parameters : Mapping
        The numbers that define it (SI, speed in km/h), for labels and records.
    """

    name: str
    duration: float
    parameters: Mapping[str, Any]
    _build: Callable[[Vehicle, float], tuple[np.ndarray, np.ndarray]] = field(repr=False)
    _lateral: Callable[[np.ndarray], np.ndarray] | None = field(default=None, repr=False)

    def inputs(self, vehicle: Vehicle, t_end: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Sample times (s) and inputs (n × 5: z_gA..z_gD in m, M_x in N m) covering
        ``[0, t_end]`` (default: the scenario's duration) for ``vehicle``."""
        t_end = self.duration if t_end is None else float(t_end)
        if not (math.isfinite(t_end) and t_end > 0):
            raise InvalidInputError(f"t_end must be finite and > 0 s, got {t_end}")
        t, u = self._build(vehicle, t_end)
        return np.ascontiguousarray(t, dtype=float), np.ascontiguousarray(u, dtype=float)

    def lateral_acceleration(self, t: np.ndarray) -> np.ndarray:
        """The equivalent lateral acceleration a_y(t) (m/s²) of a manoeuvre (0 for roads)."""
        t = np.asarray(t, dtype=float)
        return self._lateral(t) if self._lateral is not None else np.zeros_like(t)

    def __str__(self) -> str:
        args = ", ".join(f"{k}={v}" for k, v in self.parameters.items())
        return f"{self.name}({args})"


def _grid(t_end: float, dt: float, breaks: Sequence[float] = ()) -> np.ndarray:
    """A uniform grid on [0, t_end] with the given break points added (kinks stay kinks)."""
    n = math.ceil(t_end / dt - 1e-9)
    t = np.arange(n + 1) * dt
    t[-1] = max(t[-1], t_end)
    extra = [b for b in breaks if 0 < b < t[-1]]
    return np.unique(np.concatenate([t, extra])) if extra else t


def _moment_inputs(t: np.ndarray, a_y: np.ndarray, vehicle: Vehicle) -> np.ndarray:
    u = np.zeros((t.size, 5))
    u[:, 4] = vehicle.params["m_s"] * vehicle.params["h"] * a_y
    return u


def _check_positive(**values: float) -> None:
    for name, value in values.items():
        if not (math.isfinite(value) and value > 0):
            raise InvalidInputError(f"{name} must be finite and > 0, got {value}")


def fishhook(
    amplitude: float = 0.5 * G,
    t_start: float = 1.0,
    t_peak: float = 1.3,
    t_hold: float = 1.8,
    t_reverse: float = 2.4,
    t_release: float = 5.4,
    t_zero: float = 6.4,
    duration: float = 8.0,
) -> Scenario:
    """The fishhook manoeuvre as an equivalent lateral acceleration (the paper's Fig. 6a).

    a_y is piecewise linear through (0, 0), (t_start, 0), (t_peak, +A), (t_hold, +A),
    (t_reverse, −A), (t_release, −A), (t_zero, 0), and 0 after.

    Parameters
    ----------
    amplitude : float
        A (m/s²), default 0.5 g.
    t_start, t_peak, t_hold, t_reverse, t_release, t_zero : float
        Break points (s), increasing.
    duration : float
        Default simulated time (s).
    """
    breaks = [0.0, t_start, t_peak, t_hold, t_reverse, t_release, t_zero]
    if any(not math.isfinite(b) for b in breaks) or np.any(np.diff(breaks) <= 0):
        raise InvalidInputError(f"fishhook break points must increase from 0 s, got {breaks}")
    _check_positive(duration=duration)
    levels = [0.0, 0.0, amplitude, amplitude, -amplitude, -amplitude, 0.0]

    def lateral(t: np.ndarray) -> np.ndarray:
        return np.interp(t, breaks, levels)

    def build(vehicle: Vehicle, t_end: float) -> tuple[np.ndarray, np.ndarray]:
        # Exactly piecewise linear: the break points are the samples.
        t = np.array(sorted({*[b for b in breaks if b < t_end], t_end}))
        return t, _moment_inputs(t, lateral(t), vehicle)

    params = {
        "amplitude": amplitude,
        "t_start": t_start,
        "t_peak": t_peak,
        "t_hold": t_hold,
        "t_reverse": t_reverse,
        "t_release": t_release,
        "t_zero": t_zero,
        "duration": duration,
    }
    return Scenario("fishhook", duration, params, build, lateral)


def slalom(
    amplitude: float = 0.4 * G,
    frequency: float = 0.5,
    cycles: float = 3.0,
    t_start: float = 1.0,
    duration: float = 10.0,
    sample_dt: float = INPUT_DT,
) -> Scenario:
    """The slalom as an equivalent lateral acceleration (the paper's Fig. 6b):
    a_y = A sin(2π f (t − t_start)) for t_start ≤ t ≤ t_start + N/f, else 0.

    Parameters
    ----------
    amplitude : float
        A (m/s²), default 0.4 g.
    frequency : float
        f (Hz).
    cycles : float
        N, the number of periods.
    t_start : float
        Start (s).
    duration : float
        Default simulated time (s).
    sample_dt : float
        Spacing (s) of the samples the inputs are interpolated between.
    """
    _check_positive(frequency=frequency, cycles=cycles, duration=duration, sample_dt=sample_dt)
    t_stop = t_start + cycles / frequency

    def lateral(t: np.ndarray) -> np.ndarray:
        on = (t >= t_start) & (t <= t_stop)
        return np.where(on, amplitude * np.sin(2 * np.pi * frequency * (t - t_start)), 0.0)

    def build(vehicle: Vehicle, t_end: float) -> tuple[np.ndarray, np.ndarray]:
        t = _grid(t_end, sample_dt, (t_start, t_stop))
        return t, _moment_inputs(t, lateral(t), vehicle)

    params = {
        "amplitude": amplitude,
        "frequency": frequency,
        "cycles": cycles,
        "t_start": t_start,
        "duration": duration,
    }
    return Scenario("slalom", duration, params, build, lateral)


def warp(
    amplitude: float = 0.03,
    frequency: float = 1.0,
    duration: float = 10.0,
    sample_dt: float = INPUT_DT,
) -> Scenario:
    """Road warp (the paper's eq. 27): z_gi = A_i sin(2π f t) with
    A_A = −A_B = −A_C = A_D = amplitude (m), f in Hz."""
    _check_positive(frequency=frequency, duration=duration, sample_dt=sample_dt)
    signs = np.array([1.0, -1.0, -1.0, 1.0])

    def build(vehicle: Vehicle, t_end: float) -> tuple[np.ndarray, np.ndarray]:
        t = _grid(t_end, sample_dt)
        u = np.zeros((t.size, 5))
        u[:, :4] = amplitude * np.sin(2 * np.pi * frequency * t)[:, None] * signs
        return t, u

    return Scenario(
        "warp",
        duration,
        {"amplitude": amplitude, "frequency": frequency, "duration": duration},
        build,
    )


def bump(
    height: float = 0.06,
    length: float = 2.0,
    speed_kmh: float = 3.6,
    t_start: float = 1.0,
    side: str = "left",
    duration: float = 10.0,
    sample_dt: float = INPUT_DT,
) -> Scenario:
    """A cosine bump (the paper's eq. 28): z_g = H/2 (1 − cos(2π v (t − t_0)/l)) for
    t_0 ≤ t ≤ t_0 + l/v, under the front wheels at t_0 and the rear ones (a + b)/v later.

    Parameters
    ----------
    height : float
        H (m).
    length : float
        l (m).
    speed_kmh : float
        v (km/h).
    t_start : float
        t_0 (s), when the front wheels reach the bump.
    side : {"left", "both"}
        Under the left wheels only (A, C: excites roll and warp) or under all four (pure
        bounce and pitch: zero roll).
    duration : float
        Default simulated time (s).
    sample_dt : float
        Spacing (s) of the input samples.
    """
    if side not in ("left", "both"):
        raise InvalidInputError(f"side must be 'left' or 'both', got {side!r}")
    _check_positive(
        height=height, length=length, speed_kmh=speed_kmh, duration=duration, sample_dt=sample_dt
    )
    v = speed_kmh / 3.6
    wheels = [0, 2] if side == "left" else [0, 1, 2, 3]

    def profile(t: np.ndarray, t0: float) -> np.ndarray:
        s = v * (t - t0)
        on = (s >= 0) & (s <= length)
        return np.where(on, 0.5 * height * (1 - np.cos(2 * np.pi * s / length)), 0.0)

    def build(vehicle: Vehicle, t_end: float) -> tuple[np.ndarray, np.ndarray]:
        delay = (vehicle.params["a"] + vehicle.params["b"]) / v
        starts = (t_start, t_start + delay)
        breaks = [x for t0 in starts for x in (t0, t0 + length / v)]
        t = _grid(t_end, sample_dt, breaks)
        u = np.zeros((t.size, 5))
        for i in wheels:
            u[:, i] = profile(t, starts[0] if i < 2 else starts[1])
        return t, u

    params = {
        "height": height,
        "length": length,
        "speed_kmh": speed_kmh,
        "t_start": t_start,
        "side": side,
        "duration": duration,
    }
    return Scenario("bump", duration, params, build)


def from_series(
    t: Sequence[float] | np.ndarray,
    lateral_acceleration: Sequence[float] | np.ndarray | None = None,
    road: np.ndarray | Mapping[str, Sequence[float]] | None = None,
    roll_moment: Sequence[float] | np.ndarray | None = None,
    name: str = "series",
) -> Scenario:
    """A scenario from measured or synthesized series, interpolated linearly.

    Parameters
    ----------
    t : array_like
        Sample times (s), finite and strictly increasing, starting at or before 0; the default
        duration is the last time.
    lateral_acceleration : array_like, optional
        a_y (m/s²) at ``t``; the roll moment is m_s h a_y of the vehicle simulated.
    road : (n, 4) array or mapping {"A": ..., "B": ..., "C": ..., "D": ...}, optional
        Road heights under the four wheels (m); wheels missing from a mapping see 0.
    roll_moment : array_like, optional
        M_x (N m) directly, instead of (not with) ``lateral_acceleration``.
    name : str
        Label.

    Raises
    ------
    InvalidInputError
        Non-finite values, non-increasing or too short time, mismatched lengths, nothing given.
    """
    t = np.asarray(t, dtype=float).ravel()
    if t.size < 2:
        raise InvalidInputError(f"from_series needs at least 2 samples, got {t.size}")
    if not np.all(np.isfinite(t)):
        raise InvalidInputError("from_series: times must be finite")
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0)) + 1
        raise InvalidInputError(
            f"from_series: times must increase strictly, got {t[k]} after {t[k - 1]} at index {k}"
        )
    if t[0] > 0:
        raise InvalidInputError(f"from_series: times must start at or before 0 s, got {t[0]}")
    if t[-1] <= 0:
        raise InvalidInputError(f"from_series: series ends at {t[-1]} s, nothing to simulate")
    if lateral_acceleration is None and road is None and roll_moment is None:
        raise InvalidInputError("from_series needs lateral_acceleration, roll_moment or road")
    if lateral_acceleration is not None and roll_moment is not None:
        raise InvalidInputError("give lateral_acceleration or roll_moment, not both")

    def column(values: Any, what: str) -> np.ndarray:
        a = np.asarray(values, dtype=float).ravel()
        if a.size != t.size:
            raise InvalidInputError(f"from_series: {what} has {a.size} samples, t has {t.size}")
        if not np.all(np.isfinite(a)):
            k = int(np.argmax(~np.isfinite(a)))
            raise InvalidInputError(f"from_series: {what} is not finite at t = {t[k]} s")
        return a

    z = np.zeros((t.size, 4))
    if road is not None:
        if isinstance(road, Mapping):
            unknown = set(road) - set("ABCD")
            if unknown:
                raise InvalidInputError(
                    f"from_series: road wheels are A, B, C, D, got {sorted(unknown)}"
                )
            for i, wheel in enumerate("ABCD"):
                if wheel in road:
                    z[:, i] = column(road[wheel], f"road {wheel}")
        else:
            r = np.asarray(road, dtype=float)
            if r.shape != (t.size, 4):
                raise InvalidInputError(
                    f"from_series: road must have shape ({t.size}, 4), got {r.shape}"
                )
            for i, wheel in enumerate("ABCD"):
                z[:, i] = column(r[:, i], f"road {wheel}")
    a_y = (
        column(lateral_acceleration, "lateral_acceleration")
        if lateral_acceleration is not None
        else None
    )
    m_x = column(roll_moment, "roll_moment") if roll_moment is not None else None
    t_last = float(t[-1])

    def build(vehicle: Vehicle, t_end: float) -> tuple[np.ndarray, np.ndarray]:
        if t_end > t_last * (1 + 1e-12):
            raise InvalidInputError(
                f"from_series: the series ends at {t_last} s, before t_end = {t_end} s"
            )
        u = np.zeros((t.size, 5))
        u[:, :4] = z
        if a_y is not None:
            u[:, 4] = vehicle.params["m_s"] * vehicle.params["h"] * a_y
        elif m_x is not None:
            u[:, 4] = m_x
        return t.copy(), u

    lateral = (lambda s: np.interp(s, t, a_y)) if a_y is not None else None
    return Scenario(name, t_last, {"samples": t.size, "t_last": t_last}, build, lateral)
