"""Objectives and constraints of a design search, parsed from short strings.

- An objective is a metric column of the study engine (``fishhook.peak_roll_deg``,
  ``ride.C.90.rms_Wk``, ``modes.roll.zeta``) or a parameter name, optionally prefixed by
  ``min`` (the default) or ``max``: ``"max modes.roll.zeta"``.
- A constraint is ``LEFT <= RIGHT`` or ``LEFT >= RIGHT``; each side is a number, a name (a
  metric or a parameter — free or fixed) or ``FACTOR * NAME``; on the right ``FACTOR *
  preset`` (or ``preset``) means the left side's value for the starting vehicle
  ("no worse than the preset"). ``"no warning"`` asks for runs without a warning (an
  accumulator below its precharge). A margin ≥ 0 is satisfied; margins are relative to the
  right side's magnitude.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from kds.errors import InvalidInputError
from kds.parameters import PARAMETERS

__all__ = ["Objective", "Constraint", "parse_objective", "parse_constraint", "NO_WARNING"]

NO_WARNING = "no warning"
_SIDE = re.compile(r"^\s*(?:([-+0-9.eE]+)\s*\*\s*)?([A-Za-z_][A-Za-z0-9_.\-]*|[-+0-9.eE]+)\s*$")


@dataclass(frozen=True)
class Objective:
    """A metric or parameter to minimize (``sense = 1``) or maximize (``sense = -1``)."""

    name: str
    sense: int = 1

    def __str__(self) -> str:
        return f"{'min' if self.sense > 0 else 'max'} {self.name}"


@dataclass(frozen=True)
class _Side:
    factor: float
    name: str | None  # None: a number (``factor``); "preset": the left side at the preset


@dataclass(frozen=True)
class Constraint:
    """``left <= right`` (``upper = True``) or ``left >= right``; or the no-warning rule."""

    text: str
    left: _Side | None = None
    right: _Side | None = None
    upper: bool = True

    @property
    def names(self) -> list[str]:
        """The metric or parameter names the constraint reads."""
        sides = [s for s in (self.left, self.right) if s is not None]
        return [s.name for s in sides if s.name is not None and s.name != "preset"]

    def margin(self, values: Mapping[str, Any], preset: Mapping[str, Any]) -> float:
        """How far inside the constraint a design is (≥ 0: satisfied), relative to the right
        side's magnitude; ``values`` maps names to the design's values (and ``status``)."""
        if self.left is None or self.right is None:
            return 0.0 if values.get("status") != "warning" else -1.0
        left = _value(self.left, values, values)
        right = _value(self.right, values, preset, self.left)
        scale = max(abs(right), 1e-12)
        return (right - left) / scale if self.upper else (left - right) / scale


def _value(
    side: _Side, values: Mapping[str, Any], preset: Mapping[str, Any], left: _Side | None = None
) -> float:
    if side.name is None:
        return side.factor
    if side.name == "preset":
        if left is None or left.name is None:
            raise InvalidInputError.of("constraint", "'preset' needs a name on the left side")
        return side.factor * left.factor * float(preset[left.name])
    return side.factor * float(values[side.name])


def parse_objective(value: Any) -> Objective:
    """An objective from ``"min NAME"``, ``"max NAME"``, ``"NAME"`` or an Objective."""
    if isinstance(value, Objective):
        return value
    if not isinstance(value, str) or not value.strip():
        raise InvalidInputError.of(
            "objective", f"must be a string such as 'min NAME', got {value!r}"
        )
    words = value.split()
    sense = 1
    if words[0] in ("min", "minimize", "max", "maximize"):
        sense = 1 if words[0].startswith("min") else -1
        words = words[1:]
    if len(words) != 1:
        raise InvalidInputError.of(f"objective {value!r}", "must be '[min|max] NAME'")
    return Objective(words[0], sense)


def _side(text: str, where: str, right: bool) -> _Side:
    match = _SIDE.match(text)
    if match is None:
        raise InvalidInputError.of(where, f"{text.strip()!r} is not a number, NAME or k * NAME")
    factor_text, token = match.groups()
    factor = 1.0
    if factor_text is not None:
        try:
            factor = float(factor_text)
        except ValueError:
            raise InvalidInputError.of(where, f"{factor_text!r} is not a number") from None
    try:
        number = float(token)
    except ValueError:
        number = math.nan
    if not math.isnan(number):
        return _Side(factor * number, None)
    if token == "preset" and not right:
        raise InvalidInputError.of(where, "'preset' belongs on the right side")
    if not math.isfinite(factor):
        raise InvalidInputError.of(where, f"factor must be finite, got {factor}")
    return _Side(factor, token)


def parse_constraint(value: Any) -> Constraint:
    """A constraint from its text (see the module's doc) or a Constraint."""
    if isinstance(value, Constraint):
        return value
    if not isinstance(value, str):
        raise InvalidInputError.of("constraint", f"must be a string, got {value!r}")
    text = " ".join(value.split())
    if text == NO_WARNING:
        return Constraint(text)
    where = f"constraint {value!r}"
    for op, upper in (("<=", True), (">=", False)):
        if text.count(op) == 1:
            left, right = text.split(op)
            return Constraint(text, _side(left, where, False), _side(right, where, True), upper)
    raise InvalidInputError.of(where, f"must be 'LEFT <= RIGHT', 'LEFT >= RIGHT' or {NO_WARNING!r}")


def check_names(names: Sequence[str], metrics: Sequence[str], suspension: str, where: str) -> None:
    """Refuse a name that is neither a metric the analyses give nor a parameter."""
    for name in names:
        if name in metrics:
            continue
        if name in PARAMETERS and PARAMETERS[name].used_for(suspension):
            continue
        raise InvalidInputError.of(
            f"{where} {name!r}",
            "is neither a metric of the analyses nor a parameter of the "
            f"{suspension} vehicle (metrics: {', '.join(metrics)})",
        )
