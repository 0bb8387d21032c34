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
import inspect
import json
import math
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from kds import __version__, handling, modal, ride, scenarios
from kds._validation import MAX_THREADS
from kds.errors import InvalidInputError, KdsError
from kds.parameters import PARAMETERS, parameter_table
from kds.ride import WEIGHTINGS
from kds.simulation import DYNAMICS, SimulationWarning, simulate_batch
from kds.simulation import METHODS as SIM_METHODS
from kds.vehicle import SUSPENSIONS, Vehicle

# ---- shared options --------------------------------------------------------------------------


class _Parser(argparse.ArgumentParser):
    """A usage error is one line too, pointing to the command's --help."""

    def error(self, message: str) -> Any:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class _Formatter(argparse.RawDescriptionHelpFormatter):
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


def _assignment(text: str) -> tuple[str, float]:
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


def _add_vehicle_options(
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
    _add_set_option(parser)


def _add_set_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--set",
        type=_assignment,
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="change a parameter (SI units; repeatable), e.g. --set P_0=3e6 "
        "(default: none changed)",
    )


def _add_progress_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar (one is shown only on a terminal anyway)",
    )


def _vehicles(args: argparse.Namespace) -> list[Vehicle]:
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


_positive = _number("finite and > 0", lambda v: v > 0)
_finite = _number("finite", lambda v: True)
_nonnegative = _number("finite and >= 0", lambda v: v >= 0)


