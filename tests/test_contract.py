"""Issue 10, items 6-9: each input that was quietly accepted, answered with NaN, or raised a
raw Python error is now the documented error naming the argument (or file and line)."""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator

import numpy as np
import pytest

import kds
from kds import _validation, ride, road, scenarios
from kds.cli import main
from kds.errors import InvalidInputError, InvalidParameterError, MemoryLimitError

V = kds.Vehicle.paper()


@contextlib.contextmanager
def raises_naming(
    what: str, *words: str, error: type[Exception] = InvalidInputError
) -> Iterator[pytest.ExceptionInfo[Exception]]:
    """pytest.raises for ``error`` whose ``.what`` is ``what`` and whose message has ``words``."""
    with pytest.raises(error) as info:
        yield info
    assert info.value.what == what, (info.value.what, str(info.value))
    for word in words:
        assert word in str(info.value), (word, str(info.value))


# ---- item 7: quiet nonsense ------------------------------------------------------------------


@pytest.mark.parametrize("value", [math.nan, -0.5, math.inf, "1", True, None])
def test_comfort_level_refuses_what_is_not_an_rms(value):
    with raises_naming("rms"):
        ride.comfort_level(value)


def test_comfort_level_still_names_the_bands():
    assert ride.comfort_level(0.0) == "not uncomfortable"
    assert ride.comfort_level(0.9) == "fairly uncomfortable / uncomfortable"
    assert ride.comfort_level(1e6) == "extremely uncomfortable"


@pytest.mark.parametrize("build", [scenarios.slalom, scenarios.warp])
def test_a_frequency_the_sampling_cannot_represent_is_refused(build):
    with raises_naming("frequency", "10000 Hz", "sample_dt = 0.001 s"):
        build(frequency=1e4)
    with raises_naming("frequency", "sample_dt = 0.01 s"):
        build(frequency=20.0, sample_dt=0.01)  # 5 samples a period
    t, u = build(frequency=1e4, sample_dt=1e-5).inputs(V, 1.01)  # finer sampling: fine
    assert np.ptp(u) > 0 and np.all(np.diff(t) > 0)


def test_a_bump_shorter_than_the_sampling_is_refused():
    with raises_naming("speed_kmh", "sample_dt = 0.001 s"):
        scenarios.bump(length=0.1, speed_kmh=72.0)  # 5 ms over the bump
    scenarios.bump(length=0.1, speed_kmh=72.0, sample_dt=1e-4)


@pytest.mark.parametrize(
    ("build", "argument"),
    [
        (lambda: scenarios.slalom(t_start=math.nan), "t_start"),
        (lambda: scenarios.slalom(amplitude=math.inf), "amplitude"),
        (lambda: scenarios.bump(t_start=math.nan), "t_start"),
        (lambda: scenarios.warp(amplitude=math.nan), "amplitude"),
        (lambda: scenarios.fishhook(amplitude=math.nan), "amplitude"),
        (lambda: scenarios.fishhook(t_peak=True), "t_peak"),
        (lambda: scenarios.slalom(cycles="3"), "cycles"),
    ],
)
def test_scenario_numbers_must_be_finite_reals(build, argument):
    with raises_naming(argument):
        build()


def test_from_series_refuses_2d_arrays_instead_of_flattening_them():
    with raises_naming("t", "must be 1-D, got shape (3, 4)"):
        scenarios.from_series(np.zeros((3, 4)), lateral_acceleration=np.zeros(12))
    with raises_naming("lateral_acceleration", "must be 1-D, got shape (3, 1)"):
        scenarios.from_series([0.0, 1.0, 2.0], lateral_acceleration=np.zeros((3, 1)))
    with raises_naming("road A", "must be 1-D"):
        scenarios.from_series([0.0, 1.0], road={"A": [[0.0, 0.0]]})
    with raises_naming("t", "must be finite, got nan at index 1"):
        scenarios.from_series([0.0, math.nan, 2.0], roll_moment=[0, 0, 0])
    with raises_naming("road", "must be an (n, 4) array"):
        scenarios.from_series([0.0, 1.0], road="flat")


def test_ride_seeds_are_integers_and_bounded():
    with raises_naming("seeds", "must be an integer, got 2.0"):
        ride.rms_acceleration(V, "C", 90.0, method="time", seeds=2.0)
    with raises_naming("seeds", "about 400 digits"):
        ride.rms_acceleration(V, "C", 90.0, method="time", seeds=10**400)
    with pytest.raises(MemoryLimitError):
        ride.rms_acceleration(V, "C", 90.0, method="time", seeds=10**12)


