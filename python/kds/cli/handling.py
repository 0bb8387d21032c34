"""``kds handling``: the quasi-static handling figures (kds.handling)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from kds import handling
from kds.cli._parser import Formatter, add_vehicle_options, positive, vehicles_of


def _handling(args: argparse.Namespace) -> int:
    figures = [handling.handling(v, args.lateral_g, args.warp) for v in vehicles_of(args)]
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


def add_handling(sub: Any) -> None:
    parser = sub.add_parser(
        "handling",
        help="roll gradient (deg/g), roll and warp stiffness (N m/rad), tyre load ratios",
        formatter_class=Formatter,
    )
    add_vehicle_options(parser)
    parser.add_argument(
        "--lateral-g",
        type=positive,
        default=handling.DEFAULT_LATERAL_G,
        help="steady lateral acceleration (g) of the corner whose tyre loads are shown",
    )
    parser.add_argument(
        "--warp",
        type=positive,
        default=handling.DEFAULT_WARP_M,
        help="road warp amplitude (m) whose tyre loads are shown",
    )
    parser.add_argument(
        "--format", choices=("table", "csv", "json"), default="table", help="output"
    )
    parser.set_defaults(run=_handling)
