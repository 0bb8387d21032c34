"""The study store: a folder that holds a study's frozen spec and one Parquet file per finished
task, written so that no finished run is lost and a crash leaves nothing that looks finished.

Layout of DIR::

    study.json            the frozen spec (vehicle by value), its SHA-256, the kds version,
                          the task layout
    designs.parquet       the design table (one row per design, one column per factor)
    parts/task-000012.parquet   the rows of task 12 (one per (design, replicate))

A part is written to a temporary name in ``parts/``, flushed and fsynced, then renamed: a rename
within one folder is atomic, so a part either exists whole or not at all. The folder is a
Parquet dataset that pandas, pyarrow, DuckDB (``SELECT * FROM 'DIR/parts/*.parquet'``) or
polars (``pl.read_parquet('DIR/parts/*.parquet')``) read as it is.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from kds import __version__
from kds.errors import InvalidInputError
from kds.study.spec import Study, Task

__all__ = ["Store", "load"]

SPEC_FILE = "study.json"
DESIGNS_FILE = "designs.parquet"
PARTS = "parts"
_TMP_PREFIX = ".tmp-"


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return  # some file systems cannot open a folder; the rename is still atomic
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _write_atomic(path: Path, write: Any) -> None:
    """Write through ``write(tmp_path)`` to a temporary name beside ``path``, fsync, rename."""
    tmp = path.with_name(f"{_TMP_PREFIX}{path.name}.{os.getpid()}")
    try:
        write(tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    _fsync_dir(path.parent)


class Store:
    """A study's folder. :meth:`open` creates it or checks that it holds the same study."""

    def __init__(self, root: Path, study: Study, tasks: list[Task]) -> None:
        self.root = root
        self.study = study
        self.tasks = tasks

    @classmethod
    def open(cls, root: str | os.PathLike[str], study: Study, fresh: bool = False) -> Store:
        """Create the store for ``study`` at ``root``, or reopen it to resume. A store of a
        different spec is refused unless ``fresh`` (which deletes its parts)."""
        path = Path(root)
        tasks = study.tasks()
        spec_path = path / SPEC_FILE
        if path.exists() and not path.is_dir():
            raise InvalidInputError.of(str(path), "exists and is not a folder")
        if spec_path.exists():
            old = _read_spec(path)
            if old.get("hash") != study.hash:
                if not fresh:
                    raise InvalidInputError.of(
                        str(path),
                        f"holds another study ({old.get('name')!r}, spec hash "
                        f"{str(old.get('hash'))[:12]}…, this one {study.hash[:12]}…); "
                        "choose another folder, or start afresh (--fresh / fresh=True), "
                        "which deletes its results",
                    )
                shutil.rmtree(path / PARTS, ignore_errors=True)
                spec_path.unlink()
            else:
                # Resume with the layout the study started with (the cost model that cuts the
                # tasks may have changed since).
                tasks = (
                    study.tasks_of([(int(b[0]), int(b[1])) for b in old.get("tasks", [])]) or tasks
                )
        elif path.exists() and any(path.iterdir()):
            raise InvalidInputError.of(str(path), "is a non-empty folder that is not a study store")
        try:
            (path / PARTS).mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise InvalidInputError.of(
                str(path), f"cannot create the store: {e.strerror}"
            ) from None
        store = cls(path, study, tasks)
        if not spec_path.exists():
            store._write_spec()
        for stale in (path / PARTS).glob(f"{_TMP_PREFIX}*"):
            stale.unlink(missing_ok=True)  # a part a crash left half written
        return store

    def _write_spec(self) -> None:
        doc = {
            "name": self.study.name,
            "hash": self.study.hash,
            "kds_version": __version__,
            "n_designs": self.study.n_designs,
            "replicates": self.study.replicates,
            "n_runs": self.study.n_runs,
            "tasks": [[self._first_run(t), len(t.runs)] for t in self.tasks],
            "spec": self.study.to_dict(),
        }
        designs = self.study.designs()
        _write_atomic(
            self.root / DESIGNS_FILE,
            lambda tmp: pq.write_table(pa.Table.from_pandas(designs), tmp),
        )
        _write_atomic(
            self.root / SPEC_FILE,
            lambda tmp: tmp.write_text(json.dumps(doc, indent=1, allow_nan=True)),
        )

    def _first_run(self, task: Task) -> int:
        design, replicate = task.runs[0]
        return design * self.study.replicates + replicate

    def part_path(self, task: Task) -> Path:
        return self.root / PARTS / f"task-{task.index:06d}.parquet"

    def is_finished(self, task: Task) -> bool:
        """Whether the task's part exists and is whole: readable, with its rows (a part that
        is not is deleted, so the task is run again)."""
        path = self.part_path(task)
        if not path.exists():
            return False
        try:
            rows = pq.read_metadata(path).num_rows
        except (OSError, pa.ArrowException):
            rows = -1
        if rows != len(task.runs):
            path.unlink(missing_ok=True)
            return False
        return True

    def finished(self) -> set[int]:
        return {t.index for t in self.tasks if self.is_finished(t)}

    def write(self, task: Task, rows: pd.DataFrame) -> None:
        """Store a finished task's rows (atomically)."""
        if len(rows) != len(task.runs):
            raise InvalidInputError.of(
                f"task {task.index}", f"returned {len(rows)} rows for {len(task.runs)} runs"
            )
        table = pa.Table.from_pandas(rows, preserve_index=False)
        _write_atomic(self.part_path(task), lambda tmp: pq.write_table(table, tmp))

    def designs(self) -> pd.DataFrame:
        return pd.read_parquet(self.root / DESIGNS_FILE)


