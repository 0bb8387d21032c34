"""Studies: many designs × road seeds × speeds × manoeuvres, declared in a file, run on all
cores or a Dask cluster, stored so that no finished run is lost and a crashed study resumes.

>>> from kds import study
>>> s = study.Study.from_dict({
...     "study": {"name": "precharge", "seed": 1},
...     "factors": {"P_0": {"levels": [30e5, 40e5]}},
...     "analysis": [{"kind": "modes"}],
... })                                              # or study.Study.from_toml("precharge.toml")
>>> df = s.run(store="precharge", progress=False)
>>> study.load("precharge").groupby("P_0")["modes.roll.f_hz"].mean().round(3).tolist()
[1.549, 1.643]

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
