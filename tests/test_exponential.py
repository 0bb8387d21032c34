"""The exponential integrator (``method="exponential"``, ETDRK4 about equilibrium): the RK4
answer at mechanical steps, every input sample seen, refused where it does not apply."""

from __future__ import annotations

import numpy as np
import pytest

import kds
from kds import scenarios
from kds.simulation import SimulationWarning

CASES = {
    "fishhook": scenarios.fishhook(),
    "slalom": scenarios.slalom(),
    "warp": scenarios.warp(duration=3.0),
    "bump": scenarios.bump(side="left"),
}
CHANNELS = ("roll", "bounce", "pitch", "deflection_A", "deflection_D")


@pytest.mark.parametrize("suspension", ["conventional", "kds"])
@pytest.mark.parametrize("case", list(CASES))
def test_gives_the_rk4_answer_at_its_default_step(suspension: str, case: str) -> None:
    """Sample by sample, on the body and wheel channels, to 1e-6 of each channel's range (the
    fishhook's peak roll agrees to ~1e-8; RK4 at 1e-4 s is good to ~1e-13 there)."""
    v = kds.Vehicle.paper(suspension)
    scenario = CASES[case]
    exp = v.simulate(scenario, method="exponential")
    rk4 = v.simulate(scenario, method="rk4")
    if suspension == "kds":
        # Not held to RK4's 2.6e-4 s stability limit (a 1 ms input series still ends a step
        # at every sample).
        assert exp.stats["steps"] * 10 <= rk4.stats["steps"]
    assert np.ptp(rk4["deflection_A"]) > 1e-4  # the input moved the wheel
    for channel in CHANNELS:
        # Some stay zero by symmetry (the fishhook's bounce): those to 1e-12 m or rad.
        atol = 1e-6 * np.ptp(rk4[channel]) + 1e-12
        np.testing.assert_allclose(exp[channel], rk4[channel], atol=atol, err_msg=channel)


def test_no_step_crosses_an_input_sample() -> None:
    """A 20 ms bump in 8 s, and a step asked to be the whole run: every sample of the road
    ends a step, so the bump is ridden over, not jumped (SciPy's LSODA returns 0 here)."""
    v = kds.Vehicle.paper()
    t = np.array([0.0, 4.0, 4.01, 4.02, 8.0])
    scenario = scenarios.from_series(t, road={"A": [0.0, 0.0, 0.02, 0.0, 0.0]})
    rk4 = v.simulate(scenario, method="rk4", sample_dt=0.5)
    response = np.max(np.abs(rk4["deflection_A"]))
    assert response > 1e-4
    # 4 s steps are far too long to be accurate, but they see the bump; 10 ms steps are.
    for dt, steps, tolerance in ((8.0, 4, 0.3), (0.01, 800, 1e-4)):
        exp = v.simulate(scenario, method="exponential", dt=dt, sample_dt=0.5)
        assert exp.stats["steps"] == steps
        error = np.max(np.abs(exp["deflection_A"] - rk4["deflection_A"]))
        assert error < tolerance * response, (dt, error, response)


def test_error_control_from_rest_rides_over_a_late_bump() -> None:
    """Without ``dt`` the step is error-controlled: from rest the estimate is zero and the
    step grows, yet every sample of the road still ends a step (SciPy's LSODA trap)."""
    v = kds.Vehicle.paper()
    t = np.array([0.0, 4.0, 4.01, 4.02, 8.0])
    scenario = scenarios.from_series(t, road={"A": [0.0, 0.0, 0.02, 0.0, 0.0]})
    rk4 = v.simulate(scenario, method="rk4", dt=2.5e-5, sample_dt=0.01)
    exp = v.simulate(scenario, method="exponential", sample_dt=0.01)
    assert exp.options is not None and exp.options.dt is None
    response = np.max(np.abs(rk4["deflection_A"]))
    assert response > 1e-4
    error = np.max(np.abs(exp["deflection_A"] - rk4["deflection_A"]))
    assert error < 1e-5 * response, (error, response, exp.stats)
    # Long steps on the quiet stretches, short ones where the bump rings.
    assert exp.stats["dt_max"] >= 0.25 and exp.stats["dt_min"] <= 0.01, exp.stats


