"""Identification from modes: recovery of known parameters, identifiability, pairing, refusals,
the paper's Table 1 (VCS bar motion ratios; the VKDS roll / left–right hop conflict)."""

from __future__ import annotations

import concurrent.futures as cf
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import kds
from kds.errors import InvalidInputError
from kds.identify import SHAPE_COORDINATES, fit_modes, pair_modes, read_targets
from kds.identify.paper import conflict, identified_free, paper_targets
from kds.identify.targets import Targets
from kds.parameters import PARAMETERS

LABELS = ["bounce", "roll", "pitch", "hop-front-rear", "hop-left-right", "hop-sync", "hop-warp"]


def model_targets(vehicle: kds.Vehicle, shapes: bool = False) -> pd.DataFrame:
    """The seven labelled modes of ``vehicle`` as a target table (the model's own data)."""
    modes = vehicle.modes("eig")
    rows = []
    for label in LABELS:
        m = sorted(modes.by_label(label), key=lambda m: m.frequency_hz)[0]
        row = {"label": label, "f_hz": m.frequency_hz, "zeta": m.damping_ratio}
        if shapes:
            row.update(dict(zip(SHAPE_COORDINATES, m.shape[:7])))
        rows.append(row)
    return pd.DataFrame(rows)


def test_recovers_vcs_parameters_from_exact_modes() -> None:
    truth = kds.Vehicle.paper("conventional").replace(eta_f=0.45, eta_r=0.5)
    fit = fit_modes(
        kds.Vehicle.paper("conventional"),
        model_targets(truth),
        ["eta_f", "eta_r"],
        starts=3,
        workers=1,
    )
    assert fit.parameters.loc["eta_f", "estimate"] == pytest.approx(0.45, rel=1e-5)
    assert fit.parameters.loc["eta_r", "estimate"] == pytest.approx(0.5, rel=1e-5)
    assert np.max(np.abs(fit.modes["fitted_error_pct"])) < 1e-4
    assert fit.cost < 1e-8 < fit.start_cost
    assert not fit.unidentifiable
    assert np.all(np.isfinite(fit.parameters["std_error"]))


def tracked_targets(start: kds.Vehicle, truth: kds.Vehicle, steps: int = 20) -> pd.DataFrame:
    """The seven labelled modes of ``start`` followed (by eigenvalue) to ``truth`` along a
    straight path in log parameters, with their shapes: the same physical modes even where
    the VKDS's labels change (its warp hop and a bar mode swap labels near the preset)."""
    from kds.identify.targets import follow_modes

    first = {
        label: sorted(start.modes("eig").by_label(label), key=lambda m: m.frequency_hz)[0]
        for label in LABELS
    }
    eigenvalues = [m.eigenvalue for m in first.values()]
    changed = {k: v for k, v in truth.params.items() if v != start.params[k]}
    for u in np.linspace(0, 1, steps + 1)[1:]:
        at = start.replace(**{k: start.params[k] ** (1 - u) * v**u for k, v in changed.items()})
        modes = list(at.modes("eig"))
        eigenvalues = [modes[i].eigenvalue for i in follow_modes(eigenvalues, modes)]
    modes = list(truth.modes("eig"))
    rows = []
    for label, i in zip(LABELS, follow_modes(eigenvalues, modes)):
        m = modes[i]
        rows.append(
            {
                "label": label,
                "f_hz": m.frequency_hz,
                "zeta": m.damping_ratio,
                **dict(zip(SHAPE_COORDINATES, m.shape[:7])),
            }
        )
    return pd.DataFrame(rows)


def test_recovers_vkds_parameters_from_exact_modes() -> None:
    free = ["R_v", "K_h_r"]
    truth = kds.Vehicle.paper().replace(R_v=2.0e9, K_h_r=8e3)
    fit = fit_modes(kds.Vehicle.paper(), model_targets(truth), free, starts=2, workers=1)
    for name in free:
        assert fit.parameters.loc[name, "estimate"] == pytest.approx(truth.params[name], rel=1e-4)


