"""The study engine: spec validation, sampling, seeds, the store, resume after a crash, Dask."""

from __future__ import annotations

import copy
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from kds import study
from kds.errors import InvalidInputError, InvalidParameterError
from kds.study.spec import Study, run_seed

# Small but real: two manoeuvre metrics sets, a Monte-Carlo ride and the modes, ~0.1 s a run.
SPEC: dict[str, Any] = {
    "study": {"name": "tiny", "seed": 7, "vehicle": "kds"},
    "factors": {"P_0": {"levels": [30e5, 40e5]}, "V_p": {"bounds": [0.4e-3, 0.8e-3]}},
    "sampling": {"method": "grid", "n": 3, "replicates": 2, "runs_per_task": 2},
    "analysis": [
        {
            "kind": "manoeuvre",
            "scenario": "bump",
            "params": {"speed_kmh": 36.0, "t_start": 0.2, "duration": 1.5},
        },
        {
            "kind": "ride",
            "road_class": ["C"],
            "speed_kmh": [60],
            "weighting": ["none", "Wk"],
            "duration_s": 1.0,
            "warmup_s": 0.3,
        },
        {"kind": "modes"},
    ],
}


def spec(**changes: Any) -> dict[str, Any]:
    doc = copy.deepcopy(SPEC)
    for path, value in changes.items():
        table, key = path.split("__")
        doc[table][key] = value
    return doc


def without_task(frame: pd.DataFrame) -> pd.DataFrame:
    return frame.drop(columns="task")


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> pd.DataFrame:
    """The tiny study run in this process, one task after the other."""
    s = Study.from_dict(SPEC)
    return s.run(tmp_path_factory.mktemp("ref") / "store", workers=1, progress=False)


# ---- the spec ----------------------------------------------------------------------------


def test_the_readme_example_spec_validates_and_cuts_into_tasks() -> None:
    s = Study.from_toml(Path(__file__).parents[1] / "examples" / "precharge.toml")
    assert (s.n_designs, s.replicates, s.n_runs) == (24, 20, 480)
    assert [a.name for a in s.analyses] == ["fishhook", "ride", "modes"]
    tasks = s.tasks()
    runs = [r for t in tasks for r in t.runs]
    assert runs == [(d, r) for d in range(24) for r in range(20)]  # each run once, in order
    assert len(tasks) > 1


@pytest.mark.parametrize(
    ("doc", "culprit"),
    [
        ({**SPEC, "extra": {}}, "study.extra"),
        (spec(study__colour="red"), "study.colour"),
        (spec(sampling__method="halton"), "sampling.method"),
        (spec(sampling__n=0), "sampling.n"),
        (spec(sampling__replicates=2.5), "sampling.replicates"),
        (spec(factors__x_s={"levels": [1.0]}), "factors.x_s"),
        (spec(factors__m_s={"levels": [1.0], "bounds": [1, 2]}), "factors.m_s"),
        (spec(factors__m_s={"bounds": [2000, 1000]}), "factors.m_s.bounds"),
        (spec(factors__m_s={"distribution": "normal", "mean": 1500}), "factors.m_s.spread"),
        (spec(factors__m_s={"distribution": "cauchy", "mean": 1, "spread": 1}), "distribution"),
        (spec(factors__m_s={"levels": [1500, 1500]}), "factors.m_s.levels"),
        ({**SPEC, "analysis": []}, "[[analysis]]"),
        ({**SPEC, "analysis": [{"kind": "crash"}]}, "analysis[0].kind"),
        ({**SPEC, "analysis": [{"kind": "ride", "road_class": "Z"}]}, "road_class"),
        ({**SPEC, "analysis": [{"kind": "manoeuvre", "scenario": "loop"}]}, "scenario"),
        (
            {**SPEC, "analysis": [{"kind": "manoeuvre", "scenario": "bump", "params": {"q": 1}}]},
            "analysis[0].params",
        ),
        ({**SPEC, "analysis": [{"kind": "modes"}, {"kind": "modes"}]}, "'modes'"),
        (spec(study__vehicle="no-such-file.toml"), "no-such-file.toml"),
    ],
)
def test_an_invalid_spec_is_refused_naming_the_key(doc: dict[str, Any], culprit: str) -> None:
    with pytest.raises((InvalidInputError, InvalidParameterError)) as info:
        Study.from_dict(doc)
    assert culprit in str(info.value)


