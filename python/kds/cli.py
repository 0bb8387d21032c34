"""The ``kds`` command line: the common jobs on the paper preset or a vehicle TOML file.

A user error (a bad option, a missing or unreadable file, a refused parameter) prints one line
``kds: error: ...`` and exits with status 2; Ctrl-C exits with 130. Output files are checked
for writability before any computation starts.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from kds import __version__, modal, ride, scenarios
from kds._validation import MAX_THREADS
from kds.errors import InvalidInputError, KdsError
from kds.ride import WEIGHTINGS
from kds.simulation import DYNAMICS, simulate_batch
from kds.simulation import METHODS as SIM_METHODS
from kds.vehicle import SUSPENSIONS, Vehicle


def _vehicles(args: argparse.Namespace) -> list[Vehicle]:
    if args.toml:
        base = Vehicle.from_toml(args.toml)
        names = [base.suspension] if args.suspension == "both" else [args.suspension]
        return [base if n == base.suspension else base.replace(suspension=n) for n in names]
    names = list(SUSPENSIONS) if args.suspension == "both" else [args.suspension]
    return [Vehicle.paper(n) for n in names]


def _spectrum(args: argparse.Namespace) -> int:
    for vehicle in _vehicles(args):
        lam = vehicle.linearize().eigenvalues()
        print(f"{vehicle.suspension} vehicle: {vehicle.n_states} states, linear spectrum")
        print(f"  {'f (Hz)':>10}  {'zeta':>8}  {'Re (1/s)':>12}  {'Im (1/s)':>12}")
        for value in lam:
            if value.imag < 0:
                continue
            magnitude = abs(value)
            zeta = -value.real / magnitude if magnitude > 0 else float("nan")
            f_hz = magnitude / (2 * np.pi) if value.imag > 0 else 0.0
            print(f"  {f_hz:10.3f}  {zeta:8.4f}  {value.real:12.4g}  {value.imag:12.4g}")
        print()
    return 0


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
    )
    report = reproduce(options)
    print(f"report: {report.html_path}  ({len(report.files)} files in {report.out_dir})")
    print("time per section:")
    print(report.timing_table())
    return 0


def _modes(args: argparse.Namespace) -> int:
    (vehicle,) = _vehicles(args)
    band = (
        None
        if args.band_hz is None
        else (args.band_hz if len(args.band_hz) > 1 else args.band_hz[0])
    )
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


def _ride(args: argparse.Namespace) -> int:
    if args.plot:
        _check_writable("--plot", Path(args.plot))
        _check_figure_format(Path(args.plot))
    weighting = None if args.weighting == "none" else args.weighting
    df = ride.rms_vs_speed(
        _vehicles(args),
        args.road_class,
        args.speed,
        weighting,
        monte_carlo=args.seeds > 0,
        seeds=args.seeds if args.seeds > 0 else 2,
        duration=args.duration,
        progress=args.seeds > 0,
    )
    print(df.to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    if args.plot:
        from kds.plots.ride import rms_vs_speed  # matplotlib only when a figure is asked for

        rms_vs_speed(df, title=f"RMS acceleration ({weighting or 'unweighted'})").savefig(args.plot)
        print(f"figure written to {args.plot}")
    return 0


def _simulate(args: argparse.Namespace) -> int:
    scenario = getattr(scenarios, args.scenario)()
    vehicles = _vehicles(args)
    if args.csv and Path(args.csv).is_dir():
        raise InvalidInputError.of("--csv", f"{args.csv} is a folder, not a file")
    csv_paths = _csv_paths(args.csv, [v.suspension for v in vehicles]) if args.csv else {}
    for path in csv_paths.values():
        _check_writable("--csv", path)
    results = simulate_batch(
        [(v, scenario) for v in vehicles],
        t_end=args.t_end,
        dt=args.dt,
        method=args.method,
        dynamics=args.dynamics,
    )
    for vehicle, r in zip(vehicles, results):
        roll = np.degrees(np.max(np.abs(r["roll"])))
        print(
            f"{vehicle.suspension}: {scenario.name} to {r.t[-1]:g} s, {r.stats['steps']} steps; "
            f"peak |roll| {roll:.3f} deg, peak |roll rate| "
            f"{np.degrees(np.max(np.abs(r['roll_rate']))):.3f} deg/s"
        )
        for message in r.warnings:
            print(f"  warning: {message}")
        if args.csv:
            path = csv_paths[vehicle.suspension]
            r.to_frame().to_csv(path)
            print(f"  wrote {path}")
    return 0


def _csv_paths(csv: str, suspensions: list[str]) -> dict[str, Path]:
    """One file per vehicle: FILE itself for one, FILE's stem + _<suspension> for several."""
    path = Path(csv)
    if len(suspensions) == 1:
        return {suspensions[0]: path}
    suffix = path.suffix or ".csv"
    return {s: path.with_name(f"{path.stem}_{s}{suffix}") for s in suspensions}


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


def _study_run(args: argparse.Namespace) -> int:
    from kds import study

    spec = study.Study.from_toml(args.spec)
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
            progress=not args.quiet,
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

    pareto = tuple(args.pareto) if args.pareto else None
    done = study.report(args.store, args.out, metrics=args.metrics, pareto_metrics=pareto)
    print(f"wrote {done.html_path}")
    return 0


