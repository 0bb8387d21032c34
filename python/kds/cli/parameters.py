"""``kds parameters``: the parameter catalogue with the vehicles' values."""

from __future__ import annotations

import argparse
import math
from typing import Any

from kds.cli._parser import Formatter, add_vehicle_options, vehicles_of
from kds.parameters import PARAMETERS, parameter_table


def _parameters(args: argparse.Namespace) -> int:
    catalogue = parameter_table()
    table = catalogue[["unit", "section", "plausible"]].copy()
    for vehicle in vehicles_of(args):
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


def add_parameters(sub: Any) -> None:
    par = sub.add_parser(
        "parameters",
        help="the parameter catalogue: units, plausible ranges and the vehicle's values",
        formatter_class=Formatter,
    )
    add_vehicle_options(par)
    par.add_argument("--format", choices=("table", "csv"), default="table", help="output")
    par.set_defaults(run=_parameters)
