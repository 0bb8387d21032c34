"""Progress bars: shown on a terminal by default, never elsewhere or with progress=False, and
never changing a number."""

from __future__ import annotations

import contextlib
import io

import numpy as np
import pytest

import kds
from kds import ride
from kds._progress import bar
from kds.cli import main
from kds.errors import InvalidInputError

VKDS = kds.Vehicle.paper()


class _Terminal(io.StringIO):
    """Standard error as a terminal would be (what tqdm asks before it draws)."""

    def isatty(self) -> bool:
        return True


@contextlib.contextmanager
def _on_a_terminal():
    # In the test body: pytest's capture sets sys.stderr again after the fixtures ran.
    stream = _Terminal()
    with contextlib.redirect_stderr(stream):
        yield stream


def _monte_carlo(progress: bool) -> np.ndarray:
    result = ride.rms_acceleration(
        VKDS, "C", 90.0, method="time", seeds=12, duration=1.0, warmup=0.5, progress=progress
    )
    return result.per_seed


def test_monte_carlo_bar_on_a_terminal_and_the_same_values():
    with _on_a_terminal() as terminal:
        shown = _monte_carlo(progress=True)
    drawn = terminal.getvalue()
    assert "Monte-Carlo ride" in drawn and "12/12" in drawn
    with _on_a_terminal() as terminal:
        quiet = _monte_carlo(progress=False)
    assert terminal.getvalue() == ""
    # The bar runs the seeds in chunks; each seed's value depends on that seed alone.
    np.testing.assert_array_equal(shown, quiet)


def test_no_bar_when_standard_error_is_not_a_terminal(capsys):
    _monte_carlo(progress=True)
    ride.rms_vs_speed([VKDS], "C", (50, 90), monte_carlo=False)
    assert capsys.readouterr().err == ""


def test_speed_sweep_bar_on_a_terminal():
    with _on_a_terminal() as terminal:
        ride.rms_vs_speed([VKDS], "C", (50, 70, 90), monte_carlo=False)
    assert "ride RMS" in terminal.getvalue()
    with _on_a_terminal() as terminal:
        ride.rms_vs_speed([VKDS], "C", (50, 70, 90), monte_carlo=False, progress=False)
    assert terminal.getvalue() == ""


def test_cli_bar_and_no_progress(capsys):
    argv = ["ride", "--suspension", "kds", "--road-class", "C", "--speed", "90", "--seeds", "4"]
    with _on_a_terminal() as terminal:
        assert main([*argv, "--duration", "1"]) == 0
    assert "ride RMS" in terminal.getvalue()
    with _on_a_terminal() as terminal:
        assert main([*argv, "--duration", "1", "--no-progress"]) == 0
    assert terminal.getvalue() == ""


@pytest.mark.parametrize("value", [None, 1, "yes"])
def test_progress_must_be_a_bool(value):
    with pytest.raises(InvalidInputError, match="progress"):
        bar(range(2), progress=value, desc="x")
    with pytest.raises(InvalidInputError, match="progress"):
        ride.rms_acceleration(VKDS, "C", 90.0, progress=value)
