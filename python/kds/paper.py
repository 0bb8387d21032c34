"""The paper's published results (Zhang et al. 2016), shipped with the package, and their
comparison with kds: its Table 1 (``data/table1.csv``) and the claim of each figure
(``data/paper.toml``).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

    from kds.modal import ModalResult

__all__ = [
    "FREQUENCY_TOLERANCE_PCT",
    "DAMPING_TOLERANCE",
    "FigureClaim",
    "Verdict",
    "source",
    "table1",
    "figures",
    "compare_table1",
    "accuracy_sentence",
]

#: A kds frequency further than this from the paper's (%) is highlighted.
FREQUENCY_TOLERANCE_PCT = 1.0
#: A kds damping ratio further than this from the paper's (absolute) is highlighted.
DAMPING_TOLERANCE = 0.01


@dataclass(frozen=True)
class FigureClaim:
    """One of the paper's figures: what it shows and what the paper says of it."""

    number: int
    content: str
    #: "" when the figure shows inputs only.
    claim: str


@dataclass(frozen=True)
class Verdict:
    """Whether kds reproduces a figure's claim, with the computed numbers that decide it."""

    figure: int
    #: None for a figure of inputs only (nothing to reproduce but the inputs themselves).
    reproduced: bool | None
    evidence: str

    @property
    def answer(self) -> str:
        """``yes``, ``no``, ``inputs`` (a figure without a claim) or ``not evaluated`` (a
        claim this run could not test, e.g. a comparison with one vehicle analysed)."""
        if self.reproduced is None:
            return "inputs" if not figures()[self.figure].claim else "not evaluated"
        return "yes" if self.reproduced else "no"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready, with the paper's content and claim."""
        claim = figures()[self.figure]
        return {
            "figure": self.figure,
            "content": claim.content,
            "claim": claim.claim,
            "reproduced": self.reproduced,
            "evidence": self.evidence,
        }


@cache
def _document() -> dict[str, Any]:
    text = resources.files("kds.data").joinpath("paper.toml").read_text(encoding="utf-8")
    return tomllib.loads(text)


def source() -> str:
    """The paper's citation."""
    return str(_document()["source"]["citation"])


def table1() -> pd.DataFrame:
    """The paper's Table 1: columns ``suspension`` (kds names), ``mode`` (kds labels),
    ``paper_order``, ``f_hz`` and ``zeta``."""
    import pandas as pd

    with resources.files("kds.data").joinpath("table1.csv").open(encoding="utf-8") as f:
        return pd.read_csv(f)


def figures() -> dict[int, FigureClaim]:
    """The paper's Figs. 5–16 by number."""
    return {
        int(k): FigureClaim(int(k), str(v["content"]), str(v["claim"]))
        for k, v in _document()["figures"].items()
    }


def _reason(suspension: str) -> str:
    return str(_document()["differences"].get(suspension, ""))


def compare_table1(results: Mapping[str, ModalResult], paper_preset: bool = True) -> pd.DataFrame:
    """The paper's Table 1 beside the kds modes, matched by label.

    Parameters
    ----------
    results : mapping of suspension name to ModalResult
        The kds modes of each vehicle to compare (e.g. ``{"kds": vkds.modes("eig")}``).
    paper_preset : bool
        The vehicles are the paper's preset; otherwise the reason of a difference is that the
        vehicle is another one.

    Returns
    -------
    pandas.DataFrame
        One row per mode of the paper (its order): ``suspension``, ``mode``, ``paper_f_hz``,
        ``kds_f_hz``, ``f_diff_pct``, ``paper_zeta``, ``kds_zeta``, ``zeta_diff``,
        ``f_off``/``zeta_off`` (beyond :data:`FREQUENCY_TOLERANCE_PCT` or
        :data:`DAMPING_TOLERANCE`) and ``reason`` (where known, for a row with a difference).
        A mode kds does not find has NaN in its kds columns.
    """
    import pandas as pd

    paper = table1()
    rows = []
    for suspension, result in results.items():
        for _, ref in paper[paper["suspension"] == suspension].iterrows():
            found = result.by_label(str(ref["mode"]))
            f = found[0].frequency_hz if found else math.nan
            zeta = found[0].damping_ratio if found else math.nan
            f_diff = 100.0 * (f - ref["f_hz"]) / ref["f_hz"]
            zeta_diff = zeta - ref["zeta"]
            # A missing mode is a difference too (NaN compares False, hence the negation).
            f_off = not abs(f_diff) <= FREQUENCY_TOLERANCE_PCT
            zeta_off = not abs(zeta_diff) <= DAMPING_TOLERANCE
            reason = ""
            if f_off or zeta_off:
                reason = (
                    _reason(suspension)
                    if paper_preset
                    else "the analysed vehicle is not the paper's preset"
                )
            rows.append(
                {
                    "suspension": suspension,
                    "mode": ref["mode"],
                    "paper_order": int(ref["paper_order"]),
                    "paper_f_hz": float(ref["f_hz"]),
                    "kds_f_hz": f,
                    "f_diff_pct": f_diff,
                    "paper_zeta": float(ref["zeta"]),
                    "kds_zeta": zeta,
                    "zeta_diff": zeta_diff,
                    "f_off": f_off,
                    "zeta_off": zeta_off,
                    "reason": reason,
                }
            )
    return pd.DataFrame(rows)


def _within(values: pd.Series) -> str:
    worst = float(values.abs().max())
    return "nan" if math.isnan(worst) else f"{worst:.2g}"


def accuracy_sentence(comparison: pd.DataFrame) -> str:
    """'VCS: all 7 modes within 0.15 % in frequency and 0.003 in damping ratio; ...', from
    :func:`compare_table1`'s table (body modes and wheel modes separately)."""
    names = {"conventional": "VCS", "kds": "VKDS"}
    body = {"bounce", "pitch", "roll"}
    parts = []
    for suspension, rows in comparison.groupby("suspension", sort=False):
        groups = []
        for kind, sub in (
            ("body", rows[rows["mode"].isin(body)]),
            ("wheel", rows[~rows["mode"].isin(body)]),
        ):
            if len(sub):
                groups.append(
                    f"{kind} modes within {_within(sub['f_diff_pct'])} % in frequency and "
                    f"{_within(sub['zeta_diff'])} in damping ratio"
                )
        parts.append(f"{names.get(str(suspension), suspension)}: " + ", ".join(groups))
    return "; ".join(parts)
