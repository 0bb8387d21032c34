"""Ride comfort: ISO 2631-1 weightings, the exact spectral RMS against an independent NumPy
computation and against Monte Carlo, body points, invariants, bad input."""

from __future__ import annotations

import numpy as np
import pytest

import kds
from kds import ride, road
from kds.errors import InvalidInputError

VKDS = kds.Vehicle.paper("kds")
VCS = kds.Vehicle.paper("conventional")


def test_wk_at_6_3_hz_is_the_iso_value():
    # ISO 2631-1 Table 3: Wk = 1.054 at the nominal 6.3 Hz band (exactly 10^0.8 Hz).
    g = abs(ride.weighting("Wk", 10**0.8))
    assert g == pytest.approx(1.054, rel=0.005)
    assert g == pytest.approx(1.05436, abs=5e-5)  # the value this implementation gives


def test_wk_is_about_half_between_half_and_two_hz_and_the_table_values():
    f = np.array([0.5, 1.0, 2.0])
    g = np.abs(ride.weighting("Wk", f))
    # ISO 2631-1 Table 3 (× 1000): 418, 482, 531.
    np.testing.assert_allclose(g, [0.418, 0.482, 0.531], rtol=0.01)
    assert np.all(np.abs(np.abs(ride.weighting("Wk", np.linspace(0.6, 2.0, 15))) - 0.5) < 0.06)


def test_wd_is_flat_below_two_hz_and_falls_above():
    g = np.abs(ride.weighting("Wd", np.array([0.8, 1.0, 1.6, 8.0, 16.0])))
    # ISO 2631-1 Table 3, Wd (× 1000): 1.0 Hz 1011, 8 Hz 253, 16 Hz 125 (approximately).
    assert g[1] == pytest.approx(1.011, rel=0.01)
    assert g[3] == pytest.approx(0.253, rel=0.02)
    assert g[4] == pytest.approx(0.125, rel=0.02)


def test_digital_weighting_matches_the_analog_one_well_below_nyquist():
    from scipy.signal import sosfreqz

    fs = 2000.0
    f = np.array([0.5, 2.0, 6.3, 20.0])
    _, h = sosfreqz(ride.weighting_sos("Wk", fs), worN=f, fs=fs)
    np.testing.assert_allclose(np.abs(h), np.abs(ride.weighting("Wk", f)), rtol=0.01)


def numpy_psd(vehicle, spec, v, f, point=(0.0, 0.0), weighting=None, gamma=0.0):
    """Independent output PSD: dense complex solves of (jωI − A) X = B in NumPy."""
    lin = vehicle.linearize()
    nq = lin.n_states // 2 if vehicle.suspension == "conventional" else 11
    c = lin.A[nq] + point[0] * lin.A[nq + 1] + point[1] * lin.A[nq + 2]
    d = lin.B[nq, :4] + point[0] * lin.B[nq + 1, :4] + point[1] * lin.B[nq + 2, :4]
    out = []
    for fi in f:
        s = 2j * np.pi * fi
        h = c @ np.linalg.solve(s * np.eye(lin.n_states) - lin.A, lin.B[:, :4]) + d
        delay = np.exp(-s * (vehicle.a + vehicle.b) / v)
        hl, hr = h[0] + h[2] * delay, h[1] + h[3] * delay
        w2 = 1.0 if weighting is None else abs(ride.weighting(weighting, fi)) ** 2
        gt = spec(fi / v) / v
        out.append(w2 * gt * (abs(hl) ** 2 + abs(hr) ** 2 + 2 * gamma * (hl * np.conj(hr)).real))
    return np.array(out)


@pytest.mark.parametrize("vehicle", [VKDS, VCS], ids=["VKDS", "VCS"])
def test_spectral_integrand_equals_an_independent_numpy_computation(vehicle):
    f = np.array([0.3, 1.4, 5.0, 11.0, 40.0])
    spec = road.spectrum("C")
    ours = ride.acceleration_psd(vehicle, "C", 72.0, f, "Wk", point=(-1.0, 0.5))
    ref = numpy_psd(vehicle, spec, 20.0, f, point=(-1.0, 0.5), weighting="Wk")
    np.testing.assert_allclose(ours, ref, rtol=1e-7)


def test_spectral_rms_equals_a_dense_trapezoid_integral():
    spec = road.spectrum("B")
    v = 80 / 3.6
    f = np.geomspace(0.011 * v, 2.83 * v, 6000)
    ref = np.sqrt(np.trapezoid(numpy_psd(VCS, spec, v, f), f))
    assert ride.rms_acceleration(VCS, "B", 80.0).value == pytest.approx(ref, rel=2e-4)


def test_rms_scales_with_the_square_root_of_the_road_class():
    # G_d(n_0) grows 4× per class, so the RMS of a linear model doubles.
    a = ride.rms_acceleration(VKDS, "A", 60.0, "Wk").value
    d = ride.rms_acceleration(VKDS, "D", 60.0, "Wk").value
    assert d / a == pytest.approx(8.0, rel=1e-12)


