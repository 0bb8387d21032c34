"""The report's parameter table: a value column per analysed vehicle."""

from __future__ import annotations

import math

import pandas as pd

from kds.parameters import PARAMETERS, used_parameters
from kds.report import Section, Table
from kds.reproduce.options import NAMES
from kds.vehicle import Vehicle


def parameters_section(vehicles: dict[str, Vehicle]) -> Section:
    """The parameter table, once: a value column per analysed vehicle, for the parameters it
    uses ("—" for the others), with unit, provenance and meaning."""
    rows = []
    for name, spec in PARAMETERS.items():
        row: dict[str, object] = {"parameter": name}
        used = False
        for suspension, vehicle in vehicles.items():
            applies = name in used_parameters(suspension)
            used |= applies
            row[NAMES[suspension]] = float(vehicle.params[name]) if applies else math.nan
        if not used:
            continue
        row.update(unit=spec.unit, provenance=spec.provenance, meaning=spec.description)
        rows.append(row)
    frame = pd.DataFrame(rows).set_index("parameter")
    return Section(
        "parameters",
        "Vehicle parameters and their provenance",
        intro="'paper': from the paper's parameter list. 'identified': not given by the paper; "
        "identified so that the model reproduces the paper's Table 1 (how closely: the "
        "modal section). SI units; — where a vehicle does not use the parameter.",
        tables=[
            Table(
                "parameters",
                frame,
                "The parameters of the analysed vehicles.",
                formats={NAMES[s]: ".6g" for s in vehicles},
            )
        ],
    )
