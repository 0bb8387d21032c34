"""Random road profiles (ISO 8608) and the four wheel inputs they give a vehicle.

A track is synthesized in Rust as a sum of cosines,
``z(x) = Re Σ_k c_k exp(j 2π n_k x)`` (m, x in m, n_k in cycles/m): the band is cut into equal
bins, each component's frequency is drawn uniformly in its bin, its amplitude is
``|c_k| = sqrt(2 G_d(n_k) Δn)`` and its phase uniform. The stratified jitter makes every
second-order statistic (the mean square of any linear response) an unbiased estimate of the
exact spectral integral, and the profile never repeats. Random numbers are xoshiro256++ seeded
by SplitMix64: a seed gives the same road on every platform; the left and right tracks are
independent streams of it.

Roads are prefix-stable: the number of cosines (:data:`DEFAULT_COMPONENTS`, or
``n_components``) does not depend on the length, so the height at a given x depends only on
the class, the seed, the band, the coherence and ``n_components`` — never on ``length_m`` or
``duration_s``. A study that lengthens its roads keeps their beginning, sample for sample (a
5 km road starts with the 1 km road of the same seed). There is no length limit beyond memory:
the bins of width ``Δn = (n_hi − n_lo) / n_components`` set the spectral resolution
(``1 / Δn`` = 5.8 km on the default band), not a period, because every frequency is jittered
in its bin, so a longer road does not repeat itself. (The Monte-Carlo ride method draws its own
periodic roads on the FFT grid of each run, ``Tracks.synthesize(..., period_m=...)``: those
follow the run's length.)

Because a sum of cosines can be evaluated anywhere, each rear wheel sees its front wheel's
track at ``x − (a + b)`` exactly, whatever the speed and time step.

ISO 8608 classes: ``G_d(n_0) = 16e-6 · 4^k m³`` for A..H (k = 0..7), ``n_0 = 0.1`` cycles/m,
waviness ``w = 2``; the paper's "smooth", "medium-smooth", "medium-rough" and "rough" are A..D.

>>> import kds.road
>>> z = kds.road.iso8608("C", length_m=100.0, dx_m=0.1, seed=1)
>>> z.shape
(1001,)
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from kds import _core
from kds import _validation as check
from kds._typing import VehicleLike
from kds.errors import InvalidInputError

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "BAND",
    "CLASSES",
    "DEFAULT_COMPONENTS",
    "N0",
    "PAPER_NAMES",
    "RoadSpectrum",
    "Tracks",
    "WheelInputs",
    "at_speed",
    "coherence_table",
    "default_coherence",
    "input_psd",
    "iso8608",
    "measured_profile",
    "spectrum",
    "validate_band",
    "welch_psd",
    "wheel_inputs",
]

_F64 = npt.NDArray[np.float64]
#: A left/right coherence: None (independent), "default" or a function γ(n), n in cycles/m.
Coherence = Callable[[_F64], npt.ArrayLike] | str | None

#: ISO 8608 classes and their G_d(n_0) (m³), from the core.
CLASSES: dict[str, float] = dict(_core.ROAD_CLASSES)
#: The paper's road names (its Figs. 15–16) and the ISO classes taken for them (MODEL.md §6).
PAPER_NAMES: dict[str, str] = {
    "smooth": "A",
    "medium-smooth": "B",
    "medium-rough": "C",
    "rough": "D",
}
#: Reference spatial frequency (cycles/m).
N0: float = _core.ROAD_N0
#: Default spatial band (cycles/m), MODEL.md §6.
BAND: tuple[float, float] = _core.ROAD_BAND
#: Cosines per track unless ``n_components`` says otherwise; fixed, so roads are prefix-stable.
DEFAULT_COMPONENTS: int = _core.ROAD_DEFAULT_COMPONENTS
#: Points on which a coherence function is tabulated for the core (which interpolates).
_COHERENCE_POINTS = 2049


@dataclass(frozen=True)
class RoadSpectrum:
    """A one-sided spatial displacement PSD ``G_d(n) = gd0 (n / n0)^(−waviness)`` (m³).

    Attributes
    ----------
    gd0 : float
        G_d(n_0), m³ (= m² per cycle/m).
    n0 : float
        Reference spatial frequency, cycles/m.
    waviness : float
        Exponent w (2 for ISO 8608).
    name : str
        A label ("C", "rough", "custom" ...).
    """

    gd0: float
    n0: float = N0
    waviness: float = _core.ROAD_WAVINESS
    name: str = "custom"

    @property
    def core(self) -> _core.RoadSpectrum:
        """The spectrum as the core holds it (checks gd0, n0 > 0)."""
        return _core.RoadSpectrum(self.gd0, self.n0, self.waviness)

    def __call__(self, n: npt.ArrayLike) -> _F64:
        """G_d(n) (m³) at spatial frequencies n (cycles/m)."""
        a = np.asarray(n, dtype=float)
        return self.core(np.ascontiguousarray(a.ravel())).reshape(a.shape)

    def temporal(self, f: npt.ArrayLike, speed_ms: float) -> _F64:
        """One-sided temporal PSD at speed v: ``G_d(f / v) / v`` (m²/Hz), f in Hz."""
        a = np.asarray(f, dtype=float)
        v = check.positive("speed_ms", speed_ms, "m/s")
        return self.core.temporal(np.ascontiguousarray(a.ravel()), v).reshape(a.shape)


def spectrum(road_class: str | RoadSpectrum) -> RoadSpectrum:
    """The spectrum of an ISO 8608 class ("A".."H") or paper name ("smooth" ... "rough").

    Raises
    ------
    InvalidInputError
        Unknown class or name.
    """
    if isinstance(road_class, RoadSpectrum):
        return road_class
    if not isinstance(road_class, str):
        raise InvalidInputError.of(
            "road_class", f"must be an ISO 8608 class A..H or a paper name, got {road_class!r}"
        )
    key = PAPER_NAMES.get(road_class.lower(), road_class.upper())
    if key not in CLASSES:
        raise InvalidInputError.of(
            "road_class",
            f"unknown road class {road_class!r}; use A..H or {', '.join(PAPER_NAMES)}",
        )
    return RoadSpectrum(CLASSES[key], N0, _core.ROAD_WAVINESS, name=road_class)


def default_coherence(n: npt.ArrayLike) -> _F64:
    """A simple default left/right coherence ``γ(n) = exp(−n / 0.1)`` (n in cycles/m).

    Long waves (> 30 m, n < 0.033) are almost common to both tracks, waves shorter than about
    2 m almost independent. A documented convenience, not a standard: pass your own γ(n) for
    a particular road.
    """
    return np.exp(-np.asarray(n, dtype=float) / 0.1)


def validate_band(band: tuple[float, float] | None) -> tuple[float, float]:
    """A spatial band (n_lo, n_hi) in cycles/m, ``0 < n_lo < n_hi``; None gives :data:`BAND`.

    Raises
    ------
    InvalidInputError
        Not two positive finite numbers in increasing order.
    """
    try:
        lo_in, hi_in = BAND if band is None else band
    except (TypeError, ValueError):
        raise InvalidInputError.of(
            "band", f"must be (n_lo, n_hi) in cycles/m, got {band!r}"
        ) from None
    lo = check.positive("band[0]", lo_in, "cycles/m")
    hi = check.positive("band[1]", hi_in, "cycles/m")
    if hi <= lo:
        raise InvalidInputError.of("band", f"needs n_lo < n_hi (cycles/m), got ({lo}, {hi})")
    return lo, hi


def coherence_table(coherence: Coherence, band: tuple[float, float]) -> tuple[_F64, _F64] | None:
    """γ(n) tabulated on 2049 points of the band (the core interpolates linearly), or None for
    independent tracks. ``coherence`` is None, "default" (:func:`default_coherence`) or a
    function of n (cycles/m) with values in [0, 1].

    Raises
    ------
    InvalidInputError
        Not one of those, or γ outside [0, 1] or not finite on the band.
    """
    if coherence is None:
        return None
    if coherence == "default":
        coherence = default_coherence
    if not callable(coherence):
        raise InvalidInputError.of(
            "coherence", f"must be None, 'default' or a function γ(n), got {coherence!r}"
        )
    n = np.linspace(band[0], band[1], _COHERENCE_POINTS)
    gamma = np.asarray(coherence(n), dtype=float) * np.ones_like(n)
    if not np.all(np.isfinite(gamma)) or np.any(gamma < 0) or np.any(gamma > 1):
        raise InvalidInputError.of("coherence", "γ(n) must be finite and within [0, 1] on the band")
    return n, np.ascontiguousarray(gamma)


def _speed(speed_kmh: float) -> float:
    return check.positive("speed_kmh", speed_kmh, "km/h") / 3.6


def at_speed(
    road_class: str | RoadSpectrum,
    speed_kmh: float,
    *,
    band: tuple[float, float] | None = None,
    coherence: Coherence = None,
) -> _core.Road:
    """The road as the ride methods meet it: spectrum, speed, band and coherence, checked.

    Parameters
    ----------
    road_class : str or RoadSpectrum
        "A".."H", a paper name, or a spectrum.
    speed_kmh : float
        Speed, km/h (> 0).
    band : (float, float), optional
        Spatial band, cycles/m (default :data:`BAND`).
    coherence : None, "default" or callable
        Left/right coherence γ(n) (see :func:`wheel_inputs`).

    Returns
    -------
    kds._core.Road
        Picklable; its speed is in m/s.
    """
    spec = spectrum(road_class)
    lohi = validate_band(band)
    v = _speed(speed_kmh)
    return _core.Road(spec.core, v, lohi, coherence_table(coherence, lohi))


@dataclass(frozen=True)
class Tracks:
    """The left and right sum-of-cosines tracks of one seed (evaluate anywhere).

    Attributes
    ----------
    core : kds._core.Tracks
        The tracks as the core holds them (frequencies, cycles/m; complex amplitudes, m).
    spectrum : RoadSpectrum
    band : tuple of float
        Spatial band (cycles/m).
    seed : int
    """

    core: _core.Tracks
    spectrum: RoadSpectrum
    band: tuple[float, float]
    seed: int

    @property
    def freq_left(self) -> _F64:
        """Spatial frequencies of the left track, cycles/m."""
        return self.core.freq_left

    @property
    def amp_left(self) -> npt.NDArray[np.complex128]:
        """Complex amplitudes of the left track, m."""
        return self.core.amp_left

    @property
    def freq_right(self) -> _F64:
        """Spatial frequencies of the right track, cycles/m."""
        return self.core.freq_right

    @property
    def amp_right(self) -> npt.NDArray[np.complex128]:
        """Complex amplitudes of the right track, m."""
        return self.core.amp_right

    @classmethod
    def synthesize(
        cls,
        road_class: str | RoadSpectrum,
        seed: int,
        *,
        band: tuple[float, float] | None = None,
        n_components: int = DEFAULT_COMPONENTS,
        coherence: Coherence = None,
        period_m: float | None = None,
    ) -> Tracks:
        """Synthesize the two tracks of ``seed`` (see the module docstring).

        With ``period_m`` the frequencies are instead the grid ``m / period_m`` of the band (no
        jitter; ``|c_m|² = 2 ∫ G_d dn`` over each grid cell): a profile of period
        ``period_m`` (m) that an inverse FFT samples exactly — the tracks the Monte-Carlo ride
        method uses; ``n_components`` is then ignored.
        """
        spec = spectrum(road_class)
        lohi = validate_band(band)
        comps = check.integer("n_components", n_components, 1, _core.ROAD_COMPONENT_LIMIT)
        s = check.seed(seed)
        core = _core.road_tracks(
            spec.core,
            lohi,
            s,
            components=comps,
            coherence=coherence_table(coherence, lohi),
            period=None if period_m is None else check.positive("period_m", period_m, "m"),
        )
        return cls(core, spec, lohi, s)

    def evaluate(
        self, x0: float, dx: float, n_samples: int, offsets: list[float] | None = None
    ) -> _F64:
        """Heights (m) at ``x_j = x0 + j dx``, shape (n_samples, len(offsets)).

        Output i is track ``[left, right][i % 2]`` at ``x_j − offsets[i]``; the default
        offsets ``[0, 0]`` give [left, right].
        """
        offs = [0.0, 0.0] if offsets is None else [float(o) for o in offsets]
        n = check.integer("n_samples", n_samples, 0)
        return self.core.sample(offs, float(x0), float(dx), n)

    def at(self, x: npt.ArrayLike, side: str = "left") -> _F64:
        """Direct evaluation (no recurrence) at arbitrary positions x (m); slow, for checks."""
        xs = np.ascontiguousarray(np.atleast_1d(np.asarray(x, dtype=float)).ravel())
        return self.core.at(xs, check.choice("side", side, ("left", "right")))


def iso8608(
    road_class: str | RoadSpectrum,
    length_m: float,
    dx_m: float,
    seed: int,
    *,
    band: tuple[float, float] | None = None,
    n_components: int | None = None,
) -> _F64:
    """Heights (m) of one ISO 8608 track at x = 0, dx, ..., length (m).

    Parameters
    ----------
    road_class : str or RoadSpectrum
        "A".."H", or "smooth", "medium-smooth", "medium-rough", "rough" (= A..D).
    length_m : float
        Profile length, m (> 0, at least 2 samples).
    dx_m : float
        Sample spacing, m; must resolve the band (dx ≤ 1/(2 n_hi)).
    seed : int
        Seed in [0, 2**64); the same seed gives the same road.
    band : (float, float), optional
        Spatial band (cycles/m), default 0.011–2.83.
    n_components : int, optional
        Cosines in the sum (default :data:`DEFAULT_COMPONENTS`). It, not the length, fixes the
        road, so a longer profile of the same seed begins with this one.

    Returns
    -------
    ndarray
        ``floor(length / dx) + 1`` heights, m. This is the left track of the seed.

    Raises
    ------
    InvalidInputError
        Unknown class, non-positive or non-finite length/dx, too short a profile, a dx that
        aliases the band.
    """
    length = check.positive("length_m", length_m, "m")
    dx = check.positive("dx_m", dx_m, "m")
    lohi = validate_band(band)
    # Checked as a float first: 1e12 m at 5 cm is 2e13 heights (160 TB), 1e300 / 1e-300 is inf.
    check.reserve("road points", length / dx + 1, 8)
    n = math.floor(length / dx + 1e-9) + 1
    if n < 2:
        raise InvalidInputError.of(
            "length_m", f"too short: {length} m gives fewer than 2 samples at dx = {dx} m"
        )
    if dx > 1.0 / (2.0 * lohi[1]):
        raise InvalidInputError.of(
            "dx_m",
            f"{dx} m does not resolve the band's upper limit {lohi[1]} cycles/m "
            f"(needs dx <= {1 / (2 * lohi[1]):.4g} m)",
        )
    comps = DEFAULT_COMPONENTS if n_components is None else n_components
    tracks = Tracks.synthesize(road_class, seed, band=lohi, n_components=comps)
    return tracks.evaluate(0.0, dx, n, [0.0])[:, 0]


@dataclass(frozen=True)
class WheelInputs:
    """Road heights under the four wheels at one speed, sampled in time.

    Attributes
    ----------
    t : ndarray
        Times (s), ``t_k = k dt``.
    z : ndarray
        Heights (m), shape (len(t), 4), columns [A, B, C, D] = [front left, front right,
        rear left, rear right]; C and D are A and B delayed by ``delay``.
    speed_ms : float
        Speed (m/s).
    delay : float
        Rear delay ``(a + b) / v`` (s).
    source : str
        "synthesized (class C, seed 3)" or the measured file.
    spectrum : RoadSpectrum or None
        The spectrum of a synthesized road (None for a measured profile).
    tracks : Tracks or None
        The synthesized tracks (None for a measured profile), to evaluate the road elsewhere.
    """

    t: _F64
    z: _F64
    speed_ms: float
    delay: float
    source: str = ""
    spectrum: RoadSpectrum | None = field(default=None, compare=False)
    tracks: Tracks | None = field(default=None, compare=False, repr=False)

    @property
    def dt(self) -> float:
        """The sample step, s."""
        return float(self.t[1] - self.t[0])

    def as_inputs(self) -> _F64:
        """The model input array (len(t), 5): the four heights and M_x = 0."""
        return np.column_stack([self.z, np.zeros(len(self.t))])

    def to_frame(self) -> pd.DataFrame:
        """A pandas DataFrame indexed by t (s), columns z_gA..z_gD (m)."""
        import pandas as pd

        return pd.DataFrame(
            self.z, index=pd.Index(self.t, name="t (s)"), columns=["z_gA", "z_gB", "z_gC", "z_gD"]
        )


def _wheelbase(vehicle: VehicleLike | float) -> float:
    """a + b (m) of a vehicle, or the number itself."""
    if isinstance(vehicle, (int, float)):
        return check.positive("vehicle", vehicle, "m")
    return vehicle.core.wheelbase


def wheel_inputs(
    vehicle: VehicleLike | float,
    road_class: str | RoadSpectrum,
    speed_kmh: float,
    duration_s: float,
    dt_s: float,
    seed: int,
    *,
    band: tuple[float, float] | None = None,
    n_components: int | None = None,
    coherence: Coherence = None,
) -> WheelInputs:
    """The four wheel inputs of a synthesized road at a constant speed.

    Parameters
    ----------
    vehicle : Vehicle or float
        For the wheelbase a + b (m); a number is taken as the wheelbase.
    road_class : str or RoadSpectrum
    speed_kmh : float
        Speed, km/h (> 0).
    duration_s, dt_s : float
        Record length and sample step, s.
    seed : int
    band : (float, float), optional
        Spatial band, cycles/m.
    n_components : int, optional
        Cosines per track (default :data:`DEFAULT_COMPONENTS`, whatever the duration, so a longer
        record of the same seed begins with this one).
    coherence : None, "default" or callable, optional
        Left/right coherence γ(n) (n in cycles/m): ``z_R = γ z_L + sqrt(1 − γ²) z_indep`` per
        component. None: independent tracks. "default": :func:`default_coherence`.

    Returns
    -------
    WheelInputs
        The rear wheels see the front tracks at ``x − (a + b)`` exactly (no sample shifting).
    """
    v = _speed(speed_kmh)
    duration = check.positive("duration_s", duration_s, "s")
    dt = check.positive("dt_s", dt_s, "s")
    lohi = validate_band(band)
    # Times and the four heights, and the 5 columns of as_inputs() built from them.
    check.reserve("wheel input samples", duration / dt + 1, 8 * (1 + 4 + 5))
    n = math.floor(duration / dt + 1e-9) + 1
    if n < 2:
        raise InvalidInputError.of(
            "duration_s", f"too short: {duration} s gives fewer than 2 samples at dt = {dt} s"
        )
    wb = _wheelbase(vehicle)
    comps = DEFAULT_COMPONENTS if n_components is None else n_components
    tracks = Tracks.synthesize(road_class, seed, band=lohi, n_components=comps, coherence=coherence)
    z = tracks.evaluate(0.0, v * dt, n, [0.0, 0.0, wb, wb])
    spec = tracks.spectrum
    return WheelInputs(
        np.arange(n, dtype=np.float64) * dt,
        z,
        v,
        wb / v,
        f"synthesized ({spec.name}, seed {seed})",
        spec,
        tracks,
    )


def _read_profile(path: str | os.PathLike[str]) -> _F64:
    """The (distance, left, right) rows of a measured-profile CSV, checked."""
    where = os.fspath(path)
    # Rows checked with their line numbers. Parsing holds the text and its lines (a few times
    # the file's size): the file may take an eighth of the memory limit.
    data = check.read_csv(path, ("distance", "left", "right"), _core.memory_limit() // 8)
    if len(data) < 2 or np.any(np.diff(data[:, 0]) <= 0):
        raise InvalidInputError.of(
            where, "distance must be strictly increasing with at least 2 rows"
        )
    return data


def measured_profile(
    path: str | os.PathLike[str],
    vehicle: VehicleLike | float,
    speed_kmh: float,
    dt_s: float,
    *,
    duration_s: float | None = None,
) -> WheelInputs:
    """Wheel inputs from a measured profile: a CSV of distance (m), left (m), right (m).

    Heights between the measured stations are interpolated linearly, in distance, at the
    positions each wheel occupies (rear at x − (a + b)); the record starts when the rear axle
    reaches the first station. One header line is allowed.

    Raises
    ------
    InvalidInputError
        Unreadable file, wrong number of columns, NaN, non-increasing distance, or a profile
        shorter than the wheelbase plus two samples.
    """
    v = _speed(speed_kmh)
    dt = check.positive("dt_s", dt_s, "s")
    x, left, right = _read_profile(path).T
    wb = _wheelbase(vehicle)
    available = (x[-1] - x[0] - wb) / v
    duration = available if duration_s is None else check.positive("duration_s", duration_s, "s")
    if duration > available + 1e-12 or available < 2 * dt:
        raise InvalidInputError.of(
            os.fspath(path),
            f"profile of {x[-1] - x[0]:.3f} m is too short for {duration} s at {v:.3f} m/s "
            f"plus the wheelbase {wb:.3f} m",
        )
    # Times, two positions, four interpolated heights and their stacked copy.
    check.reserve("wheel input samples", duration / dt + 1, 8 * (1 + 2 + 4 + 4))
    n = math.floor(duration / dt + 1e-9) + 1
    t = np.arange(n, dtype=np.float64) * dt
    front = x[0] + wb + v * t
    rear = front - wb
    z = np.column_stack(
        [
            np.interp(front, x, left),
            np.interp(front, x, right),
            np.interp(rear, x, left),
            np.interp(rear, x, right),
        ]
    )
    return WheelInputs(t, z, v, wb / v, f"measured ({os.fspath(path)})")


def welch_psd(
    inputs: WheelInputs, *, nperseg: int | None = None, spatial: bool = False
) -> tuple[_F64, _F64]:
    """Welch PSD (scipy.signal.welch, Hann, one-sided) of the four wheel inputs.

    Parameters
    ----------
    inputs : WheelInputs
    nperseg : int, optional
        Segment length (default: len/8, at least 256 samples).
    spatial : bool
        False: f (Hz) and PSD (m²/Hz). True: n = f / v (cycles/m) and G_d = v · PSD (m³),
        directly comparable with the ISO 8608 class lines.

    Returns
    -------
    freq, psd : ndarray
        Frequencies and PSD, shape (len(freq), 4).
    """
    from scipy.signal import welch

    n = len(inputs.t)
    seg = nperseg if nperseg is not None else max(256, n // 8)
    seg = min(seg, n)
    f, p = welch(inputs.z, fs=1.0 / inputs.dt, nperseg=seg, axis=0)
    f, p = np.asarray(f, dtype=float), np.asarray(p, dtype=float)
    if spatial:
        return f / inputs.speed_ms, p * inputs.speed_ms
    return f, p


def input_psd(
    vehicle: VehicleLike | float,
    road_class: str | RoadSpectrum,
    speed_kmh: float,
    *,
    duration_s: float = 60.0,
    dt_s: float = 0.005,
    seed: int = 0,
    nperseg: int | None = None,
    spatial: bool = True,
    coherence: Coherence = None,
) -> pd.DataFrame:
    """Welch PSD of the four wheel inputs of a synthesized road (the paper's Fig. 15).

    Returns
    -------
    pandas.DataFrame
        Indexed by spatial frequency n (cycles/m) when ``spatial`` (else f, Hz); columns
        z_gA..z_gD (m³, or m²/Hz) and ``iso`` — the class line G_d(n) (or G_d(f/v)/v).
    """
    import pandas as pd

    inputs = wheel_inputs(
        vehicle, road_class, speed_kmh, duration_s, dt_s, seed, coherence=coherence
    )
    freq, p = welch_psd(inputs, nperseg=nperseg, spatial=spatial)
    keep = freq > 0
    spec = spectrum(road_class)
    line = spec(freq[keep]) if spatial else spec.temporal(freq[keep], inputs.speed_ms)
    frame = pd.DataFrame(p[keep], columns=["z_gA", "z_gB", "z_gC", "z_gD"])
    frame["iso"] = line
    frame.index = pd.Index(freq[keep], name="n (cycles/m)" if spatial else "f (Hz)")
    return frame
