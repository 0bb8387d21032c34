"""Random roads: spectrum, exact rear delay, reproducibility, coherence, measured profiles,
bad input."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.signal import welch

import kds
from kds import road
from kds.errors import InvalidInputError

WHEELBASE = 1.25 + 1.53  # a + b of the paper preset (m)


def octave_power(n: np.ndarray, p: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Power (m²) of a one-sided PSD in each [edges[i], edges[i+1]) band."""
    dn = n[1] - n[0]
    return np.array([p[(n >= a) & (n < b)].sum() * dn for a, b in itertools.pairwise(edges)])


def exact_power(spec: road.RoadSpectrum, edges: np.ndarray) -> np.ndarray:
    # G_d = G0 n0² n^-2 integrates to G0 n0² (1/a − 1/b).
    return spec.gd0 * spec.n0**2 * (1 / edges[:-1] - 1 / edges[1:])


def test_class_table_and_paper_names():
    assert road.CLASSES["A"] == pytest.approx(16e-6)
    assert road.CLASSES["H"] == pytest.approx(16e-6 * 4**7)
    for name, cls in {
        "smooth": "A",
        "medium-smooth": "B",
        "medium-rough": "C",
        "rough": "D",
    }.items():
        assert road.spectrum(name).gd0 == road.CLASSES[cls]
    assert road.spectrum("c")(0.1) == pytest.approx(256e-6)


def test_synthesized_psd_matches_iso_8608_across_the_band():
    # The default road. Welch PSD averaged over 6 seeds, integrated over octaves 0.0125–2.8
    # cycles/m: each octave's power within 10 % of the ISO 8608 integral (the Welch bins are
    # 0.0029 cycles/m). Other classes are this road scaled (next test).
    spec = road.spectrum("C")
    dx, length = 0.17, 2000.0
    psd = 0
    for seed in range(6):
        z = road.iso8608("C", length, dx, seed)
        n, p = welch(z, fs=1 / dx, nperseg=2048)
        psd = psd + p / 6
    edges = np.append(0.0125 * 2.0 ** np.arange(8), 2.8)
    ratio = octave_power(n, psd, edges) / exact_power(spec, edges)
    assert np.all(np.abs(ratio - 1) < 0.10), ratio


def test_every_class_is_one_road_scaled():
    # The random draws do not depend on the class: class k's road is sqrt(4^k / 4^2) times the
    # class-C road of the same seed, so the C spectrum test covers A..H.
    c = road.iso8608("C", 200.0, 0.1, seed=21)
    for k, cls in enumerate("ABCDEFGH"):
        z = road.iso8608(cls, 200.0, 0.1, seed=21)
        np.testing.assert_allclose(z, c * 2.0 ** (k - 2), rtol=0, atol=1e-12 * np.abs(z).max())


def test_one_road_far_longer_than_its_resolution_keeps_the_iso_spectrum():
    # 1024 cosines on the default band: bins of 1/363 m. A single 8 km road (22 times that)
    # still has each octave's power within 8 % of ISO 8608 and no line at the bin spacing.
    spec = road.spectrum("C")
    dx = 0.17
    z = road.iso8608("C", 8000.0, dx, seed=4, n_components=1024)
    n, p = welch(z, fs=1 / dx, nperseg=2048)
    edges = np.append(0.0125 * 2.0 ** np.arange(8), 2.8)
    ratio = octave_power(n, p, edges) / exact_power(spec, edges)
    assert np.all(np.abs(ratio - 1) < 0.08), ratio
    assert np.var(z) == pytest.approx(spec.core.integral(*road.BAND), rel=0.08)


def test_a_road_does_not_repeat_after_one_over_its_bin_width():
    # A fixed spacing Δn would make the road periodic with period 1/Δn; the jitter of each
    # frequency in its bin prevents it. Slopes (nearly white, so many independent values) at x
    # and x + 1/Δn are uncorrelated (std ≈ 0.02 here); the grid road of that period repeats.
    comps = 1024
    period = comps / (road.BAND[1] - road.BAND[0])  # 363 m
    jittered = road.Tracks.synthesize("C", 8, n_components=comps)
    grid = road.Tracks.synthesize("C", 8, period_m=period)
    r = []
    for tracks in (jittered, grid):
        here = tracks.evaluate(0.0, 0.17, 6000)
        there = tracks.evaluate(period, 0.17, 6000)
        r.append([np.corrcoef(np.diff(here[:, i]), np.diff(there[:, i]))[0, 1] for i in (0, 1)])
    assert np.all(np.abs(r[0]) < 0.1), r[0]
    np.testing.assert_allclose(r[1], 1.0, atol=1e-9)


