"""``kds identify``: fit free parameters to measured modes (kds.identify)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from kds.cli._parser import add_set_option, check_folder, count, vehicles_of
from kds.vehicle import SUSPENSIONS, Vehicle


def _identify(args: argparse.Namespace) -> int:
    from kds.identify import fit_modes

    if args.out:
        check_folder("--out", Path(args.out))
    if args.suspension is None:  # the TOML's own vehicle, or the paper VKDS
        args.suspension = Vehicle.from_toml(args.toml).suspension if args.toml else "kds"
    (vehicle,) = vehicles_of(args)
    fit = fit_modes(
        vehicle, args.targets, args.free, starts=args.starts, workers=args.workers, seed=args.seed
    )
    print(fit.summary())
    if args.out:
        paths = fit.save(args.out)
        print(f"wrote {', '.join(p.name for p in paths)} in {args.out}")
    return 0


def add_identify(sub: Any) -> None:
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
    add_set_option(ident)
    ident.add_argument("--starts", type=count(1), default=16, help="starts (default 16)")
    ident.add_argument(
        "--workers", type=count(1), help="processes for the starts (default: one per core)"
    )
    ident.add_argument("--seed", type=count(0), default=0, help="Latin hypercube seed (default 0)")
    ident.add_argument(
        "--out",
        help="folder for vehicle.toml and the tables (CSV) (default: none, print the summary only)",
    )
    ident.set_defaults(run=_identify)
