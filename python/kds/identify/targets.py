"""Measured modes as fit targets, and their pairing with a model's modes.

A target table has one row per measured mode: ``label`` (or ``mode``), ``f_hz``, ``zeta`` and
optionally a complex mode shape on [z_s, θ, φ, z_A..z_D] in the columns
:data:`SHAPE_COORDINATES`. Measured and model modes are paired one to one by an assignment
(:func:`scipy.optimize.linear_sum_assignment`), never by nearest neighbour, so that no model
mode serves two targets: by label when no shapes are given, by frequency and MAC when they are.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import pandas as pd
from scipy.optimize import linear_sum_assignment

from kds._core import MODE_LABELS, Mode
from kds._validation import read_text
from kds.errors import InvalidInputError

__all__ = ["SHAPE_COORDINATES", "Targets", "read_targets", "mac", "pair_modes", "follow_modes"]

_F64 = npt.NDArray[np.float64]
_C128 = npt.NDArray[np.complex128]

#: The coordinates of a mode shape, as the model's first seven states name them.
SHAPE_COORDINATES: tuple[str, ...] = ("z_s", "theta", "phi", "z_A", "z_B", "z_C", "z_D")
#: Columns a target table may carry that the fit does not read (``paper_order``) or reads to
#: choose rows (``suspension``).
_IGNORED_COLUMNS = ("paper_order", "suspension")
#: A target file is a small table: refuse anything larger than this.
_MAX_TARGET_BYTES = 1 << 20
#: Pairing by label: the cost of giving a target a model mode of another label. Larger than
#: any plausible frequency mismatch (|log f ratio| = 1 is a factor e), so a mode of the right
#: label always wins while one exists; it only decides when a fit wanders to where a label is
#: gone, so the residual stays defined.
_LABEL_MISMATCH_COST = 10.0
#: Pairing by shape: below this MAC a target is refused at the start (it matches no mode).
MIN_START_MAC = 0.5


@dataclass(frozen=True)
class Targets:
    """Validated target modes: labels, frequencies (Hz), damping ratios and optional shapes."""

    labels: tuple[str, ...]
    f_hz: _F64
    zeta: _F64
    shapes: _C128 | None = None
    #: Per-mode weight of its residuals (default 1): how much a mode counts in the fit.
    weight: _F64 | None = None

    def mode_weights(self) -> _F64:
        """The per-mode weights (ones when none were given)."""
        return np.ones(len(self.labels)) if self.weight is None else self.weight

    def __len__(self) -> int:
        return len(self.labels)

    def to_frame(self) -> pd.DataFrame:
        """The targets as a table (shape columns complex)."""
        frame = pd.DataFrame({"label": list(self.labels), "f_hz": self.f_hz, "zeta": self.zeta})
        if self.weight is not None:
            frame["weight"] = self.weight
        if self.shapes is not None:
            for i, name in enumerate(SHAPE_COORDINATES):
                frame[name] = self.shapes[:, i]
        return frame

    @classmethod
    def of(cls, data: Any, suspension: str | None = None, source: str = "targets") -> Targets:
        """Targets from a :class:`Targets`, a DataFrame, a mapping of columns or a CSV path.

        Rows whose ``suspension`` column names another vehicle are dropped (so the paper's
        ``table1.csv``, which holds both vehicles, serves either).
        """
        if isinstance(data, Targets):
            return data
        if isinstance(data, (str, os.PathLike)):
            return read_targets(data, suspension)
        if isinstance(data, Mapping):
            data = pd.DataFrame(dict(data))
        if not isinstance(data, pd.DataFrame):
            raise InvalidInputError.of(
                source, f"must be a DataFrame, a CSV path or Targets, got {type(data).__name__}"
            )
        return _from_frame(data, suspension, source)


def _from_frame(frame: pd.DataFrame, suspension: str | None, source: str) -> Targets:
    columns = [str(c) for c in frame.columns]
    label_column = "label" if "label" in columns else "mode" if "mode" in columns else None
    for required in ("f_hz", "zeta"):
        if required not in columns:
            raise InvalidInputError.of(source, f"needs a column {required!r}, has {columns}")
    if label_column is None:
        raise InvalidInputError.of(source, f"needs a column 'label' (or 'mode'), has {columns}")
    known = {label_column, "f_hz", "zeta", "weight", *SHAPE_COORDINATES, *_IGNORED_COLUMNS}
    for c in columns:
        if c not in known:
            raise InvalidInputError.of(
                f"{source} column {c!r}",
                "is not a target column (label, f_hz, zeta, weight, "
                f"{', '.join(SHAPE_COORDINATES)})",
            )
    if "suspension" in columns and suspension is not None:
        frame = frame[frame["suspension"].astype(str) == suspension]
    if frame.empty:
        chosen = f" for the {suspension} vehicle" if suspension else ""
        raise InvalidInputError.of(source, f"holds no target modes{chosen}")
    labels = tuple(str(v).strip() for v in frame[label_column])
    for label in labels:
        if not label:
            raise InvalidInputError.of(f"{source} column {label_column!r}", "has an empty label")
    repeated = sorted({x for x in labels if labels.count(x) > 1})
    if repeated:
        raise InvalidInputError.of(source, f"names a mode twice: {repeated}")
    f_hz = _numbers(frame["f_hz"], f"{source} column 'f_hz'", labels)
    zeta = _numbers(frame["zeta"], f"{source} column 'zeta'", labels)
    for label, f, z in zip(labels, f_hz, zeta):
        if not f > 0:
            raise InvalidInputError.of(f"{source} mode {label!r}", f"f_hz must be > 0, got {f:g}")
        if not 0 <= z < 1:
            raise InvalidInputError.of(
                f"{source} mode {label!r}",
                f"zeta must be in [0, 1) (an oscillating mode), got {z:g}",
            )
    weight = None
    if "weight" in columns:
        weight = _numbers(frame["weight"], f"{source} column 'weight'", labels)
        for label, w in zip(labels, weight):
            if not w > 0:
                raise InvalidInputError.of(
                    f"{source} mode {label!r}", f"weight must be > 0, got {w:g}"
                )
    present = [c for c in SHAPE_COORDINATES if c in columns]
    shapes = None
    if present:
        if len(present) != len(SHAPE_COORDINATES):
            missing = [c for c in SHAPE_COORDINATES if c not in present]
            raise InvalidInputError.of(source, f"gives part of a mode shape; missing {missing}")
        shapes = np.array(
            [
                [_complex(frame[c].iloc[i], f"{source} mode {labels[i]!r} {c}") for c in present]
                for i in range(len(labels))
            ],
            dtype=np.complex128,
        )
        for label, shape in zip(labels, shapes):
            if not np.any(shape != 0):
                raise InvalidInputError.of(f"{source} mode {label!r}", "has an all-zero shape")
    return Targets(labels, f_hz, zeta, shapes, weight)


def _numbers(column: pd.Series[Any], where: str, labels: Sequence[str]) -> _F64:
    out = np.empty(len(labels))
    for i, value in enumerate(column):
        try:
            out[i] = float(value)
        except (TypeError, ValueError):
            raise InvalidInputError.of(
                f"{where}, mode {labels[i]!r}", f"{str(value)[:40]!r} is not a number"
            ) from None
        if not math.isfinite(out[i]):
            raise InvalidInputError.of(f"{where}, mode {labels[i]!r}", "must be finite")
    return out


def _complex(value: Any, where: str) -> complex:
    """A complex number from a number or a string such as ``0.56-0.21i`` (or ``j``)."""
    if isinstance(value, (complex, float, int, np.number)) and not isinstance(value, bool):
        z = complex(value)
    else:
        text = str(value).strip().replace(" ", "").replace("i", "j")
        try:
            z = complex(text)
        except ValueError:
            raise InvalidInputError.of(
                where, f"{str(value)[:40]!r} is not a complex number"
            ) from None
    if not (math.isfinite(z.real) and math.isfinite(z.imag)):
        raise InvalidInputError.of(where, "must be finite")
    return z


def read_targets(path: str | os.PathLike[str], suspension: str | None = None) -> Targets:
    """Read a target CSV (a header line naming the columns; see :class:`Targets`)."""
    source = os.fspath(path)
    text = read_text(path, _MAX_TARGET_BYTES, "a CSV of target modes")
    rows = [r for r in csv.reader(io.StringIO(text)) if any(f.strip() for f in r)]
    if not rows:
        raise InvalidInputError.of(source, "is empty: it needs a header line of column names")
    header = [h.strip() for h in rows[0]]
    for number, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise InvalidInputError.of(
                f"{source}, row {number}", f"has {len(row)} fields, the header {len(header)}"
            )
    frame = pd.DataFrame([[f.strip() for f in r] for r in rows[1:]], columns=header)
    return _from_frame(frame, suspension, source)


def mac(a: _C128, b: _C128) -> float:
    """The modal assurance criterion of two complex shapes, |aᴴb|² / (aᴴa · bᴴb), in [0, 1]."""
    num = abs(np.vdot(a, b)) ** 2
    den = float(np.vdot(a, a).real * np.vdot(b, b).real)
    return float(num / den) if den > 0 else 0.0


def pair_modes(targets: Targets, modes: Sequence[Mode], strict: bool = False) -> list[int]:
    """The model mode (an index into ``modes``) paired with each target, one to one.

    By label when the targets have no shapes (a model mode of another label only if none of
    the right label is left), else by |log f ratio| + (1 − MAC). ``strict`` (the fit's start)
    refuses a pairing that is not clean: a target label the model has not, or a MAC below
    :data:`MIN_START_MAC`. Fewer model modes than targets is always refused.
    """
    candidates = [i for i, m in enumerate(modes) if m.oscillatory]
    if len(candidates) < len(targets):
        raise InvalidInputError.of(
            "targets",
            f"cannot be paired: {len(targets)} target modes, the model has "
            f"{len(candidates)} oscillatory modes",
        )
    f_model = np.array([modes[i].frequency_hz for i in candidates])
    cost = np.abs(np.log(f_model[None, :] / targets.f_hz[:, None]))
    macs = None
    if targets.shapes is None:
        model_labels = [modes[i].label for i in candidates]
        for t, label in enumerate(targets.labels):
            if strict and label not in model_labels:
                known = [m for m in MODE_LABELS if m in model_labels]
                raise InvalidInputError.of(
                    f"target {label!r}",
                    "cannot be paired: the model has no mode of that label (its labels: "
                    f"{', '.join(known)}); give mode shapes to pair by frequency and MAC",
                )
            cost[t] += np.array(
                [0.0 if ml == label else _LABEL_MISMATCH_COST for ml in model_labels]
            )
    else:
        macs = np.array(
            [
                [mac(shape, modes[i].shape[: len(SHAPE_COORDINATES)]) for i in candidates]
                for shape in targets.shapes
            ]
        )
        cost += 1.0 - macs
    rows, cols = linear_sum_assignment(cost)
    chosen = [0] * len(targets)
    for r, c in zip(rows, cols):
        chosen[int(r)] = candidates[int(c)]
        if strict and macs is not None and macs[r, c] < MIN_START_MAC:
            raise InvalidInputError.of(
                f"target {targets.labels[int(r)]!r}",
                f"cannot be paired: its best model mode ({f_model[c]:.3f} Hz) has MAC "
                f"{macs[r, c]:.2f} < {MIN_START_MAC}",
            )
    return chosen


def follow_modes(eigenvalues: Sequence[complex], modes: Sequence[Mode]) -> list[int]:
    """The model mode nearest each given eigenvalue (relative distance), one to one: the
    same physical modes a moment ago, whatever their labels now."""
    candidates = [i for i, m in enumerate(modes) if m.oscillatory]
    lam = np.array([modes[i].eigenvalue for i in candidates])
    ref = np.asarray(eigenvalues, dtype=np.complex128)
    cost = np.abs(lam[None, :] - ref[:, None]) / np.abs(ref)[:, None]
    rows, cols = linear_sum_assignment(cost)
    chosen = [0] * len(ref)
    for r, c in zip(rows, cols):
        chosen[int(r)] = candidates[int(c)]
    return chosen
