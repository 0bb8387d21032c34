"""Model updating: fit a vehicle's free parameters to measured modes.

The fit is weighted least squares on the logarithms of the free parameters
(:func:`scipy.optimize.least_squares`, trust-region reflective, with bounds), from several
starts — the vehicle's own values, then a Latin hypercube inside the bounds — run in parallel
on any executor. Residuals are, for each paired mode, the relative frequency error, the damping
ratio error and (with shapes) 1 − MAC, each divided by the target's uncertainty (the inverse of
``weights``), so the scaled Jacobian's singular values say directly how well the data determine
each parameter combination.
"""

from __future__ import annotations

import concurrent.futures as cf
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
from scipy.optimize import least_squares
from scipy.stats import qmc

from kds._validation import integer, positive
from kds.errors import InvalidInputError, KdsError
from kds.identify.targets import Targets, follow_modes, mac, pair_modes
from kds.parameters import PARAMETERS
from kds.vehicle import Vehicle

__all__ = ["DEFAULT_WEIGHTS", "FitResult", "fit_modes", "NULL_TOLERANCE"]

_F64 = npt.NDArray[np.float64]

#: Residual weights, 1 / (the target's uncertainty): 1 % in frequency, 0.01 in ζ, 0.05 in MAC
#: each count as one unit of residual.
DEFAULT_WEIGHTS: dict[str, float] = {"f": 100.0, "zeta": 100.0, "mac": 20.0}
#: A singular value of the scaled Jacobian below this fraction of the largest marks a
#: parameter combination the data cannot determine (finite differences of the modes are
#: accurate to about 1e-8, so a structural zero comes out below 1e-7 of the largest).
NULL_TOLERANCE = 1e-6
#: Default bounds of a free parameter without its own: this factor either side of its start
#: value, clipped to the catalogue's plausible range.
DEFAULT_BOUND_FACTOR = 10.0
#: Residual scale of an evaluation the model refuses (a combination whose matrices are not
#: finite, or one whose modes are too damped to pair).
_REFUSED_RESIDUAL = 1e4
#: Relative step of the central differences of the final Jacobian (in log parameters).
_JAC_STEP = 1e-6
#: Starts whose cost is within this factor of the best reached "the best optimum".
_SAME_OPTIMUM = 1.01


@dataclass(frozen=True)
class _Problem:
    """What every start needs; plain data, so it pickles to any worker."""

    vehicle: Vehicle
    targets: Targets
    free: tuple[str, ...]
    lower: _F64  # log of the bounds
    upper: _F64
    weights: tuple[float, float, float]

    def vehicle_at(self, x: _F64) -> Vehicle:
        return self.vehicle.replace(**{n: float(math.exp(v)) for n, v in zip(self.free, x)})

    def evaluate(
        self, vehicle: Vehicle, strict: bool = False, follow: Sequence[complex] | None = None
    ) -> tuple[_F64, list[dict[str, Any]]]:
        """Residuals and the paired model modes (f, ζ, MAC, label, eigenvalue) of one vehicle.
        ``follow``: pair each target with the mode nearest this eigenvalue (an assignment),
        so that a finite difference follows the same modes even where a label changes."""
        modes = list(vehicle.modes("eig"))
        if follow is None:
            chosen = pair_modes(self.targets, modes, strict=strict)
        else:
            chosen = follow_modes(follow, modes)
        res: list[float] = []
        per_mode = self.targets.mode_weights()
        paired = []
        for t, i in enumerate(chosen):
            m = modes[i]
            w_f, w_z, w_mac = (w * per_mode[t] for w in self.weights)
            row: dict[str, Any] = {
                "label": m.label,
                "f_hz": m.frequency_hz,
                "zeta": m.damping_ratio,
                "mac": math.nan,
                "eigenvalue": m.eigenvalue,
            }
            res.append(w_f * (m.frequency_hz / self.targets.f_hz[t] - 1.0))
            res.append(w_z * (m.damping_ratio - self.targets.zeta[t]))
            if self.targets.shapes is not None:
                row["mac"] = mac(self.targets.shapes[t], m.shape[: self.targets.shapes.shape[1]])
                res.append(w_mac * (1.0 - row["mac"]))
            paired.append(row)
        return np.asarray(res), paired

    def residuals(self, x: _F64, follow: Sequence[complex] | None = None) -> _F64:
        try:
            return self.evaluate(self.vehicle_at(x), follow=follow)[0]
        except KdsError:
            # Refused (a combination the model rejects, or too few oscillating modes left to
            # pair): large, and growing away from the middle of the bounds, so that the
            # optimiser has a slope back instead of a plateau.
            away = float(np.linalg.norm(x - 0.5 * (self.lower + self.upper)))
            return np.full(self.n_residuals, _REFUSED_RESIDUAL * (1.0 + away))

    @property
    def n_residuals(self) -> int:
        return len(self.targets) * (3 if self.targets.shapes is not None else 2)


