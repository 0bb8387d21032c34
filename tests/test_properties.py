"""The contract, drawn at random (hypothesis): whatever parameters, options and inputs a user
passes — within, at the edges of and beyond their ranges, denormals, ±inf, NaN, bools, huge
ints, strings — kds returns a finite, consistent result or raises a ``kds.errors.KdsError``:
never another exception, never NaN, never a hang.

Each case runs under a SIGALRM guard (a hang fails the test instead of stalling CI; the core's
long calls answer signals), the memory limit is lowered so that giant requests are refused
fast, and every test has a fixed, derandomized budget so the file runs in well under a minute.
"""

from __future__ import annotations

import contextlib
import math
import signal
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import kds
from kds import ride, scenarios, simulation
from kds.errors import InvalidParameterError, KdsError
from kds.parameters import PARAMETERS, used_parameters

_T = TypeVar("_T")

#: A case that runs longer than this is a hang.
CASE_SECONDS = 20.0
#: The memory limit of one request during these tests: a giant request is refused, not run.
TEST_MEMORY_LIMIT = "256M"

BUDGET = settings(
    max_examples=40,
    deadline=None,  # the SIGALRM guard bounds each case instead
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    database=None,
)

VKDS = kds.Vehicle.paper()
VEHICLES = {s: kds.Vehicle.paper(s) for s in ("kds", "conventional")}


class CaseTimeout(Exception):
    """A case ran over CASE_SECONDS: a hang (not a KdsError, so it fails the test)."""


@pytest.fixture(autouse=True, scope="module")
def _small_memory_limit() -> Iterator[None]:
    kds.set_memory_limit(TEST_MEMORY_LIMIT)
    yield
    kds.set_memory_limit(None)


@contextlib.contextmanager
def _bounded(seconds: float = CASE_SECONDS) -> Iterator[None]:
    def on_alarm(signum: int, frame: object) -> None:
        raise CaseTimeout(f"the case ran over {seconds} s")

    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def outcome(call: Callable[[], _T]) -> _T | KdsError:
    """The result of ``call`` or the KdsError it raised; any other exception (or a hang) fails
    the test."""
    with _bounded():
        try:
            result = call()
        except KdsError as exc:
            assert str(exc), "an error without a message"
            event(f"refused: {type(exc).__name__}")
            return exc
    event("accepted")  # --hypothesis-show-statistics: how often each path is taken
    return result


def assert_finite(what: str, values: Any) -> None:
    a = np.asarray(values)
    assert a.size == 0 or np.all(np.isfinite(a)), f"{what} is not finite: {a}"


# ---- strategies ------------------------------------------------------------------------------

#: Values no number argument should accept quietly.
HOSTILE = st.one_of(
    st.sampled_from(
        [
            math.nan,
            math.inf,
            -math.inf,
            5e-324,
            2.2e-308,
            1e-300,
            -1e-300,
            0.0,
            -0.0,
            1e300,
            -1e300,
            1.7976931348623157e308,
            True,
            False,
            10**400,
            -(10**400),
            2**64,
            "1",
            "nan",
            None,
            np.float64(math.nan),
            [1.0],
        ]
    ),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
)


def around(lo: float, hi: float) -> st.SearchStrategy[Any]:
    """Inside [lo, hi], at its ends, just beyond them, or hostile."""
    beyond = [lo - abs(lo) * 1e-6 - 1e-12, hi + abs(hi) * 1e-6 + 1e-12, lo / 10, hi * 10]
    return st.one_of(
        st.floats(lo, hi, allow_nan=False),
        st.sampled_from([lo, hi, *beyond]),
        HOSTILE,
    )


def parameter_values(name: str) -> st.SearchStrategy[Any]:
    lo, hi = PARAMETERS[name].plausible
    return around(lo, hi)


@st.composite
def vehicles_or_errors(draw: st.DrawFn) -> kds.Vehicle | KdsError:
    """A vehicle with one to three parameters drawn (or the error that refused them)."""
    suspension = draw(st.sampled_from(["kds", "conventional"]))
    names = draw(st.lists(st.sampled_from(used_parameters(suspension)), min_size=1, max_size=3))
    changes = {name: draw(parameter_values(name)) for name in names}
    result = outcome(lambda: VEHICLES[suspension].replace(**changes))
    if isinstance(result, KdsError):
        assert isinstance(result, InvalidParameterError), result
        assert result.name in (*changes, "parameters"), (result.name, changes)
    return result


