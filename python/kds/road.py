"""Random road profiles (ISO 8608) and the four wheel inputs they give a vehicle.

A track is synthesized in Rust as a sum of cosines,
``z(x) = Re Σ_k c_k exp(j 2π n_k x)`` (m, x in m, n_k in cycles/m): the band is cut into equal
bins, each component's frequency is drawn uniformly in its bin, its amplitude is
``|c_k| = sqrt(2 G_d(n_k) Δn)`` and its phase uniform. The stratified jitter makes every
second-order statistic (the mean square of any linear response) an unbiased estimate of the
exact spectral integral, and the profile never repeats. Random numbers are xoshiro256++ seeded
by SplitMix64: a seed gives the same road on every platform; the left and right tracks are
independent streams of it.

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
from typing import Any

import numpy as np

from kds import _core
from kds.errors import InvalidInputError

__all__ = [
    "BAND",
    "CLASSES",
    "N0",
    "PAPER_NAMES",
    "RoadSpectrum",
    "Tracks",
    "WheelInputs",
    "default_coherence",
    "input_psd",
    "iso8608",
    "measured_profile",
    "spectrum",
    "welch_psd",
    "wheel_inputs",
]

#: ISO 8608 classes and their G_d(n_0) (m³).
CLASSES: dict[str, float] = {c: 16e-6 * 4.0**k for k, c in enumerate("ABCDEFGH")}
#: The paper's road names (its Figs. 15–16) and the ISO classes taken for them (MODEL.md §6).
PAPER_NAMES: dict[str, str] = {
    "smooth": "A",
    "medium-smooth": "B",
    "medium-rough": "C",
    "rough": "D",
}
#: Reference spatial frequency (cycles/m).
N0 = 0.1
#: Default spatial band (cycles/m), MODEL.md §6.
BAND = (0.011, 2.83)

#: Default number of cosines per track is one per 1/L of band, clamped to this range.
_MIN_COMPONENTS, _MAX_COMPONENTS = 1024, 16384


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
    waviness: float = 2.0
    name: str = "custom"

    def __call__(self, n: Any) -> np.ndarray:
        """G_d(n) (m³) at spatial frequencies n (cycles/m)."""
        n = np.asarray(n, dtype=float)
        return self.gd0 * (n / self.n0) ** (-self.waviness)

    def temporal(self, f: Any, speed_ms: float) -> np.ndarray:
        """One-sided temporal PSD at speed v: ``G_d(f / v) / v`` (m²/Hz), f in Hz."""
        return self(np.asarray(f, dtype=float) / speed_ms) / speed_ms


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
        raise _bad(
            "road_class", f"must be an ISO 8608 class A..H or a paper name, got {road_class!r}"
        )
    key = PAPER_NAMES.get(road_class.lower(), road_class.upper())
    if key not in CLASSES:
        raise _bad(
            "road_class",
            f"unknown road class {road_class!r}; use A..H or {', '.join(PAPER_NAMES)}",
        )
    return RoadSpectrum(CLASSES[key], N0, 2.0, name=road_class)


def default_coherence(n: Any) -> np.ndarray:
    """A simple default left/right coherence ``γ(n) = exp(−n / 0.1)`` (n in cycles/m).

    Long waves (> 30 m, n < 0.033) are almost common to both tracks, waves shorter than about
    2 m almost independent. A documented convenience, not a standard: pass your own γ(n) for
    a particular road.
    """
    return np.exp(-np.asarray(n, dtype=float) / 0.1)


def _bad(what: str, reason: str) -> InvalidInputError:
    err = InvalidInputError(f"{what}: {reason}")
    err.what, err.reason = what, reason
    return err


def _positive(name: str, value: Any, unit: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise _bad(name, f"must be a number ({unit}), got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise _bad(name, f"must be finite and > 0 {unit}, got {v}")
    return v


def _band(band: tuple[float, float] | None) -> tuple[float, float]:
    lo, hi = BAND if band is None else band
    lo, hi = _positive("band[0]", lo, "cycles/m"), _positive("band[1]", hi, "cycles/m")
    if hi <= lo:
        raise _bad("band", f"needs n_lo < n_hi (cycles/m), got ({lo}, {hi})")
    return lo, hi


def _seed(seed: Any) -> int:
    if (
        isinstance(seed, bool)
        or not isinstance(seed, (int, np.integer))
        or not 0 <= int(seed) < 2**64
    ):
        raise _bad("seed", f"must be an integer in [0, 2**64), got {seed!r}")
    return int(seed)


def _coherence_table(
    coherence: Callable[[np.ndarray], Any] | str | None, band: tuple[float, float]
) -> tuple[np.ndarray, np.ndarray] | None:
    """γ(n) tabulated on 2049 points of the band (the core interpolates linearly)."""
    if coherence is None:
        return None
    if coherence == "default":
        coherence = default_coherence
    if not callable(coherence):
        raise _bad("coherence", f"must be None, 'default' or a function γ(n), got {coherence!r}")
    n = np.linspace(band[0], band[1], 2049)
    gamma = np.asarray(coherence(n), dtype=float) * np.ones_like(n)
    if not np.all(np.isfinite(gamma)) or np.any(gamma < 0) or np.any(gamma > 1):
        raise _bad("coherence", "γ(n) must be finite and within [0, 1] on the band")
    return n, np.ascontiguousarray(gamma)


@dataclass(frozen=True)
class Tracks:
    """The left and right sum-of-cosines tracks of one seed (evaluate anywhere).

    Attributes
    ----------
    freq_left, amp_left, freq_right, amp_right : ndarray
        Spatial frequencies (cycles/m) and complex amplitudes (m).
    spectrum : RoadSpectrum
    band : tuple of float
        Spatial band (cycles/m).
    seed : int
    """

    freq_left: np.ndarray
    amp_left: np.ndarray
    freq_right: np.ndarray
    amp_right: np.ndarray
    spectrum: RoadSpectrum
    band: tuple[float, float]
    seed: int

    @classmethod
    def synthesize(
        cls,
        road_class: str | RoadSpectrum,
        seed: int,
        *,
        band: tuple[float, float] | None = None,
        n_components: int = _MIN_COMPONENTS,
        coherence: Callable[[np.ndarray], Any] | str | None = None,
        period_m: float | None = None,
    ) -> Tracks:
        """Synthesize the two tracks of ``seed`` (see the module docstring).

        With ``period_m`` the frequencies are instead the grid ``m / period_m`` of the band (no
        jitter; ``|c_m|² = 2 ∫ G_d dn`` over each grid cell): a profile of period
        ``period_m`` (m) that an inverse FFT samples exactly — the tracks the Monte-Carlo ride
        method uses; ``n_components`` is then ignored.
        """
        spec = spectrum(road_class)
        band = _band(band)
        if (
            isinstance(n_components, bool)
            or not isinstance(n_components, (int, np.integer))
            or n_components < 1
        ):
            raise _bad("n_components", f"must be a positive integer, got {n_components!r}")
        fl, al, fr, ar = _core.road_tracks(
            spec.gd0,
            spec.n0,
            spec.waviness,
            band[0],
            band[1],
            int(n_components),
            _seed(seed),
            _coherence_table(coherence, band),
            None if period_m is None else _positive("period_m", period_m, "m"),
        )
        return cls(fl, al, fr, ar, spec, band, int(seed))

    def evaluate(
        self, x0: float, dx: float, n_samples: int, offsets: list[float] | None = None
    ) -> np.ndarray:
        """Heights (m) at ``x_j = x0 + j dx``, shape (n_samples, len(offsets)).

        Output i is track ``[left, right][i % 2]`` at ``x_j − offsets[i]``; the default
        offsets ``[0, 0]`` give [left, right].
        """
        offsets = [0.0, 0.0] if offsets is None else [float(o) for o in offsets]
        return _core.sample_tracks(
            [(self.freq_left, self.amp_left), (self.freq_right, self.amp_right)],
            offsets,
            float(x0),
            float(dx),
            int(n_samples),
        )

    def at(self, x: Any, side: str = "left") -> np.ndarray:
        """Direct evaluation (no recurrence) at arbitrary positions x (m); slow, for checks."""
        f, a = (
            (self.freq_left, self.amp_left) if side == "left" else (self.freq_right, self.amp_right)
        )
        x = np.atleast_1d(np.asarray(x, dtype=float))
        return np.real(np.exp(2j * np.pi * np.outer(x, f)) @ a)


def _components_for(length: float, band: tuple[float, float]) -> int:
    return int(np.clip(math.ceil((band[1] - band[0]) * length), _MIN_COMPONENTS, _MAX_COMPONENTS))


def iso8608(
    road_class: str | RoadSpectrum,
    length_m: float,
    dx_m: float,
    seed: int,
    *,
    band: tuple[float, float] | None = None,
    n_components: int | None = None,
) -> np.ndarray:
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
        Cosines in the sum; default one per 1/length of band, within 1024..16384.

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
    length = _positive("length_m", length_m, "m")
    dx = _positive("dx_m", dx_m, "m")
    band = _band(band)
    n = math.floor(length / dx + 1e-9) + 1
    if n < 2:
        raise _bad("length_m", f"too short: {length} m gives fewer than 2 samples at dx = {dx} m")
    if dx > 1.0 / (2.0 * band[1]):
        raise _bad(
            "dx_m",
            f"{dx} m does not resolve the band's upper limit {band[1]} cycles/m "
            f"(needs dx <= {1 / (2 * band[1]):.4g} m)",
        )
    comps = _components_for(length, band) if n_components is None else n_components
    tracks = Tracks.synthesize(road_class, seed, band=band, n_components=comps)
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
    """

    t: np.ndarray
    z: np.ndarray
    speed_ms: float
    delay: float
    source: str = ""
    spectrum: RoadSpectrum | None = field(default=None, compare=False)
    #: The synthesized tracks (None for a measured profile), to evaluate the road elsewhere.
    tracks: Tracks | None = field(default=None, compare=False, repr=False)

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])

    def as_inputs(self) -> np.ndarray:
        """The model input array (len(t), 5): the four heights and M_x = 0."""
        return np.column_stack([self.z, np.zeros(len(self.t))])

    def to_frame(self) -> Any:
        """A pandas DataFrame indexed by t (s), columns z_gA..z_gD (m)."""
        import pandas as pd

        return pd.DataFrame(
            self.z, index=pd.Index(self.t, name="t (s)"), columns=["z_gA", "z_gB", "z_gC", "z_gD"]
        )