def test_ride_refuses_speeds_and_points_no_vehicle_has():
    with raises_naming("speed_kmh", "at most 1000 km/h"):
        ride.rms_acceleration(V, "C", 1e300, "Wk")  # was NaN
    with raises_naming("point x", "within 100 m"):
        ride.rms_acceleration(V, "C", 90.0, point=(1e300, 0.0))  # was NaN
    with raises_naming("point y", "must be a real number"):
        ride.rms_acceleration(V, "C", 90.0, point=(0.0, "1"))  # was read as 1.0
    with raises_naming("confidence"):
        ride.rms_acceleration(V, "C", 90.0, confidence=1.5)


def test_rms_vs_speed_checks_what_it_loops_over():
    with raises_naming("speeds_kmh"):
        ride.rms_vs_speed(speeds_kmh=["fast"], monte_carlo=False)
    with raises_naming("road_class", "'AB'"):  # one unknown class, not "A" and "B"
        ride.rms_vs_speed(road_classes="AB", monte_carlo=False)
    with raises_naming("vehicles", "index 0"):
        ride.rms_vs_speed([V.params], monte_carlo=False)
    with raises_naming("monte_carlo"):
        ride.rms_vs_speed(monte_carlo="no")
    with raises_naming("seed", "not an option"):  # was silently ignored without Monte Carlo
        ride.rms_vs_speed(monte_carlo=False, seed=3)
    one = ride.rms_vs_speed([V], "C", 90.0, monte_carlo=False)
    assert len(one) == 1 and math.isfinite(one["spectral"].iloc[0])


def test_huge_integers_are_shown_by_size_not_digit_by_digit():
    with pytest.raises(InvalidInputError) as info:
        V.simulate(scenarios.warp(), t_end=10**5000)
    assert "an integer of about 5000 digits" in str(info.value)
    assert len(str(info.value)) < 200


# ---- item 6: no NaN where a number is promised -----------------------------------------------


def test_psd_and_weighting_refuse_what_would_be_inf_or_nan():
    with raises_naming("frequency", "not finite"):
        ride.acceleration_psd(V, "C", 90.0, [1e-300])  # was inf
    with raises_naming("f", "overflows"):
        ride.weighting("Wk", [1e300])  # was nan+nanj
    with raises_naming("f", "> 0 Hz"):
        ride.weighting("Wk", [0.0, 1.0])
    with raises_naming("f", "must be 1-D"):
        ride.acceleration_psd(V, "C", 90.0, np.ones((2, 2)))
    assert ride.acceleration_psd(V, "C", 90.0, 5.0).shape == (1,)


def test_spectral_ride_over_an_absurd_band_is_an_error_not_nan():
    with pytest.raises(InvalidInputError):
        ride.rms_acceleration(V, "C", 90.0, "Wk", band=(1e-300, 1e300))


def test_power_balance_and_energy_refuse_to_overflow():
    x = V.equilibrium() * 1e300  # finite, valid pressures, far beyond the model
    with raises_naming("x", "power balance overflows"):
        V.power_balance(x)
    with raises_naming("x", "energy overflows"):
        V.energy(x)
    with raises_naming("x", "right-hand side overflows"):
        V.rhs(x)


def test_hydraulic_constants_of_a_vehicle_without_hydraulics_are_an_error_not_nan():
    conventional = kds.Vehicle.paper("conventional")
    own = {n: conventional.params[n] for n in kds.parameters.used_parameters("conventional")}
    with raises_naming("hydraulic_constants", "no hydraulics", "V_p"):
        kds.Vehicle("conventional", **own).hydraulic_constants()
    assert all(math.isfinite(v) for v in conventional.hydraulic_constants().values())


def test_derived_quantities_are_finite_at_every_plausible_corner():
    for name, spec in kds.parameters.PARAMETERS.items():
        for end in spec.plausible:
            try:
                vehicle = V.replace(**{name: end})
            except InvalidParameterError as exc:
                assert exc.name in (name, "d", "P_0")  # relations d < D, P_0 >= P_p
                continue
            assert np.all(np.isfinite(vehicle.linearize().A)), (name, end)


# ---- item 4 (scenario part): giant input grids -----------------------------------------------


