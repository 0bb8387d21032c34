"""Ctrl-C in long calls (issue 10 item 5): a real SIGINT to a child process running each kind of
long Rust call must raise KeyboardInterrupt within half a second (1.5 s allowed here for a
loaded machine), leave no Rust panic or backtrace, and leave the process able to run a normal
call of the same kind afterwards (the interrupt token must not stick)."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

#: Each case: (the setup, a call sized to run well over 5 s, a short call of the same kind).
CASES: dict[str, tuple[str, str, str]] = {
    "simulate_rk4": (
        "",
        "v.simulate(scenarios.fishhook(), t_end=2000.0, sample_dt=0.1)",
        "v.simulate(scenarios.fishhook(), t_end=0.2)",
    ),
    "simulate_adaptive": (
        "",
        "v.simulate(scenarios.fishhook(), t_end=2000.0, sample_dt=0.1, method='adaptive')",
        "v.simulate(scenarios.fishhook(), t_end=0.2, method='adaptive')",
    ),
    "simulate_exponential": (
        "",
        # Fixed steps: the error-controlled method strides over the quiet hours too fast.
        "v.simulate(scenarios.fishhook(), t_end=20000.0, sample_dt=1.0, method='exponential', "
        "dt=5e-3)",
        "v.simulate(scenarios.fishhook(), t_end=0.2, method='exponential')",
    ),
    "simulate_batch": (
        "from kds.simulation import simulate_batch",
        "simulate_batch([(v, scenarios.fishhook())] * 2, t_end=2000.0, sample_dt=0.1, threads=2)",
        "simulate_batch([(v, scenarios.fishhook())] * 2, t_end=0.2, threads=2)",
    ),
    "landscape": (
        "from kds import modal",
        "modal.landscape(v, 30.0, n=4096, lines='distributed', threads=2)",
        "modal.landscape(v, 30.0, n=64, threads=2)",
    ),
    "det_search": (
        "",
        "v.modes('det', band_hz=(0.0, 1000.0), lines='distributed', grid=3000)",
        "v.modes('det')",
    ),
    "ride_monte_carlo": (
        "from kds import ride",
        "ride.rms_acceleration(v, 'C', 90.0, 'Wk', method='time', seeds=20000, threads=2)",
        "ride.rms_acceleration(v, 'C', 90.0, 'Wk', method='time', seeds=2, duration=1.0)",
    ),
    "ride_spectral": (
        "from kds import _core, road\nr = road.at_speed('C', 90.0)",
        "_core.ride_spectral_rms(v.core, r, weighting='Wk', panels=20_000_000)",
        "_core.ride_spectral_rms(v.core, r, weighting='Wk')",
    ),
    "road_synthesis": (
        "from kds import road",
        "road.iso8608('C', length_m=2e6, dx_m=0.05, seed=1)",
        "road.iso8608('C', length_m=100.0, dx_m=0.05, seed=1)",
    ),
}

CHILD = """
import time
import traceback
import kds
from kds import scenarios
v = kds.Vehicle.paper()
{setup}
print("ready", flush=True)
try:
    {long}
    print("finished", flush=True)
except KeyboardInterrupt as exc:
    at = time.monotonic()
    # Where it was raised: the line of the innermost Python frame, the call into the core.
    print(f"caught {{at!r}} in {{traceback.extract_tb(exc.__traceback__)[-1].line}}", flush=True)
{short}
print("after ok", flush=True)
"""


@pytest.mark.parametrize("case", list(CASES))
def test_sigint_stops_a_long_call_quickly(case: str, tmp_path: Path) -> None:
    setup, long_call, short_call = CASES[case]
    script = tmp_path / "child.py"  # a file, so that the traceback shows its lines
    script.write_text(CHILD.format(setup=textwrap.dedent(setup), long=long_call, short=short_call))
    env = dict(os.environ, RAYON_NUM_THREADS="2")
    child = subprocess.Popen(
        [sys.executable, str(script)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        assert child.stdout is not None
        first = child.stdout.readline()
        assert first.strip() == "ready", first + (child.stderr.read() if child.stderr else "")
        time.sleep(0.5)
        sent = time.monotonic()  # CLOCK_MONOTONIC: one clock for every process of the machine
        child.send_signal(signal.SIGINT)
        rest, stderr = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
            child.communicate()
    assert "finished" not in rest, f"{case}: the call ended before the signal; make it longer"
    caught = re.search(r"caught ([0-9.e+]+) in (.*)", rest)
    assert caught, f"{case}: no KeyboardInterrupt\nstdout: {rest}\nstderr: {stderr}"
    latency = float(caught.group(1)) - sent
    # Raised by the Rust call, not by Python code before or after it.
    assert "core." in caught.group(2), f"{case}: interrupted in {caught.group(2)!r}"
    assert latency < 1.5, f"{case}: KeyboardInterrupt {latency:.3f} s after the SIGINT"
    assert "after ok" in rest, f"{case}: the normal call after it failed\nstderr: {stderr}"
    assert "PanicException" not in stderr and "panicked" not in stderr, stderr
    assert "RUST_BACKTRACE" not in stderr, stderr
    assert child.returncode == 0, stderr
