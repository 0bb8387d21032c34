"""Parallel work in child processes: every start method, after the parent used the threads.

Each parallel entry point runs in a thread pool of its own (never a global one), so a child
made by ``fork`` after the parent ran a parallel batch does not wait forever on threads it
does not have, and ``threads=`` bounds the work whatever ran before in the process.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

import kds
from kds import modal, ride, scenarios
from kds.simulation import simulate_batch


def _parallel_work() -> tuple[float, float, float]:
    """A batch, a landscape and a Monte Carlo: every kind of parallel call."""
    v = kds.Vehicle.paper()
    batch = simulate_batch([(v, scenarios.bump(side="left"))] * 2, t_end=1.5, threads=2)
    grid = modal.log_abs_det(v, np.linspace(-50, 0, 64) + 30j, threads=2)
    mc = ride.rms_acceleration(v, "C", 90.0, method="time", seeds=4, duration=2.0, threads=2)
    return float(np.max(np.abs(batch[1]["roll"]))), float(grid.sum()), mc.value


@pytest.mark.parametrize("method", ["fork", "spawn", "forkserver"])
def test_children_run_parallel_work_after_the_parent_did(method):
    expected = _parallel_work()  # the parent has used thread pools now
    context = multiprocessing.get_context(method)
    with ProcessPoolExecutor(1, mp_context=context) as pool:
        got = pool.submit(_parallel_work).result(timeout=120)
    assert got == expected