def test_scenario_grids_are_reserved_before_they_are_built():
    with pytest.raises(MemoryLimitError) as info:
        scenarios.warp(sample_dt=1e-9).inputs(V)
    assert info.value.what == "scenario input samples" and info.value.bytes > 4e11
    with pytest.raises(MemoryLimitError):
        scenarios.slalom().inputs(V, t_end=1e300)


def test_a_sample_dt_far_below_the_run_step_is_refused():
    with raises_naming("sample_dt", "100 times finer", "dt = 0.0001 s"):
        scenarios.warp(sample_dt=1e-7).inputs(V, 0.01, dt=1e-4)
    t, _ = scenarios.warp(sample_dt=1e-6).inputs(V, 0.01, dt=1e-4)
    assert t.size == 10_001


# ---- item 8: files ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("content", "where", "words"),
    [
        (b"x,l,r\n0,0,0\n1,0\n", ", line 3", "has 2 fields, expected 3"),
        (b"x,l,r\n0,0,0\n1,0,0,0\n", ", line 3", "has 4 fields"),
        (b"x,l,r\n0,0,0\n1,\xff,0\n", ", line 3", "is not UTF-8"),
        (b"x,l,r\n0,0,0\n1,abc,0\n", ", line 3", "'abc' is not a number"),
        (b"0,0,0\n1,nan,0\n", ", line 2", "must be finite"),
    ],
)
def test_measured_profile_names_the_file_and_line(tmp_path, content, where, words):
    path = tmp_path / "profile.csv"
    path.write_bytes(content)
    with raises_naming(f"{path}{where}", words):
        road.measured_profile(path, 2.0, 36.0, 0.01)


def test_measured_profile_reads_a_header_and_a_bom(tmp_path):
    path = tmp_path / "profile.csv"
    rows = "\n".join(f"{x},{0.01 * x},0" for x in range(40))
    path.write_bytes(b"\xef\xbb\xbfdistance,left,right\n" + rows.encode() + b"\n\n")
    inputs = road.measured_profile(path, 2.0, 36.0, 0.01)
    assert inputs.z[0, 0] == pytest.approx(0.02)  # the front wheel starts 2 m in


def test_bounded_reads_stop_at_the_limit():
    with raises_naming("/dev/zero", "larger than 1000 bytes"):
        _validation.read_text("/dev/zero", 1000, "a test file")
    kds.set_memory_limit("8M")  # a profile may take an eighth of it
    try:
        with raises_naming("/dev/zero", "larger than 1048576 bytes"):
            road.measured_profile("/dev/zero", 2.0, 36.0, 0.01)
    finally:
        kds.set_memory_limit(None)


def test_a_non_utf8_vehicle_file_names_its_line(tmp_path):
    path = tmp_path / "v.toml"
    path.write_bytes(V.to_toml().encode() + b"# \xe9t\xe9\n")
    line = V.to_toml().count("\n") + 1
    with raises_naming(f"{path}, line {line}", "not UTF-8"):
        kds.Vehicle.from_toml(path)


# ---- item 9: the command line -----------------------------------------------------------------


def _fail_if_computed(*args, **kwargs):
    raise AssertionError("the computation ran before the output was checked")


@pytest.mark.parametrize(
    ("argv", "words", "patched"),
    [
        (["ride", "--plot", "fig.xyz"], "unknown figure format 'xyz'", "kds.ride.rms_vs_speed"),
        (["ride", "--plot", "fig"], "unknown figure format '(none)'", "kds.ride.rms_vs_speed"),
        (["simulate", "bump", "--csv", "."], "is a folder", "kds.cli.simulate.simulate_batch"),
        (["reproduce", "--out", "afile"], "afile is a file", "kds.reproduce.reproduce"),
        (["reproduce", "--out", "afile/sub"], "afile is a file", "kds.reproduce.reproduce"),
        (["ride", "--seeds", str(10**30), "--speed", "50"], "seeds", None),
    ],
)
def test_cli_output_errors_come_before_the_computation(
    argv, words, patched, capsys, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("not a folder")
    if patched:
        monkeypatch.setattr(patched, _fail_if_computed)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("kds: error:") and words in err and "\n" not in err, err


def test_cli_jobs_are_bounded_at_parse_time(capsys):
    with pytest.raises(SystemExit) as info:
        main(["reproduce", "--jobs", "100000"])
    assert info.value.code == 2
    assert "<= 1024" in capsys.readouterr().err
