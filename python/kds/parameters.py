"""The parameter catalogue of both vehicles, read from the Rust core (its single source).

Each :class:`ParameterSpec` carries the MODEL.md symbol in ASCII, the SI unit, the TOML section,
which vehicle reads it, the sign rule (``bound``) and the physically plausible range
(``plausible``: wide enough for any road vehicle, narrow enough to refuse absurd magnitudes such
as 1e-300 kg that would overflow the derived matrices), the preset value and where that value
comes from ("paper": the paper's parameter list; "identified": not given by the paper,
identified so that the model reproduces the paper's published natural frequencies and damping
ratios).

>>> from kds.parameters import PARAMETERS
>>> PARAMETERS["m_s"].unit, PARAMETERS["m_s"].paper_value
('kg', 1558.0)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from kds._core import ParameterSpec, parameter_specs

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["ParameterSpec", "PARAMETERS", "SECTIONS", "used_parameters", "parameter_table"]

PARAMETERS: dict[str, ParameterSpec] = {spec.name: spec for spec in parameter_specs()}
#: TOML sections in file order, each with its parameter names.
SECTIONS: dict[str, list[str]] = {}
for _spec in PARAMETERS.values():
    SECTIONS.setdefault(_spec.section, []).append(_spec.name)

_COLUMNS = (
    "unit",
    "section",
    "used_by",
    "bound",
    "plausible",
    "provenance",
    "paper_value",
    "description",
)


def used_parameters(suspension: str) -> list[str]:
    """Names of the parameters a ``suspension`` vehicle reads, in catalogue order."""
    return [name for name, spec in PARAMETERS.items() if spec.used_for(suspension)]


def parameter_table() -> pd.DataFrame:
    """The catalogue as a pandas DataFrame indexed by parameter name."""
    import pandas as pd

    rows = [{"name": s.name, **{c: getattr(s, c) for c in _COLUMNS}} for s in PARAMETERS.values()]
    return pd.DataFrame(rows).set_index("name")