@st.composite
def corner_vehicles(draw: st.DrawFn) -> kds.Vehicle:
    """A valid vehicle with up to four parameters at an end of their plausible ranges."""
    suspension = draw(st.sampled_from(["kds", "conventional"]))
    names = draw(st.lists(st.sampled_from(used_parameters(suspension)), min_size=1, max_size=4))
    changes = {n: draw(st.sampled_from(PARAMETERS[n].plausible)) for n in names}
    try:
        return VEHICLES[suspension].replace(**changes)
    except InvalidParameterError:  # a relation between them (d < D, P_0 >= P_p)
        return VEHICLES[suspension]


def positive_or_hostile(lo: float, hi: float) -> st.SearchStrategy[Any]:
    """Log-uniform in [lo, hi], or hostile."""
    return st.one_of(log_uniform(lo, hi), log_uniform(lo, hi), HOSTILE)


# ---- parameters ------------------------------------------------------------------------------


def _check_model(vehicle: kds.Vehicle) -> None:
    lin = vehicle.linearize()
    assert lin.A.shape == (vehicle.n_states, vehicle.n_states)
    assert_finite("A", lin.A)
    assert_finite("B", lin.B)
    lam = lin.eigenvalues()
    assert_finite("eigenvalues", lam)
    modes = outcome(lambda: vehicle.modes("eig"))
    if not isinstance(modes, KdsError):
        for m in modes.modes:
            assert math.isfinite(m.frequency_hz), m
            # ζ = −Re λ/|λ| is undefined (NaN, shown "nan") only for λ = 0 exactly.
            assert math.isfinite(m.damping_ratio) or m.eigenvalue == 0, m
    limit = outcome(lambda: simulation.rk4_stability_limit(vehicle))
    if not isinstance(limit, KdsError):
        assert math.isfinite(limit.dt_max) and limit.dt_max > 0, limit
        assert math.isfinite(limit.fastest_hz), limit
    x = vehicle.equilibrium()
    for name, value in vehicle.power_balance(x).items():
        assert math.isfinite(value), name
    assert_finite("rhs", vehicle.rhs(x))
    if vehicle.suspension == "kds":
        for name, value in vehicle.hydraulic_constants().items():
            assert math.isfinite(value) and value > 0, name


@BUDGET
@given(vehicle=vehicles_or_errors())
def test_any_parameter_gives_a_finite_model_or_names_itself(vehicle):
    if not isinstance(vehicle, KdsError):
        _check_model(vehicle)


@BUDGET
@given(vehicle=corner_vehicles())
def test_plausible_corners_give_finite_models_and_ride_values(vehicle):
    _check_model(vehicle)
    r = outcome(lambda: ride.rms_acceleration(vehicle, "C", 90.0, "Wk"))
    if not isinstance(r, KdsError):
        assert math.isfinite(r.value) and r.value >= 0, r
        assert isinstance(ride.comfort_level(r.value), str)


@settings(BUDGET, max_examples=15)
@given(vehicle=corner_vehicles(), kind=st.sampled_from(["rk4", "adaptive", "exact"]))
def test_plausible_corners_simulate_finite_or_fail_cleanly(vehicle, kind):
    dynamics = "linear" if kind == "exact" else "nonlinear"
    r = outcome(
        lambda: vehicle.simulate(
            scenarios.bump(speed_kmh=72.0, t_start=0.0),
            t_end=0.02,
            method=kind,
            dynamics=dynamics,
            max_steps=100_000,
        )
    )
    if not isinstance(r, KdsError):
        for name in r.channels:
            assert r[name].shape[0] == r.t.size, name
            assert_finite(name, r[name])


# ---- simulation options ----------------------------------------------------------------------


def log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: 10.0**e)


@st.composite
def with_one_hostile(draw: st.DrawFn, valid: dict[str, st.SearchStrategy[Any]]) -> dict[str, Any]:
    """Valid keyword arguments, one of them (or none) replaced by a hostile value: every
    path, the accepted one included, is drawn often."""
    kwargs = {k: draw(v) for k, v in valid.items()}
    spoiled = draw(st.sampled_from([None, *sorted(valid)]))
    if spoiled is not None:
        kwargs[spoiled] = draw(HOSTILE)
    return kwargs


ROUND_STEPS = st.sampled_from([1e-6, 1e-5, 5e-5, 1e-4, 2.5e-4])

