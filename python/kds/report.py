"""``kds reproduce``: the paper's whole analysis as one offline HTML report.

The analysis is a list of sections (:mod:`kds.reproduce`); each returns figures, tables and the
numbers its captions quote, all computed from the results. This module only runs them, times
them and writes ``report.html`` with every figure as PNG, every table as CSV and every quoted
number in ``summary.json``.
"""

from __future__ import annotations

import html
import json
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from kds._progress import bar as progress_bar

if TYPE_CHECKING:
    from kds.paper import Verdict

__all__ = ["Figure", "Table", "Section", "Report", "run_report", "percent", "number"]


def number(value: float, digits: int = 3) -> str:
    """``value`` with ``digits`` decimals, never ``-0.000`` (a rounded zero has no sign)."""
    return _formatted(value, f".{digits}f")


def percent(new: float, old: float, digits: int = 1) -> str:
    """The change from ``old`` to ``new`` as ``+7.5 %`` (``0.0 %``, never ``-0.0 %``)."""
    text = number(100.0 * (new - old) / old, digits)
    return f"{text if text.startswith('-') or float(text) == 0.0 else '+' + text} %"


@dataclass
class Figure:
    """A matplotlib figure with the sentence that says what it shows (numbers included), and
    the verdict on the paper's figure it reproduces."""

    name: str
    figure: Any
    caption: str
    paper: Verdict | None = None


@dataclass
class Table:
    """A pandas DataFrame with its caption.

    A table with ``in_page=False`` is written to CSV only and linked (long tables); ``marked``
    holds (row position, column) cells to highlight, ``notes`` a remark per row position.
    """

    name: str
    frame: Any
    caption: str
    index: bool = True
    in_page: bool = True
    marked: set[tuple[int, str]] = field(default_factory=set)
    #: Column → format of its numbers (default ``.4g``).
    formats: dict[str, str] = field(default_factory=dict)


@dataclass
class Section:
    """One part of the analysis, as it appears in the report."""

    key: str
    title: str
    intro: str = ""
    figures: list[Figure] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)
    #: The numbers the captions quote, by name (also written to summary.json).
    numbers: dict[str, float] = field(default_factory=dict)
    #: Structured results for summary.json (JSON-ready: the paper comparison, ...).
    data: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0

    @property
    def verdicts(self) -> list[Verdict]:
        """The verdicts on the paper's figures, in the order of this section's figures."""
        return [f.paper for f in self.figures if f.paper is not None]


@dataclass
class Report:
    """What :func:`run_report` wrote."""

    out_dir: Path
    html_path: Path
    sections: list[Section]
    files: list[Path]

    @property
    def numbers(self) -> dict[str, dict[str, float]]:
        return {s.key: s.numbers for s in self.sections}

    def timing_table(self) -> str:
        width = max(len(s.title) for s in self.sections)
        rows = [f"  {s.title:<{width}}  {s.seconds:7.2f} s" for s in self.sections]
        total = sum(s.seconds for s in self.sections)
        return "\n".join([*rows, f"  {'total':<{width}}  {total:7.2f} s"])


SectionBuilder = Callable[[], Section]
#: The page's opening HTML, or a function of the finished sections that writes it (so that it
#: can quote their results).
Preamble = str | Callable[[Sequence[Section]], str]


