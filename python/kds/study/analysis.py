"""Reading a study's results: main effects, the Pareto front of two metrics, Sobol indices.

Every function takes the DataFrame of :func:`kds.study.load` (one row per run). Metrics are
first averaged over a design's replicates (the road seeds), so a design is one point; the
confidence intervals are Student-t intervals over the runs that share a factor value.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import stats

from kds.errors import InvalidInputError

__all__ = ["metric_columns_of", "factor_columns_of", "by_design", "main_effects", "pareto",
           "sensitivity"]  # fmt: skip

_RUN_COLUMNS = ("design", "replicate", "seed", "task", "status", "message")


def _attrs(frame: pd.DataFrame, key: str) -> list[str]:
    value = frame.attrs.get(key)
    if value is None:
        raise InvalidInputError.of(
            "frame", f"has no {key!r}: pass a frame from kds.study.load, or name them"
        )
    return list(value)


def factor_columns_of(frame: pd.DataFrame) -> list[str]:
    """The factor columns of a loaded study."""
    return _attrs(frame, "factors")


def metric_columns_of(frame: pd.DataFrame) -> list[str]:
    """The metric columns of a loaded study (``<analysis>.<metric>``)."""
    factors = set(factor_columns_of(frame))
    return [c for c in frame.columns if c not in _RUN_COLUMNS and c not in factors]


def _check_columns(frame: pd.DataFrame, names: Sequence[str], what: str) -> None:
    for name in names:
        if name not in frame.columns:
            raise InvalidInputError.of(what, f"{name!r} is not a column of the study")


def by_design(frame: pd.DataFrame, metrics: Sequence[str] | None = None) -> pd.DataFrame:
    """One row per design: its factor values and each metric's mean over its replicates
    (error runs left out; a design whose every run failed has NaN)."""
    factors = factor_columns_of(frame)
    metrics = list(metrics) if metrics is not None else metric_columns_of(frame)
    _check_columns(frame, metrics, "metrics")
    good = frame[frame["status"] != "error"]
    means = good.groupby("design")[metrics].mean()
    designs = frame.groupby("design")[factors].first()
    return designs.join(means, how="left")


def main_effects(
    frame: pd.DataFrame, metric: str, factor: str, bins: int = 8, confidence: float = 0.95
) -> pd.DataFrame:
    """The mean of ``metric`` against ``factor`` with a confidence interval, over every run
    (all designs and road seeds) at each level of the factor — or in each of ``bins`` equally
    populated bins for a factor with more distinct values."""
    _check_columns(frame, [metric, factor], "main_effects")
    good = frame[(frame["status"] != "error") & np.isfinite(frame[metric])]
    values = good[factor]
    if values.nunique() > bins:
        key = pd.qcut(values, bins, duplicates="drop")
        centre = good.groupby(key, observed=True)[factor].mean()
    else:
        key = values
        centre = good.groupby(key)[factor].first()
    grouped = good.groupby(key, observed=True)[metric]
    mean, sem, count = grouped.mean(), grouped.sem(), grouped.count()
    half = stats.t.ppf(0.5 + confidence / 2, np.maximum(count - 1, 1)) * sem.fillna(0.0)
    return pd.DataFrame(
        {factor: centre.to_numpy(), "mean": mean.to_numpy(), "ci_low": (mean - half).to_numpy(),
         "ci_high": (mean + half).to_numpy(), "runs": count.to_numpy()}
    )  # fmt: skip


def pareto(
    frame: pd.DataFrame, x: str, y: str, minimize: tuple[bool, bool] = (True, True)
) -> pd.DataFrame:
    """The designs no other design beats in both metrics (each averaged over its replicates),
    sorted by ``x``: the trade-off between, say, fishhook roll and ride RMS."""
    designs = by_design(frame, [x, y]).dropna(subset=[x, y])
    signs = np.array([1.0 if m else -1.0 for m in minimize])
    points = designs[[x, y]].to_numpy() * signs
    keep = np.ones(len(points), dtype=bool)
    for i, p in enumerate(points):
        dominated = np.all(points <= p, axis=1) & np.any(points < p, axis=1)
        keep[i] = not dominated.any()
    front: pd.DataFrame = designs[keep].sort_values(x)
    return front


def sensitivity(
    frame: pd.DataFrame, metric: str, factors: Sequence[str] | None = None
) -> pd.DataFrame:
    """First-order and total Sobol indices of ``metric`` (its replicate mean) for a study
    sampled with ``method = "sobol"`` (Saltelli's scheme: designs A, B, AB_1 ... AB_d).

    Computed by :func:`scipy.stats.sobol_indices` on the stored outputs (its ``func`` as a
    dict of f_A, f_B, f_AB), with its default estimators (Saltelli 2010 first order, Jansen
    total): SciPy is already a dependency and uses the same sampling scheme, so no other
    package is needed; the bootstrap confidence intervals come from the same call.
    """
    factors = list(factors) if factors is not None else factor_columns_of(frame)
    if frame.attrs.get("sampling") not in (None, "sobol"):
        raise InvalidInputError.of(
            "sensitivity", f"needs a study sampled with method = 'sobol', not "
            f"{frame.attrs.get('sampling')!r}"
        )  # fmt: skip
    designs = by_design(frame, [metric])
    d = len(factors)
    total = int(designs.index.max()) + 1 if len(designs) else 0
    n = total // (d + 2)
    if n < 2 or n * (d + 2) != total:
        raise InvalidInputError.of(
            "sensitivity", f"{total} designs are not Saltelli's n (d + 2) for d = {d} factors"
        )
    y = designs[metric].reindex(range(total)).to_numpy()
    if not np.all(np.isfinite(y)):
        bad = int(np.sum(~np.isfinite(y)))
        raise InvalidInputError.of(
            "sensitivity", f"{bad} designs have no value of {metric} (failed runs)"
        )
    f_a, f_b = y[:n].reshape(1, n), y[n : 2 * n].reshape(1, n)
    f_ab = y[2 * n :].reshape(d, 1, n)
    result = stats.sobol_indices(func={"f_A": f_a, "f_B": f_b, "f_AB": f_ab}, n=n)
    ci = result.bootstrap()
    return pd.DataFrame(
        {
            "first_order": result.first_order.ravel(),
            "first_order_low": ci.first_order.confidence_interval.low.ravel(),
            "first_order_high": ci.first_order.confidence_interval.high.ravel(),
            "total_order": result.total_order.ravel(),
            "total_order_low": ci.total_order.confidence_interval.low.ravel(),
            "total_order_high": ci.total_order.confidence_interval.high.ravel(),
        },
        index=pd.Index(factors, name="factor"),
    )