def test_a_conventional_study_refuses_kds_only_factors() -> None:
    doc = spec(study__vehicle="conventional")
    with pytest.raises(InvalidInputError, match="P_0.*conventional"):
        Study.from_dict(doc)


def test_the_study_file_is_read_with_named_errors(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"[study\nname = 1")
    with pytest.raises(InvalidInputError, match="bad.toml: is not valid TOML"):
        Study.from_toml(bad)
    bad.write_bytes(b"\xff\xfe")
    with pytest.raises(InvalidInputError, match="not UTF-8"):
        Study.from_toml(bad)
    with pytest.raises(InvalidInputError, match="cannot read"):
        Study.from_toml(tmp_path / "missing.toml")


def test_a_vehicle_toml_is_read_relative_to_the_spec(tmp_path: Path) -> None:
    from kds import Vehicle

    Vehicle.paper().replace(m_s=1600.0).to_toml(tmp_path / "heavy.toml")
    (tmp_path / "s.toml").write_text(
        '[study]\nvehicle = "heavy.toml"\n[[analysis]]\nkind = "modes"\n'
    )
    s = Study.from_toml(tmp_path / "s.toml")
    assert s.vehicle.m_s == 1600.0
    # The vehicle is part of the spec by value: another vehicle, another hash.
    Vehicle.paper().replace(m_s=1700.0).to_toml(tmp_path / "heavy.toml")
    assert Study.from_toml(tmp_path / "s.toml").hash != s.hash


# ---- sampling ----------------------------------------------------------------------------


def test_grid_designs_are_the_full_factorial() -> None:
    d = Study.from_dict(SPEC).designs()
    assert len(d) == 6
    assert sorted(set(d["P_0"])) == [30e5, 40e5]
    np.testing.assert_allclose(sorted(set(d["V_p"])), [0.4e-3, 0.6e-3, 0.8e-3])


@pytest.mark.parametrize("method", ["lhs", "sobol", "random"])
def test_sampled_designs_stay_in_bounds_and_depend_only_on_the_seed(method: str) -> None:
    doc = spec(sampling__method=method, sampling__n=16)
    a, b = Study.from_dict(doc).designs(), Study.from_dict(doc).designs()
    pd.testing.assert_frame_equal(a, b)
    assert len(a) == (16 * (2 + 2) if method == "sobol" else 16)  # Saltelli: A, B, AB_1, AB_2
    assert a["V_p"].between(0.4e-3, 0.8e-3).all()
    assert set(a["P_0"]) == {30e5, 40e5}
    other = Study.from_dict({**doc, "study": {**doc["study"], "seed": 8}}).designs()
    assert not np.array_equal(a["V_p"], other["V_p"])
    if method == "sobol":  # AB_i is A with factor i from B
        block = [a.iloc[k * 16 : (k + 1) * 16].reset_index(drop=True) for k in range(4)]
        pd.testing.assert_series_equal(block[2]["P_0"], block[1]["P_0"])
        pd.testing.assert_series_equal(block[2]["V_p"], block[0]["V_p"])
        pd.testing.assert_series_equal(block[3]["V_p"], block[1]["V_p"])
    if method == "lhs":  # one point per stratum of each continuous factor
        strata = np.floor((a["V_p"] - 0.4e-3) / 0.4e-3 * 16).astype(int)
        assert sorted(strata) == list(range(16))


def test_a_distribution_factor_has_its_mean_and_spread() -> None:
    doc = spec(
        sampling__method="sobol",
        sampling__n=1024,
        factors__m_s={"distribution": "lognormal", "mean": 1500.0, "spread": 150.0},
    )
    m = Study.from_dict(doc).designs()["m_s"]
    assert m.mean() == pytest.approx(1500.0, rel=2e-3)
    assert m.std() == pytest.approx(150.0, rel=3e-2)
    assert (m > 0).all()


def test_designs_from_a_table(tmp_path: Path) -> None:
    (tmp_path / "designs.csv").write_text("P_0,V_p\n3e6,5e-4\n4e6,6e-4\n")
    doc = spec(sampling__method="table", sampling__table="designs.csv")
    doc["factors"] = {}
    d = Study.from_dict(doc, base_dir=tmp_path).designs()
    assert d.to_dict("list") == {"P_0": [3e6, 4e6], "V_p": [5e-4, 6e-4]}
    (tmp_path / "designs.csv").write_text("P_0,V_p\n3e6,5e-4\n4e6,abc\n")
    with pytest.raises(InvalidInputError, match="designs.csv, line 3: 'abc' is not a number"):
        Study.from_dict(doc, base_dir=tmp_path)


