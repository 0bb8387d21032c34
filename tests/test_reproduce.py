"""`kds reproduce --quick`: every file is written, and the report quotes the API's numbers."""

import json
import math
import re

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
    "pressure_sweep",
    "warp_inputs",
    "warp_deflection",
    "warp_roll",
    "bump_inputs",
    "bump_tyre_forces",
    "road_psd_90kmh",
    "rms_vs_speed_unweighted",
    "rms_vs_speed_Wk",
]
EXPECTED_TABLES = [
    "parameters",
    "table1_paper_vs_kds",
    "real_roots",
    "modes_conventional",
    "modes_kds",
    "road_psd_90kmh",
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
    assert f"VKDS {numbers['fishhook_peak_roll_deg_VKDS']:.2f}°" in text


def test_ride_numbers_equal_the_api(summary):
    from kds import ride

    numbers = summary["ride"]["numbers"]
    for suspension, tag in (("kds", "VKDS"), ("conventional", "VCS")):
        value = ride.rms_acceleration(kds.Vehicle.paper(suspension), "C", 90.0, weighting="Wk")
        assert numbers[f"Wk_C90_{tag}"] == pytest.approx(value.value, rel=1e-12)


def test_section_timings_are_reported(summary):
    assert all(section["seconds"] > 0 for section in summary.values())


def test_the_paper_is_beside_kds_for_table_1_and_every_figure(summary, report_dir):
    from kds import paper

    modes = summary["modes"]
    rows = modes["table1"]
    assert len(rows) == 14 and modes["table1_source"] == paper.source()
    results = {s: kds.Vehicle.paper(s).modes("eig", band_hz=30.0) for s in ("conventional", "kds")}
    expected = paper.compare_table1(results)
    for row, (_, ref) in zip(rows, expected.iterrows(), strict=True):
        assert row["mode"] == ref["mode"]
        assert row["kds_f_hz"] == pytest.approx(ref["kds_f_hz"], rel=1e-12)
        assert row["f_off"] == ref["f_off"] and row["zeta_off"] == ref["zeta_off"]
    # The VCS matches the paper; the VKDS roll and left-right hop do not, and say why.
    off = {(r["suspension"], r["mode"]) for r in rows if r["f_off"]}
    assert ("kds", "roll") in off and ("kds", "hop-left-right") in off
    assert not any(s == "conventional" for s, _ in off)
    assert all(r["reason"] for r in rows if r["f_off"] or r["zeta_off"])
    text = (report_dir / "report.html").read_text(encoding="utf-8")
    assert paper.accuracy_sentence(expected) in text.replace("&#x27;", "'")
    assert text.count("class='off'") >= 4
    # Every figure 5-16 has the paper's claim beside a verdict.
    verdicts = {
        v["figure"]: v for section in summary.values() for v in section.get("paper_figures", [])
    }
    assert sorted(verdicts) == list(range(5, 17))
    for number, v in verdicts.items():
        claim = paper.figures()[number]
        assert v["claim"] == claim.claim
        if not claim.claim:
            assert v["reproduced"] is None  # inputs only: nothing to reproduce
        assert f"Paper, Fig. {number}</b>" in text
    claimed = [v for v in verdicts.values() if v["claim"]]
    assert all(v["reproduced"] in (True, False) for v in claimed)
    fishhook = summary["manoeuvres"]["numbers"]
    assert verdicts[7]["reproduced"] == (
        fishhook["fishhook_peak_roll_deg_VKDS"] < 0.95 * fishhook["fishhook_peak_roll_deg_VCS"]
        and fishhook["fishhook_peak_roll_rate_deg_s_VKDS"]
        < 0.95 * fishhook["fishhook_peak_roll_rate_deg_s_VCS"]
        and fishhook["fishhook_residual_roll_rate_deg_s_VKDS"]
        < fishhook["fishhook_residual_roll_rate_deg_s_VCS"]
    )
    assert f"{fishhook['fishhook_peak_roll_deg_VKDS']:.2f}°" in verdicts[7]["evidence"]


def test_the_page_shows_summaries_not_raw_dumps(report_dir):
    text = (report_dir / "report.html").read_text(encoding="utf-8")
    # The road PSD and the ride tables are linked CSVs, not pasted into the page.
    for name in ("road_psd_90kmh", "rms_vs_speed_unweighted", "modes_kds"):
        assert f"tables/{name}.csv" in text
    psd = (report_dir / "tables" / "road_psd_90kmh.csv").read_text().splitlines()
    assert len(psd) > 100
    assert psd[50].split(",")[1][:8] not in text
    # Every table in the page but the parameters (one row each) is a short summary: the long
    # ones are CSV only.
    tables = re.findall(r"<table>.*?</table>", text, flags=re.S)
    header = "<table><tr><th>parameter</th><th>VCS</th><th>VKDS</th>"
    for table in tables:
        if not table.startswith(header):
            assert table.count("<tr") <= 30, table[:300]
    # The parameter table once, with a column per vehicle and "—" where one does not apply.
    parameter_tables = [t for t in tables if t.startswith(header)]
    assert len(parameter_tables) == 1
    assert parameter_tables[0].count(">k_arb_f<") == 1 and parameter_tables[0].count(">K_h_f<") == 1
    # No negative zero ("-0.0 %", "−0.00") anywhere in the page.
    assert not re.search(r"[-−]0\.0+(?![0-9])", text)
    assert "ζ = -1" not in text and "ζ = −1" not in text


def test_the_pressure_sweep_follows_the_vehicles_own_p0(tmp_path):
    from kds.reproduce import sweep_pressures

    assert sweep_pressures(kds.Vehicle.paper()) == (20e5, 30e5, 40e5)
    mine = kds.Vehicle.paper().replace(P_0=60e5, P_p=30e5)
    assert sweep_pressures(mine) == (30e5, 45e5, 60e5)
    same = kds.Vehicle.paper().replace(P_0=30e5, P_p=30e5)
    assert sweep_pressures(same) == (30e5, 37.5e5, 45e5)


def test_a_section_is_one_entry_of_sections(tmp_path, monkeypatch):
    from kds import reproduce as rp
    from kds.report import Section

    def extra(vehicles, options):
        return Section("extra", "Extra", numbers={"vehicles": float(len(vehicles))})

    monkeypatch.setattr(
        rp,
        "SECTIONS",
        [
            rp.SECTIONS[0],
            rp.SectionSpec("extra", extra),
            rp.SectionSpec("preset_only", extra, when=lambda options: options.toml is not None),
            rp.SectionSpec("needs_kds", extra, needs=("kds",)),
        ],
    )
    report = rp.reproduce(rp.Options(tmp_path, suspensions=("conventional",), progress=False))
    assert [s.key for s in report.sections] == ["parameters", "extra"]
    assert report.numbers["extra"] == {"vehicles": 1.0}
