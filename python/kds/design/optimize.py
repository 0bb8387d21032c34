"""Multi-objective design: search the free parameters for the best trade-off of study metrics.

Several objectives: pymoo's NSGA-II (Deb et al. 2002) with its constraint handling
(feasibility first). One objective: SciPy's differential evolution, the constraints as a
penalty. Either way every population is evaluated as a study (:mod:`kds.design.evaluate`).
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pandas as pd

from kds._validation import choice, integer
from kds._validation import seed as check_seed
from kds.design.evaluate import Evaluator, base_study, infer_analyses
from kds.design.goals import (
    Constraint,
    Objective,
    check_names,
    parse_constraint,
    parse_objective,
)
from kds.errors import InvalidInputError
from kds.parameters import PARAMETERS
from kds.study.spec import Factor
from kds.vehicle import Vehicle

__all__ = ["ALGORITHMS", "DesignResult", "optimize", "non_dominated"]

_F64 = npt.NDArray[np.float64]

ALGORITHMS: tuple[str, ...] = ("auto", "nsga2", "de")
#: What a design whose analyses failed scores: worse than any real one, and finite (the
#: optimisers compare numbers).
_FAILED_OBJECTIVE = 1e30
_FAILED_MARGIN = -1e3
#: Penalty per unit of relative constraint violation in the single-objective search.
_PENALTY = 1e3


def non_dominated(values: _F64) -> npt.NDArray[np.bool_]:
    """Which rows of ``values`` (to be minimized, one column per objective) no other row
    dominates (no worse in every objective and better in one)."""
    n = len(values)
    keep = np.ones(n, dtype=bool)
    for i in range(n):
        others = values[keep]
        worse_eq = np.all(others <= values[i], axis=1) & np.any(others < values[i], axis=1)
        if worse_eq.any():
            keep[i] = False
    return keep


@dataclass
class DesignResult:
    """A finished search.

    Attributes
    ----------
    evaluations : DataFrame
        Every evaluated design: ``tag`` (population), the free parameters, ``status``, every
        metric, the objectives (their natural sense), a ``margin: <constraint>`` column per
        constraint (≥ 0 satisfied) and ``feasible``.
    pareto : DataFrame
        The feasible non-dominated designs among them, sorted by the first objective.
    preset : Series
        The starting vehicle's row, with ``dominated`` (whether a Pareto design beats it).
    """

    vehicle: Vehicle
    free: tuple[str, ...]
    objectives: tuple[Objective, ...]
    constraints: tuple[Constraint, ...]
    evaluations: pd.DataFrame
    pareto: pd.DataFrame
    preset: pd.Series[Any]
    algorithm: str
    seconds: float
    info: dict[str, Any] = field(default_factory=dict)

    def _scaled(self, frame: pd.DataFrame) -> _F64:
        values = np.column_stack([o.sense * frame[o.name].to_numpy() for o in self.objectives])
        lo, hi = values.min(axis=0), values.max(axis=0)
        return np.asarray((values - lo) / np.where(hi > lo, hi - lo, 1.0), np.float64)

    def best_compromise(self) -> pd.Series[Any]:
        """The Pareto design nearest the ideal point (every objective at its best over the
        set), the objectives scaled to [0, 1] over the set."""
        if self.pareto.empty:
            raise InvalidInputError.of("design result", "has no feasible design")
        distance = np.linalg.norm(self._scaled(self.pareto), axis=1)
        return self.pareto.iloc[int(np.argmin(distance))]

    def vehicle_of(self, row: pd.Series[Any]) -> Vehicle:
        """The vehicle of a row of :attr:`evaluations` or :attr:`pareto`."""
        return self.vehicle.replace(**{n: float(row[n]) for n in self.free})

    def best_vehicle(self) -> Vehicle:
        """The vehicle of :meth:`best_compromise` (``.to_toml(path)`` exports it)."""
        return self.vehicle_of(self.best_compromise())

    def plot(self, x: str | None = None, y: str | None = None) -> Any:
        """The Pareto plot of two objectives (default the first two): every evaluation, the
        Pareto set, the preset and the best compromise."""
        from matplotlib.figure import Figure

        names = [o.name for o in self.objectives]
        x = x or names[0]
        y = y or (names[1] if len(names) > 1 else names[0])
        fig = Figure(figsize=(6.4, 4.4))
        ax = fig.subplots()
        ev = self.evaluations
        ok = ev["feasible"].to_numpy(bool)
        ax.scatter(ev.loc[~ok, x], ev.loc[~ok, y], s=8, c="0.8", label="infeasible")
        ax.scatter(ev.loc[ok, x], ev.loc[ok, y], s=8, c="0.55", label="feasible")
        front = self.pareto.sort_values(x)
        ax.plot(front[x], front[y], "o-", c="C0", ms=4, label="Pareto set")
        ax.plot(self.preset[x], self.preset[y], "s", c="C3", ms=8, label="preset")
        if not self.pareto.empty:
            best = self.best_compromise()
            ax.plot(best[x], best[y], "*", c="C2", ms=14, label="best compromise")
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        return fig

    def save(self, out_dir: str | os.PathLike[str]) -> list[Path]:
        """Write ``pareto.csv``, ``evaluations.csv``, ``pareto.png``, ``best.toml`` and
        ``summary.json`` into ``out_dir``."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = [
            out / n
            for n in ("pareto.csv", "evaluations.csv", "pareto.png", "best.toml", "summary.json")
        ]
        self.pareto.to_csv(paths[0], index=False)
        self.evaluations.to_csv(paths[1], index=False)
        fig = self.plot()
        fig.savefig(paths[2], dpi=120)
        summary: dict[str, Any] = {
            "algorithm": self.algorithm,
            "evaluations": len(self.evaluations),
            "pareto_size": len(self.pareto),
            "seconds": self.seconds,
            "objectives": [str(o) for o in self.objectives],
            "constraints": [c.text for c in self.constraints],
            "preset": {k: _plain(self.preset[k]) for k in self._summary_columns()},
            "preset_dominated": bool(self.preset["dominated"]),
        }
        if not self.pareto.empty:
            self.best_vehicle().to_toml(paths[3])
            best = self.best_compromise()
            summary["best_compromise"] = {k: _plain(best[k]) for k in self._summary_columns()}
        else:
            paths.remove(paths[3])
        paths[-1].write_text(json.dumps(summary, indent=1))
        return paths

    def _summary_columns(self) -> list[str]:
        margins = [f"margin: {c.text}" for c in self.constraints]
        return [*self.free, *dict.fromkeys(o.name for o in self.objectives), *margins]


