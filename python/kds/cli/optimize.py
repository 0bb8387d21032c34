"""``kds optimize``: the multi-objective design search of a TOML spec
(kds.design)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from kds.cli._parser import check_folder, count


def _optimize(args: argparse.Namespace) -> int:
    from kds.design import optimize_toml

    check_folder("--out", Path(args.out))
    result = optimize_toml(
        args.spec,
        store=Path(args.out) / "runs",
        workers=args.workers,
        threads=args.threads,
        progress=not args.quiet,
    )
    paths = result.save(args.out)
    placed = "dominated" if result.preset["dominated"] else "not dominated"
    print(
        f"{len(result.evaluations)} designs evaluated in {result.seconds:.1f} s; Pareto set of "
        f"{len(result.pareto)}; preset {placed}"
    )
    print(f"wrote {', '.join(p.name for p in paths)} in {args.out} (evaluations in runs/)")
    return 0


def add_optimize(sub: Any) -> None:
    opt = sub.add_parser(
        "optimize", help="multi-objective design search (NSGA-II) declared in a TOML file"
    )
    opt.add_argument("spec", help="a study spec with bounded factors and an [optimize] table")
    opt.add_argument(
        "--out", required=True, help="folder of the results (its runs/ is resumed if it exists)"
    )
    opt.add_argument(
        "--workers", type=count(1), help="local worker threads (default: one per core)"
    )
    opt.add_argument("--threads", type=count(1), help="rayon threads per task (default 1)")
    opt.add_argument("--quiet", action="store_true", help="no progress bars")
    opt.set_defaults(run=_optimize)
