"""The command line: one line and status 2 for every user error, checked before computing."""

from __future__ import annotations

import subprocess
import sys

import pytest

from kds.cli import main


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["modes", "--toml", "missing.toml"], "missing.toml: cannot read"),
        (["simulate", "fishhook", "--csv", "no/such/folder/out.csv"], "does not exist"),
        (["ride", "--plot", "no/such/folder/fig.png"], "does not exist"),
    ],
)
def test_user_errors_are_one_line_with_status_2(argv, words, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("kds: error:") and words in err and "\n" not in err


@pytest.mark.parametrize(
    "argv",
    [
        ["ride", "--seeds", "1"],
        ["ride", "--seeds", "-5"],
        ["simulate", "fishhook", "--dt", "0"],
        ["simulate", "fishhook", "--dt", "nan"],
        ["reproduce", "--jobs", "0"],
    ],
)
def test_bad_option_values_are_refused_not_changed(argv, capsys):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert "error: argument" in capsys.readouterr().err


def test_both_suspensions_write_two_csv_files(tmp_path):
    target = tmp_path / "run"  # no suffix: the files still do not overwrite each other
    assert main(["simulate", "bump", "--t-end", "0.5", "--csv", str(target)]) == 0
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == ["run_conventional.csv", "run_kds.csv"]


def test_version_and_module_entry_point():
    out = subprocess.run(
        [sys.executable, "-m", "kds", "--version"], capture_output=True, text=True, check=True
    )
    assert out.stdout.startswith("kds ")