def _read_spec(root: Path) -> dict[str, Any]:
    path = root / SPEC_FILE
    try:
        doc: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise InvalidInputError.of(str(path), f"is not a study spec: {e}") from None
    return doc


def _store_path(root: str | os.PathLike[str]) -> Path:
    path = Path(root)
    if not (path / SPEC_FILE).exists():
        raise InvalidInputError.of(str(path), "is not a study store (no study.json)")
    return path


def _part_files(root: Path) -> list[Path]:
    return sorted(p for p in (root / PARTS).glob("task-*.parquet"))


def _read_parts(paths: Iterable[Path]) -> pd.DataFrame:
    frames = []
    for p in paths:
        try:
            frames.append(pq.read_table(p).to_pandas())
        except (OSError, pa.ArrowException):
            continue  # unreadable: `status` reports it and a resumed run redoes it
    if not frames:
        return pd.DataFrame()
    joined: pd.DataFrame = pd.concat(frames, ignore_index=True)
    return joined


def load(root: str | os.PathLike[str]) -> pd.DataFrame:
    """All finished runs of the study in ``root``, one row per (design, replicate), sorted."""
    path = _store_path(root)
    doc = _read_spec(path)
    frame = _read_parts(_part_files(path))
    if not frame.empty:
        frame = frame.sort_values(["design", "replicate"]).reset_index(drop=True)
    spec = doc.get("spec", {})
    # What the analysis functions need to know of the study (kds.study.analysis).
    frame.attrs = {
        "name": doc.get("name"),
        "factors": list(spec.get("factors", {})),
        "sampling": spec.get("sampling", {}).get("method"),
        "replicates": spec.get("sampling", {}).get("replicates"),
        "runs": doc.get("n_runs"),
    }
    return frame


def status(root: str | os.PathLike[str]) -> dict[str, Any]:
    """What a store holds: runs and tasks done, the rows by status, and the spec's identity."""
    path = _store_path(root)
    doc = _read_spec(path)
    layout = doc.get("tasks", [])
    done_files = _part_files(path)
    # One read of each part's status column: its rows by status and, with its time, the rate.
    counts: dict[str, int] = {}
    stamps = []
    for part in done_files:
        try:
            statuses = pq.read_table(part, columns=["status"]).column("status").to_pylist()
        except (OSError, pa.ArrowException):
            continue  # unreadable: a resumed run redoes it
        for value in statuses:
            counts[value] = counts.get(value, 0) + 1
        stamps.append((part.stat().st_mtime, len(statuses)))
    stamps.sort()
    runs_done = sum(n for _, n in stamps)
    # The rate: runs landed after the first part over the time since.
    rate = math.nan
    if len(stamps) >= 2 and stamps[-1][0] > stamps[0][0]:
        rate = sum(n for _, n in stamps[1:]) / (stamps[-1][0] - stamps[0][0])
    left = (doc.get("n_runs", 0) - runs_done) / rate if rate > 0 else math.nan
    return {
        "name": doc.get("name"),
        "hash": doc.get("hash"),
        "kds_version": doc.get("kds_version"),
        "tasks": len(layout),
        "tasks_done": len(done_files),
        "runs": doc.get("n_runs"),
        "runs_done": runs_done,
        "ok": int(counts.get("ok", 0)),
        "warning": int(counts.get("warning", 0)),
        "error": int(counts.get("error", 0)),
        "runs_per_s": rate,
        "seconds_left": left,
    }