def _count(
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


def _check_writable(option: str, path: Path) -> None:
    """Refuse an output path that cannot be written, before the computation starts."""
    folder = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise InvalidInputError.of(option, f"{path} is a folder, not a file")
    if not folder.is_dir():
        raise InvalidInputError.of(option, f"folder {folder} does not exist")
    if not os.access(folder, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise InvalidInputError.of(option, f"{path} cannot be written (permission denied)")


def _check_folder(option: str, path: Path) -> None:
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


def _check_figure_format(path: Path) -> None:
    """Refuse a figure file whose suffix matplotlib cannot write (before computing)."""
    from matplotlib.backend_bases import FigureCanvasBase

    formats = FigureCanvasBase.get_supported_filetypes()
    suffix = path.suffix[1:].lower()
    if suffix not in formats:
        listed = ", ".join(sorted(formats))
        raise InvalidInputError.of(
            "--plot", f"{path}: unknown figure format {suffix or '(none)'!r}; use one of {listed}"
        )


# ---- kds parameters --------------------------------------------------------------------------


def _parameters(args: argparse.Namespace) -> int:
    catalogue = parameter_table()
    table = catalogue[["unit", "section", "plausible"]].copy()
    for vehicle in _vehicles(args):
        table[vehicle.suspension] = [
            vehicle.params[n] if PARAMETERS[n].used_for(vehicle.suspension) else math.nan
            for n in table.index
        ]
    table["description"] = catalogue["description"]
    if args.format == "csv":
        print(table.to_csv(), end="")
        return 0
    shown = table.copy()
    for column in shown.columns[3:-1]:
        shown[column] = [f"{v:.6g}" if math.isfinite(v) else "-" for v in shown[column]]
    shown["plausible"] = [f"[{lo:.3g}, {hi:.3g}]" for lo, hi in table["plausible"]]
    print("parameters by MODEL.md symbol (SI units); '-': not read by that vehicle")
    print(shown.to_string())
    return 0


def _add_parameters(sub: Any) -> None:
    par = sub.add_parser(
        "parameters",
        help="the parameter catalogue: units, plausible ranges and the vehicle's values",
        formatter_class=_Formatter,
    )
    _add_vehicle_options(par)
    par.add_argument("--format", choices=("table", "csv"), default="table", help="output")
    par.set_defaults(run=_parameters)


# ---- kds spectrum ----------------------------------------------------------------------------

#: An eigenvalue this small relative to the largest is a zero root (a conserved quantity).
_ZERO_ROOT = 1e-9


def _spectrum(args: argparse.Namespace) -> int:
    for vehicle in _vehicles(args):
        lam = vehicle.linearize().eigenvalues()
        zero = _ZERO_ROOT * float(np.max(np.abs(lam)))
        print(f"{vehicle.suspension} vehicle: {vehicle.n_states} states, linear spectrum")
        print(f"  {'f (Hz)':>10}  {'zeta':>8}  {'tau (s)':>10}  {'Re (1/s)':>12}  {'Im (1/s)':>12}")
        for value in lam:
            if value.imag < 0:
                continue
            if abs(value) <= zero:  # not a mode: a quantity the model conserves
                print(f"  {'-':>10}  {'-':>8}  {'inf':>10}  {0.0:12.4g}  {0.0:12.4g}  zero root")
            elif value.imag == 0:  # non-oscillatory: a decay of time constant tau
                tau = -1.0 / value.real
                print(f"  {'-':>10}  {'-':>8}  {tau:10.4g}  {value.real:12.4g}  {0.0:12.4g}  real")
            else:
                f_hz = abs(value) / (2 * np.pi)
                zeta = -value.real / abs(value)
                print(
                    f"  {f_hz:10.3f}  {zeta:8.4f}  {'-':>10}  {value.real:12.4g}  "
                    f"{value.imag:12.4g}"
                )
        print()
    return 0


def _add_spectrum(sub: Any) -> None:
    spectrum = sub.add_parser(
        "spectrum",
        help="eigenvalues of the linear model: f (Hz) and damping ratio, or a time constant",
        formatter_class=_Formatter,
    )
    _add_vehicle_options(spectrum)
    spectrum.set_defaults(run=_spectrum)


# ---- kds reproduce ---------------------------------------------------------------------------


def _reproduce(args: argparse.Namespace) -> int:
    # Imported here: the report pulls in matplotlib, which the other commands do not need.
    from kds.reproduce import Options, reproduce

    _check_folder("--out", Path(args.out))
    suspensions = SUSPENSIONS[::-1] if args.suspension == "both" else (args.suspension,)
    options = Options(
        out_dir=Path(args.out),
        suspensions=tuple(suspensions),
        toml=args.toml,
        quick=args.quick,
        jobs=args.jobs,
        progress=not args.no_progress,
        overrides=dict(args.set),
    )
    options.vehicles()  # a refused --set or --toml: one line, before any section runs
    report = reproduce(options)
    print(f"report: {report.html_path}  ({len(report.files)} files in {report.out_dir})")
    print("time per section:")
    print(report.timing_table())
    return 0


def _add_reproduce(sub: Any) -> None:
    rep = sub.add_parser(
        "reproduce",
        help="the paper's whole analysis as an HTML report with PNG figures and CSV tables",
        formatter_class=_Formatter,
    )
    rep.add_argument("--out", default="report", help="output folder")
    _add_vehicle_options(rep)
    rep.add_argument("--quick", action="store_true", help="fewer seeds, coarser landscape")
    rep.add_argument(
        "--jobs",
        type=_count(1, maximum=MAX_THREADS),
        help="worker threads (default: all cores or RAYON_NUM_THREADS)",
    )
    _add_progress_option(rep)
    rep.set_defaults(run=_reproduce)


# ---- kds modes -------------------------------------------------------------------------------


def _modes(args: argparse.Namespace) -> int:
    (vehicle,) = _vehicles(args)
    band = args.band if len(args.band) > 1 else args.band[0]
    result = modal.modes(vehicle, method=args.method, band_hz=band, lines=args.lines)
    if args.format == "json":
        print(result.to_json())
    elif args.format == "csv":
        print(result.to_frame().to_csv(), end="")
    else:
        band_text = (
            "all" if result.band_hz is None else f"{result.band_hz[0]:g}-{result.band_hz[1]:g} Hz"
        )
        print(
            f"{vehicle.suspension} vehicle, method {result.method}, {result.lines} lines, "
            f"band {band_text}"
        )
        if result.winding is not None:
            print(
                f"certificate: winding {result.winding} + poles {result.poles} = "
                f"{result.winding + (result.poles or 0)} roots, found {len(result.roots)}"
            )
        if result.method == "paper":
            print(
                f"Nelder-Mead missed {len(result.missed)} of the certified roots: "
                + ", ".join(f"{z:.4g}" for z in result.missed)
            )
        print(result.to_frame().to_string())
    return 0


def _add_modes(sub: Any) -> None:
    modes = sub.add_parser(
        "modes",
        help="natural frequencies, damping ratios and mode shapes (the paper's Table 1)",
        formatter_class=_Formatter,
    )
    _add_vehicle_options(modes, default="kds", both=False)
    modes.add_argument(
        "--method",
        choices=modal.METHODS,
        default="eig",
        help="eig: eigenvalues of A; det: certified roots of det(sI - A(s)); paper: the "
        "paper's Nelder-Mead",
    )
    modes.add_argument(
        "--lines",
        choices=modal.LINES,
        default="lumped",
        help="line model of the pipes (distributed: det and paper only)",
    )
    modes.add_argument("--format", choices=("table", "csv", "json"), default="table", help="output")
    modes.add_argument(
        "--band",
        "--band-hz",  # its former name
        type=_nonnegative,
        nargs="+",
        default=list(modal.BAND_HZ),
        metavar="F",
        help="natural-frequency band in Hz: F_HI or F_LO F_HI (the paper's)",
    )
    modes.set_defaults(run=_modes)


# ---- kds ride --------------------------------------------------------------------------------


def _ride_heading(args: argparse.Namespace, weighting: str | None) -> str:
    measure = (
        "unweighted (the paper's Fig. 16 measure; ISO 2631 comfort needs --weighting Wk)"
        if weighting is None
        else f"ISO 2631-1 {weighting}-weighted"
    )
    method = "exact spectral value"
    if args.seeds > 0:
        method += f", and Monte Carlo over {args.seeds} seeds x {args.duration:g} s (95 % CI)"
    text = f"RMS vertical acceleration of the body at its CG (m/s^2), {measure}; {method}"
    if args.tyre_load:
        seeds, duration = _tyre_load_runs(args)
        text += (
            f"; tyre_load_rms: the RMS dynamic tyre load ratio of the worst wheel (dynamic over "
            f"static load), Monte Carlo over {seeds} roads x {duration:g} s"
        )
    return text


def _tyre_load_runs(args: argparse.Namespace) -> tuple[int, float]:
    """Roads and record (s) of --tyre-load: --seeds and --duration, or kds.handling's."""
    if args.seeds > 0:
        return args.seeds, args.duration
    return handling.DEFAULT_TYRE_LOAD_SEEDS, handling.DEFAULT_TYRE_LOAD_DURATION


def _ride(args: argparse.Namespace) -> int:
    if args.plot:
        _check_writable("--plot", Path(args.plot))
        _check_figure_format(Path(args.plot))
    weighting = None if args.weighting == "none" else args.weighting
    vehicles = _vehicles(args)
    df = ride.rms_vs_speed(
        vehicles,
        args.road_class,
        args.speed,
        weighting,
        monte_carlo=args.seeds > 0,
        seeds=args.seeds if args.seeds > 0 else 2,
        duration=args.duration,
        progress=not args.no_progress,
    )
    if args.tyre_load:
        seeds, duration = _tyre_load_runs(args)
        by_suspension = {v.suspension: v for v in vehicles}
        df["tyre_load_rms"] = [
            max(
                handling.tyre_load_rms(
                    by_suspension[str(suspension)],
                    str(road_class),
                    float(speed),
                    seeds,
                    duration,
                    progress=not args.no_progress,
                ).values()
            )
            for suspension, road_class, speed in zip(
                df["suspension"], df["road_class"], df["speed_kmh"]
            )
        ]
    shown = df.dropna(axis=1, how="all")  # no Monte Carlo: no mc / ci columns of NaN
    if args.seeds == 0:
        shown = shown.drop(columns="n_seeds")
    if weighting != "Wk":  # the ISO 2631 reactions are for the Wk-weighted value only
        shown = shown.drop(columns="comfort")
    if args.format == "csv":
        print(shown.to_csv(index=False), end="")
    else:
        print(_ride_heading(args, weighting))
        print(
            shown.to_string(
                index=False,
                float_format=lambda v: f"{v:.4f}",
                formatters={"speed_kmh": lambda v: f"{v:g}"},
            )
        )
    if args.plot:
        from kds.plots.ride import rms_vs_speed  # matplotlib only when a figure is asked for

        rms_vs_speed(df, title=f"RMS acceleration ({weighting or 'unweighted'})").savefig(args.plot)
        print(f"figure written to {args.plot}")
    return 0


def _add_ride(sub: Any) -> None:
    parser = sub.add_parser(
        "ride",
        help="RMS body acceleration on ISO 8608 roads against speed (m/s^2; the paper's Fig. 16)",
        formatter_class=_Formatter,
    )
    _add_vehicle_options(parser)
    parser.add_argument(
        "--road-class",
        nargs="+",
        default=["A", "B", "C", "D"],
        help="ISO 8608 classes (A-H) or the paper's names (smooth, medium-smooth, "
        "medium-rough, rough)",
    )
    parser.add_argument(
        "--speed", nargs="+", type=_positive, default=[50.0, 60.0, 70.0, 80.0, 90.0], help="km/h"
    )
    parser.add_argument(
        "--weighting",
        choices=("none", *WEIGHTINGS),
        default="none",
        help="ISO 2631-1 frequency weighting; none is the paper's unweighted RMS",
    )
    parser.add_argument(
        "--seeds",
        type=_count(0, exclude=(1,)),
        default=0,
        help="Monte-Carlo seeds, 0 (exact spectral value only) or at least 2",
    )
    parser.add_argument(
        "--duration", type=_positive, default=10.0, help="Monte-Carlo record per seed (s)"
    )
    parser.add_argument(
        "--tyre-load",
        action="store_true",
        help="add the RMS dynamic tyre load ratio of the worst wheel (Monte Carlo over "
        f"--seeds roads of --duration s; {handling.DEFAULT_TYRE_LOAD_SEEDS} roads of "
        f"{handling.DEFAULT_TYRE_LOAD_DURATION:g} s when --seeds is 0; a few s a row)",
    )
    parser.add_argument("--format", choices=("table", "csv"), default="table", help="output")
    parser.add_argument("--plot", metavar="FILE", help="write the figure to FILE (default: none)")
    _add_progress_option(parser)
    parser.set_defaults(run=_ride)


# ---- kds simulate ----------------------------------------------------------------------------

#: Scenario arguments that are no command-line option: --t-end gives the run's duration.
_NOT_OPTIONS = ("duration",)


def _parameter_help(function: Callable[..., Any]) -> dict[str, str]:
    """Each argument's description from a numpydoc ``Parameters`` section (one place: the
    scenario functions document their arguments, the CLI reuses the text)."""
    doc = inspect.getdoc(function) or ""
    section = doc.split("Parameters\n----------\n", 1)[-1].split("\n\n", 1)[0]
    out: dict[str, str] = {}
    names: list[str] = []
    for line in section.splitlines():
        if line and not line.startswith(" "):
            names = [n.strip() for n in line.split(":", 1)[0].split(",")]
        elif names:
            for name in names:
                out[name] = f"{out.get(name, '')} {line.strip()}".strip()
    return out


def _add_scenario_options(parser: argparse.ArgumentParser, make: Callable[..., Any]) -> None:
    described = _parameter_help(make)
    for name, p in inspect.signature(make).parameters.items():
        if name in _NOT_OPTIONS:
            continue
        option = "--" + name.replace("_", "-")
        text = described.get(name, name).replace("%", "%%")
        if isinstance(p.default, str):  # the scenario function checks it and names the choices
            parser.add_argument(option, dest=name, default=p.default, help=text)
        else:
            parser.add_argument(
                option, dest=name, type=_finite, default=float(p.default), help=text
            )


def _tyre_load_extremes(result: Any) -> tuple[float, str, float, float, str, float]:
    """The lowest and highest tyre load ratio over the wheels and the run, with where/when."""
    lows, highs = [], []
    for wheel in handling.WHEELS:
        ratio = result[f"tyre_load_ratio_{wheel}"]
        i, j = int(np.argmin(ratio)), int(np.argmax(ratio))
        lows.append((float(ratio[i]), wheel, float(result.t[i])))
        highs.append((float(ratio[j]), wheel, float(result.t[j])))
    low, high = min(lows), max(highs)
    return (*low, *high)


def _simulate(args: argparse.Namespace) -> int:
    make = getattr(scenarios, args.scenario)
    scenario = make(**{name: getattr(args, name) for name in _scenario_arguments(make)})
    vehicles = _vehicles(args)
    if args.csv and Path(args.csv).is_dir():
        raise InvalidInputError.of("--csv", f"{args.csv} is a folder, not a file")
    csv_paths = _csv_paths(args.csv, [v.suspension for v in vehicles]) if args.csv else {}
    for path in csv_paths.values():
        _check_writable("--csv", path)
    with warnings.catch_warnings():
        # Each run's warnings print below its line, naming the vehicle: not twice.
        warnings.simplefilter("ignore", SimulationWarning)
        results = simulate_batch(
            [(v, scenario) for v in vehicles],
            t_end=args.t_end,
            dt=args.dt,
            method=args.method,
            dynamics=args.dynamics,
        )
    print(f"{scenario} ({args.dynamics} model, {args.method})")
    for vehicle, r in zip(vehicles, results):
        roll = np.degrees(np.max(np.abs(r["roll"])))
        low, low_wheel, low_t, high, high_wheel, high_t = _tyre_load_extremes(r)
        print(
            f"{vehicle.suspension}: to {r.t[-1]:g} s, {r.stats['steps']} steps; "
            f"peak |roll| {roll:.3f} deg, peak |roll rate| "
            f"{np.degrees(np.max(np.abs(r['roll_rate']))):.3f} deg/s; dynamic tyre load ratio "
            f"{low:+.3f} ({low_wheel}, {low_t:.2f} s) to {high:+.3f} ({high_wheel}, "
            f"{high_t:.2f} s){' - a wheel lifts' if low <= -1 else ''}"
        )
        for message in dict.fromkeys(r.warnings):
            print(f"  warning: {message}")
        if args.csv:
            path = csv_paths[vehicle.suspension]
            r.to_frame().to_csv(path)
            print(f"  wrote {path}")
    return 0


def _scenario_arguments(make: Callable[..., Any]) -> list[str]:
    return [n for n in inspect.signature(make).parameters if n not in _NOT_OPTIONS]


def _csv_paths(csv: str, suspensions: list[str]) -> dict[str, Path]:
    """One file per vehicle: FILE itself for one, FILE's stem + _<suspension> for several."""
    path = Path(csv)
    if len(suspensions) == 1:
        return {suspensions[0]: path}
    suffix = path.suffix or ".csv"
    return {s: path.with_name(f"{path.stem}_{s}{suffix}") for s in suspensions}


def _add_simulate(sub: Any) -> None:
    sim = sub.add_parser(
        "simulate",
        help="time-domain run of a MODEL.md scenario: peak roll, tyre load ratios; CSV",
        formatter_class=_Formatter,
    )
    kinds = sim.add_subparsers(dest="scenario", required=True, metavar="SCENARIO")
    for name in scenarios.MANOEUVRES:
        make = getattr(scenarios, name)
        summary = (inspect.getdoc(make) or name).split("\n\n", 1)[0].replace("\n", " ")
        one = kinds.add_parser(name, help=summary, description=summary, formatter_class=_Formatter)
        _add_scenario_options(one, make)
        _add_vehicle_options(one)
        one.add_argument("--method", choices=SIM_METHODS, default="rk4", help="integrator")
        one.add_argument(
            "--dynamics", choices=DYNAMICS, default="nonlinear", help="equations integrated"
        )
        one.add_argument(
            "--t-end", type=_positive, help="end time in s (default: the scenario's duration)"
        )
        one.add_argument(
            "--dt", type=_positive, help="step in s (default: the largest safe RK4 step)"
        )
        one.add_argument(
            "--csv", metavar="FILE", help="write every channel to FILE (default: none)"
        )
        one.set_defaults(run=_simulate)


# ---- kds handling ----------------------------------------------------------------------------


def _handling(args: argparse.Namespace) -> int:
    figures = [handling.handling(v, args.lateral_g, args.warp) for v in _vehicles(args)]
    table = handling.handling_table(figures)
    if args.format == "csv":
        print(table.to_csv(), end="")
    elif args.format == "json":
        print(json.dumps(table.to_dict(), indent=2))
    else:
        print(
            "quasi-static figures from the linear model (after the transients, before the "
            "circuit's slow leakage equalization; see `python -c 'import kds.handling; "
            "help(kds.handling)'`), tyres included; tyre load ratio = dynamic over static "
            "load (-1: the wheel lifts)"
        )
        print(table.to_string(float_format=lambda v: f"{v:.4g}"))
    return 0


def _add_handling(sub: Any) -> None:
    parser = sub.add_parser(
        "handling",
        help="roll gradient (deg/g), roll and warp stiffness (N m/rad), tyre load ratios",
        formatter_class=_Formatter,
    )
    _add_vehicle_options(parser)
    parser.add_argument(
        "--lateral-g",
        type=_positive,
        default=handling.DEFAULT_LATERAL_G,
        help="steady lateral acceleration (g) of the corner whose tyre loads are shown",
    )
    parser.add_argument(
        "--warp",
        type=_positive,
        default=handling.DEFAULT_WARP_M,
        help="road warp amplitude (m) whose tyre loads are shown",
    )
    parser.add_argument(
        "--format", choices=("table", "csv", "json"), default="table", help="output"
    )
    parser.set_defaults(run=_handling)


# ---- kds study -------------------------------------------------------------------------------


def _study_run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from kds import study

    spec = study.Study.from_toml(args.spec)
    if args.set:  # the frozen spec holds the vehicle by value: a changed one is another study
        spec = replace(spec, vehicle=spec.vehicle.replace(**dict(args.set)))
    executor: Any = None
    cluster: Any = None
    if args.scheduler or args.dask_local:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise InvalidInputError.of(
                "--scheduler" if args.scheduler else "--dask-local",
                "needs Dask: pip install 'kds[dask]'",
            ) from None
        if args.scheduler:
            executor = Client(args.scheduler)  # type: ignore[no-untyped-call]
        else:
            cluster = LocalCluster(  # type: ignore[no-untyped-call]
                n_workers=args.dask_local, threads_per_worker=1
            )
            executor = Client(cluster)  # type: ignore[no-untyped-call]
    try:
        frame = spec.run(
            store=args.out,
            executor=executor,
            progress=not (args.quiet or args.no_progress),
            workers=args.workers,
            threads=args.threads,
            fresh=args.fresh,
        )
    finally:
        if executor is not None:
            executor.close()
        if cluster is not None:
            cluster.close()
    counts = frame["status"].value_counts().to_dict() if len(frame) else {}
    print(
        f"{spec.name}: {len(frame)} runs in {args.out} "
        f"(ok {counts.get('ok', 0)}, warning {counts.get('warning', 0)}, "
        f"error {counts.get('error', 0)})"
    )
    return 0


def _study_status(args: argparse.Namespace) -> int:
    from kds import study

    s = study.status(args.store)
    share = s["runs_done"] / s["runs"] if s["runs"] else 1.0
    pace = ""
    if math.isfinite(s["runs_per_s"]):
        pace = f", {s['runs_per_s']:.1f} runs/s"
        if s["runs_done"] < s["runs"]:
            pace += f", about {s['seconds_left'] / 60:.1f} min left at that rate"
    print(
        f"{s['name']}: {s['runs_done']} of {s['runs']} runs ({share:.0%}), "
        f"{s['tasks_done']} of {s['tasks']} tasks{pace}; ok {s['ok']}, warning {s['warning']}, "
        f"error {s['error']}; spec {str(s['hash'])[:12]}, kds {s['kds_version']}"
    )
    return 0


def _study_report(args: argparse.Namespace) -> int:
    from kds import study

    _check_folder("--out", Path(args.out))
    pareto = tuple(args.pareto) if args.pareto else None
    done = study.report(
        args.store,
        args.out,
        metrics=args.metrics,
        pareto_metrics=pareto,
        progress=not args.no_progress,
    )
    print(f"wrote {done.html_path}")
    return 0


def _add_study(sub: Any) -> None:
    st = sub.add_parser(
        "study",
        help="designs x road seeds x speeds x manoeuvres, stored and resumable",
        formatter_class=_Formatter,
    )
    st_sub = st.add_subparsers(dest="study_command", required=True)
    run = st_sub.add_parser(
        "run", help="run (or resume) a study spec into a store folder", formatter_class=_Formatter
    )
    run.add_argument("spec", help="the study's TOML file")
    run.add_argument("--out", required=True, help="the store folder (resumed if it exists)")
    run.add_argument(
        "--set",
        type=_assignment,
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="change a parameter of the spec's vehicle (SI units; repeatable; another spec "
        "hash, so a store of the unchanged spec needs --fresh) (default: none changed)",
    )
    run.add_argument(
        "--workers", type=_count(1), help="local worker threads (default: one per core)"
    )
    run.add_argument("--threads", type=_count(1), help="rayon threads per task (default: 1)")
    where = run.add_mutually_exclusive_group()
    where.add_argument(
        "--scheduler", metavar="ADDRESS", help="a running Dask scheduler (default: local threads)"
    )
    where.add_argument(
        "--dask-local",
        type=_count(1),
        metavar="N",
        help="a local Dask cluster of N workers (default: local threads)",
    )
    run.add_argument("--fresh", action="store_true", help="start afresh in a store of another spec")
    run.add_argument("--quiet", action="store_true", help="no progress bar (as --no-progress)")
    _add_progress_option(run)
    run.set_defaults(run=_study_run)
    status = st_sub.add_parser(
        "status", help="what a study store holds", formatter_class=_Formatter
    )
    status.add_argument("store", help="the store folder")
    status.set_defaults(run=_study_status)
    rep = st_sub.add_parser(
        "report", help="an HTML report of a study store", formatter_class=_Formatter
    )
    rep.add_argument("store", help="the store folder")
    rep.add_argument("--out", required=True, help="the report's folder")
    rep.add_argument(
        "--metrics", nargs="+", metavar="METRIC", help="metrics to plot (default: every metric)"
    )
    rep.add_argument(
        "--pareto",
        nargs=2,
        metavar=("X", "Y"),
        help="the two metrics of the trade-off plot (default: none)",
    )
    _add_progress_option(rep)
    rep.set_defaults(run=_study_report)


# ---- the parser and main ---------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="kds", description=__doc__, formatter_class=_Formatter)
    parser.add_argument("--version", action="version", version=f"kds {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    _add_reproduce(sub)
    _add_modes(sub)
    _add_spectrum(sub)
    _add_simulate(sub)
    _add_handling(sub)
    _add_ride(sub)
    _add_parameters(sub)
    _add_study(sub)
    _add_identify(sub)
    _add_optimize(sub)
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


# ---- identification and design (issue 13) -------------------------------------------------
def _identify(args: argparse.Namespace) -> int:
    from kds.identify import fit_modes

    if args.out:
        _check_folder("--out", Path(args.out))
    if args.suspension is None:  # the TOML's own vehicle, or the paper VKDS
        args.suspension = Vehicle.from_toml(args.toml).suspension if args.toml else "kds"
    (vehicle,) = _vehicles(args)
    fit = fit_modes(
        vehicle, args.targets, args.free, starts=args.starts, workers=args.workers, seed=args.seed
    )
    print(fit.summary())
    if args.out:
        paths = fit.save(args.out)
        print(f"wrote {', '.join(p.name for p in paths)} in {args.out}")
    return 0


def _optimize(args: argparse.Namespace) -> int:
    from kds.design import optimize_toml

    _check_folder("--out", Path(args.out))
    result = optimize_toml(
        args.spec,
        store=Path(args.out) / "runs",
        workers=args.workers,
        threads=args.threads,
        progress=not args.quiet,
    )
    paths = result.save(args.out)
    placed = "dominated" if result.preset["dominated"] else "not dominated"
    print(
        f"{len(result.evaluations)} designs evaluated in {result.seconds:.1f} s; Pareto set of "
        f"{len(result.pareto)}; preset {placed}"
    )
    print(f"wrote {', '.join(p.name for p in paths)} in {args.out} (evaluations in runs/)")
    return 0


def _add_identify(sub: Any) -> None:
    ident = sub.add_parser(
        "identify", help="fit free parameters to measured modes (f, zeta, optional shapes)"
    )
    ident.add_argument(
        "targets",
        help="CSV: label (or mode), f_hz, zeta [, weight, z_s .. z_D complex shapes]; rows of "
        "another suspension (column 'suspension') are skipped",
    )
    ident.add_argument("--free", nargs="+", required=True, metavar="NAME", help="parameters to fit")
    ident.add_argument(
        "--suspension",
        choices=SUSPENSIONS,
        help="the vehicle (default: the --toml file's, else kds); target rows of the other "
        "suspension are skipped",
    )
    ident.add_argument("--toml", help="vehicle file to start from (default: the paper preset)")
    _add_set_option(ident)
    ident.add_argument("--starts", type=_count(1), default=16, help="starts (default 16)")
    ident.add_argument(
        "--workers", type=_count(1), help="processes for the starts (default: one per core)"
    )
    ident.add_argument("--seed", type=_count(0), default=0, help="Latin hypercube seed (default 0)")
    ident.add_argument(
        "--out",
        help="folder for vehicle.toml and the tables (CSV) (default: none, print the summary only)",
    )
    ident.set_defaults(run=_identify)


def _add_optimize(sub: Any) -> None:
    opt = sub.add_parser(
        "optimize", help="multi-objective design search (NSGA-II) declared in a TOML file"
    )
    opt.add_argument("spec", help="a study spec with bounded factors and an [optimize] table")
    opt.add_argument(
        "--out", required=True, help="folder of the results (its runs/ is resumed if it exists)"
    )
    opt.add_argument(
        "--workers", type=_count(1), help="local worker threads (default: one per core)"
    )
    opt.add_argument("--threads", type=_count(1), help="rayon threads per task (default 1)")
    opt.add_argument("--quiet", action="store_true", help="no progress bars")
    opt.set_defaults(run=_optimize)


if __name__ == "__main__":
    sys.exit(main())
