"""``kds study run|status|report``: studies stored in a folder and resumable."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from kds.cli._parser import Formatter, add_progress_option, assignment, check_folder, count
from kds.errors import InvalidInputError


def _study_run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from kds import study

    spec = study.Study.from_toml(args.spec)
    if args.set:  # the frozen spec holds the vehicle by value: a changed one is another study
        spec = replace(spec, vehicle=spec.vehicle.replace(**dict(args.set)))
    executor: Any = None
    cluster: Any = None
    if args.scheduler or args.dask_local:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise InvalidInputError.of(
                "--scheduler" if args.scheduler else "--dask-local",
                "needs Dask: pip install 'kds[dask]'",
            ) from None
        if args.scheduler:
            executor = Client(args.scheduler)  # type: ignore[no-untyped-call]
        else:
            cluster = LocalCluster(  # type: ignore[no-untyped-call]
                n_workers=args.dask_local, threads_per_worker=1
            )
            executor = Client(cluster)  # type: ignore[no-untyped-call]
    try:
        frame = spec.run(
            store=args.out,
            executor=executor,
            progress=not (args.quiet or args.no_progress),
            workers=args.workers,
            threads=args.threads,
            fresh=args.fresh,
        )
    finally:
        if executor is not None:
            executor.close()
        if cluster is not None:
            cluster.close()
    counts = frame["status"].value_counts().to_dict() if len(frame) else {}
    print(
        f"{spec.name}: {len(frame)} runs in {args.out} "
        f"(ok {counts.get('ok', 0)}, warning {counts.get('warning', 0)}, "
        f"error {counts.get('error', 0)})"
    )
    return 0


def _study_status(args: argparse.Namespace) -> int:
    from kds import study

    s = study.status(args.store)
    share = s["runs_done"] / s["runs"] if s["runs"] else 1.0
    pace = ""
    if math.isfinite(s["runs_per_s"]):
        pace = f", {s['runs_per_s']:.1f} runs/s"
        if s["runs_done"] < s["runs"]:
            pace += f", about {s['seconds_left'] / 60:.1f} min left at that rate"
    print(
        f"{s['name']}: {s['runs_done']} of {s['runs']} runs ({share:.0%}), "
        f"{s['tasks_done']} of {s['tasks']} tasks{pace}; ok {s['ok']}, warning {s['warning']}, "
        f"error {s['error']}; spec {str(s['hash'])[:12]}, kds {s['kds_version']}"
    )
    return 0


def _study_report(args: argparse.Namespace) -> int:
    from kds import study

    check_folder("--out", Path(args.out))
    pareto = tuple(args.pareto) if args.pareto else None
    done = study.report(
        args.store,
        args.out,
        metrics=args.metrics,
        pareto_metrics=pareto,
        progress=not args.no_progress,
    )
    print(f"wrote {done.html_path}")
    return 0


def add_study(sub: Any) -> None:
    st = sub.add_parser(
        "study",
        help="designs x road seeds x speeds x manoeuvres, stored and resumable",
        formatter_class=Formatter,
    )
    st_sub = st.add_subparsers(dest="study_command", required=True)
    run = st_sub.add_parser(
        "run", help="run (or resume) a study spec into a store folder", formatter_class=Formatter
    )
    run.add_argument("spec", help="the study's TOML file")
    run.add_argument("--out", required=True, help="the store folder (resumed if it exists)")
    run.add_argument(
        "--set",
        type=assignment,
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="change a parameter of the spec's vehicle (SI units; repeatable; another spec "
        "hash, so a store of the unchanged spec needs --fresh) (default: none changed)",
    )
    run.add_argument(
        "--workers", type=count(1), help="local worker threads (default: one per core)"
    )
    run.add_argument("--threads", type=count(1), help="rayon threads per task (default: 1)")
    where = run.add_mutually_exclusive_group()
    where.add_argument(
        "--scheduler", metavar="ADDRESS", help="a running Dask scheduler (default: local threads)"
    )
    where.add_argument(
        "--dask-local",
        type=count(1),
        metavar="N",
        help="a local Dask cluster of N workers (default: local threads)",
    )
    run.add_argument("--fresh", action="store_true", help="start afresh in a store of another spec")
    run.add_argument("--quiet", action="store_true", help="no progress bar (as --no-progress)")
    add_progress_option(run)
    run.set_defaults(run=_study_run)
    status = st_sub.add_parser("status", help="what a study store holds", formatter_class=Formatter)
    status.add_argument("store", help="the store folder")
    status.set_defaults(run=_study_status)
    rep = st_sub.add_parser(
        "report", help="an HTML report of a study store", formatter_class=Formatter
    )
    rep.add_argument("store", help="the store folder")
    rep.add_argument("--out", required=True, help="the report's folder")
    rep.add_argument(
        "--metrics", nargs="+", metavar="METRIC", help="metrics to plot (default: every metric)"
    )
    rep.add_argument(
        "--pareto",
        nargs=2,
        metavar=("X", "Y"),
        help="the two metrics of the trade-off plot (default: none)",
    )
    add_progress_option(rep)
    rep.set_defaults(run=_study_report)
