"""The ``kds`` command line."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from kds.errors import KdsError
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


def _simulate(args: argparse.Namespace) -> int:
    from kds import scenarios
    from kds.simulation import simulate_batch

    scenario = getattr(scenarios, args.scenario)()
    vehicles = _vehicles(args)
    results = simulate_batch([(v, scenario) for v in vehicles], t_end=args.t_end, dt=args.dt,
                             method=args.method, model=args.model)
    for vehicle, r in zip(vehicles, results):
        roll = np.degrees(np.max(np.abs(r["roll"])))
        print(f"{vehicle.suspension}: {scenario.name} to {r.t[-1]:g} s, {r.stats['steps']} steps; "
              f"peak |roll| {roll:.3f} deg, peak |roll rate| "
              f"{np.degrees(np.max(np.abs(r['roll_rate']))):.3f} deg/s")
        for message in r.warnings:
            print(f"  warning: {message}")
        if args.csv:
            path = args.csv if len(results) == 1 else args.csv.replace(".csv", f"_{vehicle.suspension}.csv")
            r.to_frame().to_csv(path)
            print(f"  wrote {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="kds", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    spectrum = sub.add_parser("spectrum", help="eigenvalues of the linear model: f (Hz) and damping ratio")
    spectrum.add_argument("--suspension", choices=("both", *SUSPENSIONS), default="both")
    spectrum.add_argument("--toml", help="vehicle file (default: the paper preset)")
    spectrum.set_defaults(run=_spectrum)
    sim = sub.add_parser("simulate", help="time-domain run of a MODEL.md scenario (peak roll; CSV)")
    sim.add_argument("scenario", choices=("fishhook", "slalom", "warp", "bump"))
    sim.add_argument("--suspension", choices=("both", *SUSPENSIONS), default="both")
    sim.add_argument("--toml", help="vehicle file (default: the paper preset)")
    sim.add_argument("--method", choices=("rk4", "adaptive", "exact"), default="rk4")
    sim.add_argument("--model", choices=("nonlinear", "linear"), default="nonlinear")
    sim.add_argument("--t-end", type=float, default=None, help="end time (s)")
    sim.add_argument("--dt", type=float, default=None, help="step (s)")
    sim.add_argument("--csv", help="write every channel to this CSV file")
    sim.set_defaults(run=_simulate)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.run(args))
    except KdsError as exc:
        print(f"kds: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
