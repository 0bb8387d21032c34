"""The report machinery: an interrupted run never leaves a stale page beside new figures."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd
import pytest

from kds.report import Figure, Section, Table, run_report


def _section(key: str) -> Section:
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    frame = pd.DataFrame({"x": [1.0, 2.0]})
    return Section(
        key, key.title(), figures=[Figure(key, fig, key)], tables=[Table(key, frame, key)]
    )


def test_a_finished_report_replaces_the_old_one(tmp_path):
    first = run_report("t", [lambda: _section("a")], tmp_path, progress=False)
    assert (tmp_path / "report.html").is_file() and (tmp_path / "figures" / "a.png").is_file()
    assert first.html_path == tmp_path / "report.html"
    second = run_report("t", [lambda: _section("b")], tmp_path, progress=False)
    assert "B" in second.html_path.read_text(encoding="utf-8")
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "figures",
        "report.html",
        "summary.json",
        "tables",
    ]


@pytest.mark.parametrize("interrupt", [KeyboardInterrupt, RuntimeError])
def test_an_interrupted_report_leaves_the_old_one_untouched(tmp_path, interrupt):
    run_report("t", [lambda: _section("a")], tmp_path, progress=False)
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}

    def fail() -> Section:
        raise interrupt

    with pytest.raises(interrupt):
        run_report("t", [lambda: _section("a"), fail], tmp_path, progress=False)
    after = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    assert after == before  # same files, same bytes, and no staging folder left behind


def test_an_unwritable_folder_fails_before_any_section_runs(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    ran = []

    def build() -> Section:
        ran.append(True)
        return _section("a")

    with pytest.raises(OSError):
        run_report("t", [build], blocker / "report", progress=False)
    assert not ran


def test_numbers_and_percentages_never_print_a_negative_zero():
    from kds.report import number, percent

    assert number(-0.0004, 3) == "0.000" and number(-0.0006, 3) == "-0.001"
    assert percent(0.99999, 1.0) == "0.0 %"
    assert percent(1.075, 1.0) == "+7.5 %" and percent(0.9, 1.0) == "-10.0 %"


def test_a_table_can_be_csv_only_and_marked_cells_are_highlighted(tmp_path):
    long = pd.DataFrame({"f": [0.1 * k for k in range(500)], "psd": [1.0] * 500})
    short = pd.DataFrame({"name": ["a", "b"], "diff": [0.5, -0.00001]})

    def build() -> Section:
        return Section(
            "s",
            "S",
            tables=[
                Table("long", long, "the long one", index=False, in_page=False),
                Table(
                    "short",
                    short,
                    "the short one",
                    index=False,
                    marked={(0, "diff")},
                    formats={"diff": "+.2f"},
                ),
            ],
        )

    report = run_report("t", [build], tmp_path, progress=False)
    text = report.html_path.read_text(encoding="utf-8")
    assert "tables/long.csv" in text and "49.9" not in text  # linked, not pasted
    assert len((tmp_path / "tables" / "long.csv").read_text().splitlines()) == 501
    assert "<td class='off'>+0.50</td>" in text
    assert "<td>0.00</td>" in text  # -0.00001 as +.2f: no signed zero


def test_the_preamble_can_quote_the_finished_sections(tmp_path):
    def build() -> Section:
        return Section("s", "S", numbers={"x": 4.25})

    report = run_report(
        "t",
        [build],
        tmp_path,
        preamble_html=lambda sections: f"<p>x = {sections[0].numbers['x']}</p>",
        progress=False,
    )
    assert "<p>x = 4.25</p>" in report.html_path.read_text(encoding="utf-8")
