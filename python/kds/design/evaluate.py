"""Evaluating designs through the study engine: every population is a study of a design table,
run on the study executor and stored like any study (``DIR/<tag>/``), so a search that is
interrupted resumes where it stopped — a generation whose store is complete is read back, not
recomputed — and a Dask ``Client`` works unchanged."""

from __future__ import annotations

import dataclasses
import math
import os
import shutil
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from kds.errors import InvalidInputError
from kds.study.metrics import metric_columns
from kds.study.spec import Factor, Study
from kds.vehicle import Vehicle

__all__ = ["Evaluator", "base_study", "infer_analyses"]

_MANOEUVRES = ("fishhook", "slalom", "warp", "bump")


def infer_analyses(names: Sequence[str]) -> list[dict[str, Any]]:
    """The study analyses that give the named metrics, when the caller names none: a
    manoeuvre per scenario prefix (``fishhook.…``), one spectral ride analysis for every
    ``ride.<class>.<speed>.rms[_<weighting>]`` and one eig modes analysis for ``modes.…``."""
    analyses: list[dict[str, Any]] = []
    classes: list[str] = []
    speeds: list[float] = []
    weightings: list[str] = []
    seen: set[str] = set()
    for name in names:
        head = name.split(".", 1)[0]
        if head in _MANOEUVRES and head not in seen:
            analyses.append({"kind": "manoeuvre", "scenario": head})
        elif head == "modes" and head not in seen:
            analyses.append({"kind": "modes"})
        elif head == "ride":
            parts = name.split(".")
            if len(parts) != 4 or not parts[3].startswith("rms"):
                raise InvalidInputError.of(
                    f"metric {name!r}", "a ride metric is ride.<class>.<speed>.rms[_<weighting>]"
                )
            try:
                speed = float(parts[2])
            except ValueError:
                raise InvalidInputError.of(
                    f"metric {name!r}", "its speed is not a number"
                ) from None
            weighting = parts[3][4:] or "none"
            for items, item in ((classes, parts[1]), (speeds, speed), (weightings, weighting)):
                if item not in items:
                    items.append(item)  # type: ignore[arg-type]
        seen.add(head)
    if classes:
        analyses.append(
            {
                "kind": "ride",
                "method": "spectral",
                "road_class": classes,
                "speed_kmh": speeds,
                "weighting": weightings,
            }
        )
    return analyses


def base_study(
    vehicle: Vehicle,
    factors: Sequence[Factor],
    analyses: Sequence[Mapping[str, Any]],
    name: str = "design",
    seed: int = 0,
) -> Study:
    """A study of ``vehicle`` with the free parameters as factors and the given analyses; its
    populations are design tables of it (:meth:`Evaluator.__call__`)."""
    doc = {
        "study": {"name": name, "seed": seed, "vehicle": vehicle.suspension},
        "factors": {f.name: f.to_dict() for f in factors},
        "sampling": {"method": "lhs", "n": 1},
        "analysis": [dict(a) for a in analyses],
    }
    study = Study.from_dict(doc, source="design")
    return dataclasses.replace(
        study, vehicle=vehicle, vehicle_source="<given>", factors=tuple(factors)
    )


class Evaluator:
    """Evaluates design tables as studies stored under ``root`` (a temporary folder, removed
    by :meth:`close`, when None)."""

    def __init__(
        self,
        study: Study,
        root: str | os.PathLike[str] | None,
        executor: Any = None,
        workers: int | None = None,
        threads: int | None = None,
        progress: bool = False,
    ) -> None:
        self.study = study
        self._temporary = root is None
        self.root = Path(tempfile.mkdtemp(prefix="kds-design-")) if root is None else Path(root)
        self.executor, self.workers, self.threads = executor, workers, threads
        self.progress = progress
        self.metrics = [c for a in study.analyses for c in metric_columns(a)]
        self.evaluations = 0

    def close(self) -> None:
        if self._temporary:
            shutil.rmtree(self.root, ignore_errors=True)

    def __call__(self, designs: pd.DataFrame, tag: str) -> pd.DataFrame:
        """One row per design (in order): the design values, ``status``, ``message`` and
        every metric (the mean over replicates)."""
        table = designs.reset_index(drop=True).astype(np.float64)
        cores = self.workers or os.cpu_count() or 1
        study = dataclasses.replace(
            self.study,
            name=f"{self.study.name}-{tag}",
            method="table",
            table=table,
            n=len(table),
            factors=tuple(Factor(str(c), levels=tuple(sorted(set(table[c])))) for c in table),
            # At least two tasks per worker so that every core is busy (a task size changes
            # how the work is cut, never a number).
            task_size=max(1, math.ceil(len(table) * self.study.replicates / (2 * cores))),
        )
        rows = study.run(
            self.root / tag,
            self.executor,
            workers=self.workers if self.executor is None else None,
            threads=self.threads,
            progress=self.progress,
        )
        self.evaluations += len(table)
        status = rows.groupby("design")["status"].agg(
            lambda s: (
                "error" if (s == "error").any() else "warning" if (s == "warning").any() else "ok"
            )
        )
        message = rows.groupby("design")["message"].agg(lambda s: "; ".join(sorted(set(s) - {""})))
        values = rows.groupby("design")[self.metrics].mean()
        out = table.copy()
        out["status"] = status.reindex(out.index).to_numpy()
        out["message"] = message.reindex(out.index).to_numpy()
        return pd.concat([out, values.reindex(out.index).reset_index(drop=True)], axis=1)
