"""``kds ride``: RMS body acceleration on ISO 8608 roads against speed."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from kds import handling, ride
from kds.cli._parser import (
    Formatter,
    add_progress_option,
    add_vehicle_options,
    check_figure_format,
    check_writable,
    count,
    positive,
    vehicles_of,
)
from kds.ride import WEIGHTINGS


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
        check_writable("--plot", Path(args.plot))
        check_figure_format(Path(args.plot))
    weighting = None if args.weighting == "none" else args.weighting
    vehicles = vehicles_of(args)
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


def add_ride(sub: Any) -> None:
    parser = sub.add_parser(
        "ride",
        help="RMS body acceleration on ISO 8608 roads against speed (m/s^2; the paper's Fig. 16)",
        formatter_class=Formatter,
    )
    add_vehicle_options(parser)
    parser.add_argument(
        "--road-class",
        nargs="+",
        default=["A", "B", "C", "D"],
        help="ISO 8608 classes (A-H) or the paper's names (smooth, medium-smooth, "
        "medium-rough, rough)",
    )
    parser.add_argument(
        "--speed", nargs="+", type=positive, default=[50.0, 60.0, 70.0, 80.0, 90.0], help="km/h"
    )
    parser.add_argument(
        "--weighting",
        choices=("none", *WEIGHTINGS),
        default="none",
        help="ISO 2631-1 frequency weighting; none is the paper's unweighted RMS",
    )
    parser.add_argument(
        "--seeds",
        type=count(0, exclude=(1,)),
        default=0,
        help="Monte-Carlo seeds, 0 (exact spectral value only) or at least 2",
    )
    parser.add_argument(
        "--duration", type=positive, default=10.0, help="Monte-Carlo record per seed (s)"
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
    add_progress_option(parser)
    parser.set_defaults(run=_ride)
