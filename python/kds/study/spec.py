"""The study specification: what to vary, how to sample it, what to compute.

A study is declared in a TOML file (or the same structure as a dict) and validated here, with
errors that name the file and the key. From a valid spec follow, deterministically, the design
table (:meth:`Study.designs`), every run's seed (:func:`run_seed`), and the cut of the runs into
tasks (:meth:`Study.tasks`) — nothing of them depends on the number of workers or threads, so a
study gives the same numbers bit for bit however it is run, interrupted and resumed.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pandas as pd
from scipy import stats
from scipy.stats import qmc

from kds import _core, scenarios
from kds._validation import choice, finite, integer, positive, read_csv_table, read_text, seed
from kds.errors import InvalidInputError, KdsError
from kds.parameters import PARAMETERS
from kds.ride import WEIGHTINGS
from kds.road import CLASSES
from kds.simulation import DYNAMICS, METHODS
from kds.vehicle import MAX_TOML_BYTES, SUSPENSIONS, Vehicle

__all__ = [
    "SAMPLING_METHODS",
    "ANALYSIS_KINDS",
    "DISTRIBUTIONS",
    "Factor",
    "Analysis",
    "Study",
    "Task",
    "run_seed",
]

_F64 = npt.NDArray[np.float64]

SAMPLING_METHODS: tuple[str, ...] = ("grid", "lhs", "sobol", "random", "table")
ANALYSIS_KINDS: tuple[str, ...] = ("manoeuvre", "ride", "modes")
#: A factor drawn from a distribution, by ``mean`` and ``spread``: the standard deviation for
#: normal and lognormal (of the value itself, not of its log), the half-width for uniform.
DISTRIBUTIONS: tuple[str, ...] = ("normal", "lognormal", "uniform")
RIDE_METHODS: tuple[str, ...] = ("time", "spectral")
#: Weighting names of a ride analysis: ISO 2631-1's, or "none" for the unweighted RMS.
RIDE_WEIGHTINGS: tuple[str, ...] = ("none", *WEIGHTINGS)

#: A task's target duration on one thread: long enough that scheduling and the part file cost
#: little (a few ms each), short enough that a crash loses little and the progress bar moves.
TARGET_TASK_SECONDS = 5.0
#: Rough one-thread costs measured on the project's 2-core machine (release build), used only to
#: cut tasks of about TARGET_TASK_SECONDS; a wrong estimate makes tasks longer or shorter, never
#: changes a number.
_COST_MANOEUVRE_PER_S = 0.012  # nonlinear RK4 at the default step and the metrics, per simulated s
_COST_RIDE_TIME_PER_S = 0.0009  # Monte-Carlo ride, per seed and simulated second
_COST_RIDE_SPECTRAL = 0.02  # spectral ride, per (class, speed)
_COST_MODES = 0.002

_TOP_KEYS = ("study", "factors", "sampling", "analysis")
_STUDY_KEYS = ("name", "seed", "vehicle")
_SAMPLING_KEYS = ("method", "n", "replicates", "table", "scramble", "runs_per_task")
_FACTOR_KEYS = ("levels", "bounds", "distribution", "mean", "spread", "scale")
_ANALYSIS_KEYS = {
    "manoeuvre": ("kind", "name", "scenario", "params", "method", "dynamics", "dt"),
    "ride": (
        "kind",
        "name",
        "road_class",
        "speed_kmh",
        "weighting",
        "duration_s",
        "method",
        "dt",
        "warmup_s",
        "point",
    ),
    "modes": ("kind", "name", "method", "lines"),
}


def _unknown(where: str, table: Mapping[str, Any], allowed: Sequence[str]) -> None:
    for key in table:
        if key not in allowed:
            listed = ", ".join(allowed)
            raise InvalidInputError.of(f"{where}.{key}", f"is not a key here (keys: {listed})")


def _table(where: str, value: Any) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise InvalidInputError.of(where, f"must be a table, got {type(value).__name__}")
    return value


def _name_list(where: str, value: Any, options: Sequence[str]) -> tuple[str, ...]:
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, list) or not items:
        raise InvalidInputError.of(where, f"must be one of {list(options)} or a list of them")
    out = tuple(choice(where, v, tuple(options)) for v in items)
    if len(set(out)) != len(out):
        raise InvalidInputError.of(where, f"lists a value twice: {list(out)}")
    return out


def _number_list(where: str, value: Any, unit: str) -> tuple[float, ...]:
    items = value if isinstance(value, list) else [value]
    if not items:
        raise InvalidInputError.of(where, "must not be empty")
    out = tuple(positive(where, v, unit) for v in items)
    if len(set(out)) != len(out):
        raise InvalidInputError.of(where, f"lists a value twice: {list(out)}")
    return out


@dataclass(frozen=True)
class Factor:
    """One varied parameter: discrete ``levels``, continuous ``bounds`` (linear or log scale),
    or a ``distribution`` by mean and spread (see :data:`DISTRIBUTIONS`)."""

    name: str
    levels: tuple[float, ...] | None = None
    bounds: tuple[float, float] | None = None
    scale: str = "linear"
    distribution: str | None = None
    mean: float = math.nan
    spread: float = math.nan

    @property
    def continuous(self) -> bool:
        return self.levels is None

    def from_unit(self, u: _F64) -> _F64:
        """Map points of [0, 1) to values of the factor (the inverse CDF of its law)."""
        if self.levels is not None:
            index = np.minimum((u * len(self.levels)).astype(np.int64), len(self.levels) - 1)
            return np.asarray(self.levels, dtype=np.float64)[index]
        if self.bounds is not None:
            lo, hi = self.bounds
            if self.scale == "log":
                return np.asarray(np.exp(np.log(lo) + u * (np.log(hi) - np.log(lo))), np.float64)
            return np.asarray(lo + u * (hi - lo), np.float64)
        if self.distribution == "normal":
            return np.asarray(stats.norm.ppf(u, self.mean, self.spread), dtype=np.float64)
        if self.distribution == "lognormal":
            sigma2 = math.log1p((self.spread / self.mean) ** 2)
            mu = math.log(self.mean) - sigma2 / 2
            return np.asarray(np.exp(mu + math.sqrt(sigma2) * stats.norm.ppf(u)), np.float64)
        return np.asarray(self.mean + (2 * u - 1) * self.spread, np.float64)  # uniform

    def grid(self, n: int) -> _F64:
        """The factor's points in a grid study: its levels, n points spanning its bounds, or
        the medians of n equally probable strata of its distribution."""
        if self.levels is not None:
            return np.asarray(self.levels, dtype=np.float64)
        if self.bounds is not None:
            return self.from_unit(np.linspace(0.0, 1.0, n))
        return self.from_unit((np.arange(n) + 0.5) / n)

    def to_dict(self) -> dict[str, Any]:
        if self.levels is not None:
            return {"levels": list(self.levels)}
        if self.bounds is not None:
            return {"bounds": list(self.bounds), "scale": self.scale}
        return {"distribution": self.distribution, "mean": self.mean, "spread": self.spread}

    @classmethod
    def parse(cls, where: str, name: str, value: Any) -> Factor:
        if name not in PARAMETERS:
            raise InvalidInputError.of(where, "is not a parameter of the catalogue")
        table = _table(where, value)
        _unknown(where, table, _FACTOR_KEYS)
        unit = PARAMETERS[name].unit
        kinds = [k for k in ("levels", "bounds", "distribution") if k in table]
        if len(kinds) != 1:
            raise InvalidInputError.of(where, "needs exactly one of levels, bounds or distribution")
        if "levels" in table:
            levels = table["levels"]
            if not isinstance(levels, list) or not levels:
                raise InvalidInputError.of(f"{where}.levels", "must be a non-empty list")
            values = tuple(finite(f"{where}.levels", v, unit) for v in levels)
            if len(set(values)) != len(values):
                raise InvalidInputError.of(f"{where}.levels", f"lists a value twice: {levels}")
            return cls(name, levels=values)
        if "bounds" in table:
            bounds = table["bounds"]
            if not isinstance(bounds, list) or len(bounds) != 2:
                raise InvalidInputError.of(f"{where}.bounds", "must be [low, high]")
            lo, hi = (finite(f"{where}.bounds", v, unit) for v in bounds)
            if not lo < hi:
                raise InvalidInputError.of(f"{where}.bounds", f"needs low < high, got {bounds}")
            scale = choice(f"{where}.scale", table.get("scale", "linear"), ("linear", "log"))
            if scale == "log" and lo <= 0:
                raise InvalidInputError.of(f"{where}.bounds", "must be > 0 on a log scale")
            return cls(name, bounds=(lo, hi), scale=scale)
        law = choice(f"{where}.distribution", table["distribution"], DISTRIBUTIONS)
        for key in ("mean", "spread"):
            if key not in table:
                raise InvalidInputError.of(f"{where}.{key}", f"is required by a {law} factor")
        mean = finite(f"{where}.mean", table["mean"], unit)
        spread = positive(f"{where}.spread", table["spread"], unit)
        if law == "lognormal" and mean <= 0:
            raise InvalidInputError.of(f"{where}.mean", "must be > 0 for a lognormal factor")
        return cls(name, distribution=law, mean=mean, spread=spread)


@dataclass(frozen=True)
class Analysis:
    """One analysis every design goes through; its metrics are named ``<name>.<metric>``."""

    kind: str
    name: str
    options: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "name": self.name, **self.options}

    @property
    def per_replicate(self) -> bool:
        """Whether the analysis depends on the run's seed (a random road)."""
        return self.kind == "ride" and self.options["method"] == "time"

    def cost_seconds(self) -> float:
        """A rough one-thread cost of one design (or one replicate, if per_replicate)."""
        o = self.options
        if self.kind == "manoeuvre":
            return _COST_MANOEUVRE_PER_S * scenario_of(self).duration
        if self.kind == "ride":
            cases = len(o["road_class"]) * len(o["speed_kmh"])
            if o["method"] == "spectral":
                return _COST_RIDE_SPECTRAL * cases * len(o["weighting"])
            return _COST_RIDE_TIME_PER_S * cases * len(o["weighting"]) * float(o["duration_s"])
        return _COST_MODES

    @classmethod
    def parse(cls, where: str, value: Any) -> Analysis:
        table = dict(_table(where, value))
        kind = choice(f"{where}.kind", table.get("kind"), ANALYSIS_KINDS)
        _unknown(where, table, _ANALYSIS_KEYS[kind])
        options: dict[str, Any] = {}
        if kind == "manoeuvre":
            scenario = choice(f"{where}.scenario", table.get("scenario"), scenarios.MANOEUVRES)
            params = dict(_table(f"{where}.params", table.get("params", {})))
            try:
                getattr(scenarios, scenario)(**params)
            except (TypeError, KdsError) as e:
                raise InvalidInputError.of(f"{where}.params", str(e)) from None
            options = {
                "scenario": scenario,
                "params": params,
                "method": choice(f"{where}.method", table.get("method", "rk4"), METHODS),
                "dynamics": choice(
                    f"{where}.dynamics", table.get("dynamics", "nonlinear"), DYNAMICS
                ),
                "dt": None if table.get("dt") is None else positive(f"{where}.dt", table["dt"]),
            }
            default_name = scenario
        elif kind == "ride":
            options = {
                "road_class": _name_list(
                    f"{where}.road_class", table.get("road_class"), tuple(CLASSES)
                ),
                "speed_kmh": _number_list(f"{where}.speed_kmh", table.get("speed_kmh"), "km/h"),
                "weighting": _name_list(
                    f"{where}.weighting", table.get("weighting", "Wk"), RIDE_WEIGHTINGS
                ),
                "duration_s": positive(f"{where}.duration_s", table.get("duration_s", 10.0), "s"),
                "method": choice(f"{where}.method", table.get("method", "time"), RIDE_METHODS),
                "dt": None if table.get("dt") is None else positive(f"{where}.dt", table["dt"]),
                "warmup_s": None
                if table.get("warmup_s") is None
                else positive(f"{where}.warmup_s", table["warmup_s"], "s"),
            }
            if "point" in table:  # only when given: older specs keep their hash
                point = table["point"]
                if not isinstance(point, list) or len(point) != 2:
                    raise InvalidInputError.of(f"{where}.point", "must be [x, y] (m from the CG)")
                options["point"] = tuple(finite(f"{where}.point", v, "m") for v in point)
            default_name = "ride"
        else:
            options = {
                "method": choice(f"{where}.method", table.get("method", "eig"), ("eig", "det")),
                "lines": choice(
                    f"{where}.lines", table.get("lines", "lumped"), ("lumped", "distributed")
                ),
            }
            default_name = "modes"
        name = table.get("name", default_name)
        if not isinstance(name, str) or not name.isidentifier():
            raise InvalidInputError.of(f"{where}.name", f"must be an identifier, got {name!r}")
        return cls(kind, name, options)


