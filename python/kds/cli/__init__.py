"""The ``kds`` command line: the common jobs on the paper preset or a vehicle TOML file.

Every command that analyses a vehicle takes ``--suspension``, ``--toml FILE`` and
``--set NAME=VALUE`` (repeatable: a parameter by its MODEL.md symbol, SI units; ``kds
parameters`` lists them). A user error (a bad option, a missing or unreadable file, a refused
parameter) prints one line ``kds: error: ...`` and exits with status 2; Ctrl-C exits with 130.
Output files are checked for writability before any computation starts. Warnings print once,
as ``kds: warning: ...``. Long work shows a progress bar on a terminal (``--no-progress``:
none).
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from typing import Any

from kds import __version__
from kds.cli._parser import Formatter, Parser
from kds.cli.handling import add_handling
from kds.cli.identify import add_identify
from kds.cli.modes import add_modes, add_spectrum
from kds.cli.optimize import add_optimize
from kds.cli.parameters import add_parameters
from kds.cli.reproduce import add_reproduce
from kds.cli.ride import add_ride
from kds.cli.simulate import add_simulate
from kds.cli.study import add_study
from kds.errors import KdsError

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="kds", description=__doc__, formatter_class=Formatter)
    parser.add_argument("--version", action="version", version=f"kds {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    add_reproduce(sub)
    add_modes(sub)
    add_spectrum(sub)
    add_simulate(sub)
    add_handling(sub)
    add_ride(sub)
    add_parameters(sub)
    add_study(sub)
    add_identify(sub)
    add_optimize(sub)
    return parser


def _show_once(seen: set[str]) -> Callable[..., None]:
    def show(message: Warning | str, category: type[Warning], *_: Any, **__: Any) -> None:
        text = str(message)
        if text not in seen:
            seen.add(text)
            print(f"kds: warning: {text}", file=sys.stderr)

    return show


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 2 user error, 130 interrupted)."""
    args = build_parser().parse_args(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("always")  # every warning reaches show_once, which dedupes
        warnings.showwarning = _show_once(set())
        try:
            return int(args.run(args))
        except BrokenPipeError:  # `kds modes | head`: the reader left; nothing to report
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - the interpreter closes it
            return 0
        except (KdsError, OSError) as exc:
            print(f"kds: error: {exc}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("kds: interrupted", file=sys.stderr)
            return 130
