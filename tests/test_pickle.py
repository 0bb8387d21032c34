"""Objects users send to other processes (multiprocessing, Dask, concurrent.futures) pickle,
deep-copy, and work on the other side: each is sent to a worker started with the *spawn* method
(a fresh interpreter that shares nothing with this one) and used there."""

from __future__ import annotations

import copy
import multiprocessing
import pickle
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
import pytest

import kds
from kds import _core, modal, road, scenarios
from kds.parameters import PARAMETERS, used_parameters
from kds.simulation import SimResult


@pytest.fixture(scope="module")
def spawn_pool() -> Iterator[ProcessPoolExecutor]:
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        yield pool


def _linear_a_sum(vehicle: kds.Vehicle) -> tuple[str, float]:
    return vehicle.suspension, float(vehicle.linearize().A.sum())


def _model_rhs(model: _core.Model) -> list[float]:
    x = model.equilibrium()
    x[0] = 0.01
    return list(model.rhs(x, np.zeros(5)))


def _echo(obj: Any) -> Any:
    return obj


@pytest.mark.parametrize("suspension", kds.SUSPENSIONS)
def test_vehicle_round_trips_and_works_in_a_spawned_worker(spawn_pool, suspension):
    v = kds.Vehicle.paper(suspension).replace(m_s=1600.0)
    for clone in (pickle.loads(pickle.dumps(v)), copy.deepcopy(v), copy.copy(v)):
        assert clone == v and clone.params["m_s"] == 1600.0
    got = spawn_pool.submit(_linear_a_sum, v).result(timeout=120)
    assert got == _linear_a_sum(v)


def test_core_model_pickles_with_exactly_its_parameters(spawn_pool):
    used = used_parameters("conventional")
    model = kds.Vehicle("conventional", **{n: PARAMETERS[n].paper_value for n in used}).core
    clone = pickle.loads(pickle.dumps(model))
    assert clone.suspension == model.suspension
    assert clone.parameters == model.parameters
    # The conventional model leaves the KDS parameters unset, and so does its copy.
    assert "P_0" not in clone.parameters
    assert spawn_pool.submit(_model_rhs, model).result(timeout=120) == _model_rhs(model)


def test_parameter_specs_pickle_to_the_same_entry(spawn_pool):
    spec = PARAMETERS["K_h_f"]
    clone = spawn_pool.submit(_echo, spec).result(timeout=120)
    assert (clone.name, clone.unit, clone.paper_value) == (spec.name, spec.unit, spec.paper_value)


def _run(vehicle: kds.Vehicle, scenario: scenarios.Scenario) -> float:
    return float(np.max(np.abs(vehicle.simulate(scenario, t_end=1.5)["roll"])))


def _peak_roll(result: SimResult) -> float:
    return float(np.max(np.abs(result["roll"])))


def _first_frequency(result: modal.ModalResult) -> float:
    return result.modes[0].frequency_hz


def _ride_value(road_: _core.Road, options: _core.MonteCarloOptions) -> float:
    model = kds.Vehicle.paper().core
    return float(_core.ride_monte_carlo(model, road_, [1, 2], options).sum())


@pytest.mark.parametrize("name", scenarios.MANOEUVRES)
def test_scenarios_travel_to_a_spawned_worker_and_drive_the_same_run(spawn_pool, name):
    scenario = getattr(scenarios, name)()
    v = kds.Vehicle.paper()
    assert spawn_pool.submit(_run, v, scenario).result(timeout=120) == _run(v, scenario)


def test_results_options_modes_and_roads_travel_to_a_spawned_worker(spawn_pool):
    v = kds.Vehicle.paper()
    result = v.simulate(scenarios.bump(), t_end=1.0)
    assert spawn_pool.submit(_peak_roll, result).result(timeout=120) == _peak_roll(result)
    options = _core.SimOptions(method="adaptive", t_end=1.0, rtol=1e-5)
    assert spawn_pool.submit(_echo, options).result(timeout=120) == options
    modes = v.modes("det")
    got = spawn_pool.submit(_first_frequency, modes).result(timeout=120)
    assert got == _first_frequency(modes)
    road_ = road.at_speed("C", 90.0)
    mc = _core.MonteCarloOptions(dt=0.002, duration=1.0, warmup=0.5)
    assert spawn_pool.submit(_ride_value, road_, mc).result(timeout=120) == _ride_value(road_, mc)
