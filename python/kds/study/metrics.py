"""What one task computes: every analysis of a study for a block of runs, as rows of metrics.

:func:`run_task` is the function a worker calls (in this process, a process pool or a Dask
worker); it is pure — its rows depend only on the study, the task and the designs, never on the
threads or on which other runs share the task. Every metric is documented in :data:`METRICS`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from kds import ride
from kds._core import MODE_LABELS
from kds.errors import KdsError
from kds.simulation import SimResult, default_dt, simulate_batch
from kds.study.spec import Analysis, Study, Task, run_seed, scenario_of
from kds.vehicle import Vehicle

__all__ = ["METRICS", "MODE_METRIC_LABELS", "metric_columns", "run_task", "TaskRows"]

#: The mode labels whose frequency and damping a "modes" analysis reports (the bar and hydraulic
#: modes and the real roots are many and unnamed, or have no frequency, and are left out).
MODE_METRIC_LABELS: tuple[str, ...] = tuple(
    m for m in MODE_LABELS if m not in ("bar", "hydraulic", "leakage", "non-oscillatory")
)
_WHEELS = ("A", "B", "C", "D")

#: Every metric, by analysis kind: column suffix → (unit, meaning). Columns are named
#: ``<analysis name>.<suffix>``; ride suffixes are ``<class>.<speed>.rms`` (unweighted) or
#: ``<class>.<speed>.rms_<weighting>``, mode suffixes ``<label>.f_hz`` and ``<label>.zeta``.
METRICS: dict[str, dict[str, tuple[str, str]]] = {
    "manoeuvre": {
        "peak_roll_deg": ("deg", "largest |roll angle| of the sprung mass"),
        "peak_roll_rate_deg_s": ("deg/s", "largest |roll rate|"),
        "peak_deflection_mm": ("mm", "largest |suspension deflection| over the four wheels"),
        **{
            f"peak_tyre_force_{w}": ("N", f"largest |dynamic tyre force| at wheel {w}")
            for w in _WHEELS
        },
        "min_tyre_load_ratio": (
            "1",
            "lowest dynamic/static tyre load over the wheels (−1: a wheel would lift)",
        ),
        "peak_pressure_bar": (
            "bar",
            "largest chamber pressure (absolute) of the KDS cylinders (NaN for the VCS)",
        ),
    },
    "ride": {
        "<class>.<speed>.rms": (
            "m/s²",
            "RMS vertical acceleration of the sprung mass (at the CG, or at the analysis's "
            "point = [x, y])",
        ),
        "<class>.<speed>.rms_<weighting>": (
            "m/s²",
            "the same, ISO 2631-1 frequency-weighted (Wk vertical, Wd horizontal)",
        ),
    },
    "modes": {
        "<label>.f_hz": ("Hz", "damped natural frequency of the lowest mode with that label"),
        "<label>.zeta": ("1", "its damping ratio"),
    },
}


def _ride_suffix(road_class: str, speed: float, weighting: str) -> str:
    tail = "rms" if weighting == "none" else f"rms_{weighting}"
    return f"{road_class}.{speed:g}.{tail}"


def metric_columns(analysis: Analysis) -> list[str]:
    """The metric columns an analysis fills, in order."""
    o = analysis.options
    if analysis.kind == "manoeuvre":
        suffixes = list(METRICS["manoeuvre"])
    elif analysis.kind == "ride":
        suffixes = [
            _ride_suffix(c, v, w)
            for c in o["road_class"]
            for v in o["speed_kmh"]
            for w in o["weighting"]
        ]
    else:
        suffixes = [f"{label}.{q}" for label in MODE_METRIC_LABELS for q in ("f_hz", "zeta")]
    return [f"{analysis.name}.{s}" for s in suffixes]


@dataclass
class _Outcome:
    """What one analysis gave one design (or one run): metrics, or an error, and warnings."""

    values: dict[str, float]
    error: str | None = None
    warning: str | None = None


_CHAMBERS = ("P_ft", "P_fb", "P_rt", "P_rb")


def _manoeuvre_metrics(result: SimResult) -> dict[str, float]:
    names = result.channels
    chambers = [c for c in _CHAMBERS if c in names]
    per_wheel = ("deflection_", "tyre_force_", "tyre_load_ratio_")
    # One call of the core derives exactly these (no accelerations: no ẋ).
    ch = result.select(
        ["roll", "roll_rate", *(p + w for p in per_wheel for w in _WHEELS), *chambers]
    )

    def peak(name: str) -> float:
        return float(np.max(np.abs(ch[name])))

    out = {
        "peak_roll_deg": math.degrees(peak("roll")),
        "peak_roll_rate_deg_s": math.degrees(peak("roll_rate")),
        "peak_deflection_mm": 1e3 * max(peak(f"deflection_{w}") for w in _WHEELS),
        "min_tyre_load_ratio": min(float(np.min(ch[f"tyre_load_ratio_{w}"])) for w in _WHEELS),
    }
    for w in _WHEELS:
        out[f"peak_tyre_force_{w}"] = peak(f"tyre_force_{w}")
    out["peak_pressure_bar"] = max(peak(c) for c in chambers) / 1e5 if chambers else math.nan
    return out


def _run_manoeuvre(
    analysis: Analysis, vehicles: Mapping[int, Vehicle], threads: int | None
) -> dict[int, _Outcome]:
    o = analysis.options
    scenario = scenario_of(analysis)
    # Each design at its own step (a shared one would make a design's numbers depend on which
    # designs share its task): one batch per distinct step. Only RK4 takes the default step
    # of the design; the other methods choose theirs (None: error-controlled or dt-free).
    by_step: dict[float | None, list[int]] = {}
    for d, v in vehicles.items():
        if o["dt"] is not None:
            step = o["dt"]
        elif o["method"] == "rk4":
            step = default_dt(v)
        else:
            step = None
        by_step.setdefault(step, []).append(d)
    out: dict[int, _Outcome] = {}
    for step, designs in by_step.items():
        kw: dict[str, Any] = {"dt": step, "method": o["method"], "dynamics": o["dynamics"]}
        results: list[SimResult | KdsError]
        try:
            results = list(
                simulate_batch([(vehicles[d], scenario) for d in designs], threads=threads, **kw)
            )
        except KdsError:
            # One design failed; run them one by one to tell which (failures are rare).
            results = []
            for d in designs:
                try:
                    results.append(simulate_batch([(vehicles[d], scenario)], threads=1, **kw)[0])
                except KdsError as e:
                    results.append(e)
        for d, r in zip(designs, results):
            if isinstance(r, Exception):
                out[d] = _Outcome({}, error=str(r))
            else:
                warning = "; ".join(r.warnings) if r.warnings else None
                out[d] = _Outcome(_manoeuvre_metrics(r), warning=warning)
    return out


def _run_ride(
    analysis: Analysis,
    vehicle: Vehicle,
    seeds: list[int],
    threads: int | None,
) -> list[_Outcome]:
    """One outcome per seed (the time method) or a single one (spectral)."""
    o = analysis.options
    extra: dict[str, Any] = {}
    if o["dt"] is not None:
        extra["dt"] = o["dt"]
    if o["warmup_s"] is not None:
        extra["warmup"] = o["warmup_s"]
    if o.get("point") is not None:  # a body point (x, y) instead of the CG
        extra["point"] = tuple(o["point"])
    n = len(seeds) if o["method"] == "time" else 1
    outcomes = [_Outcome({}) for _ in range(n)]
    try:
        for c in o["road_class"]:
            for v in o["speed_kmh"]:
                for w in o["weighting"]:
                    weighting = None if w == "none" else w
                    key = _ride_suffix(c, v, w)
                    if o["method"] == "spectral":
                        point = extra.get("point")
                        value = ride.rms_acceleration(vehicle, c, v, weighting, point=point).value
                        outcomes[0].values[key] = value
                        continue
                    per_seed = ride.per_seed_rms(
                        vehicle,
                        c,
                        v,
                        weighting,
                        seeds=seeds,
                        duration=o["duration_s"],
                        threads=threads,
                        **extra,
                    )
                    for outcome, value in zip(outcomes, per_seed):
                        outcome.values[key] = float(value)
    except KdsError as e:
        return [_Outcome({}, error=str(e)) for _ in range(n)]
    return outcomes


def _run_modes(analysis: Analysis, vehicle: Vehicle) -> _Outcome:
    o = analysis.options
    try:
        modes = vehicle.modes(o["method"], lines=o["lines"])
    except KdsError as e:
        return _Outcome({}, error=str(e))
    values: dict[str, float] = {}
    for label in MODE_METRIC_LABELS:
        found = sorted(modes.by_label(label), key=lambda m: m.frequency_hz)
        values[f"{label}.f_hz"] = found[0].frequency_hz if found else math.nan
        values[f"{label}.zeta"] = found[0].damping_ratio if found else math.nan
    return _Outcome(values)


#: The rows of one task, as columns (what a part file holds).
TaskRows = pd.DataFrame


def run_task(
    study: Study,
    task: Task,
    designs: Mapping[int, Mapping[str, float]],
    threads: int | None = 1,
) -> TaskRows:
    """Compute every analysis for the task's runs; one row per (design, replicate) with the
    factor values, ``design``, ``replicate``, ``seed``, ``task``, ``status`` ('ok', 'warning'
    or 'error'), ``message`` and the metric columns (NaN where an analysis failed)."""
    vehicles: dict[int, Vehicle] = {}
    design_errors: dict[int, str] = {}
    for d in task.designs:
        try:
            vehicles[d] = study.vehicle_of(designs[d])
        except KdsError as e:
            design_errors[d] = f"design: {e}"
    reps: dict[int, list[int]] = {}
    for d, r in task.runs:
        reps.setdefault(d, []).append(r)

    # (design, replicate) → the analyses' outcomes, by analysis name.
    per_run: dict[tuple[int, int], dict[str, _Outcome]] = {run: {} for run in task.runs}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # warnings become the rows' status and message
        for analysis in study.analyses:
            if analysis.kind == "manoeuvre":
                by_design = _run_manoeuvre(analysis, vehicles, threads)
                for run in task.runs:
                    if run[0] in by_design:
                        per_run[run][analysis.name] = by_design[run[0]]
            elif analysis.kind == "ride":
                for d, vehicle in vehicles.items():
                    seeds = [run_seed(study.seed, d, r) for r in reps[d]]
                    outcomes = _run_ride(analysis, vehicle, seeds, threads)
                    for i, r in enumerate(reps[d]):
                        per_run[(d, r)][analysis.name] = outcomes[i if len(outcomes) > 1 else 0]
            else:
                for d, vehicle in vehicles.items():
                    outcome = _run_modes(analysis, vehicle)
                    for r in reps[d]:
                        per_run[(d, r)][analysis.name] = outcome

    columns = [c for a in study.analyses for c in metric_columns(a)]
    rows = []
    for d, r in task.runs:
        row: dict[str, Any] = {
            "design": d,
            "replicate": r,
            "seed": run_seed(study.seed, d, r),
            "task": task.index,
        }
        row.update({name: float(value) for name, value in designs[d].items()})
        errors, notes = [], []
        if d in design_errors:
            errors.append(design_errors[d])
        for name, outcome in per_run[(d, r)].items():
            for key, value in outcome.values.items():
                row[f"{name}.{key}"] = value
            if outcome.error:
                errors.append(f"{name}: {outcome.error}")
            if outcome.warning:
                notes.append(f"{name}: {outcome.warning}")
        row["status"] = "error" if errors else ("warning" if notes else "ok")
        row["message"] = "; ".join(errors + notes)
        rows.append(row)
    frame = pd.DataFrame(rows)
    for c in columns:
        if c not in frame:
            frame[c] = math.nan
    factor_names = [f.name for f in study.factors]
    head = ["design", "replicate", "seed", "task", *factor_names, "status", "message"]
    frame = frame[head + columns]
    return frame.astype({c: np.float64 for c in columns + factor_names})