def _plain(value: Any) -> Any:
    return float(value) if isinstance(value, (int, float, np.number)) else str(value)


def _factors(vehicle: Vehicle, free: Mapping[str, Any]) -> list[Factor]:
    if not free:
        raise InvalidInputError.of("free", "names no parameter to vary")
    out = []
    for name, spec in free.items():
        if isinstance(spec, Factor):
            out.append(spec)
            continue
        if not isinstance(spec, (tuple, list)) or len(spec) not in (2, 3):
            raise InvalidInputError.of(
                f"free[{name!r}]", "must be (low, high) or (low, high, 'log')"
            )
        bounds: dict[str, Any] = {"bounds": [spec[0], spec[1]]}
        if len(spec) == 3:
            bounds["scale"] = spec[2]
        out.append(Factor.parse(f"free[{name!r}]", name, bounds))
    for f in out:
        if not PARAMETERS[f.name].used_for(vehicle.suspension):
            raise InvalidInputError.of(
                f"free[{f.name!r}]", f"is not a parameter of the {vehicle.suspension} vehicle"
            )
        if f.bounds is None:
            raise InvalidInputError.of(f"free[{f.name!r}]", "needs bounds")
    return out


class _Scorer:
    """Turns evaluated rows into objective values (minimized) and constraint margins."""

    def __init__(
        self,
        vehicle: Vehicle,
        objectives: Sequence[Objective],
        constraints: Sequence[Constraint],
        preset: Mapping[str, float],
    ) -> None:
        self.vehicle, self.objectives, self.constraints = vehicle, objectives, constraints
        self.preset = preset

    def values(self, row: Mapping[str, Any]) -> dict[str, Any]:
        full = {**self.vehicle.params, **row}
        return full

    def score(self, rows: pd.DataFrame) -> tuple[_F64, _F64]:
        f = np.empty((len(rows), len(self.objectives)))
        g = np.empty((len(rows), len(self.constraints)))
        for i, row in enumerate(rows.to_dict("records")):
            values = self.values({str(k): v for k, v in row.items()})
            failed = row.get("status") == "error"
            for j, o in enumerate(self.objectives):
                v = float(values[o.name])
                f[i, j] = _FAILED_OBJECTIVE if failed or not math.isfinite(v) else o.sense * v
            for j, c in enumerate(self.constraints):
                m = c.margin(values, self.preset)
                g[i, j] = _FAILED_MARGIN if failed or not math.isfinite(m) else m
        return f, g


