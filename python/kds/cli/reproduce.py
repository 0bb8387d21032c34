"""``kds reproduce``: the paper's whole analysis as an HTML report."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from kds._validation import MAX_THREADS
from kds.cli._parser import Formatter, add_progress_option, add_vehicle_options, check_folder, count
from kds.vehicle import SUSPENSIONS


def _reproduce(args: argparse.Namespace) -> int:
    # Imported here: the report pulls in matplotlib, which the other commands do not need.
    from kds.reproduce import Options, reproduce

    check_folder("--out", Path(args.out))
    suspensions = SUSPENSIONS[::-1] if args.suspension == "both" else (args.suspension,)
    options = Options(
        out_dir=Path(args.out),
        suspensions=tuple(suspensions),
        toml=args.toml,
        quick=args.quick,
        jobs=args.jobs,
        progress=not args.no_progress,
        overrides=dict(args.set),
    )
    options.vehicles()  # a refused --set or --toml: one line, before any section runs
    report = reproduce(options)
    print(f"report: {report.html_path}  ({len(report.files)} files in {report.out_dir})")
    print("time per section:")
    print(report.timing_table())
    return 0


def add_reproduce(sub: Any) -> None:
    rep = sub.add_parser(
        "reproduce",
        help="the paper's whole analysis as an HTML report with PNG figures and CSV tables",
        formatter_class=Formatter,
    )
    rep.add_argument("--out", default="report", help="output folder")
    add_vehicle_options(rep)
    rep.add_argument("--quick", action="store_true", help="fewer seeds, coarser landscape")
    rep.add_argument(
        "--jobs",
        type=count(1, maximum=MAX_THREADS),
        help="worker threads (default: all cores or RAYON_NUM_THREADS)",
    )
    add_progress_option(rep)
    rep.set_defaults(run=_reproduce)
