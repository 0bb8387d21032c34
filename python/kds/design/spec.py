"""A design search declared in a file: a study spec (``[study]``, ``[factors]`` with bounds,
``[[analysis]]``) plus an ``[optimize]`` table::

    [optimize]
    objectives = ["min fishhook.peak_roll_deg", "min ride.C.90.rms_Wk"]
    constraints = ["ride.C.90.rms_Wk <= 1.0 * preset", "no warning"]
    algorithm = "nsga2"      # or "de" (one objective), "auto"
    population = 40
    generations = 25
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path
from typing import Any

from kds._validation import read_text
from kds.design.optimize import DesignResult, optimize
from kds.errors import InvalidInputError
from kds.study.spec import Study
from kds.vehicle import MAX_TOML_BYTES

__all__ = ["optimize_toml"]

_OPTIMIZE_KEYS = ("objectives", "constraints", "algorithm", "population", "generations")


def optimize_toml(
    path: str | os.PathLike[str],
    store: str | os.PathLike[str] | None = None,
    executor: Any = None,
    **options: Any,
) -> DesignResult:
    """Run the design search a TOML file declares (see the module's doc); ``store`` keeps
    every evaluation (resumable), ``options`` go to :func:`kds.design.optimize`."""
    source = os.fspath(path)
    try:
        doc = tomllib.loads(read_text(path, MAX_TOML_BYTES, "a design file"))
    except tomllib.TOMLDecodeError as e:
        raise InvalidInputError.of(source, f"is not valid TOML: {e}") from None
    table = doc.pop("optimize", None)
    if not isinstance(table, dict):
        raise InvalidInputError.of(f"{source}: [optimize]", "is required (objectives = [...])")
    for key in table:
        if key not in _OPTIMIZE_KEYS:
            raise InvalidInputError.of(
                f"{source}: optimize.{key}",
                f"is not a key here (keys: {', '.join(_OPTIMIZE_KEYS)})",
            )
    study = Study.from_dict(doc, base_dir=Path(source).parent, source=Path(source).name)
    for f in study.factors:
        if f.bounds is None:
            raise InvalidInputError.of(f"{source}: factors.{f.name}", "needs bounds = [low, high]")
    for key in ("objectives", "constraints"):
        if not isinstance(table.get(key, []), list):
            raise InvalidInputError.of(f"{source}: optimize.{key}", "must be a list of strings")
    kwargs: dict[str, Any] = {
        k: table[k] for k in ("algorithm", "population", "generations") if k in table
    }
    return optimize(
        study.vehicle,
        {f.name: f for f in study.factors},
        table.get("objectives", []),
        table.get("constraints", []),
        executor=executor,
        seed=study.seed,
        analyses=doc["analysis"],  # the tables as written (validated by the study above)
        store=store,
        name=study.name,
        **kwargs,
        **options,
    )
