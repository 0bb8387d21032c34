"""Multi-objective design: the Pareto set is non-dominated, re-evaluates to its stored values,
finds a known front, resumes from its store; objectives and constraints are checked."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import minimize_scalar

import kds
from kds.design import non_dominated, optimize, optimize_toml, parse_constraint, parse_objective
from kds.errors import InvalidInputError

pytest.importorskip("pymoo")

FREE_RV = {"R_v": (1e8, 1e11, "log")}
KNOWN = ["max modes.roll.zeta", "min R_v"]


def roll_zeta(r_v: float) -> float:
    return float(
        kds.Vehicle.paper().replace(R_v=r_v).modes("eig").by_label("roll")[0].damping_ratio
    )


def test_non_dominated_matches_brute_force() -> None:
    rng = np.random.default_rng(0)
    points = rng.random((200, 3))
    keep = non_dominated(points)
    for i, p in enumerate(points):
        dominated = any(np.all(q <= p) and np.any(q < p) for q in points)
        assert keep[i] == (not dominated)


@pytest.fixture(scope="module")
def known_front() -> kds.design.DesignResult:
    # Two objectives of one parameter: the roll damping ratio has one maximum in R_v, so the
    # front is R_v from its lower bound up to that maximum, and nothing beyond it.
    return optimize(kds.Vehicle.paper(), FREE_RV, KNOWN, population=16, generations=10, seed=2)


def test_finds_the_known_front(known_front: kds.design.DesignResult) -> None:
    best = minimize_scalar(
        lambda u: -roll_zeta(10**u), bounds=(8, 11), method="bounded", options={"xatol": 1e-4}
    )
    r_star = 10**best.x
    front = known_front.pareto["R_v"].to_numpy()
    assert np.all(front <= r_star * 1.02)
    assert front.min() < 1.2e8  # reaches the lower bound
    assert front.max() > r_star / 1.1  # and the maximum of ζ
    assert known_front.pareto["modes.roll.zeta"].max() == pytest.approx(-best.fun, rel=2e-3)
    # Covers the front, not one corner of it: a point in every decade of R_v up to R*.
    decades = set(np.floor(np.log10(front)).astype(int))
    assert decades >= set(range(8, int(math.log10(r_star)) + 1))


def test_pareto_set_is_non_dominated_among_all_evaluations(
    known_front: kds.design.DesignResult,
) -> None:
    ev = known_front.evaluations
    every = np.column_stack([-ev["modes.roll.zeta"], ev["R_v"]])
    for _, row in known_front.pareto.iterrows():
        p = np.array([-row["modes.roll.zeta"], row["R_v"]])
        assert not np.any(np.all(every <= p, axis=1) & np.any(every < p, axis=1))
    assert len(ev) == 16 * 10


def test_pareto_points_re_evaluate_to_their_stored_objectives(
    known_front: kds.design.DesignResult,
) -> None:
    for _, row in known_front.pareto.head(5).iterrows():
        vehicle = known_front.vehicle_of(row)
        assert roll_zeta(vehicle.R_v) == row["modes.roll.zeta"]  # bit for bit


def test_fishhook_and_ride_objectives_re_evaluate_bit_for_bit() -> None:
    analyses = [
        {"kind": "manoeuvre", "scenario": "fishhook", "params": {"duration": 2.0}},
        {
            "kind": "ride",
            "method": "spectral",
            "road_class": "C",
            "speed_kmh": 90,
            "weighting": "Wk",
        },
        {
            "kind": "ride",
            "name": "side",
            "method": "spectral",
            "road_class": "C",
            "speed_kmh": 90,
            "weighting": "Wk",
            "point": [0.0, 0.6],
        },
    ]
    r = optimize(
        kds.Vehicle.paper(),
        {"P_0": (25e5, 60e5), "K_h_f": (10e3, 30e3)},
        ["min fishhook.peak_roll_deg", "min ride.C.90.rms_Wk"],
        ["no warning"],
        population=6,
        generations=2,
        analyses=analyses,
    )
    assert len(r.evaluations) == 12 and not r.pareto.empty
    for _, row in r.pareto.iterrows():
        v = r.vehicle_of(row)
        run = kds.simulation.simulate_batch(
            [(v, kds.scenarios.fishhook(duration=2.0))], dt=kds.simulation.default_dt(v)
        )[0]
        assert math.degrees(float(np.max(np.abs(run["roll"])))) == row["fishhook.peak_roll_deg"]
        spectral = kds.ride.rms_acceleration(v, "C", 90.0, "Wk").value
        assert spectral == row["ride.C.90.rms_Wk"]
        side = kds.ride.rms_acceleration(v, "C", 90.0, "Wk", point=(0.0, 0.6)).value
        assert side == row["side.C.90.rms_Wk"] and side != spectral


def test_a_ride_point_is_checked() -> None:
    from kds.study import Study

    doc = {
        "analysis": [{"kind": "ride", "road_class": "C", "speed_kmh": 90, "point": [0.0]}],
    }
    with pytest.raises(InvalidInputError, match="point"):
        Study.from_dict(doc)
    doc["analysis"][0]["point"] = [0.0, "side"]  # type: ignore[index]
    with pytest.raises(InvalidInputError, match="point"):
        Study.from_dict(doc)


def test_constraints_are_honoured_and_the_preset_is_placed() -> None:
    r = optimize(
        kds.Vehicle.paper(),
        FREE_RV,
        KNOWN,
        ["modes.roll.f_hz <= 1.0 * preset"],
        population=8,
        generations=4,
    )
    preset_f = r.preset["modes.roll.f_hz"]
    assert np.all(r.pareto["modes.roll.f_hz"] <= preset_f * (1 + 1e-12))
    infeasible = r.evaluations[~r.evaluations["feasible"]]
    assert np.all(infeasible["modes.roll.f_hz"] > preset_f)
    assert r.preset["margin: modes.roll.f_hz <= 1.0 * preset"] == 0.0
    assert isinstance(bool(r.preset["dominated"]), bool)


def test_single_objective_uses_differential_evolution() -> None:
    r = optimize(
        kds.Vehicle.paper(), FREE_RV, ["max modes.roll.zeta"], population=8, generations=6, seed=1
    )
    assert r.algorithm == "de"
    best = r.best_compromise()
    assert best["modes.roll.zeta"] == r.evaluations["modes.roll.zeta"].max()
    assert best["modes.roll.zeta"] > roll_zeta(1.71e9)


def test_resumes_from_its_store(tmp_path: Path) -> None:
    first = optimize(
        kds.Vehicle.paper(), FREE_RV, KNOWN, population=6, generations=3, store=tmp_path / "runs"
    )
    parts = sorted((tmp_path / "runs").glob("*/parts/*.parquet"))
    stamps = [p.stat().st_mtime_ns for p in parts]
    second = optimize(
        kds.Vehicle.paper(), FREE_RV, KNOWN, population=6, generations=3, store=tmp_path / "runs"
    )
    assert [p.stat().st_mtime_ns for p in parts] == stamps  # nothing recomputed
    pd.testing.assert_frame_equal(first.evaluations, second.evaluations)
    assert (tmp_path / "runs" / "preset" / "study.json").exists()


def test_save_exports_the_best_compromise(
    tmp_path: Path, known_front: kds.design.DesignResult
) -> None:
    paths = known_front.save(tmp_path)
    assert {p.name for p in paths} == {
        "pareto.csv",
        "evaluations.csv",
        "pareto.png",
        "best.toml",
        "summary.json",
    }
    assert kds.Vehicle.from_toml(tmp_path / "best.toml") == known_front.best_vehicle()


def test_parses_objectives_and_constraints() -> None:
    assert parse_objective("max modes.roll.zeta").sense == -1
    assert parse_objective("fishhook.peak_roll_deg").sense == 1
    c = parse_constraint("P_0 >= 1.1 * P_p")
    assert c.margin({"P_0": 33e5, "P_p": 20e5}, {}) == pytest.approx(0.5)
    assert c.margin({"P_0": 20e5, "P_p": 20e5}, {}) < 0
    c = parse_constraint("ride.C.90.rms_Wk <= 0.9 * preset")
    assert c.margin({"ride.C.90.rms_Wk": 0.9}, {"ride.C.90.rms_Wk": 1.0}) == pytest.approx(0.0)
    assert parse_constraint("no warning").margin({"status": "warning"}, {}) < 0
    for bad in ("P_0 > 3", "preset <= P_0", "P_0 <= 1 * 2 * P_p", "", 3):
        with pytest.raises(InvalidInputError):
            parse_constraint(bad)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"objectives": ["min fishhook.peak_rol_deg"]}, "neither a metric"),
        ({"objectives": ["min R_v"]}, "need a metric"),
        ({"objectives": KNOWN, "algorithm": "de"}, "optimizes one objective"),
        ({"objectives": KNOWN, "free": {"eta_f": (0.3, 0.5)}}, "not a parameter of the kds"),
        ({"objectives": KNOWN, "free": {"R_v": (2e9, 1e9)}}, "low < high"),
        ({"objectives": KNOWN, "population": 2}, "population"),
        ({"objectives": ["min ride.C.fast.rms_Wk"]}, "speed is not a number"),
    ],
)
def test_refuses_bad_searches(kwargs: dict[str, object], message: str) -> None:
    args: dict[str, object] = {"free": FREE_RV, "population": 4, "generations": 1, **kwargs}
    with pytest.raises(InvalidInputError, match=message):
        optimize(kds.Vehicle.paper(), **args)  # type: ignore[arg-type]


SPEC = """
[study]
name = "tiny-design"
seed = 3
vehicle = "kds"
[factors]
R_v = { bounds = [1e8, 1e11], scale = "log" }
[[analysis]]
kind = "modes"
[optimize]
objectives = ["max modes.roll.zeta", "min R_v"]
population = 6
generations = 2
"""


def test_optimize_toml_and_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from kds.cli import main

    spec = tmp_path / "design.toml"
    spec.write_text(SPEC)
    r = optimize_toml(spec)
    assert len(r.evaluations) == 12
    assert main(["optimize", str(spec), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    assert (tmp_path / "out" / "pareto.csv").exists()
    assert "Pareto set" in capsys.readouterr().out
    spec.write_text(SPEC.replace("population = 6", "populations = 6"))
    assert main(["optimize", str(spec), "--out", str(tmp_path / "out2")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("kds: error: ") and "optimize.populations" in err
