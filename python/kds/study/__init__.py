"""Studies: many designs × road seeds × speeds × manoeuvres, declared in a file, run on all
cores or a Dask cluster, stored so that no finished run is lost and a crashed study resumes.

>>> from kds import study
>>> s = study.Study.from_toml("precharge.toml")            # doctest: +SKIP
>>> df = s.run(store="precharge")                           # doctest: +SKIP
>>> study.load("precharge").groupby("P_0")["fishhook.peak_roll_deg"].mean()  # doctest: +SKIP

The spec (:mod:`kds.study.spec`), what each analysis computes (:data:`METRICS`), the store
(:mod:`kds.study.store`) and the executors (:mod:`kds.study.runner`) each have their module.
"""

from kds.study.analysis import by_design, main_effects, pareto, sensitivity
from kds.study.metrics import METRICS, run_task
from kds.study.report import report
from kds.study.runner import run
from kds.study.spec import Analysis, Factor, Study, Task, run_seed
from kds.study.store import Store, load, status

__all__ = [
    "Study",
    "Factor",
    "Analysis",
    "Task",
    "METRICS",
    "Store",
    "load",
    "status",
    "run",
    "run_seed",
    "run_task",
    "by_design",
    "main_effects",
    "pareto",
    "sensitivity",
    "report",
]