@pytest.mark.parametrize(
    "road_class, seed, band, dx",
    [
        ("C", 7, None, 0.17),  # the case: 67 mm apart before
        ("A", 0, (0.011, 0.5), 1.0),
        ("H", 2**64 - 1, (0.05, 0.3), 1.5),
    ],
)
def test_lengthening_a_road_keeps_its_beginning(road_class, seed, band, dx):
    long = road.iso8608(road_class, 5000.0, dx, seed, band=band)
    for length in (1000.0, 2345.6):
        short = road.iso8608(road_class, length, dx, seed, band=band)
        np.testing.assert_allclose(short, long[: len(short)], rtol=0, atol=1e-12)
    assert np.std(long) > 1e-4  # a real road, not zeros


@pytest.mark.parametrize("road_class, seed, coherence", [("B", 3, None), ("D", 11, "default")])
def test_lengthening_the_wheel_inputs_keeps_all_four(road_class, seed, coherence):
    # Both tracks and the delayed rear wheels, independent or coherent right track: 1000 m and
    # 5000 m at 90 km/h (a narrow band, so that 1 m samples resolve it).
    args = (WHEELBASE, road_class, 90.0)
    kw = {"band": (0.011, 0.5), "coherence": coherence}
    long = road.wheel_inputs(*args, 200.0, 0.04, seed, **kw)
    short = road.wheel_inputs(*args, 40.0, 0.04, seed, **kw)
    np.testing.assert_allclose(short.z, long.z[: len(short.t)], rtol=0, atol=1e-12)
    assert np.all(np.std(long.z, axis=0) > 1e-4)


def test_variance_is_the_band_integral():
    z = np.concatenate([road.iso8608("D", 5000.0, 0.1, s, n_components=2048) for s in range(4)])
    exact = 1024e-6 * 0.01 * (1 / 0.011 - 1 / 2.83)
    assert np.var(z) == pytest.approx(exact, rel=0.15)


def test_welch_of_the_four_wheel_inputs_follows_the_class_line():
    # The paper's Fig. 15 check: at 72 km/h the spatial PSD of every input is G_d(n).
    veh = kds.Vehicle.paper()
    spec = road.spectrum("B")
    total = 0
    for seed in range(4):
        inputs = road.wheel_inputs(veh, "B", 72.0, 100.0, 0.005, seed, n_components=2048)
        n, p = road.welch_psd(inputs, nperseg=4096, spatial=True)
        total = total + p / 4
    edges = np.array([0.05, 0.1, 0.2, 0.4, 0.8, 1.6])
    for col in range(4):
        ratio = octave_power(n, total[:, col], edges) / exact_power(spec, edges)
        assert np.all(np.abs(ratio - 1) < 0.15), (col, ratio)


def test_rear_wheels_see_the_front_track_delayed_exactly():
    veh = kds.Vehicle.paper()
    speed = 63.7  # km/h: the delay is not a whole number of steps
    dt = 0.0013
    inputs = road.wheel_inputs(veh, "C", speed, 3.0, dt, seed=4, n_components=1024)
    v = speed / 3.6
    assert inputs.delay == pytest.approx(WHEELBASE / v, rel=1e-15)
    assert (inputs.delay / dt) % 1 > 0.05
    x = v * inputs.t
    tr = inputs.tracks
    scale = np.abs(tr.amp_left).sum()
    np.testing.assert_allclose(inputs.z[:, 0], tr.at(x, "left"), atol=1e-10 * scale)
    np.testing.assert_allclose(inputs.z[:, 1], tr.at(x, "right"), atol=1e-10 * scale)
    np.testing.assert_allclose(inputs.z[:, 2], tr.at(x - WHEELBASE, "left"), atol=1e-10 * scale)
    np.testing.assert_allclose(inputs.z[:, 3], tr.at(x - WHEELBASE, "right"), atol=1e-10 * scale)


def test_with_a_whole_step_delay_rear_equals_shifted_front():
    # v = 25 m/s, dt = (a + b)/v / 139: the rear input is the front input 139 samples earlier.
    dt = WHEELBASE / 25.0 / 139
    inputs = road.wheel_inputs(WHEELBASE, "D", 90.0, 2.0, dt, seed=9, n_components=1024)
    np.testing.assert_allclose(inputs.z[139:, 2], inputs.z[:-139, 0], atol=1e-11)
    np.testing.assert_allclose(inputs.z[139:, 3], inputs.z[:-139, 1], atol=1e-11)


def test_grid_tracks_are_periodic_and_on_the_grid():
    tr = road.Tracks.synthesize("C", 3, period_m=409.6)
    np.testing.assert_allclose(tr.freq_left * 409.6, np.round(tr.freq_left * 409.6), atol=1e-9)
    x = np.array([1.0, 17.3])
    np.testing.assert_allclose(tr.at(x), tr.at(x + 409.6), atol=1e-12)