def test_recovers_vkds_parameters_from_exact_shapes_where_labels_change() -> None:
    free = ["K_h_f", "R_v", "n"]
    truth = kds.Vehicle.paper().replace(K_h_f=22e3, R_v=2.5e9, n=1.25)
    targets = tracked_targets(kds.Vehicle.paper(), truth)
    fit = fit_modes(kds.Vehicle.paper(), targets, free, starts=2, workers=1)
    for name in free:
        assert fit.parameters.loc[name, "estimate"] == pytest.approx(truth.params[name], rel=1e-4)
    assert fit.modes["fitted_mac"].min() > 1 - 1e-6


def test_recovers_within_standard_errors_from_noisy_modes() -> None:
    # 1 % noise in f and 0.01 in ζ: the default weights' uncertainties, so the standard
    # errors are calibrated and the truth lies within three of them.
    # (Not eta_f: a stiffer front bar swaps the VCS's left–right and warp hop labels.)
    free = ["k_sf", "c_sf", "c_sr"]
    vcs = kds.Vehicle.paper("conventional")
    truth = vcs.replace(k_sf=38e3, c_sf=3200.0, c_sr=2900.0)
    rng = np.random.default_rng(3)
    targets = model_targets(truth)
    targets["f_hz"] *= 1 + 0.01 * rng.standard_normal(len(targets))
    targets["zeta"] += 0.01 * rng.standard_normal(len(targets))
    fit = fit_modes(vcs, targets, free, starts=2, workers=1)
    for name in free:
        row = fit.parameters.loc[name]
        assert 0 < row["std_error"] < row["estimate"]
        assert abs(row["estimate"] - truth.params[name]) < 3 * row["std_error"]
        assert row["estimate"] != pytest.approx(truth.params[name], rel=1e-6)  # the noise shows


def test_reports_a_product_the_data_cannot_split() -> None:
    # The VCS front bar enters only as η_f² k_arb,f: one combination is undetermined.
    truth = kds.Vehicle.paper("conventional")
    fit = fit_modes(truth, model_targets(truth), ["eta_f", "k_arb_f"], starts=2, workers=1)
    assert len(fit.unidentifiable) == 1
    assert fit.singular_values[1] < 1e-6 * fit.singular_values[0]
    null = fit.singular_vectors[1]
    assert null[1] / null[0] == pytest.approx(-2.0, rel=1e-3)  # d log k = −2 d log η
    assert "eta_f" in fit.unidentifiable[0] and "k_arb_f" in fit.unidentifiable[0]
    assert np.all(np.isinf(fit.parameters["std_error"]))


def test_pairs_by_frequency_and_mac_without_labels() -> None:
    truth = kds.Vehicle.paper("conventional").replace(eta_f=0.45)
    targets = model_targets(truth, shapes=True).sample(frac=1.0, random_state=1)
    targets["label"] = [f"measured {i}" for i in range(len(targets))]
    fit = fit_modes(kds.Vehicle.paper("conventional"), targets, ["eta_f"], starts=1, workers=1)
    assert fit.parameters.loc["eta_f", "estimate"] == pytest.approx(0.45, rel=1e-5)
    assert fit.modes["fitted_mac"].min() > 1 - 1e-9
    assert sorted(fit.modes["model_label"]) == sorted(LABELS)  # one to one


