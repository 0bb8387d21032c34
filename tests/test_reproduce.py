"""`kds reproduce --quick`: every file is written, and the report quotes the API's numbers."""

import json
import math

import numpy as np
import pytest

import kds
from kds.cli import main

EXPECTED_FIGURES = [
    "mode_shapes_conventional",
    "mode_shapes_kds",
    "landscape_vkds",
    "lateral_acceleration_inputs",
    "fishhook_roll",
    "slalom_roll",
    "pressure_sweep_fishhook",
    "pressure_sweep_slalom",
    "warp_response",
    "bump_inputs",
    "bump_tyre_forces",
    "road_psd_C",
    "rms_vs_speed_unweighted",
    "rms_vs_speed_Wk",
]
EXPECTED_TABLES = [
    "parameters",
    "modes_conventional",
    "modes_kds",
    "road_psd_C",
    "rms_vs_speed_unweighted",
    "rms_vs_speed_Wk",
]


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert main(["reproduce", "--quick", "--out", str(out), "--no-progress", "--jobs", "2"]) == 0
    return out


@pytest.fixture(scope="module")
def summary(report_dir):
    return json.loads((report_dir / "summary.json").read_text())


def test_every_expected_file_exists_and_is_not_empty(report_dir):
    html = report_dir / "report.html"
    assert html.stat().st_size > 10_000
    for name in EXPECTED_FIGURES:
        path = report_dir / "figures" / f"{name}.png"
        assert path.stat().st_size > 5_000, name
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"figures/{name}.png" in html.read_text(encoding="utf-8")
    for name in EXPECTED_TABLES:
        path = report_dir / "tables" / f"{name}.csv"
        assert len(path.read_text().splitlines()) > 2, name


def test_report_states_assumptions_and_provenance(report_dir):
    text = (report_dir / "report.html").read_text(encoding="utf-8")
    assert "Model assumptions" in text and "provenance" in text
    assert "identified" in text and "MODEL.md" in text


def test_modal_numbers_equal_the_api(summary):
    numbers = summary["modes"]["numbers"]
    for suspension, tag in (("kds", "VKDS"), ("conventional", "VCS")):
        result = kds.Vehicle.paper(suspension).modes("eig", band_hz=30.0)
        for label in ("bounce", "pitch", "roll"):
            mode = result.by_label(label)[0]
            assert numbers[f"{tag}_{label}_hz"] == pytest.approx(mode.frequency_hz, rel=1e-12)
            assert numbers[f"{tag}_{label}_zeta"] == pytest.approx(mode.damping_ratio, rel=1e-12)
        assert numbers[f"{tag}_eig_det_max_rel_diff"] < 1e-8


def test_manoeuvre_numbers_equal_the_api(summary, report_dir):
    from kds import scenarios

    numbers = summary["manoeuvres"]["numbers"]
    for suspension, tag in (("kds", "VKDS"), ("conventional", "VCS")):
        run = kds.Vehicle.paper(suspension).simulate(scenarios.fishhook())
        peak = math.degrees(np.max(np.abs(run["roll"])))
        assert numbers[f"fishhook_peak_roll_deg_{tag}"] == pytest.approx(peak, rel=1e-9)
    text = (report_dir / "report.html").read_text(encoding="utf-8")
    assert f"VKDS {numbers['fishhook_peak_roll_deg_VKDS']:.3g} °" in text


def test_ride_numbers_equal_the_api(summary):
    from kds import ride

    numbers = summary["ride"]["numbers"]
    for suspension, tag in (("kds", "VKDS"), ("conventional", "VCS")):
        value = ride.rms_acceleration(kds.Vehicle.paper(suspension), "C", 90.0, weighting="Wk")
        assert numbers[f"Wk_C90_{tag}"] == pytest.approx(value.value, rel=1e-12)


def test_section_timings_are_reported(summary):
    assert all(section["seconds"] > 0 for section in summary.values())
