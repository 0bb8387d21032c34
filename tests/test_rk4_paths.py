"""An explicit ``dt`` equal to the default step is the default run: the same options reach the
core (so the same path through it, the RK4 hot loop), and the same states come back, bit for
bit. (A run with ``dt`` given once took twice as long in a benchmark; this pins down that
nothing on the way distinguishes the two calls, without timing anything.)"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import kds
from kds import scenarios
from kds.simulation import default_dt, simulate_batch


@pytest.mark.parametrize("sample_dt", [None, 0.01])
@pytest.mark.parametrize("suspension", ["kds", "conventional"])
def test_an_explicit_default_step_is_the_default_run(
    suspension: str, sample_dt: float | None
) -> None:
    v = kds.Vehicle.paper(suspension)
    s = scenarios.fishhook(duration=2.0)
    implicit = v.simulate(s, sample_dt=sample_dt)
    step = default_dt(v, implicit.options.sample_dt)
    explicit = v.simulate(s, dt=step, sample_dt=sample_dt)
    assert implicit.options == explicit.options
    assert implicit.options.dt == step
    assert implicit.stats == explicit.stats
    assert implicit.stats["steps"] == round(2.0 / step)
    np.testing.assert_array_equal(implicit.t, explicit.t)
    np.testing.assert_array_equal(implicit.states, explicit.states)
    # A different step is a different run: the comparison above can fail.
    other = v.simulate(s, dt=step / 2, sample_dt=sample_dt)
    assert other.options != implicit.options
    assert not np.array_equal(other.states, implicit.states)


def test_a_batch_with_the_default_step_given_is_the_batch_without_it() -> None:
    v = kds.Vehicle.paper()
    pairs = [(v, scenarios.fishhook(duration=1.0)), (v.replace(P_0=30e5), scenarios.slalom())]
    implicit = simulate_batch(pairs, t_end=1.0, threads=1)
    explicit = simulate_batch(pairs, t_end=1.0, dt=default_dt(v), threads=1)
    for a, b in zip(implicit, explicit):
        assert a.options == b.options
        np.testing.assert_array_equal(a.states, b.states)
        # The batch's runs are the runs alone.
        alone = a.vehicle.simulate(a.scenario, t_end=1.0)
        np.testing.assert_array_equal(a.states, alone.states)


def test_the_options_travel_with_the_result() -> None:
    r = kds.Vehicle.paper().simulate(scenarios.fishhook(duration=0.5), method="exponential")
    assert r.options is not None
    assert r.options.method == "exponential"
    assert r.options.dt is None  # no step given: the error-controlled exponential method
    back = pickle.loads(pickle.dumps(r))
    assert back.options == r.options