def optimize(
    vehicle: Vehicle,
    free: Mapping[str, Any],
    objectives: Sequence[Any],
    constraints: Sequence[Any] = (),
    algorithm: str = "auto",
    population: int = 40,
    generations: int = 25,
    executor: Any = None,
    seed: int = 0,
    *,
    analyses: Sequence[Mapping[str, Any]] | None = None,
    store: str | os.PathLike[str] | None = None,
    workers: int | None = None,
    threads: int | None = None,
    progress: bool = False,
    name: str = "design",
) -> DesignResult:
    """Search ``free`` for the designs that best trade off ``objectives``.

    Parameters
    ----------
    vehicle : Vehicle
        The starting design (the "preset"); parameters not in ``free`` stay as they are.
    free : mapping name → (low, high) or (low, high, "log")
        The design variables and their bounds (SI), or :class:`kds.study.Factor` objects.
    objectives : sequence of str
        ``"[min|max] NAME"``: a study metric (``fishhook.peak_roll_deg``,
        ``ride.C.90.rms_Wk``) or a parameter (see :mod:`kds.design.goals`).
    constraints : sequence of str
        ``"LEFT <= RIGHT"``, ``"LEFT >= RIGHT"`` (sides: number, NAME, k * NAME, k * preset)
        or ``"no warning"``.
    algorithm : {"auto", "nsga2", "de"}
        pymoo's NSGA-II (several objectives), SciPy's differential evolution (one); "auto"
        picks by the number of objectives.
    population, generations : int
        Designs per generation and generations (NSGA-II evaluates population × generations
        designs; differential evolution about as many).
    executor : None, concurrent.futures.Executor or dask.distributed.Client
        Where the evaluations run (the study executor: see :func:`kds.study.run`).
    seed : int
        Seed of the search (the same seed repeats the same populations: a resumed search
        reads them from ``store``).
    analyses : sequence of mappings, optional
        The study analyses (``[[analysis]]`` tables of a study spec) that compute the
        metrics; by default inferred from the metric names (spectral ride).
    store : path, optional
        Folder of the evaluations, one study store per population (resumable). Default: a
        temporary folder, removed at the end.
    workers, threads : int, optional
        The default executor's worker threads and rayon threads per task.
    """
    started = time.perf_counter()
    if not isinstance(vehicle, Vehicle):
        raise InvalidInputError.of(
            "vehicle", f"must be a kds.Vehicle, got {type(vehicle).__name__}"
        )
    goals = tuple(parse_objective(o) for o in objectives)
    if not goals:
        raise InvalidInputError.of("objectives", "names no objective")
    rules = tuple(parse_constraint(c) for c in constraints)
    algo = choice("algorithm", algorithm, ALGORITHMS)
    if algo == "auto":
        algo = "nsga2" if len(goals) > 1 else "de"
    if algo == "de" and len(goals) > 1:
        raise InvalidInputError.of("algorithm", "'de' optimizes one objective; use 'nsga2'")
    pop = integer("population", population, 4, 100_000)
    gens = integer("generations", generations, 1, 100_000)
    seed_value = check_seed(seed)
    factors = _factors(vehicle, free)
    wanted = [o.name for o in goals] + [n for c in rules for n in c.names]
    metric_names = [n for n in wanted if n not in PARAMETERS]
    analysis_docs = list(analyses) if analyses is not None else infer_analyses(metric_names)
    if not analysis_docs:
        raise InvalidInputError.of(
            "objectives", "need a metric of an analysis, not parameters only"
        )
    study = base_study(vehicle, factors, analysis_docs, name, seed_value)
    evaluator = Evaluator(study, store, executor, workers, threads, progress)
    check_names(wanted, evaluator.metrics, vehicle.suspension, "objective or constraint")
    try:
        start = pd.DataFrame([{f.name: vehicle.params[f.name] for f in factors}])
        preset_rows = evaluator(start, "preset")
        preset_values: dict[str, Any] = {**vehicle.params}
        preset_values.update({str(k): v for k, v in preset_rows.iloc[0].to_dict().items()})
        scorer = _Scorer(vehicle, goals, rules, preset_values)
        frames: list[pd.DataFrame] = []

        def evaluate(unit: _F64) -> tuple[_F64, _F64]:
            designs = pd.DataFrame(
                {f.name: f.from_unit(np.clip(unit[:, i], 0.0, 1.0)) for i, f in enumerate(factors)}
            )
            rows = evaluator(designs, f"population-{len(frames):04d}")
            rows.insert(0, "tag", f"population-{len(frames):04d}")
            frames.append(rows)
            return scorer.score(rows)

        if algo == "nsga2":
            _nsga2(evaluate, len(factors), len(goals), len(rules), pop, gens, seed_value)
        else:
            _differential_evolution(evaluate, len(factors), pop, gens, seed_value)
    finally:
        evaluator.close()
    return _result(vehicle, factors, goals, rules, frames, preset_rows, scorer, algo, started)


