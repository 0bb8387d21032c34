"""Giant requests (issue 10 item 4): every request is estimated before anything is allocated
and refused above the memory limit with a MemoryLimitError that says how big it would have
been; integer options that do not fit are InvalidInputErrors naming the option (item 8).

Requests that aborted the process before the fix run in a child process, so a regression fails
this test instead of killing pytest; the others run in-process under a tiny limit."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from collections.abc import Iterator

import numpy as np
import pytest

import kds
from kds import _core, modal, ride, road, scenarios
from kds.errors import InvalidInputError, MemoryLimitError
from kds.simulation import simulate_batch


@pytest.fixture(autouse=True)
def default_limit() -> Iterator[None]:
    """Every test starts and ends with the default limit (or the environment's)."""
    kds.set_memory_limit(None)
    yield
    kds.set_memory_limit(None)


@pytest.fixture(scope="module")
def vkds() -> kds.Vehicle:
    return kds.Vehicle.paper()


def run_child(code: str, env: dict[str, str] | None = None) -> list[dict[str, object]]:
    """Run `code` (which appends result dicts to `out`) in a child; its results."""
    script = (
        textwrap.dedent(
            """
        import json
        import kds
        from kds import _core, ride, road, scenarios
        from kds.errors import MemoryLimitError
        from kds.simulation import simulate_batch
        out = []
        def attempt(name, call):
            try:
                call()
                out.append({"name": name, "error": None})
            except Exception as exc:
                out.append({"name": name, "error": type(exc).__name__, "message": str(exc),
                            "bytes": getattr(exc, "bytes", None),
                            "what": getattr(exc, "what", None)})
        v = kds.Vehicle.paper()
        """
        )
        + textwrap.dedent(code)
        + "\nprint(json.dumps(out))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        timeout=120,
        env=dict(os.environ, **(env or {})),
    )
    assert done.returncode == 0, f"the child died ({done.returncode}):\n{done.stderr[-3000:]}"
    assert "panicked" not in done.stderr, done.stderr
    results: list[dict[str, object]] = json.loads(done.stdout.strip().splitlines()[-1])
    return results


# One row of a sample of the paper VKDS (t, 32 states, 5 inputs, 5 rates), B: held once (NumPy
# reads the run's own arrays; derivatives are evaluated on request).
ROW = 8 * (1 + 32 + 5 + 5)


def test_the_known_aborts_are_refused_with_their_size() -> None:
    results = run_child(
        """
        fish = scenarios.fishhook()
        attempt("adaptive 1e5 s", lambda: v.simulate(fish, t_end=1e5, method="adaptive"))
        attempt("rk4 1e5 s", lambda: v.simulate(fish, t_end=1e5, max_steps=10**12))
        attempt("rk4 tiny sample_dt",
                lambda: v.simulate(fish, t_end=200.0, dt=1e-5, sample_dt=1e-5, max_steps=10**9))
        attempt("exact 1e6 s", lambda: v.simulate(fish, t_end=1e6, method="exact",
                                                  dynamics="linear", max_steps=10**12))
        attempt("t_end 1e300", lambda: v.simulate(fish, t_end=1e300))
        attempt("batch", lambda: simulate_batch([(v, fish)] * 40, t_end=400.0, threads=1))
        attempt("road 1e12 m", lambda: road.iso8608("C", length_m=1e12, dx_m=0.05, seed=1))
        attempt("road dx 1e-12", lambda: road.iso8608("C", length_m=500.0, dx_m=1e-12, seed=1))
        tracks = road.Tracks.synthesize("C", 1)
        attempt("Tracks.sample", lambda: tracks.core.sample([0.0], 0.0, 0.05, 10**12))
        attempt("grid tracks", lambda: road.Tracks.synthesize("C", 1, period_m=3.5e7))
        attempt("det grid", lambda: v.modes("det", grid=10**6))
        attempt("many seeds", lambda: ride.rms_acceleration(v, "C", 90.0, method="time",
                                                                 seeds=10**12))
        """
    )
    true_bytes = {
        "adaptive 1e5 s": 1e8 * ROW,
        "rk4 1e5 s": 1e8 * ROW,
        "rk4 tiny sample_dt": 2e7 * ROW,
        "exact 1e6 s": 1e9 * ROW,
        "t_end 1e300": 1e303 * ROW,
        "batch": 40 * 4e5 * ROW,
        "road 1e12 m": 2e13 * 8,
        "road dx 1e-12": 5e14 * 8,
        "Tracks.sample": 1e12 * 8,
        "grid tracks": 2 * 3.5e7 * 2.8 * 24,
        "det grid": 1e12 * 8,
        "many seeds": 1e12 * 8,
    }
    assert [r["name"] for r in results] == list(true_bytes)
    for r in results:
        name = str(r["name"])
        assert r["error"] == "MemoryLimitError", r
        assert isinstance(r["bytes"], float) and r["bytes"] >= true_bytes[name], r
        assert "memory limit" in str(r["message"]) and r["what"], r
    # The count is the float one, not a saturated integer.
    assert "18446744073709551615" not in json.dumps(results)


def test_the_limit_comes_from_the_environment_and_a_normal_run_passes_under_the_default() -> None:
    code = """
    attempt("limit", lambda: out.append({"limit": kds.memory_limit()}))
    attempt("4 s run", lambda: v.simulate(scenarios.fishhook(), t_end=4.0))
    """
    small = run_child(code, env={"KDS_MEMORY_LIMIT": "1M"})
    assert small[0] == {"limit": 1 << 20}
    assert small[2]["error"] == "MemoryLimitError", small
    assert small[2]["what"] == "trajectory samples"
    default = run_child(code, env={"KDS_MEMORY_LIMIT": ""})
    assert default[0] == {"limit": _core.DEFAULT_MEMORY_LIMIT}
    assert default[2]["error"] is None, default


def test_set_memory_limit_changes_what_is_refused(vkds: kds.Vehicle) -> None:
    fish = scenarios.fishhook()
    kds.set_memory_limit("1M")
    assert kds.memory_limit() == 1 << 20
    with pytest.raises(MemoryLimitError) as info:
        vkds.simulate(fish, t_end=4.0)
    # 4001 samples and the final one.
    assert info.value.bytes >= 4001 * ROW
    assert info.value.limit == 1 << 20
    kds.set_memory_limit("16M")
    assert len(vkds.simulate(fish, t_end=2.0)) == 2001


def test_copies_and_derived_series_are_counted(vkds: kds.Vehicle) -> None:
    r = vkds.simulate(scenarios.fishhook(), t_end=0.2, energy=True)
    n = len(r)
    kds.set_memory_limit(1000)
    with pytest.raises(MemoryLimitError, match="trajectory channels"):
        r.trajectory.channels()
    with pytest.raises(MemoryLimitError, match="energy series"):
        _ = r.trajectory.energy
    with pytest.raises(MemoryLimitError, match="trajectory derivatives") as info:
        _ = r.derivatives
    assert info.value.bytes == n * 32 * 8
    # The sampled arrays are the run's own, read-only: reading them allocates nothing.
    states = r.trajectory.states
    assert np.shares_memory(states, r.states) and not states.flags.writeable
    kds.set_memory_limit(None)
    assert r["roll"].shape == (n,)
    kds.set_memory_limit(n * 8 * 10)
    with pytest.raises(MemoryLimitError, match="frame cells"):
        r.to_frame()


def test_parallel_and_modal_requests_are_checked(vkds: kds.Vehicle) -> None:
    kds.set_memory_limit("1M")
    with pytest.raises(MemoryLimitError, match="landscape points") as info:
        modal.landscape(vkds, 30.0, n=1000, threads=1)
    assert info.value.bytes >= 1000 * 1000 * 8
    with pytest.raises(MemoryLimitError, match="s points"):
        modal.log_abs_det(vkds, np.full(100_000, -1.0 + 10j))
    with pytest.raises(MemoryLimitError, match="road points"):
        road.iso8608("C", length_m=10_000.0, dx_m=0.05, seed=1)
    # Two seeds at once (one per thread), ~0.45 MB each at the default options.
    kds.set_memory_limit("512K")
    with pytest.raises(MemoryLimitError, match="Monte-Carlo seeds"):
        ride.rms_acceleration(vkds, "C", 90.0, method="time", seeds=4, threads=2)
    kds.set_memory_limit("1M")
    with pytest.raises(MemoryLimitError, match="wheel input samples"):
        road.wheel_inputs(vkds, "C", 90.0, 100.0, 0.001, seed=1)
    with pytest.raises(MemoryLimitError, match="batch trajectories"):
        simulate_batch([(vkds, scenarios.fishhook())] * 2, t_end=2.0, threads=1)
    kds.set_memory_limit(None)
    assert modal.landscape(vkds, 30.0, n=16, threads=1).log_abs_det.shape == (16, 16)


HUGE = 10**400


@pytest.mark.parametrize(
    ("option", "call"),
    [
        ("max_steps", lambda v: v.simulate(scenarios.fishhook(), t_end=0.1, max_steps=HUGE)),
        ("max_steps", lambda v: _core.SimOptions(max_steps=2**64)),
        ("max_steps", lambda v: _core.SimOptions(max_steps=True)),
        ("n", lambda v: _core.modal_landscape(v.core, 30.0, 2**70, "lumped")),
        ("threads", lambda v: _core.modal_landscape(v.core, 30.0, 8, "lumped", threads=HUGE)),
        ("grid", lambda v: _core.modal_search(v.core, 0.0, 30.0, "lumped", grid=-1)),
        ("panels", lambda v: _core.ride_spectral_rms(v.core, road.at_speed("C", 90), panels=HUGE)),
        ("seeds", lambda v: _core.ride_monte_carlo(v.core, road.at_speed("C", 90), [2**64])),
        ("n_samples", lambda v: road.Tracks.synthesize("C", 1).evaluate(0.0, 0.1, HUGE)),
        ("seed", lambda v: _core.road_tracks(road.spectrum("C").core, road.BAND, 2**64)),
        (
            "components",
            lambda v: _core.road_tracks(road.spectrum("C").core, road.BAND, 1, components=2.5),
        ),
        ("bytes_each", lambda v: _core.reserve("x", 1.0, HUGE)),
    ],
)
def test_integer_options_that_do_not_fit_name_the_option(option, call, vkds) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InvalidInputError) as info:
        call(vkds)
    assert info.value.what == option
    assert option in str(info.value)