def run_report(
    title: str,
    builders: Sequence[SectionBuilder],
    out_dir: str | Path,
    preamble_html: Preamble = "",
    progress: bool = True,
) -> Report:
    """Run every section builder, then write the report into ``out_dir``.

    The report is built in a staging folder inside ``out_dir`` and published only when every
    section is done: figures and tables first, ``summary.json`` and ``report.html`` last. An
    interrupted run (an error, Ctrl-C) leaves an older report in ``out_dir`` as it was, never
    an old ``report.html`` beside new figures. A folder that cannot be written fails at once,
    before any computation.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".kds-partial-", dir=out))
    try:
        sections = _build(title, builders, staging, preamble_html, progress)
        files = _publish(staging, out)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return Report(out, out / "report.html", sections, files)


def _publish(staging: Path, out: Path) -> list[Path]:
    """Move a finished report from ``staging`` into ``out``; the page itself goes last."""
    for stale in ("report.html", "summary.json"):
        (out / stale).unlink(missing_ok=True)
    files = []
    for folder in ("figures", "tables"):
        (out / folder).mkdir(exist_ok=True)
        for src in sorted((staging / folder).iterdir()):
            os.replace(src, out / folder / src.name)
            files.append(out / folder / src.name)
    for name in ("summary.json", "report.html"):
        os.replace(staging / name, out / name)
        files.append(out / name)
    return files


def _build(
    title: str,
    builders: Sequence[SectionBuilder],
    out: Path,
    preamble_html: Preamble,
    progress: bool,
) -> list[Section]:
    """Run the builders and write the whole report into ``out`` (the staging folder)."""
    import matplotlib

    matplotlib.use("Agg")  # before pyplot is imported: no display is needed or wanted
    import matplotlib.pyplot as plt

    (out / "figures").mkdir()
    (out / "tables").mkdir()
    sections: list[Section] = []
    bar = progress_bar(builders, progress=progress, desc="kds reproduce", unit="section")
    for build in bar:
        bar.set_postfix_str(getattr(build, "__name__", ""))
        t0 = time.perf_counter()
        section = build()
        for fig in section.figures:
            path = out / "figures" / f"{fig.name}.png"
            fig.figure.savefig(path, dpi=110, bbox_inches="tight")
            plt.close(fig.figure)
        for table in section.tables:
            table.frame.to_csv(out / "tables" / f"{table.name}.csv", index=table.index)
        section.seconds = time.perf_counter() - t0
        sections.append(section)
    summary: dict[str, Any] = {}
    for s in sections:
        summary[s.key] = {"title": s.title, "seconds": s.seconds, "numbers": s.numbers, **s.data}
        if s.verdicts:
            summary[s.key]["paper_figures"] = [v.to_dict() for v in s.verdicts]
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
    preamble = preamble_html if isinstance(preamble_html, str) else preamble_html(sections)
    (out / "report.html").write_text(_render(title, preamble, sections), encoding="utf-8")
    return sections


_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 2em auto; padding: 0 1em;
       color: #222; line-height: 1.45; }
h1 { border-bottom: 2px solid #335; } h2 { margin-top: 2em; border-bottom: 1px solid #ccd; }
figure { margin: 1.5em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.95em; color: #333; margin-top: 0.4em; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.5em 0 1.5em; }
td, th { border: 1px solid #ccd; padding: 2px 6px; text-align: right; }
th { background: #f3f3f8; } .caption { font-size: 0.95em; margin-bottom: 0.2em; }
td.off { background: #fde2c8; font-weight: 600; } td.text { text-align: left; }
.paper { background: #f4f6fb; border-left: 4px solid #557; padding: 0.4em 0.8em;
         font-size: 0.95em; margin: 0.3em 0 0; }
.yes { color: #15692b; font-weight: 600; } .no { color: #a12020; font-weight: 600; }
nav ul { columns: 2; } .timing { font-size: 0.85em; color: #555; }
"""


def verdict_html(v: Verdict) -> str:
    """The paper's claim of a figure and whether kds reproduces it, as a paragraph."""
    from kds.paper import figures

    claim = figures()[v.figure]
    said = f"claims {html.escape(claim.claim)}" if claim.claim else "shows inputs only"
    return (
        f"<p class='paper'><b>Paper, Fig. {v.figure}</b> ({html.escape(claim.content)}) {said}. "
        f"<b>kds:</b> <span class='{v.answer}'>{v.answer}</span> — {html.escape(v.evidence)}</p>"
    )


def table_html(t: Table) -> str:
    """A table as HTML: numbers by the table's formats, marked cells highlighted."""
    frame = t.frame
    columns = list(frame.columns)
    head = ([html.escape(str(frame.index.name or ""))] if t.index else []) + [
        html.escape(str(c)) for c in columns
    ]
    rows = ["<tr>" + "".join(f"<th>{h}</th>" for h in head) + "</tr>"]
    for i, (label, row) in enumerate(frame.iterrows()):
        cells = [f"<th>{html.escape(str(label))}</th>"] if t.index else []
        for c in columns:
            value = row[c]
            if isinstance(value, float):
                text = "—" if value != value else _formatted(value, t.formats.get(c, ".4g"))
                kind = ""
            else:
                text, kind = html.escape(str(value)), "text"
            classes = " ".join(k for k in (kind, "off" if (i, c) in t.marked else "") if k)
            cells.append(f"<td class='{classes}'>{text}</td>" if classes else f"<td>{text}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    return "<table>" + "".join(rows) + "</table>"


def _formatted(value: float, fmt: str) -> str:
    """``format(value, fmt)`` without the sign of a zero (``-0.0`` and ``+0.0`` read ``0.0``)."""
    text = format(value, fmt)
    return text[1:] if text[:1] in "+-" and float(text) == 0.0 else text


def _render(title: str, preamble_html: str, sections: Sequence[Section]) -> str:
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
        preamble_html,
        "<nav><ul>",
        *[f"<li><a href='#{s.key}'>{html.escape(s.title)}</a></li>" for s in sections],
        "</ul></nav>",
    ]
    for s in sections:
        parts.append(f"<h2 id='{s.key}'>{html.escape(s.title)}</h2>")
        if s.intro:
            parts.append(f"<p>{html.escape(s.intro)}</p>")
        for t in s.tables:
            parts.append(
                f"<p class='caption'>{html.escape(t.caption)} "
                f"(<a href='tables/{t.name}.csv'>CSV</a>)</p>"
            )
            if t.in_page:
                parts.append(table_html(t))
        for f in s.figures:
            parts.append(
                f"<figure><img src='figures/{f.name}.png' alt='{html.escape(f.name)}'>"
                f"<figcaption>{html.escape(f.caption)}</figcaption>"
                + (verdict_html(f.paper) if f.paper else "")
                + "</figure>"
            )
        parts.append(f"<p class='timing'>Section computed in {s.seconds:.2f} s.</p>")
    parts.append("</body></html>")
    return "\n".join(parts)