def _nsga2(
    evaluate: Any, n_var: int, n_obj: int, n_constr: int, pop: int, gens: int, seed: int
) -> None:
    try:
        from pymoo.algorithms.moo.nsga2 import NSGA2
        from pymoo.core.problem import Problem
        from pymoo.optimize import minimize
    except ImportError:
        raise InvalidInputError.of(
            "algorithm 'nsga2'", "needs pymoo: pip install 'kds[design]' (or pip install pymoo)"
        ) from None

    class _Problem(Problem):  # type: ignore[misc]
        def __init__(self) -> None:
            super().__init__(n_var=n_var, n_obj=n_obj, n_ieq_constr=n_constr, xl=0.0, xu=1.0)

        def _evaluate(self, x: _F64, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
            f, g = evaluate(np.atleast_2d(x))
            out["F"] = f
            if n_constr:
                out["G"] = -g  # pymoo: G ≤ 0 is satisfied; our margins: ≥ 0

    minimize(_Problem(), NSGA2(pop_size=pop), ("n_gen", gens), seed=seed % 2**32, verbose=False)


def _differential_evolution(evaluate: Any, n_var: int, pop: int, gens: int, seed: int) -> None:
    from scipy.optimize import differential_evolution

    def penalized(x: _F64) -> _F64:
        f, g = evaluate(np.atleast_2d(x.T))
        return np.asarray(f[:, 0] + _PENALTY * np.sum(np.maximum(-g, 0.0), axis=1), np.float64)

    differential_evolution(
        penalized,
        [(0.0, 1.0)] * n_var,
        popsize=max(1, math.ceil(pop / n_var)),
        maxiter=max(0, gens - 1),
        seed=seed % 2**32,
        polish=False,
        vectorized=True,
        updating="deferred",
        tol=0.0,
    )


def _result(
    vehicle: Vehicle,
    factors: Sequence[Factor],
    goals: tuple[Objective, ...],
    rules: tuple[Constraint, ...],
    frames: list[pd.DataFrame],
    preset_rows: pd.DataFrame,
    scorer: _Scorer,
    algo: str,
    started: float,
) -> DesignResult:
    evaluations = pd.concat(frames, ignore_index=True)
    preset = preset_rows.copy()
    preset.insert(0, "tag", "preset")
    for frame in (evaluations, preset):
        f, g = scorer.score(frame)
        for j, o in enumerate(goals):
            if o.name not in frame:  # a parameter as objective
                frame[o.name] = o.sense * f[:, j]
        for j, c in enumerate(rules):
            frame[f"margin: {c.text}"] = g[:, j]
        frame["feasible"] = np.all(g >= 0, axis=1) & (frame["status"] != "error")
    free = tuple(f.name for f in factors)
    unique = evaluations.drop_duplicates(subset=list(free))
    feasible = unique[unique["feasible"]]
    scores = scorer.score(feasible)[0]
    pareto = feasible[non_dominated(scores)] if len(feasible) else feasible
    pareto = pareto.sort_values(goals[0].name, ascending=goals[0].sense > 0).reset_index(drop=True)
    preset_row = preset.iloc[0].copy()
    p_score = scorer.score(preset)[0][0]
    front = scorer.score(pareto)[0] if len(pareto) else np.empty((0, len(goals)))
    preset_row["dominated"] = bool(
        np.any(np.all(front <= p_score, axis=1) & np.any(front < p_score, axis=1))
    )
    return DesignResult(
        vehicle=vehicle,
        free=free,
        objectives=goals,
        constraints=rules,
        evaluations=evaluations,
        pareto=pareto,
        preset=preset_row,
        algorithm=algo,
        seconds=time.perf_counter() - started,
        info={"populations": len(frames)},
    )