# Fixed steps must divide t_end and sample_dt: mostly round values, sometimes any.
SIMULATION_OPTIONS = {
    "method": st.sampled_from(["rk4", "rk4", "adaptive", "exact"]),
    "dynamics": st.sampled_from(["nonlinear", "linear"]),
    "t_end": st.one_of(st.none(), st.sampled_from([1e-3, 0.01, 0.02, 0.05])),
    "dt": st.one_of(st.none(), ROUND_STEPS, ROUND_STEPS, log_uniform(1e-6, 1e-3)),
    "sample_dt": st.one_of(st.none(), st.sampled_from([1e-4, 1e-3, 0.01])),
    "max_step": st.one_of(st.none(), log_uniform(1e-5, 1.0)),
    "max_steps": st.integers(1, 200_000),
    "rtol": log_uniform(1e-10, 1e-2),
}


@settings(BUDGET, max_examples=60)
@given(
    suspension=st.sampled_from(["kds", "conventional"]),
    options=with_one_hostile(SIMULATION_OPTIONS),
)
def test_simulation_options_run_or_are_refused(suspension, options):
    vehicle = VEHICLES[suspension]
    r = outcome(lambda: vehicle.simulate(scenarios.warp(duration=0.05), **options))
    if not isinstance(r, KdsError):
        assert r.t.ndim == 1 and r.t.size >= 2 and np.all(np.diff(r.t) > 0)
        assert r.t[-1] == pytest.approx(options["t_end"] or 0.05)
        assert r.states.shape == (r.t.size, vehicle.n_states)
        assert_finite("t", r.t)
        assert_finite("states", r.states)
        assert_finite("roll", r["roll"])


# ---- scenarios and series --------------------------------------------------------------------

BUILDERS: dict[str, tuple[Callable[..., scenarios.Scenario], dict[str, tuple[float, float]]]] = {
    "fishhook": (scenarios.fishhook, {"amplitude": (-20.0, 20.0), "t_start": (0.01, 2.0)}),
    "slalom": (
        scenarios.slalom,
        {
            "amplitude": (-20.0, 20.0),
            "frequency": (0.01, 50.0),
            "cycles": (0.1, 10.0),
            "t_start": (-1.0, 2.0),
            "sample_dt": (1e-4, 0.01),
        },
    ),
    "warp": (
        scenarios.warp,
        {"amplitude": (-0.1, 0.1), "frequency": (0.01, 50.0), "sample_dt": (1e-4, 0.01)},
    ),
    "bump": (
        scenarios.bump,
        {
            "height": (1e-3, 0.2),
            "length": (0.1, 10.0),
            "speed_kmh": (1.0, 200.0),
            "t_start": (0.0, 1.0),
            "sample_dt": (1e-4, 0.01),
        },
    ),
}


@st.composite
def scenario_calls(draw: st.DrawFn) -> tuple[str, dict[str, Any]]:
    name = draw(st.sampled_from(sorted(BUILDERS)))
    ranges = BUILDERS[name][1]
    keys = draw(st.lists(st.sampled_from(sorted(ranges)), max_size=3, unique=True))
    return name, {k: draw(around(*ranges[k])) for k in keys}


@settings(BUDGET, max_examples=80)
@given(call=scenario_calls(), t_end=st.one_of(st.none(), positive_or_hostile(1e-3, 3.0)))
def test_scenarios_give_finite_inputs_or_name_the_argument(call, t_end):
    name, kwargs = call
    build = BUILDERS[name][0]
    scenario = outcome(lambda: build(**kwargs))
    if isinstance(scenario, KdsError):
        # It names the argument, or (a relation: frequency and sample_dt) mentions it.
        named = getattr(scenario, "what", "")
        assert named in kwargs or any(k in str(scenario) for k in kwargs), (named, kwargs)
        return
    inputs = outcome(lambda: scenario.inputs(VKDS, t_end))
    if isinstance(inputs, KdsError):
        return
    t, u = inputs
    assert t.ndim == 1 and u.shape == (t.size, 5)
    assert t[0] == 0 and np.all(np.diff(t) > 0)
    assert_finite("t", t)
    assert_finite("u", u)


ARRAYS = st.one_of(
    # Well formed: increasing times from 0.
    st.integers(2, 40).map(lambda n: np.linspace(0.0, 0.05, n)),
    # Anything: NaN, inf, repeated or decreasing times, empty, 0-D, 2-D, ragged, strings.
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=8).map(np.array),
    st.sampled_from(
        [
            np.zeros((3, 4)),
            np.zeros((0,)),
            np.float64(1.0),
            [0.0, 1.0, 1.0],
            [1.0, 0.0],
            [[0.0, 1.0], [2.0]],
            "0 1 2",
            None,
            [0.0, math.nan, 1.0],
            [True, False],
        ]
    ),
)