def test_assignment_never_uses_a_model_mode_twice() -> None:
    vehicle = kds.Vehicle.paper()
    modes = list(vehicle.modes("eig"))
    roll = vehicle.modes("eig").by_label("roll")[0]
    shape = dict(zip(SHAPE_COORDINATES, roll.shape[:7]))
    # Two targets that both look like the roll mode: they must get two different modes.
    targets = Targets.of(
        pd.DataFrame(
            [
                {"label": "a", "f_hz": roll.frequency_hz, "zeta": 0.3, **shape},
                {"label": "b", "f_hz": roll.frequency_hz * 1.01, "zeta": 0.3, **shape},
            ]
        )
    )
    chosen = pair_modes(targets, modes)
    assert len(set(chosen)) == 2


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda t: t.assign(label=["rolling", *t["label"][1:]]), "cannot be paired"),
        (
            lambda t: pd.concat([t] * 3, ignore_index=True).assign(
                label=[f"m{i}" for i in range(21)]
            ),
            "cannot be paired",
        ),
        (lambda t: t.assign(label=["roll"] * len(t)), "names a mode twice"),
        (lambda t: t.drop(columns="zeta"), "needs a column 'zeta'"),
        (lambda t: t.assign(zeta=1.2), "zeta must be in [0, 1)"),
        (lambda t: t.assign(f_hz=-1.0), "f_hz must be > 0"),
        (lambda t: t.assign(z_s=1.0), "gives part of a mode shape"),
        (lambda t: t.assign(colour="red"), "is not a target column"),
        (lambda t: t.assign(f_hz="fast"), "is not a number"),
    ],
)
def test_refuses_targets_that_cannot_be_paired(change: object, message: str) -> None:
    targets = change(model_targets(kds.Vehicle.paper()))  # type: ignore[operator]
    with pytest.raises(InvalidInputError, match=message.replace("[", r"\[").replace(")", r"\)")):
        fit_modes(kds.Vehicle.paper(), targets, ["R_v"], starts=1, workers=1)


def test_refuses_bad_free_parameters_bounds_and_weights() -> None:
    v, t = kds.Vehicle.paper(), model_targets(kds.Vehicle.paper())
    with pytest.raises(InvalidInputError, match="not a parameter of the kds vehicle"):
        fit_modes(v, t, ["eta_f"], workers=1)
    with pytest.raises(InvalidInputError, match="not in the catalogue"):
        fit_modes(v, t, ["nope"], workers=1)
    with pytest.raises(InvalidInputError, match="twice"):
        fit_modes(v, t, ["R_v", "R_v"], workers=1)
    with pytest.raises(InvalidInputError, match="give it bounds > 0"):
        fit_modes(v, t, ["K_v"], workers=1)
    with pytest.raises(InvalidInputError, match="low < high"):
        fit_modes(v, t, ["R_v"], bounds={"R_v": (2e9, 1e9)}, workers=1)
    with pytest.raises(InvalidInputError, match="not a weight"):
        fit_modes(v, t, ["R_v"], weights={"phase": 1.0}, workers=1)
    with pytest.raises(InvalidInputError, match="executor"):
        fit_modes(v, t, ["R_v"], starts=2, executor="cluster")


def test_result_round_trips_and_saves(tmp_path: Path) -> None:
    truth = kds.Vehicle.paper().replace(R_v=2.0e9, K_h_r=8e3)
    fit = fit_modes(kds.Vehicle.paper(), model_targets(truth), ["R_v"], starts=1, workers=1)
    paths = fit.save(tmp_path)
    assert kds.Vehicle.from_toml(tmp_path / "vehicle.toml") == fit.vehicle
    assert {p.name for p in paths} >= {"vehicle.toml", "modes.csv", "parameters.csv"}
    assert "R_v" in fit.summary()


def test_executors_give_the_same_fit() -> None:
    truth = kds.Vehicle.paper().replace(R_v=2.0e9, K_h_r=8e3)
    targets = model_targets(truth)
    here = fit_modes(kds.Vehicle.paper(), targets, ["R_v", "K_h_r"], starts=3, workers=1)
    with cf.ThreadPoolExecutor(2) as pool:
        threaded = fit_modes(
            kds.Vehicle.paper(), targets, ["R_v", "K_h_r"], starts=3, executor=pool
        )
    pd.testing.assert_frame_equal(here.starts, threaded.starts)


def test_dask_client_runs_the_starts() -> None:
    distributed = pytest.importorskip("distributed")
    truth = kds.Vehicle.paper().replace(R_v=2.0e9, K_h_r=8e3)  # the preset's labels intact
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        fit = fit_modes(
            kds.Vehicle.paper(), model_targets(truth), ["R_v", "K_h_r"], starts=2, executor=client
        )
    assert fit.parameters.loc["R_v", "estimate"] == pytest.approx(2.0e9, rel=1e-4)


