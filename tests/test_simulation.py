"""Time-domain simulation: integrator accuracy, physical invariants, bad input."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import kds
from kds import scenarios
from kds.simulation import SimulationWarning, pressure_sweep, simulate_batch


@pytest.fixture(scope="module")
def vkds() -> kds.Vehicle:
    return kds.Vehicle.paper()


@pytest.fixture(scope="module")
def vcs() -> kds.Vehicle:
    return kds.Vehicle.paper("conventional")


def pulse(t_end: float = 0.2, moment: float = 3000.0, road: float = 0.01) -> kds.scenarios.Scenario:
    """A roll-moment pulse plus a left-front road hump, sampled every 1 ms."""
    t = np.arange(0, t_end + 5e-4, 1e-3)
    s = np.sin(np.pi * t / t_end)
    return scenarios.from_series(t, roll_moment=moment * s, road={"A": road * s**2})


def kicked(vehicle: kds.Vehicle) -> np.ndarray:
    """Equilibrium with the front-left half-bar spinning: excites the 1.7 kHz modes too."""
    x0 = vehicle.equilibrium()
    x0[vehicle.state_names.index("beta_A_dot")] = 1.0
    return x0


# ---- accuracy against the exact discretization of the linear model --------------------------


def test_rk4_converges_with_order_four(vkds):
    scen = pulse(0.05)
    x0 = kicked(vkds)
    exact = vkds.simulate(scen, method="exact", dynamics="linear", dt=1e-3, x0=x0)
    errors = []
    for dt in (2.5e-5, 1.25e-5, 6.25e-6):
        r = vkds.simulate(scen, method="rk4", dynamics="linear", dt=dt, sample_dt=1e-3, x0=x0)
        errors.append(np.max(np.abs(r["P_ft"] - exact["P_ft"])))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 4) < 0.3), (orders, errors)


def test_adaptive_error_within_tolerance(vkds):
    """Global error below 100 × (atol + rtol |x|) per state, and proportional to the tolerance.

    The steps are bounded by stability (the 1.7 kHz modes), not accuracy, so the error is set
    by how the controller keeps those modes at its tolerance level (~45× on P_ft here).
    """
    scen = pulse(0.2)
    exact = vkds.simulate(scen, method="exact", dynamics="linear", dt=1e-3)
    errs = {}
    for rtol in (1e-5, 1e-8):
        r = vkds.simulate(scen, method="adaptive", dynamics="linear", rtol=rtol)
        atol = {
            "roll": 1e-2 * rtol,
            "deflection_A": 1e-2 * rtol,
            "P_ft": 1e5 * rtol,
            "q_ft": 1e-5 * rtol,
        }
        for name, a in atol.items():
            err = np.max(np.abs(r[name] - exact[name]))
            tol = a + rtol * np.max(np.abs(exact[name]))
            assert err < 100 * tol, (rtol, name, err, tol)
            errs[rtol, name] = err
    assert errs[1e-8, "P_ft"] < 1e-2 * errs[1e-5, "P_ft"]


def test_nonlinear_equals_linear_at_small_amplitude(vkds):
    """The nonlinear − linear difference is second order: it falls ~10× per 10× amplitude."""
    rel = []
    for g_frac in (0.05, 0.005):
        scen = scenarios.fishhook(amplitude=g_frac * scenarios.G, duration=3.0)
        nl = vkds.simulate(scen)
        lin = vkds.simulate(scen, method="exact", dynamics="linear")
        rel.append(np.max(np.abs(nl["roll"] - lin["roll"])) / np.max(np.abs(lin["roll"])))
    assert rel[1] < 1e-3
    assert 5 < rel[0] / rel[1] < 20, rel


# ---- energy ---------------------------------------------------------------------------------


def test_energy_balance_closes_along_a_run(vkds):
    """Input work = dissipation + ΔE + compressibility flux, to RK4 accuracy."""
    scen = scenarios.bump(t_start=0.1, speed_kmh=18.0, duration=1.5)
    residual = []
    for dt in (2e-4, 1e-4):
        r = vkds.simulate(scen, dt=dt, energy=True)
        scale = np.max(np.abs(r["work_input"]))
        assert scale > 1.0  # the bump does real work (J)
        residual.append(np.max(np.abs(r["energy_residual"])) / scale)
    assert residual[1] < 1e-7, residual


def test_lossless_vkds_conserves_energy_up_to_the_compressibility_flux(vkds):
    lossless = vkds.replace(c_sf=0.0, c_sr=0.0, R_v=0.0, mu=0.0, K_v=0.0, H=1e30)
    scen = scenarios.warp(duration=1.0)
    r = lossless.simulate(scen, dt=5e-5, energy=True)
    stored, w_in, w_c = r["energy_stored"], r["work_input"], r["work_compressibility"]
    scale = np.max(np.abs(w_in))
    # Only the H = 1e30 leak is left: ~1e-19 J.
    assert np.max(np.abs(r["work_dissipated"])) < 1e-15 * scale
    balance = stored - stored[0] - w_in + w_c
    assert np.max(np.abs(balance)) < 1e-8 * scale
    # The flux is the (known, tiny) price of incompressible lines: far below the stored energy.
    assert np.max(np.abs(w_c)) < 1e-3 * np.max(np.abs(stored - stored[0]))


# ---- symmetry and physics -------------------------------------------------------------------


@pytest.mark.parametrize("suspension", ["kds", "conventional"])
def test_symmetric_bump_gives_zero_roll(suspension):
    v = kds.Vehicle.paper(suspension)
    both = v.simulate(scenarios.bump(side="both", duration=3.0, speed_kmh=7.2))
    left = v.simulate(scenarios.bump(side="left", duration=3.0, speed_kmh=7.2))
    assert np.max(np.abs(both["bounce"])) > 1e-3
    assert np.max(np.abs(both["roll"])) < 1e-14
    assert np.max(np.abs(left["roll"])) > 1e-3


def test_tyre_force_and_load_ratio(vkds):
    r = vkds.simulate(scenarios.warp(duration=0.5))
    p = vkds.params
    np.testing.assert_allclose(r["tyre_force_A"], p["k_t"] * (r["z_g_A"] - r["z_A"]))
    static_front = p["m_s"] * scenarios.G * p["b"] / (p["a"] + p["b"]) / 2 + p["m_uf"] * scenarios.G
    np.testing.assert_allclose(r["tyre_load_ratio_A"] * static_front, r["tyre_force_A"])


def test_kds_rolls_less_than_vcs_in_the_fishhook(vkds, vcs):
    scen = scenarios.fishhook()
    roll_k = np.max(np.abs(vkds.simulate(scen)["roll"]))
    roll_c = np.max(np.abs(vcs.simulate(scen)["roll"]))
    assert roll_k < roll_c


def test_roll_moments_balance_quasi_statically(vkds):
    """Hold the fishhook plateau: spring + damper + bar moments carry m_s h a_y (tyres and
    wheel inertia excepted: the body's own roll equation)."""
    r = vkds.simulate(scenarios.fishhook(duration=5.0))
    k = np.searchsorted(r.t, 4.5)
    body = r["M_spring"][k] + r["M_damper"][k] + r["M_bar"][k] + r["M_x"][k]
    assert abs(body - 600.0 * r["roll_acc"][k]) < 1e-6 * abs(r["M_x"][k])
    # Through the nearly massless half-bars the cylinders' moment is the bars' moment.
    assert abs(r["M_h"][k] - r["M_bar"][k]) < 1e-3 * abs(r["M_bar"][k])


# ---- refusals and reports -------------------------------------------------------------------


def test_dt_over_the_stability_limit_is_refused(vkds):
    limit = kds.simulation.rk4_stability_limit(vkds)
    assert 2.5e-4 < limit.dt_max < 2.8e-4
    assert abs(limit.fastest_hz - 1700) < 20
    with pytest.raises(
        kds.IntegrationError, match=r"exceeds the RK4 stability limit 2\.6.*1\.70 kHz"
    ) as e:
        vkds.simulate(scenarios.fishhook(), dt=5e-4)
    assert e.value.dt == 5e-4
    # Just below the limit a run goes through.
    vkds.simulate(scenarios.fishhook(duration=0.5), dt=2.5e-4, sample_dt=5e-4)


def test_nan_input_is_refused(vkds):
    t = np.linspace(0, 1, 11)
    a = np.zeros(11)
    a[3] = np.nan
    with pytest.raises(kds.InvalidInputError, match="not finite"):
        scenarios.from_series(t, lateral_acceleration=a)
    values = np.zeros((11, 5))
    values[4, 2] = np.inf
    with pytest.raises(kds.InvalidInputError, match="z_gC"):
        kds._core.simulate_one(
            vkds.core, t, values, kds._core.SimOptions(t_end=1.0, dt=1e-4, max_steps=10**6)
        )


def test_emptied_chamber_is_reported(vkds):
    x0 = vkds.equilibrium()
    names = vkds.state_names
    beta = 0.05 / (2 * vkds.params["l_2"])  # front stroke 50 mm of the 51 mm that empty it
    x0[names.index("beta_A")], x0[names.index("beta_B")] = beta, -beta
    x0[names.index("beta_A_dot")] = 200.0
    scen = scenarios.from_series([0.0, 1.0], roll_moment=[0.0, 0.0])
    with pytest.raises(kds.IntegrationError, match="chamber|pressure") as e:
        vkds.simulate(scen, t_end=0.1, dt=1e-5, x0=x0)
    assert 0 < e.value.t < 0.1


def test_accumulator_below_precharge_is_warned(vkds):
    at_precharge = vkds.replace(P_0=vkds.params["P_p"])
    with pytest.warns(SimulationWarning, match="below its precharge"):
        r = at_precharge.simulate(scenarios.fishhook(duration=2.0))
    assert r.warnings and 1.0 <= r.warning_times[0] <= 2.0
    with warnings.catch_warnings():
        warnings.simplefilter("error", SimulationWarning)
        assert not vkds.simulate(scenarios.fishhook(duration=2.0)).warnings


def test_exact_needs_the_linear_model(vkds):
    with pytest.raises(kds.InvalidInputError, match="dynamics=.linear."):
        vkds.simulate(scenarios.fishhook(), method="exact")
    with pytest.raises(kds.InvalidInputError, match="method"):
        vkds.simulate(scenarios.fishhook(), method="euler")


def test_conventional_has_no_hydraulic_channels(vcs):
    r = vcs.simulate(scenarios.fishhook(duration=1.0))
    with pytest.raises(KeyError, match="no KDS circuits.*available: bounce"):
        r["P_ft"]
    assert "roll" in r and "M_bar" in r


def test_from_series_validation(vkds):
    with pytest.raises(kds.InvalidInputError, match="increase"):
        scenarios.from_series([0, 1, 1, 2], lateral_acceleration=[0, 1, 1, 0])
    with pytest.raises(kds.InvalidInputError, match="at least 2"):
        scenarios.from_series([0], lateral_acceleration=[0])
    with pytest.raises(kds.InvalidInputError, match="samples"):
        scenarios.from_series([0, 1, 2], lateral_acceleration=[0, 1])
    with pytest.raises(kds.InvalidInputError, match="road wheels"):
        scenarios.from_series([0, 1], road={"E": [0, 1]})
    with pytest.raises(kds.InvalidInputError, match="needs"):
        scenarios.from_series([0, 1])
    with pytest.raises(kds.InvalidInputError, match="start"):
        scenarios.from_series([0.5, 1], lateral_acceleration=[0, 1])
    short = scenarios.from_series([0, 1], lateral_acceleration=[0, 1])
    with pytest.raises(kds.InvalidInputError, match="ends at 1"):
        vkds.simulate(short, t_end=2.0)
    # A valid series reproduces the equivalent built-in scenario exactly.
    fh = scenarios.fishhook(duration=3.0)
    t = np.linspace(0, 3, 3001)
    mine = scenarios.from_series(t, lateral_acceleration=fh.lateral_acceleration(t))
    np.testing.assert_allclose(vkds.simulate(mine)["roll"], vkds.simulate(fh)["roll"], atol=1e-12)


# ---- batch, sweep, frame --------------------------------------------------------------------


def test_batch_equals_serial_and_sweep_orders_pressures(vkds, vcs):
    scen = scenarios.slalom(duration=3.0)
    batch = simulate_batch([(vkds, scen), (vcs, scen)])
    for one, vehicle in zip(batch, (vkds, vcs)):
        # One shared dt: the smallest default (the VKDS's 1e-4 s).
        np.testing.assert_array_equal(one["roll"], vehicle.simulate(scen, dt=1e-4)["roll"])
    with pytest.warns(SimulationWarning, match="accumulator"):  # at P_0 = P_p = 20 bar
        sweep = pressure_sweep(vkds, scenarios.fishhook(duration=3.0))
    assert list(sweep) == [20e5, 30e5, 40e5]
    peaks = [np.max(np.abs(r["roll"])) for r in sweep.values()]
    assert peaks[0] > peaks[1] > peaks[2]  # a higher oil pressure rolls less


def test_to_frame(vkds):
    r = vkds.simulate(scenarios.warp(duration=0.2))
    df = r.to_frame()
    assert df.index.name == "t" and len(df) == r.t.size == 201
    np.testing.assert_array_equal(df["roll"].to_numpy(), r["roll"])
    assert {"warp_moment", "M_h", "P_a1", "tyre_load_ratio_D", "q_ft"} <= set(df.columns)


@settings(max_examples=8, deadline=None)
@given(st.floats(-3, 3), st.floats(-3, 3))
def test_linear_runs_superpose(a, b):
    """The linear model is linear: u = a u1 + b u2 gives a x1 + b x2 (deviations)."""
    v = kds.Vehicle.paper()
    t = np.arange(0, 0.1001, 1e-3)
    m1, z2 = 1000 * np.sin(20 * t), 0.01 * np.sin(30 * t) ** 2

    def run(m, z):
        scenario = scenarios.from_series(t, roll_moment=m, road={"B": z})
        return v.simulate(scenario, method="exact", dynamics="linear")["roll"]

    np.testing.assert_allclose(
        run(a * m1, b * z2), a * run(m1, 0 * t) + b * run(0 * t, z2), atol=1e-12
    )


def test_time_plots_build_headless(vkds, vcs):
    import matplotlib

    matplotlib.use("Agg")
    from kds.plots import time as tplots

    short = scenarios.bump(duration=1.5, t_start=0.2, speed_kmh=18.0)
    runs = simulate_batch([(vcs, short), (vkds, short)])
    figs = [
        tplots.lateral_acceleration_inputs(),
        tplots.roll_comparison(runs, "bump"),
        tplots.pressure_sweep_roll({40e5: runs[1]}),
        tplots.warp_response(runs),
        tplots.bump_inputs(runs[0]),
        tplots.tyre_forces(runs, ratio=True),
    ]
    assert all(len(f.axes) >= 1 for f in figs)
    assert len(figs[-1].axes) == 4 and len(figs[-1].axes[0].lines) == 2


# ---- the typed boundary: pickling, threads, constants from the core -------------------------


def _all_scenarios() -> list[kds.scenarios.Scenario]:
    t = np.linspace(0, 1, 11)
    return [
        scenarios.fishhook(duration=2.0),
        scenarios.slalom(duration=2.0),
        scenarios.warp(duration=1.0),
        scenarios.bump(side="both", duration=2.0),
        scenarios.from_series(t, lateral_acceleration=np.sin(t), road={"C": 0.01 * t}),
        scenarios.from_series(t, roll_moment=100 * t, name="measured"),
    ]


def test_scenarios_pickle_and_rebuild_the_same_inputs(vkds):
    import pickle

    for s in _all_scenarios():
        back = pickle.loads(pickle.dumps(s))
        assert back == s and str(back) == str(s)
        for a, b in zip(back.inputs(vkds), s.inputs(vkds)):
            np.testing.assert_array_equal(a, b)
        t = np.linspace(0, s.duration, 50)
        np.testing.assert_array_equal(back.lateral_acceleration(t), s.lateral_acceleration(t))


def test_results_and_core_objects_pickle(vkds):
    import pickle

    r = vkds.simulate(scenarios.fishhook(duration=0.5), energy=True)
    back = pickle.loads(pickle.dumps(r))
    assert back.channels == r.channels
    for name in ("roll", "M_h", "energy_residual", "q_ft"):
        np.testing.assert_array_equal(back[name], r[name])
    assert back.stats == r.stats and back.stability == r.stability
    assert back.warnings == r.warnings
    options = kds._core.SimOptions(method="adaptive", t_end=2.0, rtol=1e-8, atol=[1e-9])
    assert pickle.loads(pickle.dumps(options)) == options
    limit = kds.simulation.rk4_stability_limit(vkds)
    assert pickle.loads(pickle.dumps(limit)) == limit
    assert limit.eigenvalue.real <= 0 and isinstance(limit.eigenvalue, complex)
    trajectory = pickle.loads(pickle.dumps(r.trajectory))
    np.testing.assert_array_equal(trajectory.states, r.states)
    assert trajectory.channel_names == r.channels


def test_batches_give_the_same_runs_on_one_and_two_threads(vkds, vcs):
    scen = scenarios.bump(duration=0.5, t_start=0.1, speed_kmh=18.0)
    pairs = [(vkds, scen), (vcs, scen), (vkds.replace(P_0=30e5), scen)]
    one = simulate_batch(pairs, threads=1)
    two = simulate_batch(pairs, threads=2)
    for a, b in zip(one, two):
        np.testing.assert_array_equal(a.states, b.states)
    sweep1 = pressure_sweep(vkds, scen, (30e5, 40e5), threads=1)
    sweep2 = pressure_sweep(vkds, scen, (30e5, 40e5), threads=2)
    for p in sweep1:
        np.testing.assert_array_equal(sweep1[p]["roll"], sweep2[p]["roll"])
    with pytest.raises(kds.InvalidInputError, match="threads"):
        simulate_batch(pairs, threads=0)


def test_options_are_checked_by_the_core_naming_the_option():
    core = kds._core
    for kwargs, what in (
        ({"method": "euler"}, "method"),
        ({"dynamics": "stiff"}, "dynamics"),
        ({"sample_dt": 0.0}, "sample_dt"),
        ({"dt": -1.0}, "dt"),
        ({"rtol": float("nan")}, "rtol"),
        ({"atol": [-1.0]}, "atol"),
        ({"max_steps": 0}, "max_steps"),
        ({"method": "exact"}, "method"),
        ({"dynamics": "linear", "energy": True}, "energy"),
    ):
        with pytest.raises(kds.InvalidInputError) as e:
            core.SimOptions(**kwargs)
        assert e.value.what == what, (kwargs, e.value)


def test_constants_come_from_the_core(vkds, vcs):
    core = kds._core
    assert (
        kds.simulation.METHODS == tuple(core.METHODS) == ("rk4", "adaptive", "exact", "exponential")
    )
    assert kds.simulation.DYNAMICS == tuple(core.DYNAMICS)
    assert kds.simulation.SAMPLE_DT == core.DEFAULT_SAMPLE_DT
    assert scenarios.G == core.GRAVITY
    assert kds.simulation.default_dt(vkds) == core.default_dt(vkds.core) == 1e-4
    assert core.default_dt(vkds.core) in core.RK4_STEPS
    r = vcs.simulate(scenarios.fishhook(duration=0.2))
    assert r.channels == core.channel_names("conventional")
    assert r.trajectory.channel_names == r.channels
    assert set(core.channel_names("conventional")) < set(core.channel_names("kds"))


def test_a_trajectory_rebuilt_from_inconsistent_parts_is_refused(vkds):
    r = vkds.simulate(scenarios.fishhook(duration=0.2), energy=True)
    model, parts = r.trajectory.__reduce__()[1][0], list(r.trajectory.__reduce__()[1][1:])
    states = parts[1]
    parts[1] = states[:-1]  # one sample short
    with pytest.raises(kds.InvalidInputError, match="states"):
        kds._core.Trajectory(model, *parts)
    parts[1] = states
    stored, w_in, w_diss, w_comp = parts[4]
    parts[4] = (stored[:-1], w_in, w_diss, w_comp)
    with pytest.raises(kds.InvalidInputError, match="energy"):
        kds._core.Trajectory(model, *parts)


def _pulse(rng: np.random.Generator) -> scenarios.Scenario:
    """A short road pulse under one wheel at a random time: narrower than any step the
    adaptive method would take from rest."""
    start, width = rng.uniform(0.2, 1.5), rng.uniform(0.005, 0.05)
    wheel = "ABCD"[int(rng.integers(4))]
    height = rng.uniform(0.01, 0.05)
    t = [0.0, start, start + width / 2, start + width, 2.0]
    return scenarios.from_series(t, road={wheel: [0.0, 0.0, height, 0.0, 0.0]})


_ADAPTIVE_CASES = {
    "fishhook": scenarios.fishhook(),
    "slalom": scenarios.slalom(),
    "warp": scenarios.warp(duration=3.0),
    "bump": scenarios.bump(side="left"),
    "bump at 72 km/h": scenarios.bump(speed_kmh=72.0, duration=3.0),
    "5 Hz slalom from 2 s": scenarios.slalom(frequency=5.0, t_start=2.0, duration=4.0),
    **{f"pulse {k}": _pulse(np.random.default_rng(k)) for k in range(3)},
}


@pytest.mark.parametrize("suspension", ["conventional", "kds"])
@pytest.mark.parametrize("case", list(_ADAPTIVE_CASES))
def test_adaptive_steps_see_the_input_and_give_the_rk4_answer(suspension, case):
    """From rest the error estimate is zero: unchecked, the step grew over pulses and kinks
    and returned no response at all (a 57 mm bump deflection came out as 0)."""
    v = kds.Vehicle.paper(suspension)
    scenario = _ADAPTIVE_CASES[case]
    adaptive = v.simulate(scenario, method="adaptive")
    fixed = v.simulate(scenario, method="rk4", dt=1e-5)  # the reference, 10× finer than default
    deflections = [f"deflection_{s}" for s in "ABCD"]
    scale = {
        "deflection": max(np.max(np.abs(fixed[c])) for c in deflections),
        "roll": np.max(np.abs(fixed["roll"])),
        "bounce": np.max(np.abs(fixed["bounce"])),
    }
    assert scale["deflection"] > 1e-4  # the input moved the wheels
    for channel in (*deflections, "roll", "bounce"):
        # Sample by sample, to 1e-4 of the response's size (it agrees to ~1e-7 where the
        # step sees the input; a step that jumps a pulse misses it by 100 %).
        atol = 1e-4 * scale[channel.split("_")[0]] + 1e-12
        np.testing.assert_allclose(adaptive[channel], fixed[channel], atol=atol, err_msg=channel)


def test_max_step_bounds_the_adaptive_step_and_is_validated(vcs):
    free = vcs.simulate(scenarios.fishhook(), method="adaptive")
    bounded = vcs.simulate(scenarios.fishhook(), method="adaptive", max_step=2e-3)
    assert free.stats["dt_max"] > 2e-3 >= bounded.stats["dt_max"]
    np.testing.assert_allclose(bounded["roll"], free["roll"], atol=1e-6 * np.ptp(free["roll"]))
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(kds.InvalidInputError) as info:
            vcs.simulate(scenarios.fishhook(), method="adaptive", max_step=bad)
        assert info.value.what == "max_step"
    import pickle

    options = kds._core.SimOptions(method="adaptive", max_step=1e-3)
    assert pickle.loads(pickle.dumps(options)).max_step == 1e-3


def test_every_builtin_scenario_has_a_constructor_and_an_input_builder(vkds):
    for name in scenarios.MANOEUVRES:
        scenario = getattr(scenarios, name)()
        assert scenario.name == name
        t, u = scenario.inputs(vkds)
        assert u.shape == (t.size, 5)
