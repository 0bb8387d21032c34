"""``kds study report``: a study's results as one offline HTML page (the machinery of
``kds reproduce``, :mod:`kds.report`): what ran and failed, main effects with confidence
intervals, factors against metrics, the Pareto front of two metrics and, for Sobol sampling,
the sensitivity indices."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from kds.errors import InvalidInputError
from kds.report import Figure, Report, Section, Table, run_report
from kds.study.analysis import (
    by_design,
    factor_columns_of,
    main_effects,
    metric_columns_of,
    pareto,
    sensitivity,
)
from kds.study.store import load, status

__all__ = ["report"]

#: Metrics shown when the caller names none: the first of each analysis is the headline.
_HEADLINES_PER_ANALYSIS = 2


def _headlines(metrics: Sequence[str]) -> list[str]:
    seen: dict[str, int] = {}
    out = []
    for m in metrics:
        analysis = m.split(".", 1)[0]
        if seen.get(analysis, 0) < _HEADLINES_PER_ANALYSIS:
            out.append(m)
            seen[analysis] = seen.get(analysis, 0) + 1
    return out


def report(
    store: str | os.PathLike[str],
    out: str | os.PathLike[str],
    metrics: Sequence[str] | None = None,
    pareto_metrics: tuple[str, str] | None = None,
    progress: bool = False,
) -> Report:
    """Write the report of the study in ``store`` into ``out`` (``report.html``, figures,
    CSV tables). ``metrics``: the metrics to plot (default: the first two of each analysis);
    ``pareto_metrics``: the two metrics of the trade-off plot (default: the first two
    headline metrics of different analyses), both minimised."""
    import matplotlib.pyplot as plt

    frame = load(store)
    if frame.empty:
        raise InvalidInputError.of(str(store), "holds no finished run yet")
    state = status(store)
    factors = factor_columns_of(frame)
    all_metrics = metric_columns_of(frame)
    shown = list(metrics) if metrics is not None else _headlines(all_metrics)
    for m in shown:
        if m not in all_metrics:
            raise InvalidInputError.of("metrics", f"{m!r} is not a metric of the study")
    if pareto_metrics is None:
        firsts: dict[str, str] = {}
        for m in shown:
            firsts.setdefault(m.split(".", 1)[0], m)
        pair = list(firsts.values())[:2]
        pareto_pair = (pair[0], pair[1]) if len(pair) == 2 else None
    else:
        pareto_pair = pareto_metrics
        for m in pareto_pair:
            if m not in all_metrics:
                raise InvalidInputError.of("pareto", f"{m!r} is not a metric of the study")

    def overview() -> Section:
        counts = frame["status"].value_counts()
        summary = pd.DataFrame(
            {
                "value": [
                    state["name"], state["runs"], state["runs_done"], int(counts.get("ok", 0)),
                    int(counts.get("warning", 0)), int(counts.get("error", 0)),
                    frame.attrs.get("sampling"), ", ".join(factors), state["hash"][:16],
                    state["kds_version"],
                ]
            },
            index=["study", "runs", "runs done", "ok", "warning", "error", "sampling",
                   "factors", "spec hash", "kds"],
        )  # fmt: skip
        failed = frame[frame["status"] == "error"][["design", "replicate", "message"]]
        tables = [Table("overview", summary, "The study and what its store holds.")]
        if len(failed):
            grouped = failed.groupby("message").agg(
                runs=("design", "size"), first_design=("design", "min")
            )
            tables.append(
                Table(
                    "failed_runs",
                    grouped.reset_index(),
                    f"Failed runs ({len(failed)}), by message (all rows: the store).",
                    index=False,
                )
            )
        numbers = {
            "runs_done": float(state["runs_done"]),
            "errors": float(counts.get("error", 0)),
        }
        return Section("overview", "The study", figures=[], tables=tables, numbers=numbers)

    def effects() -> Section:
        figures = []
        for factor in factors:
            fig, axes = plt.subplots(1, len(shown), figsize=(3.2 * len(shown), 2.8), squeeze=False)
            for ax, metric in zip(axes[0], shown):
                me = main_effects(frame, metric, factor)
                ax.errorbar(
                    me[factor], me["mean"],
                    yerr=[me["mean"] - me["ci_low"], me["ci_high"] - me["mean"]],
                    marker="o", capsize=3,
                )  # fmt: skip
                ax.set_xlabel(factor)
                ax.set_title(metric, fontsize=9)
                ax.grid(alpha=0.3)
            fig.tight_layout()
            figures.append(
                Figure(
                    f"main_effect_{factor}",
                    fig,
                    f"Main effect of {factor}: the mean of each metric over every run (all "
                    "other factors and road seeds) at each level or bin of the factor, with "
                    "its 95 % confidence interval.",
                )
            )
        return Section("main_effects", "Main effects", figures=figures)

    def scatter() -> Section:
        designs = by_design(frame, shown)
        fig, axes = plt.subplots(
            len(shown), len(factors), figsize=(2.6 * len(factors), 2.2 * len(shown)),
            squeeze=False,
        )  # fmt: skip
        for i, metric in enumerate(shown):
            for j, factor in enumerate(factors):
                ax = axes[i][j]
                ax.scatter(designs[factor], designs[metric], s=8, alpha=0.7)
                if i == len(shown) - 1:
                    ax.set_xlabel(factor)
                if j == 0:
                    ax.set_ylabel(metric, fontsize=8)
        fig.tight_layout()
        caption = "Each design (its replicate mean) as a point: factors across, metrics down."
        return Section("scatter", "Factors against metrics",
                       figures=[Figure("scatter_matrix", fig, caption)])  # fmt: skip

    def trade_off() -> Section:
        assert pareto_pair is not None
        x, y = pareto_pair
        designs = by_design(frame, [x, y])
        front = pareto(frame, x, y)
        fig, ax = plt.subplots(figsize=(5.5, 4.0))
        ax.scatter(designs[x], designs[y], s=10, color="0.6", label="designs")
        ax.plot(front[x], front[y], "o-", color="C3", label="Pareto front")
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.legend()
        ax.grid(alpha=0.3)
        caption = (
            f"{len(front)} of {len(designs)} designs are on the front of {x} against {y} "
            "(both minimised; each design its replicate mean)."
        )
        return Section(
            "pareto", "Trade-off",
            figures=[Figure("pareto", fig, caption)],
            tables=[Table("pareto_front", front, "The designs on the front.")],
            numbers={"front_size": float(len(front))},
        )  # fmt: skip

    def indices() -> Section:
        tables = []
        numbers: dict[str, float] = {}
        for metric in shown:
            try:
                table = sensitivity(frame, metric)
            except InvalidInputError as e:
                tables.append(Table(f"sobol_{metric}", pd.DataFrame({"not computed": [str(e)]}),
                                    f"Sobol indices of {metric}: not computed."))  # fmt: skip
                continue
            tables.append(
                Table(
                    f"sobol_{metric}",
                    table.round(3),
                    f"Sobol indices of {metric} (scipy.stats.sobol_indices on Saltelli's "
                    "designs, bootstrap 95 % intervals).",
                )
            )
            for factor, row in table.iterrows():
                numbers[f"{metric}.{factor}.total"] = float(row["total_order"])
        return Section("sensitivity", "Sobol sensitivity indices", tables=tables, numbers=numbers)

    builders = [overview, effects, scatter]
    if pareto_pair is not None:
        builders.append(trade_off)
    if frame.attrs.get("sampling") == "sobol":
        builders.append(indices)
    finite = np.isfinite(frame[shown].to_numpy(dtype=np.float64)).any()
    if not finite:
        raise InvalidInputError.of(str(store), "no run has a finite value of the metrics shown")
    return run_report(f"kds study: {state['name']}", builders, Path(out), progress=progress)
