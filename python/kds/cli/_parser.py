"""What every command shares: the parser and its help formatter, the vehicle options
(``--suspension``, ``--toml``, ``--set``), argument types that name the limit they break, and
the checks of output paths made before anything is computed."""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from kds.errors import InvalidInputError
from kds.parameters import PARAMETERS
from kds.vehicle import SUSPENSIONS, Vehicle


class Parser(argparse.ArgumentParser):
    """A usage error is one line too, pointing to the command's --help."""

    def error(self, message: str) -> Any:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class Formatter(argparse.RawDescriptionHelpFormatter):
    """Help that states every option's default: appended unless the text already says it, or
    the option is a flag (off by default) or has no default (its help says what happens)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if (
            "default" in text
            or not action.option_strings
            or any(action.default is empty for empty in (None, False, argparse.SUPPRESS))
            or isinstance(action, argparse._HelpAction | argparse._VersionAction)
        ):
            return text
        values = action.default if isinstance(action.default, list) else [action.default]
        shown = " ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in values)
        return f"{text} (default: {shown})"


def assignment(text: str) -> tuple[str, float]:
    """``NAME=VALUE`` of ``--set``: a known parameter and a finite number."""
    name, sep, value = text.partition("=")
    name = name.strip()
    if not sep:
        raise argparse.ArgumentTypeError(f"{text!r} is not NAME=VALUE (e.g. P_0=3e6)")
    if name not in PARAMETERS:
        raise argparse.ArgumentTypeError(
            f"{name!r} is not a parameter; `kds parameters` lists them"
        )
    try:
        number = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{name}: {value!r} is not a number") from None
    if not math.isfinite(number):
        raise argparse.ArgumentTypeError(f"{name}: must be finite, got {value}")
    return name, number


def add_vehicle_options(
    parser: argparse.ArgumentParser, default: str = "both", both: bool = True
) -> None:
    choices = ("both", *SUSPENSIONS) if both else SUSPENSIONS
    parser.add_argument(
        "--suspension",
        choices=choices,
        default=default,
        help="kds (the VKDS), conventional (the VCS)" + (" or both" if both else ""),
    )
    parser.add_argument(
        "--toml",
        metavar="FILE",
        help="vehicle file, as Vehicle.to_toml writes (default: the paper preset)",
    )
    add_set_option(parser)


def add_set_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--set",
        type=assignment,
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="change a parameter (SI units; repeatable), e.g. --set P_0=3e6 "
        "(default: none changed)",
    )


def add_progress_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar (one is shown only on a terminal anyway)",
    )


def vehicles_of(args: argparse.Namespace) -> list[Vehicle]:
    if args.toml:
        base = Vehicle.from_toml(args.toml)
        names = [base.suspension] if args.suspension == "both" else [args.suspension]
        fleet = [base if n == base.suspension else base.replace(suspension=n) for n in names]
    else:
        names = list(SUSPENSIONS[::-1]) if args.suspension == "both" else [args.suspension]
        fleet = [Vehicle.paper(n) for n in names]
    changes = dict(args.set)
    return [v.replace(**changes) for v in fleet] if changes else fleet


def _number(kind: str, test: Callable[[float], bool]) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not (math.isfinite(value) and test(value)):
            raise argparse.ArgumentTypeError(f"must be {kind}, got {text}")
        return value

    return parse


positive = _number("finite and > 0", lambda v: v > 0)
finite = _number("finite", lambda v: True)
nonnegative = _number("finite and >= 0", lambda v: v >= 0)


def count(
    minimum: int, exclude: tuple[int, ...] = (), maximum: int | None = None
) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if value < minimum or value in exclude or (maximum is not None and value > maximum):
            extra = f" and not {', '.join(map(str, exclude))}" if exclude else ""
            upto = f" and <= {maximum}" if maximum is not None else ""
            raise argparse.ArgumentTypeError(
                f"must be an integer >= {minimum}{upto}{extra}, got {text}"
            )
        return value

    return parse


def check_writable(option: str, path: Path) -> None:
    """Refuse an output path that cannot be written, before the computation starts."""
    folder = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise InvalidInputError.of(option, f"{path} is a folder, not a file")
    if not folder.is_dir():
        raise InvalidInputError.of(option, f"folder {folder} does not exist")
    if not os.access(folder, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise InvalidInputError.of(option, f"{path} cannot be written (permission denied)")


def check_folder(option: str, path: Path) -> None:
    """Refuse an output folder that is a file or cannot be made, before computing."""
    if path.exists() and not path.is_dir():
        raise InvalidInputError.of(option, f"{path} is a file, not a folder")
    existing = path
    while not existing.exists():  # the nearest existing ancestor: the folder is made there
        existing = existing.parent
    if not existing.is_dir():
        raise InvalidInputError.of(option, f"{existing} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise InvalidInputError.of(option, f"{existing} cannot be written (permission denied)")


def check_figure_format(path: Path) -> None:
    """Refuse a figure file whose suffix matplotlib cannot write (before computing)."""
    from matplotlib.backend_bases import FigureCanvasBase

    formats = FigureCanvasBase.get_supported_filetypes()
    suffix = path.suffix[1:].lower()
    if suffix not in formats:
        listed = ", ".join(sorted(formats))
        raise InvalidInputError.of(
            "--plot", f"{path}: unknown figure format {suffix or '(none)'!r}; use one of {listed}"
        )
