"""The command line: one line and status 2 for every user error, checked before computing."""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import warnings

import numpy as np
import pytest

import kds
from kds import cli, handling, ride, scenarios
from kds.cli import build_parser, main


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


# ---- every option documented; one-line errors -------------------------------------------------


def _parsers(parser, prefix="kds"):
    yield prefix, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, child in action.choices.items():
                yield from _parsers(child, f"{prefix} {name}")


def test_every_option_has_help_with_its_default():
    for command, parser in _parsers(build_parser()):
        formatter = parser._get_formatter()
        for action in parser._actions:
            if not action.option_strings or isinstance(
                action, (argparse._HelpAction, argparse._VersionAction)
            ):
                continue
            text = formatter._get_help_string(action)
            assert action.help and action.help != action.dest, (
                f"{command} {action.option_strings[0]} has no help"
            )
            if not (isinstance(action, argparse._StoreTrueAction) or action.required):
                assert "default" in text, f"{command} {action.option_strings[0]}: {text!r}"


def test_every_help_page_prints(capsys):
    for command, _ in _parsers(build_parser()):
        with pytest.raises(SystemExit) as info:
            main([*command.split()[1:], "--help"])
        assert info.value.code == 0
        assert "usage:" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["modes", "--set", "nope=1"], "'nope' is not a parameter"),
        (["modes", "--set", "P_0"], "is not NAME=VALUE"),
        (["modes", "--set", "P_0=abc"], "is not a number"),
        (["ride", "--set", "m_s=nan"], "must be finite"),
        (["simulate", "fishhook", "--amplitude", "x"], "is not a number"),
        (["simulate"], "required"),
    ],
)
def test_usage_errors_are_one_line(argv, words, capsys):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error:" in err and words in err


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["modes", "--set", "m_s=-1"], "m_s must be > 0"),
        (["reproduce", "--set", "m_s=-1", "--out", "r"], "m_s must be > 0"),
        (["handling", "--set", "h=0"], "h"),
        (["simulate", "bump", "--side", "right"], "side"),
        (["simulate", "fishhook", "--t-peak", "0.5"], "t_peak"),
    ],
)
def test_refused_values_are_one_line_before_computing(argv, words, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("kds: error:") and words in err and "\n" not in err
    assert not (tmp_path / "r").exists()  # reproduce stopped before writing anything


def test_warnings_print_once(monkeypatch, capsys):
    def twice(args):
        for _ in range(2):
            warnings.warn("the same thing", UserWarning, stacklevel=1)
        return 0

    monkeypatch.setattr(cli.modes, "_spectrum", twice)
    assert main(["spectrum"]) == 0
    assert capsys.readouterr().err == "kds: warning: the same thing\n"


def test_simulation_warnings_print_once_under_their_vehicle(capsys):
    argv = ["simulate", "fishhook", "--suspension", "kds", "--set", "P_0=2.1e6", "--t-end", "3"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    lines = [line for line in captured.out.splitlines() if "warning:" in line]
    assert lines and len(lines) == len(set(lines))
    assert "below its precharge" in lines[0] and captured.err == ""


# ---- what the commands compute ---------------------------------------------------------------


def test_modes_default_to_the_papers_band(capsys):
    assert main(["modes"]) == 0
    assert "band 0-30 Hz" in capsys.readouterr().out.splitlines()[0]


def test_set_changes_the_vehicle(capsys):
    assert main(["modes", "--set", "P_0=3e6", "--format", "json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    rolls = [m["frequency_hz"] for m in shown["modes"] if m["label"] == "roll"]
    expected = kds.Vehicle.paper().replace(P_0=3e6).modes(band_hz=(0, 30)).by_label("roll")
    assert rolls == pytest.approx([expected[0].frequency_hz], rel=1e-12)
    assert rolls[0] != pytest.approx(kds.Vehicle.paper().modes().by_label("roll")[0].frequency_hz)


def test_ride_is_unweighted_by_default_and_prints_no_nan(capsys):
    assert main(["ride", "--road-class", "C", "--speed", "90"]) == 0
    out = capsys.readouterr().out
    heading, header = out.splitlines()[:2]
    assert "unweighted" in heading
    assert header.split() == ["suspension", "road_class", "speed_kmh", "spectral"]
    assert "nan" not in out.lower()
    value = ride.rms_acceleration(kds.Vehicle.paper(), "C", 90.0).value
    assert f"{value:.4f}" in out


def test_ride_weighted_with_monte_carlo_shows_its_columns(capsys):
    argv = ["ride", "--road-class", "C", "--speed", "90", "--weighting", "Wk", "--seeds", "2"]
    assert main([*argv, "--duration", "1", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "Wk-weighted" in out.splitlines()[0]
    assert {"mc", "ci_low", "ci_high", "comfort"} <= set(out.splitlines()[1].split())
    assert "nan" not in out.lower()


def _peak_roll(out: str) -> float:
    return float(re.search(r"peak \|roll\| ([0-9.]+) deg", out).group(1))


def test_scenario_amplitude_option_scales_the_linear_response(capsys):
    base = ["simulate", "fishhook", "--suspension", "kds", "--dynamics", "linear"]
    assert main([*base, "--amplitude", "2.0"]) == 0
    small = _peak_roll(capsys.readouterr().out)
    assert main([*base, "--amplitude", "4.0"]) == 0
    large = _peak_roll(capsys.readouterr().out)
    assert large == pytest.approx(2 * small, abs=2e-3)  # printed to 1e-3 deg


def test_simulate_prints_the_dynamic_tyre_load_ratio(capsys):
    assert main(["simulate", "warp", "--suspension", "conventional", "--t-end", "2"]) == 0
    out = capsys.readouterr().out
    low, high = map(float, re.search(r"ratio ([-+0-9.]+) \(.*to ([-+0-9.]+)", out).groups())
    r = kds.Vehicle.paper("conventional").simulate(scenarios.warp(), t_end=2.0)
    ratios = np.stack([r[f"tyre_load_ratio_{w}"] for w in "ABCD"])
    assert low == pytest.approx(ratios.min(), abs=1e-3)
    assert high == pytest.approx(ratios.max(), abs=1e-3)


def test_handling_prints_the_module_figures(capsys):
    assert main(["handling", "--format", "json", "--lateral-g", "0.3"]) == 0
    shown = json.loads(capsys.readouterr().out)
    for vehicle in (kds.Vehicle.paper("conventional"), kds.Vehicle.paper()):
        h = handling.handling(vehicle, lateral_g=0.3)
        column = shown[vehicle.suspension]
        assert column["roll gradient (deg/g)"] == pytest.approx(h.roll_gradient_deg_per_g)
        assert column["warp stiffness (N m/rad)"] == pytest.approx(h.warp_stiffness)
        assert column["tyre load ratio A, 0.3 g corner"] == pytest.approx(
            h.tyre_load_ratio_corner["A"]
        )


def test_parameters_show_the_changed_value(capsys):
    assert main(["parameters", "--suspension", "kds", "--set", "P_0=3e6", "--format", "csv"]) == 0
    rows = {line.split(",")[0]: line for line in capsys.readouterr().out.splitlines()}
    assert ",3000000.0," in rows["P_0"]


def test_spectrum_shows_decays_as_time_constants(capsys):
    assert main(["spectrum", "--suspension", "kds"]) == 0
    out = capsys.readouterr().out
    assert "zero root" in out and "real" in out
    assert "nan" not in out.lower() and "-1.0000" not in out


def test_study_run_with_set_is_another_study(tmp_path, capsys):
    spec = tmp_path / "tiny.toml"
    spec.write_text(
        '[study]\nname = "tiny"\n[factors]\nK_h_f = { levels = [15e3, 20e3] }\n'
        '[[analysis]]\nkind = "modes"\n'
    )
    assert main(["study", "run", str(spec), "--out", str(tmp_path / "a"), "--quiet"]) == 0
    changed = ["study", "run", str(spec), "--out", str(tmp_path / "b"), "--set", "P_0=3e6"]
    assert main([*changed, "--no-progress"]) == 0
    from kds import study

    a, b = study.load(tmp_path / "a"), study.load(tmp_path / "b")
    roll = kds.Vehicle.paper().replace(P_0=3e6, K_h_f=15e3).modes().by_label("roll")[0]
    assert b["modes.roll.f_hz"].iloc[0] == pytest.approx(roll.frequency_hz, rel=1e-9)
    assert a["modes.roll.f_hz"].iloc[0] != pytest.approx(roll.frequency_hz, rel=1e-3)


def test_ride_tyre_load_column_is_the_worst_wheel(capsys):
    argv = ["ride", "--suspension", "kds", "--road-class", "C", "--speed", "90", "--tyre-load"]
    assert main([*argv, "--seeds", "2", "--duration", "2", "--format", "csv"]) == 0
    rows = capsys.readouterr().out.splitlines()
    column = rows[0].split(",").index("tyre_load_rms")
    shown = float(rows[1].split(",")[column])
    rms = handling.tyre_load_rms(kds.Vehicle.paper(), "C", 90.0, seeds=2, duration=2.0)
    assert shown == pytest.approx(max(rms.values()), rel=1e-12)
