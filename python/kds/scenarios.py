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

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from kds import _core
from kds._typing import VehicleLike
from kds._validation import choice, finite, positive, reserve, vector
from kds.errors import InvalidInputError

__all__ = ["G", "MANOEUVRES", "Scenario", "bump", "fishhook", "from_series", "slalom", "warp"]

#: The built-in scenarios of MODEL.md §6, each made by the function of that name.
MANOEUVRES: tuple[str, ...] = ("fishhook", "slalom", "warp", "bump")

#: Standard gravity (m/s²), the core's.
G: float = _core.GRAVITY

#: Default spacing of sampled inputs (s).
INPUT_DT = 1e-3
#: The fewest samples per period (or per bump) a sampled input may have: linear interpolation
#: between 10 samples a period keeps a sine's peaks within 5 % (1 - cos(pi/10)); fewer would
#: alias it or flatten it without a word.
SAMPLES_PER_PERIOD = 10
#: How much finer than the run's step an input may be sampled: the integrator reads the
#: input only at its steps, so finer samples cost memory and change nothing it sees.
FINEST_SAMPLING = 100

_Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Scenario:
    """A named input history, as plain data: its kind, duration and parameters. The inputs are
    built from them by module-level functions (one per kind), so a scenario pickles.

    Attributes
    ----------
    name : str
        Short name (``"fishhook"``, ``"slalom"``, ``"warp"``, ``"bump"``, ``"series"``).
    duration : float
        Default simulated time (s).
    parameters : Mapping
        The numbers that define it (SI, speed in km/h), for labels and records.
    kind : str
        Which builder makes its inputs (the name unless a series was given another).
    data : Mapping
        What the builder needs beyond ``parameters`` (sample spacing, a series' arrays).
    """

    name: str
    duration: float
    parameters: Mapping[str, Any]
    kind: str = ""
    data: Mapping[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def inputs(
        self, vehicle: VehicleLike, t_end: float | None = None, *, dt: float | None = None
    ) -> tuple[_Array, _Array]:
        """Sample times (s) and inputs (n × 5: z_gA..z_gD in m, M_x in N m) covering
        ``[0, t_end]`` (default: the scenario's duration) for ``vehicle``.

        ``dt`` is the step of the run the inputs are for: a ``sample_dt`` more than
        :data:`FINEST_SAMPLING` times finer is refused (the integrator would never see the
        samples in between, only pay for their memory)."""
        end = self.duration if t_end is None else positive("t_end", t_end, "s")
        sample_dt = self.data.get("sample_dt")
        if dt is not None and sample_dt is not None:
            step = positive("dt", dt, "s")
            if float(sample_dt) * FINEST_SAMPLING * (1 + 1e-9) < step:
                raise InvalidInputError.of(
                    "sample_dt",
                    f"{sample_dt:g} s is more than {FINEST_SAMPLING} times finer than the "
                    f"run's step dt = {step:g} s: the integrator sees the input only at its "
                    f"steps; use sample_dt >= {step / FINEST_SAMPLING:g} s",
                )
        t, u = _BUILDERS[self.kind or self.name](self, vehicle, end)
        return np.ascontiguousarray(t, dtype=float), np.ascontiguousarray(u, dtype=float)

    def lateral_acceleration(self, t: npt.ArrayLike) -> _Array:
        """The equivalent lateral acceleration a_y(t) (m/s²) of a manoeuvre (0 for roads)."""
        times = np.asarray(t, dtype=float)
        lateral = _LATERAL.get(self.kind or self.name)
        if lateral is None:
            return np.zeros(times.shape)
        return lateral(self, times)

    def __str__(self) -> str:
        args = ", ".join(f"{k}={v}" for k, v in self.parameters.items())
        return f"{self.name}({args})"


def _grid(t_end: float, dt: float, breaks: Sequence[float] = ()) -> _Array:
    """A uniform grid on [0, t_end] with the given break points added (kinks stay kinks);
    its size is checked against the memory limit first (each sample: t and 5 inputs)."""
    n = max(1, reserve("scenario input samples", t_end / dt - 1e-9 + 1, bytes_each=8 * 6) - 1)
    t: _Array = np.arange(n + 1, dtype=float) * dt
    # Within one sample of 0, [0, t_end] itself.
    t[-1] = t_end if n == 1 else max(t[-1], t_end)
    extra = [b for b in breaks if 0 < b < t[-1]]
    return np.asarray(np.unique(np.concatenate([t, extra])), dtype=float) if extra else t


def _moment_inputs(t: _Array, a_y: _Array, vehicle: VehicleLike) -> _Array:
    u = np.zeros((t.size, 5))
    u[:, 4] = vehicle.core.roll_moment(np.ascontiguousarray(a_y, dtype=float))
    return u


def _check_positive(**values: float) -> None:
    for name, value in values.items():
        positive(name, value)


def _check_finite(**values: float) -> None:
    for name, value in values.items():
        finite(name, value)


def _check_resolved(what: str, duration: float, sample_dt: float, detail: str) -> None:
    """Refuse a feature (a period, a bump) of ``duration`` s that ``sample_dt`` cannot
    represent with :data:`SAMPLES_PER_PERIOD` samples."""
    if duration < SAMPLES_PER_PERIOD * sample_dt:
        raise InvalidInputError.of(
            what,
            f"{detail} lasts {duration:g} s, fewer than {SAMPLES_PER_PERIOD} samples of "
            f"sample_dt = {sample_dt:g} s: the sampled input could not represent it; "
            f"lower sample_dt to <= {duration / SAMPLES_PER_PERIOD:g} s",
        )


# ---- fishhook --------------------------------------------------------------------------------

_FISHHOOK_BREAKS = ("t_start", "t_peak", "t_hold", "t_reverse", "t_release", "t_zero")


def _fishhook_breaks(s: Scenario) -> list[float]:
    return [0.0, *(float(s.parameters[k]) for k in _FISHHOOK_BREAKS)]


def _fishhook_lateral(s: Scenario, t: _Array) -> _Array:
    a = float(s.parameters["amplitude"])
    levels = [0.0, 0.0, a, a, -a, -a, 0.0]
    return np.asarray(np.interp(t, _fishhook_breaks(s), levels), dtype=float)


def _fishhook_inputs(s: Scenario, vehicle: VehicleLike, t_end: float) -> tuple[_Array, _Array]:
    # Exactly piecewise linear: the break points are the samples.
    t = np.array(sorted({*[b for b in _fishhook_breaks(s) if b < t_end], t_end}))
    return t, _moment_inputs(t, _fishhook_lateral(s, t), vehicle)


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
    _check_finite(
        amplitude=amplitude,
        t_start=t_start,
        t_peak=t_peak,
        t_hold=t_hold,
        t_reverse=t_reverse,
        t_release=t_release,
        t_zero=t_zero,
    )
    times = [t_start, t_peak, t_hold, t_reverse, t_release, t_zero]
    previous_name, previous = "the start, 0", 0.0
    for name, value in zip(_FISHHOOK_BREAKS, times):
        if value <= previous:
            raise InvalidInputError.of(
                name,
                f"must be after {previous_name} s (the break points increase), got {value:g} s",
            )
        previous_name, previous = f"{name} = {value:g}", value
    _check_positive(duration=duration)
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
    return Scenario("fishhook", duration, params, "fishhook")


# ---- slalom ----------------------------------------------------------------------------------


def _slalom_lateral(s: Scenario, t: _Array) -> _Array:
    p = s.parameters
    t_start, f = float(p["t_start"]), float(p["frequency"])
    t_stop = t_start + float(p["cycles"]) / f
    on = (t >= t_start) & (t <= t_stop)
    return np.where(on, float(p["amplitude"]) * np.sin(2 * np.pi * f * (t - t_start)), 0.0)


def _slalom_inputs(s: Scenario, vehicle: VehicleLike, t_end: float) -> tuple[_Array, _Array]:
    p = s.parameters
    t_start = float(p["t_start"])
    t_stop = t_start + float(p["cycles"]) / float(p["frequency"])
    t = _grid(t_end, float(s.data["sample_dt"]), (t_start, t_stop))
    return t, _moment_inputs(t, _slalom_lateral(s, t), vehicle)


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
    _check_finite(amplitude=amplitude, t_start=t_start)
    _check_positive(frequency=frequency, cycles=cycles, duration=duration, sample_dt=sample_dt)
    _check_resolved("frequency", 1 / frequency, sample_dt, f"a period of {frequency:g} Hz")
    params = {
        "amplitude": amplitude,
        "frequency": frequency,
        "cycles": cycles,
        "t_start": t_start,
        "duration": duration,
    }
    return Scenario("slalom", duration, params, "slalom", {"sample_dt": sample_dt})


# ---- warp ------------------------------------------------------------------------------------

_WARP_SIGNS = (1.0, -1.0, -1.0, 1.0)


def _warp_inputs(s: Scenario, vehicle: VehicleLike, t_end: float) -> tuple[_Array, _Array]:
    p = s.parameters
    t = _grid(t_end, float(s.data["sample_dt"]))
    u = np.zeros((t.size, 5))
    wave = float(p["amplitude"]) * np.sin(2 * np.pi * float(p["frequency"]) * t)
    u[:, :4] = wave[:, None] * np.array(_WARP_SIGNS)
    return t, u


def warp(
    amplitude: float = 0.03,
    frequency: float = 1.0,
    duration: float = 10.0,
    sample_dt: float = INPUT_DT,
) -> Scenario:
    """Road warp (the paper's eq. 27): z_gi = A_i sin(2π f t) with
    A_A = −A_B = −A_C = A_D = amplitude (m), f in Hz.

    Parameters
    ----------
    amplitude : float
        A (m), the road height at the raised wheels A and D.
    frequency : float
        f (Hz).
    duration : float
        Default simulated time (s).
    sample_dt : float
        Spacing (s) of the samples the inputs are interpolated between.
    """
    _check_finite(amplitude=amplitude)
    _check_positive(frequency=frequency, duration=duration, sample_dt=sample_dt)
    _check_resolved("frequency", 1 / frequency, sample_dt, f"a period of {frequency:g} Hz")
    params = {"amplitude": amplitude, "frequency": frequency, "duration": duration}
    return Scenario("warp", duration, params, "warp", {"sample_dt": sample_dt})


# ---- bump ------------------------------------------------------------------------------------


def _bump_inputs(s: Scenario, vehicle: VehicleLike, t_end: float) -> tuple[_Array, _Array]:
    p = s.parameters
    height, length = float(p["height"]), float(p["length"])
    v = float(p["speed_kmh"]) / 3.6
    t_start = float(p["t_start"])
    delay = vehicle.core.wheelbase / v
    starts = (t_start, t_start + delay)
    breaks = [x for t0 in starts for x in (t0, t0 + length / v)]
    t = _grid(t_end, float(s.data["sample_dt"]), breaks)
    u = np.zeros((t.size, 5))
    wheels = [0, 2] if p["side"] == "left" else [0, 1, 2, 3]
    for i in wheels:
        travelled = v * (t - (starts[0] if i < 2 else starts[1]))
        on = (travelled >= 0) & (travelled <= length)
        u[:, i] = np.where(on, 0.5 * height * (1 - np.cos(2 * np.pi * travelled / length)), 0.0)
    return t, u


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
    choice("side", side, ("left", "both"))
    _check_finite(t_start=t_start)
    _check_positive(
        height=height, length=length, speed_kmh=speed_kmh, duration=duration, sample_dt=sample_dt
    )
    _check_resolved(
        "speed_kmh",
        length / (speed_kmh / 3.6),
        sample_dt,
        f"a {length:g} m bump at {speed_kmh:g} km/h",
    )
    params = {
        "height": height,
        "length": length,
        "speed_kmh": speed_kmh,
        "t_start": t_start,
        "side": side,
        "duration": duration,
    }
    return Scenario("bump", duration, params, "bump", {"sample_dt": sample_dt})


# ---- series ----------------------------------------------------------------------------------


def _series_inputs(s: Scenario, vehicle: VehicleLike, t_end: float) -> tuple[_Array, _Array]:
    t, t_last = s.data["t"], float(s.parameters["t_last"])
    if t_end > t_last * (1 + 1e-12):
        raise InvalidInputError.of(
            "from_series", f"the series ends at {t_last} s, before t_end = {t_end} s"
        )
    u = np.zeros((t.size, 5))
    u[:, :4] = s.data["road"]
    if s.data["lateral_acceleration"] is not None:
        a_y = np.ascontiguousarray(s.data["lateral_acceleration"], dtype=float)
        u[:, 4] = vehicle.core.roll_moment(a_y)
    elif s.data["roll_moment"] is not None:
        u[:, 4] = s.data["roll_moment"]
    return np.array(t, copy=True), u


def _series_lateral(s: Scenario, t: _Array) -> _Array:
    a_y = s.data["lateral_acceleration"]
    if a_y is None:
        return np.zeros(t.shape)
    return np.asarray(np.interp(t, s.data["t"], a_y), dtype=float)


def _series_times(t: Sequence[float] | _Array) -> _Array:
    times = vector("t", t)
    if times.size < 2:
        raise InvalidInputError.of("from_series", f"needs at least 2 samples, got {times.size}")
    if np.any(np.diff(times) <= 0):
        k = int(np.argmax(np.diff(times) <= 0)) + 1
        raise InvalidInputError.of(
            "from_series",
            f"times must increase strictly, got {times[k]} after {times[k - 1]} at index {k}",
        )
    if times[0] > 0:
        raise InvalidInputError.of(
            "from_series", f"times must start at or before 0 s, got {times[0]}"
        )
    if times[-1] <= 0:
        raise InvalidInputError.of(
            "from_series", f"series ends at {times[-1]} s, nothing to simulate"
        )
    return times


def _series_road(
    road: _Array | Mapping[str, Sequence[float]] | None,
    column: Callable[[Any, str], _Array],
    n: int,
) -> _Array:
    z = np.zeros((n, 4))
    if road is None:
        return z
    if isinstance(road, Mapping):
        unknown = set(road) - set("ABCD")
        if unknown:
            raise InvalidInputError.of(
                "from_series", f"road wheels are A, B, C, D, got {sorted(unknown)}"
            )
        for i, wheel in enumerate("ABCD"):
            if wheel in road:
                z[:, i] = column(road[wheel], f"road {wheel}")
        return z
    try:
        r = np.asarray(road, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError.of(
            "road", f"must be an (n, 4) array of numbers or a mapping, got {road!r}"
        ) from None
    if r.shape != (n, 4):
        raise InvalidInputError.of("from_series", f"road must have shape ({n}, 4), got {r.shape}")
    for i, wheel in enumerate("ABCD"):
        z[:, i] = column(r[:, i], f"road {wheel}")
    return z


def from_series(
    t: Sequence[float] | _Array,
    lateral_acceleration: Sequence[float] | _Array | None = None,
    road: _Array | Mapping[str, Sequence[float]] | None = None,
    roll_moment: Sequence[float] | _Array | None = None,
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
    times = _series_times(t)
    if lateral_acceleration is None and road is None and roll_moment is None:
        raise InvalidInputError.of("from_series", "needs lateral_acceleration, roll_moment or road")
    if lateral_acceleration is not None and roll_moment is not None:
        raise InvalidInputError.of(
            "from_series", "give lateral_acceleration or roll_moment, not both"
        )

    def column(values: Any, what: str) -> _Array:
        a = vector(what, values, check_finite=False)
        if a.size != times.size:
            raise InvalidInputError.of(
                "from_series", f"{what} has {a.size} samples, t has {times.size}"
            )
        if not np.all(np.isfinite(a)):
            k = int(np.argmax(~np.isfinite(a)))
            raise InvalidInputError.of("from_series", f"{what} is not finite at t = {times[k]} s")
        return a

    data = {
        "t": times,
        "road": _series_road(road, column, times.size),
        "lateral_acceleration": (
            None
            if lateral_acceleration is None
            else column(lateral_acceleration, "lateral_acceleration")
        ),
        "roll_moment": None if roll_moment is None else column(roll_moment, "roll_moment"),
    }
    for array in data.values():
        if array is not None:
            array.setflags(write=False)
    t_last = float(times[-1])
    return Scenario(name, t_last, {"samples": times.size, "t_last": t_last}, "series", data)


_Builder = Callable[[Scenario, VehicleLike, float], tuple[_Array, _Array]]
_BUILDERS: dict[str, _Builder] = {
    "fishhook": _fishhook_inputs,
    "slalom": _slalom_inputs,
    "warp": _warp_inputs,
    "bump": _bump_inputs,
    "series": _series_inputs,
}
_LATERAL: dict[str, Callable[[Scenario, _Array], _Array]] = {
    "fishhook": _fishhook_lateral,
    "slalom": _slalom_lateral,
    "series": _series_lateral,
}