def test_run_seeds_are_distinct_and_do_not_depend_on_anything_else() -> None:
    seeds = {run_seed(7, d, r) for d in range(200) for r in range(50)}
    assert len(seeds) == 200 * 50
    assert run_seed(7, 3, 4) == run_seed(7, 3, 4) != run_seed(8, 3, 4)
    assert all(0 <= s < 2**63 for s in seeds)


# ---- running and the store ---------------------------------------------------------------


def test_a_study_gives_one_row_per_run_with_every_metric(reference: pd.DataFrame) -> None:
    assert len(reference) == 12
    assert list(reference[["design", "replicate"]].itertuples(index=False, name=None)) == [
        (d, r) for d in range(6) for r in range(2)
    ]
    for column in (
        "bump.peak_roll_deg",
        "bump.peak_tyre_force_A",
        "ride.C.60.rms",
        "ride.C.60.rms_Wk",
        "modes.roll.f_hz",
        "modes.roll.zeta",
    ):
        assert np.isfinite(reference[column]).all(), column
    assert set(reference["status"]) <= {"ok", "warning"}
    # The road differs by replicate, the manoeuvre and the modes do not.
    one = reference[reference.design == 0]
    assert one["ride.C.60.rms"].nunique() == 2
    assert one["bump.peak_roll_deg"].nunique() == 1
    # Each row's ride value is the public Monte Carlo's value for that row's seed.
    from kds import Vehicle, ride

    vehicle = Vehicle.paper().replace(P_0=one["P_0"].iloc[0], V_p=one["V_p"].iloc[0])
    direct = ride.rms_acceleration(
        vehicle, "C", 60, "Wk", method="time", seeds=list(one["seed"]), duration=1.0, warmup=0.3
    )
    np.testing.assert_array_equal(direct.per_seed, one["ride.C.60.rms_Wk"])


def test_the_numbers_do_not_depend_on_workers_threads_or_task_size(
    tmp_path: Path, reference: pd.DataFrame
) -> None:
    doc = spec(sampling__runs_per_task=5)
    again = Study.from_dict(doc).run(tmp_path / "a", workers=2, threads=1, progress=False)
    pd.testing.assert_frame_equal(without_task(again), without_task(reference))
    one = Study.from_dict(spec(sampling__runs_per_task=1))
    serial = one.run(tmp_path / "b", workers=1, threads=2, progress=False)
    pd.testing.assert_frame_equal(without_task(serial), without_task(reference))


def test_a_process_pool_gives_the_same_rows(tmp_path: Path, reference: pd.DataFrame) -> None:
    import concurrent.futures as cf
    import multiprocessing

    with cf.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        frame = Study.from_dict(SPEC).run(tmp_path / "s", executor=pool, progress=False)
    pd.testing.assert_frame_equal(without_task(frame), without_task(reference))


def test_a_finished_study_is_not_run_again(tmp_path: Path, reference: pd.DataFrame) -> None:
    s = Study.from_dict(SPEC)
    s.run(tmp_path / "s", workers=1, progress=False)
    stamps = {p: p.stat().st_mtime_ns for p in (tmp_path / "s" / "parts").iterdir()}
    again = s.run(tmp_path / "s", workers=1, progress=False)
    assert {p: p.stat().st_mtime_ns for p in (tmp_path / "s" / "parts").iterdir()} == stamps
    pd.testing.assert_frame_equal(again, reference)
    assert study.status(tmp_path / "s")["runs_done"] == 12


def test_a_changed_spec_is_refused_unless_fresh(tmp_path: Path) -> None:
    Study.from_dict(SPEC).run(tmp_path / "s", workers=1, progress=False)
    changed = Study.from_dict(spec(study__seed=8))
    with pytest.raises(InvalidInputError, match="holds another study"):
        changed.run(tmp_path / "s", workers=1, progress=False)
    frame = changed.run(tmp_path / "s", workers=1, progress=False, fresh=True)
    assert (frame["seed"] == [run_seed(8, d, r) for d in range(6) for r in range(2)]).all()