def test_identical_tracks_give_no_roll_on_the_symmetric_vehicle():
    # γ = 1: both tracks identical, so a left/right-symmetric car neither rolls nor has any
    # lateral variation of its vertical acceleration.
    def one(n):
        return np.ones_like(n)

    centre = ride.rms_acceleration(VKDS, "C", 70.0, coherence=one).value
    side = ride.rms_acceleration(VKDS, "C", 70.0, coherence=one, point=(0.0, 0.7)).value
    assert side == pytest.approx(centre, rel=1e-9)
    independent = ride.rms_acceleration(VKDS, "C", 70.0, point=(0.0, 0.7)).value
    assert independent > ride.rms_acceleration(VKDS, "C", 70.0).value  # roll adds


@pytest.mark.parametrize(
    "vehicle, weighting, point",
    [(VKDS, "Wk", None), (VCS, None, (1.0, 0.5))],
    ids=["VKDS-Wk-CG", "VCS-unweighted-point"],
)
def test_monte_carlo_mean_is_within_three_standard_errors_of_the_spectral_value(
    vehicle, weighting, point
):
    exact = ride.rms_acceleration(vehicle, "C", 90.0, weighting, point=point).value
    mc = ride.rms_acceleration(
        vehicle, "C", 90.0, weighting, "time", seeds=range(100, 124), duration=8.0, point=point
    )
    assert mc.n_seeds == 24 and len(mc.per_seed) == 24
    assert mc.ci_low < mc.value < mc.ci_high
    assert abs(mc.value - exact) < 3 * mc.standard_error, (mc.value, mc.standard_error, exact)
    # The spread is real: seeds differ.
    assert np.std(mc.per_seed) > 0


def test_monte_carlo_is_reproducible():
    a = ride.rms_acceleration(VCS, "B", 50.0, "Wk", "time", seeds=[3, 4], duration=2.0)
    b = ride.rms_acceleration(VCS, "B", 50.0, "Wk", "time", seeds=[3, 4], duration=2.0)
    np.testing.assert_array_equal(a.per_seed, b.per_seed)
    assert a.per_seed[0] != a.per_seed[1]


def test_comfort_levels():
    assert ride.comfort_level(0.2) == "not uncomfortable"
    assert ride.comfort_level(0.55) == "a little uncomfortable / fairly uncomfortable"
    assert ride.comfort_level(3.0) == "extremely uncomfortable"


def test_rms_vs_speed_table():
    df = ride.rms_vs_speed(
        road_classes=["A", "D"], speeds_kmh=[50, 90], weighting="Wk", monte_carlo=False
    )
    assert len(df) == 2 * 2 * 2
    assert set(df.columns) >= {
        "suspension",
        "road_class",
        "speed_kmh",
        "spectral",
        "mc",
        "ci_low",
        "ci_high",
    }
    assert np.all(df["spectral"] > 0) and df["mc"].isna().all()
    one = ride.rms_vs_speed([VCS], ["C"], [60], seeds=4, duration=2.0)
    assert one["ci_low"].iloc[0] < one["mc"].iloc[0] < one["ci_high"].iloc[0]


@pytest.mark.parametrize(
    "kwargs, what",
    [
        ({"road_class": "X"}, "road_class"),
        ({"speed_kmh": -30.0}, "speed_kmh"),
        ({"speed_kmh": float("nan")}, "speed_kmh"),
        ({"speed_kmh": 0.0}, "speed_kmh"),
        ({"weighting": "Wz"}, "weighting"),
        ({"method": "fem"}, "method"),
        ({"method": "time", "seeds": 1}, "seeds"),
        ({"method": "time", "duration": float("nan")}, "duration"),
        ({"method": "time", "dt": -0.001}, "dt"),
        ({"method": "time", "duration": 1e6}, "duration"),
        ({"point": (float("nan"), 0.0)}, "point"),
    ],
)
def test_bad_input_is_refused_by_name(kwargs, what):
    args = {"road_class": "C", "speed_kmh": 60.0} | kwargs
    with pytest.raises(InvalidInputError) as info:
        ride.rms_acceleration(VKDS, **args)
    assert what in str(info.value)


def test_too_coarse_a_step_for_the_band_is_refused():
    with pytest.raises(InvalidInputError, match="too coarse"):
        ride.rms_acceleration(VKDS, "C", 90.0, method="time", seeds=2, duration=1.0, dt=0.01)


def test_monte_carlo_with_coherent_tracks_agrees_with_the_spectral_value():
    # The coherence enters the spectral method as 2γ Re(h_L h_R*) and the time method as
    # mixed track amplitudes: two independent routes to the same number.
    point = (0.0, 0.6)
    exact = ride.rms_acceleration(VKDS, "C", 60.0, "Wk", point=point, coherence="default").value
    independent = ride.rms_acceleration(VKDS, "C", 60.0, "Wk", point=point).value
    assert exact < independent  # coherent tracks excite less roll
    mc = ride.rms_acceleration(
        VKDS,
        "C",
        60.0,
        "Wk",
        "time",
        seeds=range(24),
        duration=8.0,
        point=point,
        coherence="default",
    )
    assert abs(mc.value - exact) < 3 * mc.standard_error, (mc.value, mc.standard_error, exact)


