"""What every bench script shares: timing (min and median of repeats), the machine line, the
table rows, and the optional baselines (Numba, the C port) with a clear skip message."""

from __future__ import annotations

import functools
import os
import platform
from types import ModuleType
from typing import Any

import numpy as np
from baselines.timing import Timing, timed

import kds

__all__ = ["Timing", "timed", "load", "header", "row", "numba_baseline", "c_baseline"]


def load() -> str:
    """The 1, 5 and 15 minute load averages (other work on the machine inflates wall times)."""
    return "load average " + ", ".join(f"{x:.1f}" for x in os.getloadavg())


def header(title: str) -> None:
    """The bench's first lines: what runs, on what, under what load."""
    print(title)
    print(
        f"  kds {kds.__version__}, numpy {np.__version__}, Python {platform.python_version()}, "
        f"{os.cpu_count()} logical CPUs, {load()}"
    )


def row(task: str, kds_timing: Timing, baseline: str, base: Timing | None, note: str = "") -> None:
    """One line of the table: kds and a baseline timed in the same run, and kds ÷ baseline."""
    line = f"  {task}: kds {kds_timing}"
    if base is not None:
        line += f" | {baseline} {base} | kds / baseline {kds_timing.best / base.best:.2f}"
    print(line + (f"  [{note}]" if note else ""))


@functools.cache
def numba_baseline() -> ModuleType | None:
    """``baselines.numba_model``, or None (with a message) when Numba is not installed."""
    try:
        from baselines import numba_model
    except ImportError as exc:
        print(f"  (skipped: the Numba baselines need numba, pip install '.[bench]': {exc})")
        return None
    import numba

    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    return numba_model


@functools.cache
def c_baseline() -> Any | None:
    """The compiled C port, or None (with a message) when gcc is missing or fails."""
    from baselines import c_model

    try:
        return c_model.load()
    except c_model.CompilerUnavailable as exc:
        print(f"  (skipped: the C baseline needs gcc with OpenMP: {exc})")
        return None