def _wheelbase(vehicle: Any) -> float:
    try:
        return float(vehicle.a) + float(vehicle.b)
    except AttributeError:
        return float(vehicle)


def _speed(speed_kmh: Any) -> float:
    return _positive("speed_kmh", speed_kmh, "km/h") / 3.6


def wheel_inputs(
    vehicle: Any,
    road_class: str | RoadSpectrum,
    speed_kmh: float,
    duration_s: float,
    dt_s: float,
    seed: int,
    *,
    band: tuple[float, float] | None = None,
    n_components: int | None = None,
    coherence: Callable[[np.ndarray], Any] | str | None = None,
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
        Cosines per track (default: one per 1/L of band for the travelled length L, 1024..16384).
    coherence : None, "default" or callable, optional
        Left/right coherence γ(n) (n in cycles/m): ``z_R = γ z_L + sqrt(1 − γ²) z_indep`` per
        component. None: independent tracks. "default": :func:`default_coherence`.

    Returns
    -------
    WheelInputs
        The rear wheels see the front tracks at ``x − (a + b)`` exactly (no sample shifting).
    """
    v = _speed(speed_kmh)
    duration = _positive("duration_s", duration_s, "s")
    dt = _positive("dt_s", dt_s, "s")
    band = _band(band)
    n = math.floor(duration / dt + 1e-9) + 1
    if n < 2:
        raise _bad(
            "duration_s", f"too short: {duration} s gives fewer than 2 samples at dt = {dt} s"
        )
    wb = _wheelbase(vehicle)
    comps = _components_for(v * duration, band) if n_components is None else n_components
    tracks = Tracks.synthesize(road_class, seed, band=band, n_components=comps, coherence=coherence)
    z = tracks.evaluate(0.0, v * dt, n, [0.0, 0.0, wb, wb])
    spec = tracks.spectrum
    return WheelInputs(
        np.arange(n) * dt, z, v, wb / v, f"synthesized ({spec.name}, seed {seed})", spec, tracks
    )


def measured_profile(
    path: str | os.PathLike[str],
    vehicle: Any,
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
    dt = _positive("dt_s", dt_s, "s")
    try:
        data = np.genfromtxt(os.fspath(path), delimiter=",", dtype=float)
    except OSError as exc:
        raise _bad(str(path), f"cannot read: {exc}") from None
    data = np.atleast_2d(data)
    if data.size and np.all(np.isnan(data[0])):
        data = data[1:]  # a header line
    if data.ndim != 2 or data.shape[1] != 3:
        raise _bad(str(path), f"needs 3 columns (distance, left, right), got shape {data.shape}")
    if not np.all(np.isfinite(data)):
        raise _bad(str(path), "contains NaN/Inf or non-numeric values")
    x, left, right = data.T
    if len(x) < 2 or np.any(np.diff(x) <= 0):
        raise _bad(str(path), "distance must be strictly increasing with at least 2 rows")
    wb = _wheelbase(vehicle)
    available = (x[-1] - x[0] - wb) / v
    duration = available if duration_s is None else _positive("duration_s", duration_s, "s")
    if duration > available + 1e-12 or available < 2 * dt:
        raise _bad(
            str(path),
            f"profile of {x[-1] - x[0]:.3f} m is too short for {duration} s at {v:.3f} m/s "
            f"plus the wheelbase {wb:.3f} m",
        )
    n = math.floor(duration / dt + 1e-9) + 1
    t = np.arange(n) * dt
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
) -> tuple[np.ndarray, np.ndarray]:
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
    if spatial:
        return f / inputs.speed_ms, p * inputs.speed_ms
    return f, p


def check_class(road_class: Any) -> None:
    """Raise InvalidInputError if ``road_class`` is not a known class or name."""
    spectrum(road_class)


def input_psd(
    vehicle: Any,
    road_class: str | RoadSpectrum,
    speed_kmh: float,
    *,
    duration_s: float = 60.0,
    dt_s: float = 0.005,
    seed: int = 0,
    nperseg: int | None = None,
    spatial: bool = True,
    coherence: Callable[[np.ndarray], Any] | str | None = None,
) -> Any:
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
