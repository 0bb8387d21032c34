"""The paper's data shipped with the package and its comparison with kds."""

from __future__ import annotations

import math

import pytest

import kds
from kds import modal, paper


def test_table_1_and_the_figure_claims_ship_with_the_package():
    table = paper.table1()
    assert len(table) == 14
    for suspension in ("conventional", "kds"):
        rows = table[table["suspension"] == suspension]
        assert sorted(rows["paper_order"]) == list(range(1, 8))
        assert set(rows["mode"]) <= set(modal.LABELS) and len(set(rows["mode"])) == 7
    # The paper's own numbers (its section 5.1 quotes them): spot checks.
    vkds = table[table["suspension"] == "kds"].set_index("mode")
    assert vkds.loc["hop-warp", "f_hz"] == 9.040 and vkds.loc["roll", "zeta"] == 0.350
    figures = paper.figures()
    assert sorted(figures) == list(range(5, 17))
    assert not figures[6].claim and "roll" in figures[7].claim
    assert "Shock and Vibration" in paper.source()


def test_the_comparison_matches_by_label_and_flags_what_is_off():
    results = {s: kds.Vehicle.paper(s).modes("eig", band_hz=30.0) for s in ("conventional", "kds")}
    frame = paper.compare_table1(results)
    assert len(frame) == 14
    for _, row in frame.iterrows():
        mode = results[row["suspension"]].by_label(row["mode"])[0]
        assert row["kds_f_hz"] == mode.frequency_hz
        assert row["f_diff_pct"] == pytest.approx(100 * (mode.frequency_hz / row["paper_f_hz"] - 1))
        assert row["f_off"] == (abs(row["f_diff_pct"]) > paper.FREQUENCY_TOLERANCE_PCT)
        assert row["zeta_off"] == (abs(row["zeta_diff"]) > paper.DAMPING_TOLERANCE)
        assert bool(row["reason"]) == (row["f_off"] or row["zeta_off"])
    # The identified VCS reproduces the paper within the tolerances (MODEL.md §5: 0.2 %).
    vcs = frame[frame["suspension"] == "conventional"]
    assert not vcs["f_off"].any() and not vcs["zeta_off"].any()
    assert vcs["f_diff_pct"].abs().max() < 0.2
    sentence = paper.accuracy_sentence(frame)
    worst = frame[frame["suspension"] == "kds"]["f_diff_pct"].abs().max()
    assert f"wheel modes within {worst:.2g} % in frequency" in sentence


def test_a_mode_kds_does_not_find_is_a_difference():
    result = kds.Vehicle.paper("conventional").modes("eig", band_hz=5.0)  # no wheel modes
    frame = paper.compare_table1({"conventional": result}, paper_preset=False)
    hops = frame[frame["mode"].str.startswith("hop")]
    assert len(hops) == 4 and hops["kds_f_hz"].isna().all() and hops["f_off"].all()
    assert (hops["reason"] == "the analysed vehicle is not the paper's preset").all()
    assert math.isnan(hops["zeta_diff"].iloc[0])


def test_a_verdict_says_what_it_is():
    assert paper.Verdict(7, True, "x").answer == "yes"
    assert paper.Verdict(7, False, "x").answer == "no"
    assert paper.Verdict(6, None, "x").answer == "inputs"
    assert paper.Verdict(7, None, "x").answer == "not evaluated"
    assert paper.Verdict(9, True, "e").to_dict()["claim"] == paper.figures()[9].claim