@dataclass(frozen=True)
class Task:
    """A block of consecutive runs (design-major order): what one worker call computes."""

    index: int
    runs: tuple[tuple[int, int], ...]  # (design, replicate)

    @property
    def designs(self) -> list[int]:
        return sorted({d for d, _ in self.runs})


def scenario_of(analysis: Analysis) -> scenarios.Scenario:
    """The scenario of a manoeuvre analysis."""
    builder = getattr(scenarios, analysis.options["scenario"])
    scenario: scenarios.Scenario = builder(**analysis.options["params"])
    return scenario


def run_seed(study_seed: int, design: int, replicate: int) -> int:
    """The seed of run (design, replicate): a hash of the three, so it depends on nothing else
    (not the chunking, the order or the number of workers). 63 bits."""
    state = np.random.SeedSequence([study_seed, design, replicate]).generate_state(2, np.uint32)
    return (int(state[0]) << 31) ^ int(state[1])


@dataclass(frozen=True)
class Study:
    """A validated study spec. Build it with :meth:`from_toml` or :meth:`from_dict`."""

    name: str
    seed: int
    vehicle: Vehicle
    vehicle_source: str
    factors: tuple[Factor, ...]
    method: str
    n: int
    replicates: int
    analyses: tuple[Analysis, ...]
    table: pd.DataFrame | None = field(default=None, compare=False, repr=False)
    scramble: bool = True
    #: Runs per task (None: about TARGET_TASK_SECONDS of work). Changes how the work is cut,
    #: never a number, so it is not part of the spec's hash.
    task_size: int | None = None

    # ---- construction ----------------------------------------------------------------------
    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> Study:
        """Read and validate a study file; relative paths in it are relative to the file."""
        source = os.fspath(path)
        text = read_text(path, MAX_TOML_BYTES, "a study file")
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise InvalidInputError.of(source, f"is not valid TOML: {e}") from None
        return cls.from_dict(doc, base_dir=Path(source).parent, source=Path(source).name)

    @classmethod
    def from_dict(
        cls, doc: Mapping[str, Any], base_dir: str | os.PathLike[str] = ".", source: str = "study"
    ) -> Study:
        """Validate a spec given as nested dicts (the TOML's structure)."""
        base = Path(base_dir)
        _unknown(source, doc, _TOP_KEYS)
        head = _table(f"{source}: [study]", doc.get("study", {}))
        _unknown(f"{source}: study", head, _STUDY_KEYS)
        name = head.get("name", "study")
        if not isinstance(name, str) or not name:
            raise InvalidInputError.of(f"{source}: study.name", "must be a non-empty string")
        study_seed = seed(head.get("seed", 0), f"{source}: study.seed")
        vehicle_source = head.get("vehicle", "kds")
        if not isinstance(vehicle_source, str):
            raise InvalidInputError.of(f"{source}: study.vehicle", "must be a string")
        if vehicle_source in SUSPENSIONS:
            vehicle = Vehicle.paper(vehicle_source)
        else:
            vehicle = Vehicle.from_toml(base / vehicle_source)

        factors_doc = _table(f"{source}: [factors]", doc.get("factors", {}))
        factors = tuple(
            Factor.parse(f"{source}: factors.{k}", k, v) for k, v in factors_doc.items()
        )
        for f in factors:
            if not PARAMETERS[f.name].used_for(vehicle.suspension):
                raise InvalidInputError.of(
                    f"{source}: factors.{f.name}",
                    f"is not a parameter of the {vehicle.suspension} vehicle",
                )

        sampling = _table(f"{source}: [sampling]", doc.get("sampling", {}))
        _unknown(f"{source}: sampling", sampling, _SAMPLING_KEYS)
        method = choice(
            f"{source}: sampling.method", sampling.get("method", "grid"), SAMPLING_METHODS
        )
        n = integer(f"{source}: sampling.n", sampling.get("n", 1), 1, 10**7)
        replicates = integer(
            f"{source}: sampling.replicates", sampling.get("replicates", 1), 1, 10**6
        )
        scramble = sampling.get("scramble", True)
        if not isinstance(scramble, bool):
            raise InvalidInputError.of(f"{source}: sampling.scramble", "must be true or false")
        task_size = sampling.get("runs_per_task")
        if task_size is not None:
            task_size = integer(f"{source}: sampling.runs_per_task", task_size, 1, 10**8)
        table = None
        if method == "table":
            table = _read_design_table(f"{source}: sampling.table", base, sampling.get("table"))
            for column in table.columns:
                if not PARAMETERS[column].used_for(vehicle.suspension):
                    raise InvalidInputError.of(
                        f"{source}: sampling.table column {column}",
                        f"is not a parameter of the {vehicle.suspension} vehicle",
                    )
            factors = tuple(Factor(str(c), levels=tuple(sorted(set(table[c])))) for c in table)
        elif "table" in sampling:
            raise InvalidInputError.of(
                f"{source}: sampling.table", f"is only read by method = 'table', not {method!r}"
            )
        elif method == "grid" and any(f.distribution for f in factors):
            pass  # strata medians: see Factor.grid
        elif not factors and method != "grid":
            raise InvalidInputError.of(
                f"{source}: sampling.method", f"{method!r} needs at least one factor"
            )
        if method == "sobol" and n & (n - 1):
            raise InvalidInputError.of(
                f"{source}: sampling.n",
                f"must be a power of 2 for Sobol sampling (its balance), got {n}",
            )

        analyses_doc = doc.get("analysis", [])
        if not isinstance(analyses_doc, list) or not analyses_doc:
            raise InvalidInputError.of(
                f"{source}: [[analysis]]", "the study needs at least one analysis"
            )
        analyses = tuple(
            Analysis.parse(f"{source}: analysis[{i}]", a) for i, a in enumerate(analyses_doc)
        )
        names = [a.name for a in analyses]
        for a in analyses:
            if names.count(a.name) > 1:
                raise InvalidInputError.of(
                    f"{source}: analysis name {a.name!r}",
                    "is used twice; give each analysis its own name = ...",
                )
        study = cls(
            name=name,
            seed=study_seed,
            vehicle=vehicle,
            vehicle_source=vehicle_source,
            factors=factors,
            method=method,
            n=n,
            replicates=replicates,
            analyses=analyses,
            table=table,
            scramble=scramble,
            task_size=task_size,
        )
        size = study.n_designs * replicates
        if size > 10**8:
            raise InvalidInputError.of(
                f"{source}: [sampling]", f"asks for {size:.3g} runs; the limit is 1e8"
            )
        return study

    # ---- what follows from the spec --------------------------------------------------------
    @property
    def n_designs(self) -> int:
        if self.table is not None:
            return len(self.table)
        if self.method == "grid":
            return int(np.prod([len(f.grid(self.n)) for f in self.factors], dtype=np.float64))
        if self.method == "sobol":
            return self.n * (len(self.factors) + 2)  # Saltelli: A, B and one AB per factor
        return self.n

    @property
    def n_runs(self) -> int:
        return self.n_designs * self.replicates

    def designs(self) -> pd.DataFrame:
        """The design table: one row per design (index ``design``), one column per factor."""
        names = [f.name for f in self.factors]
        if self.table is not None:
            values = self.table.to_numpy(dtype=np.float64)
        elif self.method == "grid":
            axes = [f.grid(self.n) for f in self.factors]
            mesh = np.meshgrid(*axes, indexing="ij") if axes else []
            values = np.column_stack([m.ravel() for m in mesh]) if axes else np.empty((1, 0))
        else:
            u = self._unit_points()
            values = np.column_stack([f.from_unit(u[:, i]) for i, f in enumerate(self.factors)])
        frame = pd.DataFrame(values, columns=names)
        frame.index.name = "design"
        return frame

    def _unit_points(self) -> _F64:
        d = len(self.factors)
        rng_seed = int(np.random.SeedSequence([self.seed, 0xD5]).generate_state(1)[0])
        if self.method == "lhs":
            return np.asarray(qmc.LatinHypercube(d=d, seed=rng_seed).random(self.n), np.float64)
        if self.method == "sobol":
            # Saltelli's scheme, as scipy.stats.sobol_indices builds it: the first d columns
            # of a 2d-dimensional scrambled Sobol sequence are A, the last d are B, and AB_i is
            # A with column i from B. Designs: A (n), B (n), AB_1 ... AB_d (n each).
            base = qmc.Sobol(d=2 * d, scramble=self.scramble, seed=rng_seed).random(self.n)
            a, b = base[:, :d], base[:, d:]
            blocks = [a, b]
            for i in range(d):
                ab = a.copy()
                ab[:, i] = b[:, i]
                blocks.append(ab)
            return np.asarray(np.vstack(blocks), np.float64)
        return np.random.default_rng(rng_seed).random((self.n, d))

    def vehicle_of(self, values: Mapping[str, float]) -> Vehicle:
        """The vehicle of one design (raises InvalidParameterError for an invalid one)."""
        return self.vehicle.replace(**values)

    def cost_of_design(self) -> tuple[float, float]:
        """Rough one-thread seconds of one design: (per design, per replicate)."""
        fixed = sum(a.cost_seconds() for a in self.analyses if not a.per_replicate)
        per_rep = sum(a.cost_seconds() for a in self.analyses if a.per_replicate)
        return fixed, per_rep

    def runs_per_task(self) -> int:
        if self.task_size is not None:
            return min(self.task_size, self.n_runs)
        fixed, per_rep = self.cost_of_design()
        per_run = per_rep + fixed / self.replicates
        return max(1, min(self.n_runs, int(TARGET_TASK_SECONDS / max(per_run, 1e-6))))

    def tasks(self) -> list[Task]:
        """The runs cut into tasks of about TARGET_TASK_SECONDS, in design-major order."""
        size = self.runs_per_task()
        return self.tasks_of([(s, min(size, self.n_runs - s)) for s in range(0, self.n_runs, size)])

    def tasks_of(self, blocks: Sequence[tuple[int, int]]) -> list[Task]:
        """Tasks from (first run, run count) blocks of the design-major run order."""
        return [
            Task(i, tuple(divmod(r, self.replicates) for r in range(start, start + count)))
            for i, (start, count) in enumerate(blocks)
        ]

    def run(
        self,
        store: str | os.PathLike[str],
        executor: Any = None,
        progress: bool = True,
        **options: Any,
    ) -> pd.DataFrame:
        """Run the study into the folder ``store`` (resuming it if it holds this study); see
        :func:`kds.study.run` for the executors and options."""
        from kds.study.runner import run

        return run(self, store, executor, progress=progress, **options)

    # ---- identity --------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The frozen spec: everything the numbers depend on, the vehicle by value."""
        out: dict[str, Any] = {
            "study": {"name": self.name, "seed": self.seed, "vehicle": self.vehicle_source},
            "vehicle": {"suspension": self.vehicle.suspension, **dict(self.vehicle.params)},
            "factors": {f.name: f.to_dict() for f in self.factors},
            "sampling": {
                "method": self.method,
                "n": self.n,
                "replicates": self.replicates,
                "scramble": self.scramble,
            },
            "analysis": [_jsonable(a.to_dict()) for a in self.analyses],
        }
        if self.table is not None:
            out["sampling"]["table"] = self.table.to_dict(orient="list")
        return out

    @property
    def hash(self) -> str:
        """SHA-256 of the frozen spec: two specs with the same hash give the same numbers."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


def _jsonable(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    return value


def _read_design_table(where: str, base: Path, value: Any) -> pd.DataFrame:
    if not isinstance(value, str):
        raise InvalidInputError.of(where, "must be the path of a CSV of designs")
    path = base / value
    # Rows checked with their line numbers (the file may take an eighth of the memory limit,
    # as a road profile may).
    columns, values = read_csv_table(path, _core.memory_limit() // 8)
    for column in columns:
        if column not in PARAMETERS:
            raise InvalidInputError.of(
                f"{where} ({path}) column {column!r}", "is not a parameter of the catalogue"
            )
    if len(set(columns)) != len(columns):
        raise InvalidInputError.of(f"{where} ({path})", f"names a column twice: {columns}")
    if not len(values):
        raise InvalidInputError.of(f"{where} ({path})", "has no designs")
    return pd.DataFrame(values, columns=columns)