def test_same_seed_same_road_and_different_seeds_independent():
    a = road.iso8608("C", 300.0, 0.17, seed=12)
    np.testing.assert_array_equal(a, road.iso8608("C", 300.0, 0.17, seed=12))
    # Slopes are nearly white (G_slope ∝ n² G_d = const): 11 800 nearly independent samples,
    # so the correlation of independent roads has a standard deviation of ~0.01.
    seed_12 = road.Tracks.synthesize("C", 12).evaluate(0.0, 0.17, 11800)
    seed_13 = road.Tracks.synthesize("C", 13).evaluate(0.0, 0.17, 11800, [0.0])
    np.testing.assert_array_equal(seed_12[: len(a), 0], a)
    slopes = np.diff(np.column_stack([seed_12, seed_13]), axis=0)
    r = np.corrcoef(slopes.T)
    assert abs(r[0, 2]) < 0.05  # left tracks of two seeds
    assert abs(r[0, 1]) < 0.05  # left and right of one seed


def test_full_coherence_makes_both_tracks_equal_and_zero_makes_them_uncorrelated():
    same = road.wheel_inputs(
        WHEELBASE, "C", 60.0, 20.0, 0.01, seed=1, coherence=lambda n: np.ones_like(n)
    )
    np.testing.assert_allclose(same.z[:, 0], same.z[:, 1], atol=1e-12)
    none = road.wheel_inputs(
        WHEELBASE, "C", 60.0, 100.0, 0.01, seed=1, coherence=lambda n: 0 * n, n_components=2048
    )
    r = np.corrcoef(np.diff(none.z[:, 0]), np.diff(none.z[:, 1]))[0, 1]
    assert abs(r) < 0.05


def test_default_coherence_gives_coherent_long_waves():
    # Averaged over seeds, the magnitude-squared coherence at long waves is near γ² and small
    # for short waves.
    from scipy.signal import coherence

    num = 0
    for seed in range(4):
        inputs = road.wheel_inputs(
            WHEELBASE, "C", 36.0, 400.0, 0.01, seed=seed, coherence="default", n_components=2048
        )
        n, c = coherence(inputs.z[:, 0], inputs.z[:, 1], fs=1 / (10 * 0.01), nperseg=1024)
        num = num + c / 4
    gamma2 = road.default_coherence(n) ** 2
    long_waves = (n > 0.02) & (n < 0.05)
    short_waves = (n > 0.8) & (n < 2.5)
    assert np.mean(np.abs(num[long_waves] - gamma2[long_waves])) < 0.15
    assert np.mean(num[short_waves]) < 0.1


def test_measured_profile_gives_the_same_wheel_input_object(tmp_path):
    x = np.arange(0, 200.0, 0.05)
    left, right = 0.01 * np.sin(2 * np.pi * x / 7.0), 0.02 * np.cos(2 * np.pi * x / 11.0)
    path = tmp_path / "profile.csv"
    np.savetxt(
        path,
        np.column_stack([x, left, right]),
        delimiter=",",
        header="distance,left,right",
        comments="",
    )
    inputs = road.measured_profile(path, kds.Vehicle.paper(), 36.0, 0.01)
    assert isinstance(inputs, road.WheelInputs)
    v = 10.0
    front = WHEELBASE + v * inputs.t
    np.testing.assert_allclose(inputs.z[:, 0], 0.01 * np.sin(2 * np.pi * front / 7.0), atol=3e-5)
    np.testing.assert_allclose(
        inputs.z[:, 3], 0.02 * np.cos(2 * np.pi * (front - WHEELBASE) / 11.0), atol=3e-5
    )
    assert inputs.to_frame().shape == (len(inputs.t), 4)


@pytest.mark.parametrize(
    "kwargs, what",
    [
        ({"road_class": "Z"}, "road_class"),
        ({"road_class": "I"}, "road_class"),
        ({"road_class": 3}, "road_class"),
        ({"length_m": -5.0}, "length_m"),
        ({"length_m": float("nan")}, "length_m"),
        ({"length_m": 0.05}, "length_m"),
        ({"dx_m": 0.0}, "dx_m"),
        ({"dx_m": float("inf")}, "dx_m"),
        ({"dx_m": 0.5}, "dx_m"),
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"band": (2.0, 1.0)}, "band"),
    ],
)
def test_bad_input_is_refused_by_name(kwargs, what):
    args = {"road_class": "C", "length_m": 100.0, "dx_m": 0.1, "seed": 0} | kwargs
    with pytest.raises(InvalidInputError) as info:
        road.iso8608(**args)
    assert info.value.what == what
    assert what in str(info.value)


def test_bad_wheel_input_arguments():
    with pytest.raises(InvalidInputError, match="speed_kmh"):
        road.wheel_inputs(WHEELBASE, "C", -10.0, 1.0, 0.01, 0)
    with pytest.raises(InvalidInputError, match="duration_s"):
        road.wheel_inputs(WHEELBASE, "C", 10.0, float("nan"), 0.01, 0)
    with pytest.raises(InvalidInputError, match="coherence"):
        road.wheel_inputs(WHEELBASE, "C", 10.0, 1.0, 0.01, 0, coherence=lambda n: 2 + 0 * n)


