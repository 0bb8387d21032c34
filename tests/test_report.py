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