def _shaped_like(t: Any, draw: st.DrawFn) -> Any:
    """A series matching t's length (usually), or a hostile one."""
    n = np.size(t) if isinstance(t, np.ndarray) else 3
    good = st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n).map(np.array)
    return draw(st.one_of(good, good, ARRAYS))


@settings(BUDGET, max_examples=80)
@given(data=st.data())
def test_from_series_gives_a_finite_run_or_names_the_array(data):
    t = data.draw(ARRAYS, "t")
    kind = data.draw(st.sampled_from(["lateral_acceleration", "roll_moment", "road"]))
    series = _shaped_like(t, data.draw)
    if kind == "road" and data.draw(st.booleans()):
        series = {data.draw(st.sampled_from("ABCDE")): series}
    scenario = outcome(lambda: scenarios.from_series(t, **{kind: series}))
    if isinstance(scenario, KdsError):
        return
    r = outcome(lambda: VKDS.simulate(scenario, method="exact", dynamics="linear"))
    if not isinstance(r, KdsError):
        assert_finite("states", r.states)
        assert r.t[-1] == pytest.approx(scenario.duration)


# ---- ride -------------------------------------------------------------------------------------


RIDE_OPTIONS = {
    "road_class": st.sampled_from(["A", "C", "H", "rough", "smooth"]),
    "speed_kmh": log_uniform(1.0, 300.0),
    "weighting": st.sampled_from([None, "Wk", "wd", "none"]),
    "seeds": st.one_of(st.integers(2, 4), st.lists(st.integers(0, 9), min_size=2, max_size=3)),
    "duration": log_uniform(0.2, 1.0),
    "dt": st.one_of(st.just(ride.DEFAULT_DT), log_uniform(5e-4, 0.01)),
    "warmup": st.sampled_from([0.0, 0.1]),
    "point": st.one_of(st.none(), st.tuples(st.floats(-2.0, 2.0), st.floats(-1.0, 1.0))),
    "confidence": st.sampled_from([0.5, 0.95]),
}


@settings(BUDGET, max_examples=60)
@given(
    suspension=st.sampled_from(["kds", "conventional"]),
    method=st.sampled_from(["spectral", "time", "time", "fft"]),
    options=with_one_hostile(RIDE_OPTIONS),
)
def test_ride_values_are_finite_or_refused(suspension, method, options):
    vehicle = VEHICLES[suspension]
    r = outcome(lambda: ride.rms_acceleration(vehicle, method=method, threads=1, **options))
    if isinstance(r, KdsError):
        return
    assert math.isfinite(r.value) and r.value >= 0
    assert r.ci_low <= r.value <= r.ci_high
    assert_finite("per_seed", r.per_seed)
    if r.method == "time":
        assert r.n_seeds == r.per_seed.size >= 2
        assert r.ci_high > r.ci_low  # distinct seeds: a real spread
    assert isinstance(r.comfort, str) and r.comfort


@BUDGET
@given(
    f=st.one_of(
        st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=1, max_size=5),
        st.floats(allow_nan=True, allow_infinity=True),
        st.sampled_from([np.ones((2, 2)), [], "1", [1e-300], [1e300]]),
    ),
    weighting=st.sampled_from([None, "Wk", "Wd"]),
    speed=positive_or_hostile(1.0, 300.0),
)
def test_psd_and_weighting_are_finite_or_refused(f, weighting, speed):
    psd = outcome(lambda: ride.acceleration_psd(VKDS, "C", speed, f, weighting))
    if not isinstance(psd, KdsError):
        assert psd.shape == (np.size(f),)
        assert_finite("psd", psd)
        assert np.all(psd >= 0)
    if weighting is not None:
        w = outcome(lambda: ride.weighting(weighting, f))
        if not isinstance(w, KdsError):
            assert w.shape == np.shape(f)
            assert_finite("weighting", w)


@BUDGET
@given(value=st.one_of(st.floats(0.0, 10.0), HOSTILE))
def test_comfort_level_names_a_band_or_refuses(value):
    level = outcome(lambda: ride.comfort_level(value))
    if not isinstance(level, KdsError):
        assert level and "uncomfortable" in level