def test_a_folder_that_is_not_a_store_is_not_touched(tmp_path: Path) -> None:
    (tmp_path / "mine.txt").write_text("keep")
    with pytest.raises(InvalidInputError, match="not a study store"):
        Study.from_dict(SPEC).run(tmp_path, workers=1, progress=False)
    assert (tmp_path / "mine.txt").read_text() == "keep"


def test_a_truncated_part_is_detected_and_redone(tmp_path: Path, reference: pd.DataFrame) -> None:
    s = Study.from_dict(SPEC)
    s.run(tmp_path / "s", workers=1, progress=False)
    part = tmp_path / "s" / "parts" / "task-000002.parquet"
    part.write_bytes(part.read_bytes()[: part.stat().st_size // 2])
    assert study.status(tmp_path / "s")["tasks_done"] == 6  # the file is there ...
    assert len(study.load(tmp_path / "s")) == 10  # ... but unreadable, so not loaded
    again = s.run(tmp_path / "s", workers=1, progress=False)
    pd.testing.assert_frame_equal(again, reference)


def test_failing_designs_become_error_rows_and_the_study_goes_on(tmp_path: Path) -> None:
    doc = spec(factors__m_s={"levels": [1500.0, 1e9]})
    frame = Study.from_dict(doc).run(tmp_path / "s", workers=1, progress=False)
    bad = frame[frame["m_s"] == 1e9]
    good = frame[frame["m_s"] == 1500.0]
    assert (bad["status"] == "error").all() and len(bad) == 12
    assert bad["message"].str.contains("m_s is outside its plausible range").all()
    assert bad["bump.peak_roll_deg"].isna().all()
    assert (good["status"] != "error").all() and np.isfinite(good["bump.peak_roll_deg"]).all()


def test_an_integration_failure_is_an_error_row(tmp_path: Path) -> None:
    doc = copy.deepcopy(SPEC)
    doc["analysis"] = [
        {"kind": "manoeuvre", "scenario": "bump", "dt": 1e-3, "params": {"duration": 1.0}},
        {"kind": "modes"},
    ]
    frame = Study.from_dict(doc).run(tmp_path / "s", workers=1, progress=False)
    assert (frame["status"] == "error").all()
    assert frame["message"].str.contains("bump: ").all()
    assert np.isfinite(frame["modes.roll.f_hz"]).all()  # the other analysis still ran


# ---- crashes -----------------------------------------------------------------------------

_CHILD = textwrap.dedent(
    """
    import os, signal, sys
    from kds.study import store as store_module
    from kds.study.spec import Study
    import json
    doc = json.loads(sys.argv[2])
    writes = 0
    real_replace = os.replace

    def dying_replace(src, dst):
        global writes
        if str(dst).endswith(".parquet") and "task-" in str(dst):
            writes += 1
            if writes == int(sys.argv[3]):
                if sys.argv[4] == "mid-write":
                    os.kill(os.getpid(), signal.SIGKILL)  # the part written, not yet renamed
                real_replace(src, dst)
                os.kill(os.getpid(), signal.SIGKILL)  # right after a part landed
        real_replace(src, dst)

    store_module.os.replace = dying_replace
    Study.from_dict(doc).run(sys.argv[1], workers=1, progress=False)
    """
)


@pytest.mark.parametrize("when", ["mid-write", "between-tasks"])
def test_a_study_killed_with_sigkill_resumes_to_the_same_rows(
    tmp_path: Path, reference: pd.DataFrame, when: str
) -> None:
    import json

    store = tmp_path / "s"
    child = subprocess.run(
        [sys.executable, "-c", _CHILD, str(store), json.dumps(SPEC), "3", when],
        capture_output=True,
        timeout=120,
    )
    assert child.returncode == -signal.SIGKILL, child.stderr.decode()
    parts = sorted(p.name for p in (store / "parts").iterdir())
    finished = [p for p in parts if p.startswith("task-")]
    assert len(finished) == (2 if when == "mid-write" else 3)
    assert any(p.startswith(".tmp-") for p in parts) == (when == "mid-write")
    assert study.status(store)["runs_done"] == 2 * len(finished)
    resumed = Study.from_dict(SPEC).run(store, workers=1, progress=False)
    pd.testing.assert_frame_equal(resumed, reference)  # no duplicate, no missing row
    assert not any(p.name.startswith(".tmp-") for p in (store / "parts").iterdir())


def test_the_cli_runs_and_reports_status(tmp_path: Path) -> None:
    import json

    spec_file = tmp_path / "tiny.toml"
    spec_file.write_text(_toml(SPEC))
    assert Study.from_toml(spec_file).hash == Study.from_dict(json.loads(json.dumps(SPEC))).hash
    run = subprocess.run(
        [sys.executable, "-m", "kds", "study", "run", str(spec_file), "--out",
         str(tmp_path / "s"), "--workers", "1", "--quiet"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert "12 runs" in run.stdout
    status = subprocess.run(
        [sys.executable, "-m", "kds", "study", "status", str(tmp_path / "s")],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert "12 of 12 runs (100%)" in status.stdout
    bad = subprocess.run(
        [sys.executable, "-m", "kds", "study", "run", str(tmp_path / "nope.toml"), "--out", "x"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert "nope.toml: cannot read" in bad.stderr


def _toml(doc: dict[str, Any]) -> str:
    """Just enough TOML for SPEC."""

    def value(v: Any) -> str:
        if isinstance(v, str):
            return f'"{v}"'
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        return repr(v)

    lines = []
    for table in ("study", "factors", "sampling"):
        lines.append(f"[{table}]")
        lines += [f"{k} = {value(v)}" for k, v in doc[table].items()]
    for a in doc["analysis"]:
        lines.append("[[analysis]]")
        lines += [f"{k} = {value(v)}" for k, v in a.items()]
    return "\n".join(lines) + "\n"


# ---- Dask --------------------------------------------------------------------------------

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def dask_client() -> Any:
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


def test_a_dask_study_equals_the_local_one(
    tmp_path: Path, reference: pd.DataFrame, dask_client: Any
) -> None:
    frame = Study.from_dict(SPEC).run(tmp_path / "s", executor=dask_client, progress=False)
    pd.testing.assert_frame_equal(without_task(frame), without_task(reference))


def test_a_killed_dask_worker_s_task_is_retried(
    tmp_path: Path, reference: pd.DataFrame, dask_client: Any
) -> None:
    store = tmp_path / "s"
    killed: list[int] = []

    def kill_a_busy_worker() -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not killed:
            busy = [
                w for w, tasks in dask_client.processing().items() if tasks
            ]  # workers with a task running
            if busy:
                pid = dask_client.run(os.getpid, workers=[busy[0]])[busy[0]]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
            time.sleep(0.02)

    killer = threading.Thread(target=kill_a_busy_worker)
    killer.start()
    frame = Study.from_dict(SPEC).run(store, executor=dask_client, progress=False)
    killer.join()
    assert killed, "no worker was busy to be killed"
    pd.testing.assert_frame_equal(without_task(frame), without_task(reference))


# ---- analysis ----------------------------------------------------------------------------


def _frame(designs: pd.DataFrame, metric: dict[str, np.ndarray], sampling: str) -> pd.DataFrame:
    """A loaded-study-like frame of one replicate per design."""
    frame = designs.reset_index()
    frame["replicate"], frame["status"] = 0, "ok"
    for name, values in metric.items():
        frame[name] = values
    frame.attrs = {"factors": list(designs.columns), "sampling": sampling}
    return frame


def test_pareto_keeps_exactly_the_non_dominated_designs() -> None:
    designs = pd.DataFrame({"P_0": [1.0, 2, 3, 4, 5]}).rename_axis("design")
    frame = _frame(
        designs, {"a.x": np.array([1.0, 2, 3, 2, 5]), "b.y": np.array([5.0, 3, 1, 4, 0])}, "grid"
    )
    front = study.pareto(frame, "a.x", "b.y")
    assert list(front.index) == [0, 1, 2, 4]  # design 3 (2, 4) is beaten by design 1 (2, 3)
    maximised = study.pareto(frame, "a.x", "b.y", minimize=(False, True))
    assert list(maximised.index) == [4]  # the largest x and the smallest y: beats all


def test_main_effects_average_over_the_other_factors_with_an_interval() -> None:
    rng = np.random.default_rng(0)
    designs = pd.DataFrame({"P_0": np.repeat([1.0, 2.0], 200), "V_p": rng.random(400)}).rename_axis(
        "design"
    )
    y = 3.0 * designs["P_0"].to_numpy() + rng.normal(0, 0.5, 400)
    me = study.main_effects(_frame(designs, {"a.y": y}, "random"), "a.y", "P_0")
    assert list(me["P_0"]) == [1.0, 2.0] and list(me["runs"]) == [200, 200]
    assert (me["ci_low"] < [3.0, 6.0]).all() and (me["ci_high"] > [3.0, 6.0]).all()
    assert (me["ci_high"] - me["ci_low"] < 0.2).all()


def test_sobol_indices_of_a_known_function() -> None:
    # y = x1 + 2 x2 with x uniform on [0, 1]: first-order indices 1/5 and 4/5, no interaction.
    doc = spec(sampling__method="sobol", sampling__n=1024)
    doc["factors"] = {"V_p": {"bounds": [0.0, 1.0]}, "D": {"bounds": [0.0, 1.0]}}
    designs = Study.from_dict(doc).designs()
    y = designs["V_p"].to_numpy() + 2 * designs["D"].to_numpy()
    indices = study.sensitivity(_frame(designs, {"a.y": y}, "sobol"), "a.y")
    np.testing.assert_allclose(indices["first_order"], [0.2, 0.8], atol=0.02)
    np.testing.assert_allclose(indices["total_order"], [0.2, 0.8], atol=0.02)
    with pytest.raises(InvalidInputError, match="sobol"):
        study.sensitivity(_frame(designs, {"a.y": y}, "lhs"), "a.y")


def test_the_study_report_is_written(tmp_path: Path) -> None:
    s = Study.from_dict(SPEC)
    s.run(tmp_path / "s", workers=1, progress=False)
    done = study.report(tmp_path / "s", tmp_path / "r")
    page = done.html_path.read_text()
    assert "Main effects" in page and "Trade-off" in page
    figures = sorted(p.name for p in (tmp_path / "r" / "figures").iterdir())
    assert figures == [
        "main_effect_P_0.png", "main_effect_V_p.png", "pareto.png", "scatter_matrix.png"
    ]  # fmt: skip
    assert done.numbers["overview"]["runs_done"] == 12
    with pytest.raises(InvalidInputError, match="not a metric"):
        study.report(tmp_path / "s", tmp_path / "r2", metrics=["bump.nothing"])


def test_per_seed_rms_refuses_what_rms_acceleration_refuses() -> None:
    from kds import Vehicle, ride

    vehicle = Vehicle.paper()
    for kw, culprit in [
        ({"speed_kmh": 1e9}, "speed_kmh"),
        ({"speed_kmh": 90.0, "point": (1e300, 0.0)}, "point"),
        ({"speed_kmh": 90.0, "seeds": []}, "seeds"),
        ({"speed_kmh": 90.0, "seeds": [1, 1]}, "seeds"),
    ]:
        with pytest.raises(InvalidInputError) as info:
            ride.per_seed_rms(vehicle, "C", **kw)
        assert info.value.what.startswith(culprit), (kw, info.value)


def test_a_manoeuvre_by_another_method_keeps_its_own_step(tmp_path: Path) -> None:
    """Only RK4 takes the design's default step: the error-controlled exponential method and
    the adaptive one run as a direct call without ``dt`` would (not at the RK4 step)."""
    from kds import Vehicle, scenarios

    params = {"speed_kmh": 36.0, "t_start": 0.2, "duration": 1.5}
    for method in ("exponential", "adaptive"):
        doc: dict[str, Any] = {
            "study": {"name": f"by-{method}", "seed": 1, "vehicle": "kds"},
            "factors": {"P_0": {"levels": [30e5, 40e5]}},
            "sampling": {"method": "grid", "n": 2, "replicates": 1},
            "analysis": [
                {"kind": "manoeuvre", "scenario": "bump", "params": params, "method": method}
            ],
        }
        s = Study.from_dict(doc)
        frame = s.run(tmp_path / method, workers=1, progress=False)
        for p0, got in zip(frame["P_0"], frame["bump.peak_roll_deg"], strict=True):
            r = (
                Vehicle.paper("kds")
                .replace(P_0=p0)
                .simulate(scenarios.bump(**params), method=method)
            )
            assert r.options is not None and r.options.dt is None
            assert got == np.degrees(np.max(np.abs(r["roll"]))), (method, p0)