def test_a_tighter_tolerance_takes_more_steps_and_lands_closer() -> None:
    v = kds.Vehicle.paper()
    scenario = scenarios.fishhook()
    rk4 = v.simulate(scenario, method="rk4", dt=2.5e-5)
    peak = np.max(np.abs(rk4["roll"]))
    errors, steps = [], []
    for rtol in (1e-3, 1e-4, 1e-6):
        exp = v.simulate(scenario, method="exponential", rtol=rtol)
        errors.append(np.max(np.abs(exp["roll"] - rk4["roll"])) / peak)
        steps.append(exp.stats["steps"])
    assert steps == sorted(steps) and steps[0] < steps[-1], steps
    assert errors[-1] < 1e-6 and errors[-1] < errors[0], errors


def test_a_finely_sampled_input_is_not_refused_for_a_long_step() -> None:
    """RK4 refuses an input sampled over 100 times finer than its step (it would read only
    every 100th sample); the exponential method ends a step at each sample, so it uses them."""
    v = kds.Vehicle.paper()
    slalom = scenarios.slalom(duration=2.0)  # sampled every 1 ms
    r = v.simulate(slalom, method="exponential", dt=0.5, sample_dt=0.01)
    assert r.stats["steps"] == 2000
    assert r.stats["dt_max"] <= 1e-3 * (1 + 1e-9)


def test_dense_output_matches_the_steps_it_interpolates() -> None:
    """Samples inside a step (dense output, order 3) against the same run sampled at step
    ends only: equal where they coincide, and close to a fine run in between. Equal to
    rounding, not bit for bit: the 1 ms run composes its step's φ-functions from those of the
    1 ms spacing, the 10 ms run evaluates them at 10 ms (they agree to ~2e-14, and the states
    after 800 steps to ~2e-12 of the roll)."""
    v = kds.Vehicle.paper()
    s = scenarios.fishhook()
    coarse = v.simulate(s, method="exponential", dt=0.01, sample_dt=0.01)
    dense = v.simulate(s, method="exponential", dt=0.01, sample_dt=0.001)
    peak = np.max(np.abs(coarse["roll"]))
    np.testing.assert_allclose(dense["roll"][::10], coarse["roll"], rtol=0, atol=1e-11 * peak)
    fine = v.simulate(s, method="exponential", dt=0.001, sample_dt=0.001)
    scale = np.max(np.abs(fine["roll"]))
    np.testing.assert_allclose(dense["roll"], fine["roll"], atol=1e-6 * scale)


def test_linear_dynamics_are_refused_with_the_method_to_use() -> None:
    v = kds.Vehicle.paper()
    with pytest.raises(kds.InvalidInputError, match="method='exact'"):
        v.simulate(scenarios.fishhook(), method="exponential", dynamics="linear")
    with pytest.raises(kds.InvalidInputError, match="max_steps"):
        v.simulate(scenarios.fishhook(), method="exponential", max_steps=0)
    with pytest.raises(kds.IntegrationError, match="max_steps = 10"):
        v.simulate(scenarios.fishhook(), method="exponential", max_steps=10)
    for method in ("exponential", "adaptive"):
        with pytest.raises(kds.InvalidInputError, match="max_step: must be >= 1e-14 s"):
            v.simulate(scenarios.fishhook(), method=method, max_step=1e-300)


def test_warns_below_precharge_like_the_other_methods() -> None:
    v = kds.Vehicle.paper().replace(P_0=kds.Vehicle.paper().params["P_p"])
    with pytest.warns(SimulationWarning, match="precharge"):
        r = v.simulate(scenarios.fishhook(), method="exponential")
    assert any("precharge" in w for w in r.warnings)
