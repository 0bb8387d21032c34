"""``kds simulate SCENARIO``: a time-domain run of a MODEL.md scenario; its
options come from the scenario function's signature and docstring."""

from __future__ import annotations

import argparse
import inspect
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from kds import handling, scenarios
from kds.cli._parser import (
    Formatter,
    add_vehicle_options,
    check_writable,
    finite,
    positive,
    vehicles_of,
)
from kds.errors import InvalidInputError
from kds.simulation import DYNAMICS, SimulationWarning, simulate_batch
from kds.simulation import METHODS as SIM_METHODS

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
            parser.add_argument(option, dest=name, type=finite, default=float(p.default), help=text)


def _tyre_load_extremes(result: Any) -> tuple[float, str, float, float, str, float]:
    """The lowest and highest tyre load ratio over the wheels and the run, with where/when."""
    lows, highs = [], []
    ratios = result.select([f"tyre_load_ratio_{wheel}" for wheel in handling.WHEELS])
    for wheel in handling.WHEELS:
        ratio = ratios[f"tyre_load_ratio_{wheel}"]
        i, j = int(np.argmin(ratio)), int(np.argmax(ratio))
        lows.append((float(ratio[i]), wheel, float(result.t[i])))
        highs.append((float(ratio[j]), wheel, float(result.t[j])))
    low, high = min(lows), max(highs)
    return (*low, *high)


def _simulate(args: argparse.Namespace) -> int:
    make = getattr(scenarios, args.scenario)
    scenario = make(**{name: getattr(args, name) for name in _scenario_arguments(make)})
    vehicles = vehicles_of(args)
    if args.csv and Path(args.csv).is_dir():
        raise InvalidInputError.of("--csv", f"{args.csv} is a folder, not a file")
    csv_paths = _csv_paths(args.csv, [v.suspension for v in vehicles]) if args.csv else {}
    for path in csv_paths.values():
        check_writable("--csv", path)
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


def add_simulate(sub: Any) -> None:
    sim = sub.add_parser(
        "simulate",
        help="time-domain run of a MODEL.md scenario: peak roll, tyre load ratios; CSV",
        formatter_class=Formatter,
    )
    kinds = sim.add_subparsers(dest="scenario", required=True, metavar="SCENARIO")
    for name in scenarios.MANOEUVRES:
        make = getattr(scenarios, name)
        summary = (inspect.getdoc(make) or name).split("\n\n", 1)[0].replace("\n", " ")
        one = kinds.add_parser(name, help=summary, description=summary, formatter_class=Formatter)
        _add_scenario_options(one, make)
        add_vehicle_options(one)
        one.add_argument("--method", choices=SIM_METHODS, default="rk4", help="integrator")
        one.add_argument(
            "--dynamics", choices=DYNAMICS, default="nonlinear", help="equations integrated"
        )
        one.add_argument(
            "--t-end", type=positive, help="end time in s (default: the scenario's duration)"
        )
        one.add_argument(
            "--dt",
            type=positive,
            help="step in s (default: rk4 the largest safe step; exponential and adaptive "
            "choose their own by the error estimate)",
        )
        one.add_argument(
            "--csv", metavar="FILE", help="write every channel to FILE (default: none)"
        )
        one.set_defaults(run=_simulate)
