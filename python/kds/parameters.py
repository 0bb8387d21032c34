"""The parameter catalogue of both vehicles, read from the Rust core (its single source).

Each :class:`ParameterSpec` carries the MODEL.md symbol in ASCII, the SI unit, the TOML section,
which vehicle reads it, the admissible range, the preset value and where that value comes from
("paper": the paper's parameter list; "identified": not given by the paper, identified so that
the model reproduces the paper's published natural frequencies and damping ratios).
"""

from __future__ import annotations

from dataclasses import dataclass

from kds import _core

__all__ = ["ParameterSpec", "PARAMETERS", "SECTIONS", "used_parameters", "parameter_table"]


@dataclass(frozen=True)
class ParameterSpec:
    """One vehicle parameter (SI)."""

    name: str
    unit: str
    section: str
    used_by: str  # "both", "conventional" or "kds"
    bound: str
    provenance: str  # "paper" or "identified"
    paper_value: float
    description: str

    def used_for(self, suspension: str) -> bool:
        """Whether a vehicle with ``suspension`` reads this parameter."""
        return self.used_by in ("both", suspension)


PARAMETERS: dict[str, ParameterSpec] = {
    d["name"]: ParameterSpec(**d) for d in _core.parameter_specs()
}
#: TOML sections in file order, each with its parameter names.
SECTIONS: dict[str, list[str]] = {}
for _spec in PARAMETERS.values():
    SECTIONS.setdefault(_spec.section, []).append(_spec.name)


def used_parameters(suspension: str) -> list[str]:
    """Names of the parameters a ``suspension`` vehicle reads, in catalogue order."""
    return [name for name, spec in PARAMETERS.items() if spec.used_for(suspension)]


def parameter_table():
    """The catalogue as a pandas DataFrame indexed by parameter name."""
    import pandas as pd

    return pd.DataFrame([vars(s) for s in PARAMETERS.values()]).set_index("name")