def test_figures_are_built_headless(tmp_path):
    from kds.plots import ride as ride_plots

    df = ride.rms_vs_speed([VCS, VKDS], ["B"], [50, 90], "Wk", seeds=3, duration=1.0)
    fig = ride_plots.rms_vs_speed(df, title="Wk")
    fig.savefig(tmp_path / "fig16.png")
    fig15 = ride_plots.road_psd(VKDS, "C", 72.0, duration_s=20.0, nperseg=1024)
    fig15.savefig(tmp_path / "fig15.png")
    assert (tmp_path / "fig16.png").stat().st_size > 0 and (
        tmp_path / "fig15.png"
    ).stat().st_size > 0
    psd = road.input_psd(VKDS, "C", 72.0, duration_s=20.0, nperseg=1024)
    assert list(psd.columns) == ["z_gA", "z_gB", "z_gC", "z_gD", "iso"]


def test_monte_carlo_gives_identical_results_for_one_and_two_threads():
    args = (VKDS, "C", 80.0, "Wk", "time")
    one = ride.rms_acceleration(*args, seeds=[7, 8, 9], duration=1.0, threads=1)
    two = ride.rms_acceleration(*args, seeds=[7, 8, 9], duration=1.0, threads=2)
    np.testing.assert_array_equal(one.per_seed, two.per_seed)
    table = ride.rms_vs_speed([VCS], ["B"], [60], seeds=3, duration=1.0, threads=2)
    assert table["mc"].iloc[0] == pytest.approx(
        ride.rms_acceleration(VCS, "B", 60, None, "time", 3, 1.0, threads=1).value, rel=0
    )


@pytest.mark.parametrize("threads", [0, 1025, 1.5, True])
def test_bad_thread_counts_are_refused(threads):
    with pytest.raises(InvalidInputError) as info:
        ride.rms_acceleration(VKDS, "C", 60.0, method="time", seeds=2, threads=threads)
    assert info.value.what == "threads"


def test_python_errors_fill_the_fields_of_the_core_errors():
    with pytest.raises(InvalidInputError) as info:
        ride.rms_acceleration(VKDS, "C", -1.0)
    assert info.value.what == "speed_kmh"
    assert "km/h" in info.value.reason
    with pytest.raises(InvalidInputError) as info:
        ride.rms_acceleration(VKDS, "C", 60.0, method="time", seeds=[1, 1])
    assert info.value.what == "seeds"


def test_defaults_and_names_come_from_the_core():
    from kds import _core

    assert ride.DEFAULT_DT == _core.RIDE_DEFAULT_DT == 0.002
    assert ride.DEFAULT_WARMUP == _core.RIDE_DEFAULT_WARMUP == 2.0
    assert ride.DEFAULT_DURATION == _core.RIDE_DEFAULT_DURATION == 10.0
    assert ride.WEIGHTINGS == tuple(_core.RIDE_WEIGHTINGS) == ("Wk", "Wd")
    assert _core.RIDE_SPECTRAL_PANELS == 256 and _core.RIDE_MAX_SAMPLES == 2**24
    # Default options are the core's defaults, and give the same numbers as spelling them out.
    r = road.at_speed("B", 50.0)
    implicit = _core.ride_monte_carlo(VCS.core, r, [1, 2])
    explicit = _core.ride_monte_carlo(
        VCS.core, r, [1, 2], _core.MonteCarloOptions(0.002, 10.0, 2.0)
    )
    np.testing.assert_array_equal(implicit, explicit)


def test_road_and_options_pickle_and_give_the_same_numbers():
    import pickle

    from kds import _core

    r = road.at_speed("C", 72.0, coherence="default")
    back = pickle.loads(pickle.dumps(r))
    assert (back.speed, back.band, back.spectrum.gd0) == (r.speed, r.band, r.spectrum.gd0)
    np.testing.assert_array_equal(back.coherence[1], r.coherence[1])
    assert "Road(" in repr(back)
    a = _core.ride_spectral_rms(VKDS.core, r, weighting="Wk", point=(0.0, 0.6))
    b = _core.ride_spectral_rms(VKDS.core, back, weighting="Wk", point=(0.0, 0.6))
    assert a == b
    opts = _core.MonteCarloOptions(0.001, 3.0, 1.0)
    again = pickle.loads(pickle.dumps(opts))
    assert (again.dt, again.duration, again.warmup) == (0.001, 3.0, 1.0)
    spec = pickle.loads(pickle.dumps(_core.RoadSpectrum.iso("D")))
    assert spec.gd0 == road.CLASSES["D"] and spec.n0 == road.N0


def test_bad_monte_carlo_options_are_refused_by_the_core():
    from kds import _core

    with pytest.raises(InvalidInputError, match="duration"):
        _core.MonteCarloOptions(0.002, 0.01, 1.0)
    with pytest.raises(InvalidInputError, match="warmup"):
        _core.MonteCarloOptions(0.002, 1.0, -1.0)
