"""Timing of the benches: min and median of repeated calls."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Timing:
    """Wall times (s) of ``repeat`` calls and the last call's result."""

    best: float
    median: float
    repeat: int
    result: Any

    def __str__(self) -> str:
        return f"min {_fmt(self.best)}, median {_fmt(self.median)} of {self.repeat}"


def _fmt(seconds: float) -> str:
    if seconds >= 1.0:
        return f"{seconds:.2f} s"
    if seconds >= 1e-3:
        return f"{seconds * 1e3:.1f} ms"
    return f"{seconds * 1e6:.0f} us"


def timed(fn: Callable[[], Any], repeat: int, warmup: bool = True) -> Timing:
    """Time ``fn`` ``repeat`` times (after one untimed call unless ``warmup`` is False)."""
    if warmup:
        fn()
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return Timing(min(times), statistics.median(times), repeat, result)