@dataclass
class _Start:
    x0: _F64
    x: _F64
    cost: float
    evaluations: int
    status: int
    message: str


def _solve(problem: _Problem, x0: _F64) -> _Start:
    """One start: least squares from x0 (runs on a worker)."""
    count = [0]

    def fun(x: _F64) -> _F64:
        count[0] += 1
        return problem.residuals(x)

    r = least_squares(
        fun, x0, bounds=(problem.lower, problem.upper), method="trf", x_scale=1.0, max_nfev=2000
    )
    return _Start(x0, np.asarray(r.x), float(r.cost), count[0], int(r.status), str(r.message))


def _jacobian(problem: _Problem, x: _F64) -> tuple[_F64, int]:
    """Central differences in the log parameters (one-sided at a bound); and the evaluations."""
    r0, paired = problem.evaluate(problem.vehicle_at(x))
    follow = [p["eigenvalue"] for p in paired]
    jac = np.empty((len(r0), len(x)))
    for j in range(len(x)):
        h = _JAC_STEP * max(1.0, abs(x[j]))
        up, down = x.copy(), x.copy()
        up[j] = min(x[j] + h, problem.upper[j])
        down[j] = max(x[j] - h, problem.lower[j])
        jac[:, j] = (problem.residuals(up, follow) - problem.residuals(down, follow)) / (
            up[j] - down[j]
        )
    return jac, 1 + 2 * len(x)