def _add_study(sub: Any) -> None:
    st = sub.add_parser(
        "study", help="designs x road seeds x speeds x manoeuvres, stored and resumable"
    )
    st_sub = st.add_subparsers(dest="study_command", required=True)
    run = st_sub.add_parser("run", help="run (or resume) a study spec into a store folder")
    run.add_argument("spec", help="the study's TOML file")
    run.add_argument("--out", required=True, help="the store folder (resumed if it exists)")
    run.add_argument(
        "--workers", type=_count(1), help="local worker threads (default: one per core)"
    )
    run.add_argument("--threads", type=_count(1), help="rayon threads per task (default 1)")
    where = run.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler")
    where.add_argument(
        "--dask-local", type=_count(1), metavar="N", help="a local Dask cluster of N workers"
    )
    run.add_argument("--fresh", action="store_true", help="start afresh in a store of another spec")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(run=_study_run)
    status = st_sub.add_parser("status", help="what a study store holds")
    status.add_argument("store", help="the store folder")
    status.set_defaults(run=_study_status)
    rep = st_sub.add_parser("report", help="an HTML report of a study store")
    rep.add_argument("store", help="the store folder")
    rep.add_argument("--out", required=True, help="the report's folder")
    rep.add_argument("--metrics", nargs="+", metavar="METRIC", help="metrics to plot")
    rep.add_argument(
        "--pareto", nargs=2, metavar=("X", "Y"), help="the two metrics of the trade-off plot"
    )
    rep.set_defaults(run=_study_report)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="kds",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"kds {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    spectrum = sub.add_parser(
        "spectrum", help="eigenvalues of the linear model: f (Hz) and damping ratio"
    )
    spectrum.add_argument("--suspension", choices=("both", *SUSPENSIONS), default="both")
    spectrum.add_argument("--toml", help="vehicle file (default: the paper preset)")
    spectrum.set_defaults(run=_spectrum)

    rep = sub.add_parser(
        "reproduce",
        help="the paper's whole analysis as an HTML report with PNG figures and CSV tables",
    )
    rep.add_argument("--out", default="report", help="output folder (default: ./report)")
    rep.add_argument("--suspension", choices=("both", *SUSPENSIONS), default="both")
    rep.add_argument("--toml", help="vehicle file (default: the paper preset)")
    rep.add_argument("--quick", action="store_true", help="fewer seeds, coarser landscape")
    rep.add_argument(
        "--jobs",
        type=_count(1, maximum=MAX_THREADS),
        help="worker threads (default: all cores or RAYON_NUM_THREADS)",
    )
    rep.add_argument("--no-progress", action="store_true", help="no progress bar")
    rep.set_defaults(run=_reproduce)
    modes = sub.add_parser("modes", help="natural frequencies, damping ratios and mode shapes")
    modes.add_argument("--suspension", choices=SUSPENSIONS, default="kds")
    modes.add_argument("--toml", help="vehicle file (default: the paper preset)")
    modes.add_argument("--method", choices=modal.METHODS, default="eig")
    modes.add_argument("--lines", choices=modal.LINES, default="lumped")
    modes.add_argument("--format", choices=("table", "csv", "json"), default="table")
    modes.add_argument(
        "--band-hz",
        type=float,
        nargs="+",
        metavar="F",
        help="natural-frequency band: F_HI or F_LO F_HI (Hz; default all for eig, 0 30 otherwise)",
    )
    modes.set_defaults(run=_modes)
    ride = sub.add_parser(
        "ride", help="RMS body acceleration on ISO 8608 roads against speed (m/s^2)"
    )
    ride.add_argument("--suspension", choices=("both", *SUSPENSIONS), default="both")
    ride.add_argument("--toml", help="vehicle file (default: the paper preset)")
    ride.add_argument(
        "--road-class",
        nargs="+",
        default=["A", "B", "C", "D"],
        help="ISO 8608 classes or paper names",
    )
    ride.add_argument(
        "--speed", nargs="+", type=_positive, default=[50, 60, 70, 80, 90], help="km/h"
    )
    ride.add_argument("--weighting", choices=("none", *WEIGHTINGS), default="Wk")
    ride.add_argument(
        "--seeds",
        type=_count(0, exclude=(1,)),
        default=0,
        help="Monte-Carlo seeds, 0 (spectral only) or at least 2 (default: 0)",
    )
    ride.add_argument(
        "--duration", type=_positive, default=10.0, help="Monte-Carlo record per seed (s)"
    )
    ride.add_argument("--plot", help="write the figure to this file")
    ride.set_defaults(run=_ride)
    sim = sub.add_parser("simulate", help="time-domain run of a MODEL.md scenario (peak roll; CSV)")
    sim.add_argument("scenario", choices=scenarios.MANOEUVRES)
    sim.add_argument("--suspension", choices=("both", *SUSPENSIONS), default="both")
    sim.add_argument("--toml", help="vehicle file (default: the paper preset)")
    sim.add_argument("--method", choices=SIM_METHODS, default="rk4")
    sim.add_argument("--dynamics", choices=DYNAMICS, default="nonlinear")
    sim.add_argument("--t-end", type=_positive, default=None, help="end time (s)")
    sim.add_argument("--dt", type=_positive, default=None, help="step (s)")
    sim.add_argument("--csv", help="write every channel to this CSV file")
    sim.set_defaults(run=_simulate)
    _add_study(sub)
    _add_identify(sub)
    _add_optimize(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 2 user error, 130 interrupted)."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.run(args))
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
    ident.add_argument("--starts", type=_count(1), default=16, help="starts (default 16)")
    ident.add_argument(
        "--workers", type=_count(1), help="processes for the starts (default: one per core)"
    )
    ident.add_argument("--seed", type=_count(0), default=0, help="Latin hypercube seed (default 0)")
    ident.add_argument("--out", help="folder for vehicle.toml and the tables (CSV)")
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