def test_read_targets_csv_with_complex_shapes(tmp_path: Path) -> None:
    path = tmp_path / "t.csv"
    path.write_text(
        "label,f_hz,zeta,z_s,theta,phi,z_A,z_B,z_C,z_D\n"
        "roll,1.6,0.3,0,0,1,0.06+0.05i,-0.06-0.05i,0.06+0.04i,-0.06-0.04i\n"
    )
    t = read_targets(path)
    assert t.shapes is not None and t.shapes[0, 3] == pytest.approx(0.06 + 0.05j)
    path.write_text("label,f_hz,zeta\nroll,1.6\n")
    with pytest.raises(InvalidInputError, match="row 2"):
        read_targets(path)


def test_paper_targets_are_the_shipped_table1() -> None:
    shipped = kds.paper.table1()
    for suspension in ("kds", "conventional"):
        rows = shipped[shipped["suspension"] == suspension]
        targets = paper_targets(suspension)
        assert list(targets.labels) == list(rows["mode"])
        assert np.array_equal(targets.f_hz, rows["f_hz"].to_numpy())


def test_vcs_fit_recovers_model_md_bar_motion_ratios() -> None:
    vcs = kds.Vehicle.paper("conventional")
    fit = fit_modes(
        vcs, paper_targets("conventional"), identified_free("conventional"), starts=4, workers=1
    )
    # MODEL.md gives them to three decimals (0.396, 0.592).
    for name in ("eta_f", "eta_r"):
        assert fit.parameters.loc[name, "estimate"] == pytest.approx(
            PARAMETERS[name].paper_value, abs=0.005
        )
    assert fit.modes["fitted_error_pct"].abs().max() < 0.2
    assert fit.best_start_share == 1.0


def test_vkds_roll_and_left_right_hop_conflict_is_structural() -> None:
    vkds = kds.Vehicle.paper()
    free = [n for n in identified_free("kds") if n != "h"]
    c = conflict(vkds, free)
    s = c.singular_values
    assert len(s) == 6  # f and ζ of roll, left–right hop and warp hop
    # The change Table 1 needs lies partly along a direction the parameters barely move.
    assert s[-1] < 1e-4 * s[0]
    assert abs(c.steps[-1]) > 100  # log units: a factor e^100, no parameter range has it
    # Every hydraulic loss damps both modes together.
    for name in ("R_v", "mu"):
        assert c.damping_ratio[name] > 0


def test_meeting_roll_costs_the_left_right_hop() -> None:
    vkds = kds.Vehicle.paper()
    table = paper_targets("kds").to_frame()
    weights = [
        1.0 if m == "roll" else 0.01 if m == "hop-left-right" else 1.0 for m in table["label"]
    ]
    fit = fit_modes(vkds, table.assign(weight=weights), identified_free("kds"), starts=1, workers=1)
    modes = fit.modes.set_index("label")
    assert abs(modes.loc["roll", "fitted_error_pct"]) < 0.5
    assert abs(modes.loc["hop-left-right", "fitted_error_pct"]) > 5
    assert math.isfinite(fit.cost)


def test_cli_identify(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from kds.cli import main

    csv = tmp_path / "targets.csv"
    model_targets(kds.Vehicle.paper().replace(R_v=2.0e9, K_h_r=8e3)).to_csv(csv, index=False)
    assert (
        main(
            [
                "identify",
                str(csv),
                "--free",
                "R_v",
                "--starts",
                "1",
                "--workers",
                "1",
                "--out",
                str(tmp_path / "fit"),
            ]
        )
        == 0
    )
    assert (tmp_path / "fit" / "vehicle.toml").exists()
    assert "R_v" in capsys.readouterr().out
    bad = tmp_path / "bad.csv"
    bad.write_text("label,f_hz,zeta\nrolling,1.6,0.3\n")
    assert main(["identify", str(bad), "--free", "R_v", "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert (
        err.startswith("kds: error: ") and "cannot be paired" in err and len(err.splitlines()) == 1
    )