@dataclass
class FitResult:
    """What a model-updating engineer reads of a fit.

    Attributes
    ----------
    vehicle : Vehicle
        The fitted vehicle (``vehicle.to_toml(path)`` writes it; the round trip is exact).
    initial : Vehicle
        The vehicle the fit started from.
    free : tuple of str
        The free parameters.
    modes : DataFrame
        Per target mode: target, start and fitted f (Hz) and ζ, the errors in % and in ζ, the
        paired model mode's label, and the MAC when shapes are given.
    parameters : DataFrame
        Per free parameter: start, estimate, bounds, whether at a bound, the approximate
        standard error from the Jacobian (inf for a parameter in an undetermined combination)
        and its ratio to the estimate.
    residual : ndarray
        The weighted residuals at the optimum.
    cost : float
        Half their sum of squares (as scipy reports it).
    start_cost : float
        The same at the start (the vehicle given).
    jacobian : ndarray
        The scaled Jacobian d residual / d log parameter at the optimum.
    singular_values : ndarray
        Its singular values, one per free parameter (zeros past the number of residuals).
    singular_vectors : ndarray
        The matching right singular vectors, as rows, on the log parameters.
    unidentifiable : list of str
        The parameter combinations the data cannot determine: "l_1^1.00 · K_h_f^2.00 ..." —
        multiplying each parameter by c to that power leaves the modes unchanged (to first
        order).
    starts : DataFrame
        Every start: its cost, evaluations, status and optimum.
    evaluations : int
        Modal evaluations (eigen-decompositions of the model) the whole fit made.
    seconds : float
        Wall time of the fit.
    """

    vehicle: Vehicle
    initial: Vehicle
    free: tuple[str, ...]
    modes: pd.DataFrame
    parameters: pd.DataFrame
    residual: _F64
    cost: float
    start_cost: float
    jacobian: _F64
    singular_values: _F64
    singular_vectors: _F64
    unidentifiable: list[str]
    starts: pd.DataFrame
    evaluations: int
    seconds: float
    weights: dict[str, float] = field(default_factory=dict)

    @property
    def best_start_share(self) -> float:
        """The fraction of starts that reached the best optimum (cost within 1 %)."""
        costs = self.starts["cost"].to_numpy()
        return float(np.mean(costs <= self.cost * _SAME_OPTIMUM + 1e-12))

    def spread(self) -> pd.Series[float]:
        """Per parameter, max/min − 1 of its optimum over the starts that reached the best
        cost: near zero where the data fix it, large along an undetermined combination."""
        costs = self.starts["cost"].to_numpy()
        best = self.starts[costs <= self.cost * _SAME_OPTIMUM + 1e-12]
        values = best[list(self.free)]
        return (values.max() / values.min() - 1.0).rename("spread")

    def to_toml(self, path: str | os.PathLike[str] | None = None) -> str:
        """The fitted vehicle as TOML (written to ``path`` if given)."""
        return self.vehicle.to_toml(path)

    def save(self, out_dir: str | os.PathLike[str]) -> list[Path]:
        """Write ``vehicle.toml``, ``modes.csv``, ``parameters.csv``, ``starts.csv`` and
        ``singular.csv`` into ``out_dir``; return the paths."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = [out / n for n in ("vehicle.toml", "modes.csv", "parameters.csv", "starts.csv")]
        self.to_toml(paths[0])
        self.modes.to_csv(paths[1], index=False)
        self.parameters.to_csv(paths[2])
        self.starts.to_csv(paths[3], index=False)
        singular = pd.DataFrame(self.singular_vectors, columns=list(self.free))
        singular.insert(0, "singular_value", self.singular_values)
        paths.append(out / "singular.csv")
        singular.to_csv(paths[-1], index=False)
        return paths

    def summary(self) -> str:
        """A few lines for a terminal."""
        lines = [
            f"fit of {len(self.free)} parameters to {len(self.modes)} modes: cost "
            f"{self.cost:.4g}, {self.evaluations} modal evaluations in {self.seconds:.2f} s, "
            f"{self.best_start_share:.0%} of {len(self.starts)} starts at the best optimum",
            self.modes.to_string(index=False, float_format=lambda v: f"{v:.4g}"),
            self.parameters.to_string(float_format=lambda v: f"{v:.4g}"),
            "singular values of the scaled Jacobian: "
            + ", ".join(f"{s:.3g}" for s in self.singular_values),
        ]
        if self.unidentifiable:
            lines.append("not determined by the data: " + "; ".join(self.unidentifiable))
        return "\n".join(lines)


def _bounds(
    vehicle: Vehicle, free: Sequence[str], bounds: Mapping[str, tuple[float, float]] | None
) -> tuple[_F64, _F64]:
    given = dict(bounds or {})
    for name in given:
        if name not in free:
            raise InvalidInputError.of(f"bounds[{name!r}]", "is not a free parameter")
    lo, hi = np.empty(len(free)), np.empty(len(free))
    for i, name in enumerate(free):
        spec = PARAMETERS[name]
        p_lo, p_hi = spec.plausible
        value = vehicle.params[name]
        if name in given:
            pair = given[name]
            if not isinstance(pair, (tuple, list)) or len(pair) != 2:
                raise InvalidInputError.of(f"bounds[{name!r}]", "must be (low, high)")
            b_lo = positive(f"bounds[{name!r}] low", pair[0], spec.unit)
            b_hi = positive(f"bounds[{name!r}] high", pair[1], spec.unit)
            if not b_lo < b_hi:
                raise InvalidInputError.of(f"bounds[{name!r}]", f"needs low < high, got {pair}")
        else:
            if not value > 0:
                raise InvalidInputError.of(
                    f"free parameter {name}",
                    f"is {value:g}: the fit is on log scale, give it bounds > 0",
                )
            b_lo, b_hi = value / DEFAULT_BOUND_FACTOR, value * DEFAULT_BOUND_FACTOR
        b_lo, b_hi = max(b_lo, p_lo, 1e-300), min(b_hi, p_hi)
        if not b_lo < b_hi:
            raise InvalidInputError.of(
                f"bounds[{name!r}]", f"lie outside the plausible range {spec.plausible}"
            )
        lo[i], hi[i] = math.log(b_lo), math.log(b_hi)
    return lo, hi


def _weights(weights: Mapping[str, float] | None) -> tuple[float, float, float]:
    merged = dict(DEFAULT_WEIGHTS)
    for key, value in (weights or {}).items():
        if key not in DEFAULT_WEIGHTS:
            raise InvalidInputError.of(f"weights[{key!r}]", "is not a weight (f, zeta, mac)")
        merged[key] = positive(f"weights[{key!r}]", value)
    return merged["f"], merged["zeta"], merged["mac"]


def _combination(vector: _F64, free: Sequence[str]) -> str:
    scaled = vector / vector[np.argmax(np.abs(vector))]
    terms = [f"{n}^{v:+.2f}" for n, v in zip(free, scaled) if abs(v) >= 0.05]
    return " · ".join(terms)


def _run_starts(
    problem: _Problem, points: list[_F64], executor: Any, workers: int | None
) -> list[_Start]:
    from kds.study.runner import _is_dask_client

    if executor is None:
        n = min(workers or os.cpu_count() or 1, len(points))
        if n <= 1:
            return [_solve(problem, x0) for x0 in points]
        with cf.ProcessPoolExecutor(n) as pool:
            return list(pool.map(_solve, [problem] * len(points), points))
    if _is_dask_client(executor):
        futures = executor.map(_solve, [problem] * len(points), points, pure=False)
        return list(executor.gather(futures))
    if isinstance(executor, cf.Executor):
        return list(executor.map(_solve, [problem] * len(points), points))
    raise InvalidInputError.of(
        "executor",
        "must be None, a concurrent.futures.Executor or a dask.distributed.Client, "
        f"got {type(executor).__name__}",
    )


def fit_modes(
    vehicle: Vehicle,
    targets: Any,
    free: Sequence[str],
    bounds: Mapping[str, tuple[float, float]] | None = None,
    weights: Mapping[str, float] | None = None,
    starts: int = 16,
    executor: Any = None,
    *,
    workers: int | None = None,
    seed: int = 0,
) -> FitResult:
    """Fit the parameters ``free`` of ``vehicle`` to measured modes.

    Parameters
    ----------
    vehicle : Vehicle
        The model; its values of ``free`` are the first start, the rest stay fixed.
    targets : DataFrame, path or Targets
        The measured modes (see :class:`kds.identify.Targets`): label, f_hz, zeta, optionally
        complex shapes on [z_s, θ, φ, z_A..z_D]. Rows of another suspension are dropped.
    free : sequence of str
        Parameter names (the catalogue's) to fit.
    bounds : mapping name → (low, high), optional
        In SI units, > 0 (the fit is on log scale). Default: a factor 10 either side of the
        start, within the plausible range.
    weights : mapping, optional
        1 / uncertainty of the residuals: ``f`` (relative frequency, default 100: 1 %),
        ``zeta`` (absolute, default 100: 0.01), ``mac`` (default 20: 0.05).
    starts : int
        Number of starts: the vehicle's own values, then a Latin hypercube inside the bounds.
    executor : None, concurrent.futures.Executor or dask.distributed.Client
        Where the starts run. None: a process pool of ``workers`` (default one per core;
        ``workers=1`` runs them here).
    seed : int
        Seed of the Latin hypercube.

    Returns
    -------
    FitResult

    Raises
    ------
    InvalidInputError
        Targets that cannot be paired with the model's modes (a label it has not, too few
        modes, a MAC below 0.5), unknown or repeated free parameters, bad bounds or weights.
    """
    started = time.perf_counter()
    if not isinstance(vehicle, Vehicle):
        raise InvalidInputError.of(
            "vehicle", f"must be a kds.Vehicle, got {type(vehicle).__name__}"
        )
    target_set = Targets.of(targets, vehicle.suspension)
    names = tuple(free)
    if not names:
        raise InvalidInputError.of("free", "names no parameter to fit")
    for name in names:
        if name not in PARAMETERS:
            raise InvalidInputError.of(f"free parameter {name!r}", "is not in the catalogue")
        if not PARAMETERS[name].used_for(vehicle.suspension):
            raise InvalidInputError.of(
                f"free parameter {name!r}",
                f"is not a parameter of the {vehicle.suspension} vehicle",
            )
    if len(set(names)) != len(names):
        raise InvalidInputError.of("free", f"names a parameter twice: {list(names)}")
    n_starts = integer("starts", starts, 1, 10_000)
    lower, upper = _bounds(vehicle, names, bounds)
    problem = _Problem(vehicle, target_set, names, lower, upper, _weights(weights))
    start_residual, start_modes = problem.evaluate(vehicle, strict=True)

    x_start = np.clip(
        [
            math.log(vehicle.params[n]) if vehicle.params[n] > 0 else lower[i]
            for i, n in enumerate(names)
        ],
        lower,
        upper,
    )
    points = [np.asarray(x_start, dtype=np.float64)]
    if n_starts > 1:
        unit = qmc.LatinHypercube(d=len(names), seed=seed).random(n_starts - 1)
        points += [lower + u * (upper - lower) for u in unit]
    runs = _run_starts(problem, points, executor, workers)
    best = min(runs, key=lambda r: r.cost)
    jac, jac_evaluations = _jacobian(problem, best.x)
    fitted = problem.vehicle_at(best.x)
    residual, fitted_modes = problem.evaluate(fitted)
    evaluations = 1 + sum(r.evaluations for r in runs) + jac_evaluations + 1
    return _result(
        problem,
        fitted,
        best,
        runs,
        jac,
        residual,
        start_modes,
        fitted_modes,
        evaluations,
        time.perf_counter() - started,
        start_residual,
    )


def _result(
    problem: _Problem,
    fitted: Vehicle,
    best: _Start,
    runs: list[_Start],
    jac: _F64,
    residual: _F64,
    start_modes: list[dict[str, Any]],
    fitted_modes: list[dict[str, Any]],
    evaluations: int,
    seconds: float,
    start_residual: _F64,
) -> FitResult:
    names, t = problem.free, problem.targets
    n = len(names)
    _, s, vt = np.linalg.svd(jac, full_matrices=True)
    singular = np.zeros(n)
    singular[: len(s)] = s
    null = singular < NULL_TOLERANCE * max(singular[0], 1e-300)
    unidentifiable = [_combination(vt[k], names) for k in np.flatnonzero(null)]
    # Covariance of the log parameters from the determined directions only; a parameter with
    # a share in an undetermined direction has no finite standard error.
    keep = ~null
    cov = (vt[keep].T / singular[keep] ** 2) @ vt[keep]
    in_null = np.any(np.abs(vt[null]) > 1e-3, axis=0) if null.any() else np.zeros(n, bool)
    se_log = np.where(in_null, np.inf, np.sqrt(np.maximum(np.diag(cov), 0.0)))
    estimate = np.exp(best.x)
    # Within 1e-4 of a bound in log (0.01 %): the trust-region method stops just inside.
    at_bound = (best.x <= problem.lower + 1e-4) | (best.x >= problem.upper - 1e-4)
    parameters = pd.DataFrame(
        {
            "unit": [PARAMETERS[k].unit for k in names],
            "start": [problem.vehicle.params[k] for k in names],
            "estimate": estimate,
            "std_error": estimate * se_log,
            "relative_std_error": se_log,
            "lower": np.exp(problem.lower),
            "upper": np.exp(problem.upper),
            "at_bound": at_bound,
        },
        index=pd.Index(names, name="parameter"),
    )
    rows = []
    for i, label in enumerate(t.labels):
        s0, s1 = start_modes[i], fitted_modes[i]
        row = {
            "label": label,
            "target_f_hz": t.f_hz[i],
            "target_zeta": t.zeta[i],
            "start_f_hz": s0["f_hz"],
            "start_zeta": s0["zeta"],
            "fitted_f_hz": s1["f_hz"],
            "fitted_zeta": s1["zeta"],
            "start_error_pct": 100 * (s0["f_hz"] / t.f_hz[i] - 1),
            "fitted_error_pct": 100 * (s1["f_hz"] / t.f_hz[i] - 1),
            "start_zeta_error": s0["zeta"] - t.zeta[i],
            "fitted_zeta_error": s1["zeta"] - t.zeta[i],
            "model_label": s1["label"],
        }
        if t.shapes is not None:
            row["start_mac"], row["fitted_mac"] = s0["mac"], s1["mac"]
        rows.append(row)
    starts = pd.DataFrame(
        [
            {
                "start": k,
                "cost": r.cost,
                "evaluations": r.evaluations,
                "status": r.status,
                **{name: math.exp(v) for name, v in zip(names, r.x)},
            }
            for k, r in enumerate(runs)
        ]
    )
    w_f, w_z, w_mac = problem.weights
    return FitResult(
        vehicle=fitted,
        initial=problem.vehicle,
        free=names,
        modes=pd.DataFrame(rows),
        parameters=parameters,
        residual=residual,
        cost=best.cost,
        start_cost=float(0.5 * np.sum(start_residual**2)),
        jacobian=jac,
        singular_values=singular,
        singular_vectors=vt,
        unidentifiable=unidentifiable,
        starts=starts,
        evaluations=evaluations,
        seconds=seconds,
        weights={"f": w_f, "zeta": w_z, "mac": w_mac},
    )
