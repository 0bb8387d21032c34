"""Running a study: its unfinished tasks on an executor, each finished task stored at once.

The executor is the caller's choice and the numbers do not depend on it:

- ``None``: this machine — ``workers`` worker threads (default: one per core), each task on
  ``threads`` rayon threads (default 1, so workers × threads = cores). Threads, not processes:
  the work runs in Rust with the GIL released, so they start at once and pickle nothing (a
  process pool started 1–2 s late and reached 76–89 % of the direct Rust batch's throughput;
  threads 94 %). ``workers=1`` (or a single task to run) runs the tasks in this thread, on
  every core unless ``threads``.
- any :class:`concurrent.futures.Executor` (a process pool of your own, a thread pool ...).
- a Dask ``distributed.Client`` (a ``LocalCluster``, a Slurm or Kubernetes cluster through
  dask-jobqueue or dask-kubernetes): its tasks run one rayon thread per Dask worker thread,
  and a task whose worker dies is retried by Dask's scheduler.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pandas as pd
from tqdm import tqdm

from kds._progress import bar as progress_bar
from kds._validation import integer
from kds._validation import threads as check_threads
from kds.errors import InvalidInputError
from kds.study.metrics import run_task
from kds.study.spec import Study, Task
from kds.study.store import Store, load

__all__ = ["run"]

#: Tasks submitted ahead of the results to a local or unknown executor: enough to keep every
#: worker busy, few enough that a study of 10⁶ runs does not queue 10⁵ pickled tasks at once.
_IN_FLIGHT_PER_WORKER = 4


@contextlib.contextmanager
def _exclusive(root: Path) -> Iterator[None]:
    """Hold the store's lock for the run: two runs writing one store would redo each other's
    tasks."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock, the store stays correct, only work is repeated
        yield
        return
    with open(root / ".lock", "a+") as lock:
        try:
            fcntl.flock(lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise InvalidInputError.of(
                str(root), "another kds study run is writing this store"
            ) from None
        try:
            yield
        finally:
            fcntl.flock(lock.fileno(), fcntl.LOCK_UN)


def _is_dask_client(executor: Any) -> bool:
    return type(executor).__module__.startswith("distributed") and hasattr(executor, "get_executor")


def run(
    study: Study,
    store: str | os.PathLike[str],
    executor: Any = None,
    *,
    workers: int | None = None,
    threads: int | None = None,
    progress: bool = True,
    fresh: bool = False,
) -> pd.DataFrame:
    """Run the study's unfinished tasks and return every run (:func:`kds.study.load`).

    Parameters
    ----------
    store : path
        The study's folder: created if new; if it holds this study, finished tasks are skipped
        (resume); if it holds another, refused unless ``fresh``.
    executor : None, concurrent.futures.Executor or dask.distributed.Client
        Where the tasks run (see the module's doc). The numbers do not depend on it.
    workers : int, optional
        Worker threads of the default executor (default: one per core). Only with
        ``executor=None``; for processes pass ``concurrent.futures.ProcessPoolExecutor``.
    threads : int, optional
        Rayon threads per task (default 1; all cores when ``workers=1``).
    progress : bool
        Show a progress bar (runs done, runs/s, time left).
    fresh : bool
        Start afresh in a store that holds another spec (its results are deleted).
    """
    if workers is not None:
        workers = integer("workers", workers, 1, 4096)
        if executor is not None:
            raise InvalidInputError.of("workers", "is for the default executor only")
    n_threads = check_threads(threads)
    handle = Store.open(store, study, fresh=fresh)
    with _exclusive(handle.root):
        todo = [t for t in handle.tasks if not handle.is_finished(t)]
        done_runs = study.n_runs - sum(len(t.runs) for t in todo)
        designs = study.designs()
        values = {
            int(d): {str(k): float(v) for k, v in row.items()}
            for d, row in zip(designs.index, designs.to_dict("records"))
        }
        bar = progress_bar(
            total=study.n_runs,
            initial=done_runs,
            unit="run",
            desc=study.name,
            progress=progress,
            smoothing=0.1,
        )
        with bar:
            # One worker, or one task left: in this process, on every core (a pool of
            # processes would only add their start-up).
            if executor is None and min(workers or os.cpu_count() or 1, len(todo)) <= 1:
                for task in todo:
                    rows = run_task(study, task, _design_values(values, task), n_threads)
                    handle.write(task, rows)
                    bar.update(len(task.runs))
            else:
                _run_on(handle, study, todo, values, executor, workers, n_threads, bar)
    return load(handle.root)


def _design_values(values: dict[int, dict[str, float]], task: Task) -> dict[int, dict[str, float]]:
    return {d: values[d] for d in task.designs}


def _run_on(
    handle: Store,
    study: Study,
    todo: list[Task],
    values: dict[int, dict[str, float]],
    executor: Any,
    workers: int | None,
    threads: int | None,
    bar: tqdm[Any],
) -> None:
    own = executor is None
    if own:
        n = workers or os.cpu_count() or 1
        pool: cf.Executor = cf.ThreadPoolExecutor(n, thread_name_prefix="kds-study")
        window = n * _IN_FLIGHT_PER_WORKER
    elif _is_dask_client(executor):
        pool = executor.get_executor(pure=False)
        window = len(todo)  # Dask's scheduler queues and balances them itself
    elif isinstance(executor, cf.Executor):
        pool = executor
        window = max(16, (os.cpu_count() or 1) * _IN_FLIGHT_PER_WORKER)
    else:
        raise InvalidInputError.of(
            "executor",
            "must be None, a concurrent.futures.Executor or a dask.distributed.Client, "
            f"got {type(executor).__name__}",
        )
    per_task_threads = 1 if threads is None else threads
    pending: dict[cf.Future[pd.DataFrame], Task] = {}
    queue = iter(todo)
    try:
        while True:
            while len(pending) < window:
                task = next(queue, None)
                if task is None:
                    break
                future = pool.submit(
                    run_task, study, task, _design_values(values, task), per_task_threads
                )
                pending[future] = task
            if not pending:
                break
            finished, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for future in finished:
                task = pending.pop(future)
                handle.write(task, future.result())
                bar.update(len(task.runs))
    finally:
        for future in pending:
            future.cancel()
        if own:
            pool.shutdown(wait=True, cancel_futures=True)