def test_bad_measured_profiles(tmp_path):
    bad = tmp_path / "nan.csv"
    bad.write_text("0,0,0\n1,nan,0\n2,0,0\n")
    with pytest.raises(InvalidInputError, match="NaN"):
        road.measured_profile(bad, WHEELBASE, 36.0, 0.01)
    short = tmp_path / "short.csv"
    short.write_text("0,0,0\n1,0,0\n2,0,0\n")
    with pytest.raises(InvalidInputError, match="too short"):
        road.measured_profile(short, WHEELBASE, 36.0, 0.01)
    cols = tmp_path / "cols.csv"
    cols.write_text("0,0\n1,0\n")
    with pytest.raises(InvalidInputError, match="3 columns"):
        road.measured_profile(cols, WHEELBASE, 36.0, 0.01)
    back = tmp_path / "back.csv"
    back.write_text("0,0,0\n5,0,0\n4,0,0\n")
    with pytest.raises(InvalidInputError, match="increasing"):
        road.measured_profile(back, WHEELBASE, 36.0, 0.01)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**64 - 1), x0=st.floats(-1e4, 1e4), dx=st.floats(0.01, 0.15))
def test_recurrence_equals_direct_evaluation_for_any_seed_and_grid(seed, x0, dx):
    tr = road.Tracks.synthesize("E", seed, n_components=64)
    z = tr.evaluate(x0, dx, 700, [0.0, 0.0, WHEELBASE, WHEELBASE])
    x = x0 + dx * np.arange(700)
    scale = np.abs(tr.amp_left).sum() + np.abs(tr.amp_right).sum()
    assert np.max(np.abs(z[:, 2] - tr.at(x - WHEELBASE, "left"))) < 1e-9 * scale
    assert np.max(np.abs(z[:, 1] - tr.at(x, "right"))) < 1e-9 * scale
    assert math.isfinite(z.sum())


def test_constants_come_from_the_core():
    from kds import _core

    assert road.CLASSES == _core.ROAD_CLASSES
    assert list(road.CLASSES) == list("ABCDEFGH")
    assert road.BAND == _core.ROAD_BAND == (0.011, 2.83)
    assert road.N0 == _core.ROAD_N0 == 0.1
    assert road.DEFAULT_COMPONENTS == _core.ROAD_DEFAULT_COMPONENTS == 16384
    # Whatever the length, a road is its seed's default tracks.
    tracks = road.Tracks.synthesize("C", 5)
    assert len(tracks.freq_left) == len(tracks.freq_right) == road.DEFAULT_COMPONENTS
    for length in (10.0, 300.0):
        z = road.iso8608("C", length, 0.1, 5)
        np.testing.assert_array_equal(z, tracks.evaluate(0.0, 0.1, len(z), [0.0])[:, 0])


def test_tracks_pickle_and_evaluate_the_same():
    import pickle

    tr = road.Tracks.synthesize("C", 5, n_components=128, coherence="default")
    back = pickle.loads(pickle.dumps(tr))
    np.testing.assert_array_equal(back.amp_right, tr.amp_right)
    np.testing.assert_array_equal(back.evaluate(0.0, 0.1, 50), tr.evaluate(0.0, 0.1, 50))
    assert "128 left" in repr(tr.core)


def test_at_speed_builds_the_core_road():
    r = road.at_speed("rough", 36.0, band=(0.05, 2.0), coherence="default")
    assert r.speed == pytest.approx(10.0)
    assert r.band == (0.05, 2.0)
    assert r.spectrum.gd0 == road.CLASSES["D"]
    n, gamma = r.coherence
    np.testing.assert_allclose(gamma, road.default_coherence(n))
    assert road.at_speed("A", 50.0).coherence is None
    with pytest.raises(InvalidInputError) as info:
        road.at_speed("A", 50.0, band=(0.1,))
    assert info.value.what == "band"
    with pytest.raises(InvalidInputError) as info:
        road.Tracks.synthesize("A", 1).at([0.0], side="middle")
    assert info.value.what == "side"


def test_spectrum_is_evaluated_by_the_core():
    spec = road.spectrum("B")
    n = np.array([[0.05, 0.1], [0.2, 0.4]])
    np.testing.assert_allclose(spec(n), road.CLASSES["B"] * (n / 0.1) ** -2, rtol=1e-14)
    np.testing.assert_allclose(spec.temporal(2.0, 20.0), spec(0.1) / 20.0, rtol=1e-15)
    with pytest.raises(InvalidInputError, match="G_d"):
        road.RoadSpectrum(-1.0)(0.1)
