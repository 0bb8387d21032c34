"""What ``kds reproduce`` was asked for, and how the report names the vehicles."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from kds.vehicle import Vehicle


@dataclass
class Options:
    """What ``kds reproduce`` was asked for."""

    out_dir: Path
    suspensions: tuple[str, ...] = ("conventional", "kds")
    toml: str | None = None
    quick: bool = False
    #: Threads of every parallel computation (None: all cores, or RAYON_NUM_THREADS).
    jobs: int | None = None
    progress: bool = True
    #: Parameters changed from the preset or the TOML file (``kds reproduce --set``).
    overrides: dict[str, float] = field(default_factory=dict)

    def vehicles(self) -> dict[str, Vehicle]:
        """The vehicles to analyse, by suspension."""
        if self.toml:
            base = Vehicle.from_toml(self.toml)
        else:
            base = Vehicle.paper()
        if self.overrides:
            base = base.replace(**self.overrides)
        out = {}
        for name in self.suspensions:
            out[name] = base if name == base.suspension else base.replace(suspension=name)
        return out


#: The report's name of each suspension's vehicle.
NAMES = {"conventional": "VCS", "kds": "VKDS"}

#: The verdict on a claim of the paper that compares the two vehicles when only one was analysed.
NEEDS_BOTH = "not evaluated: the claim compares the VCS and the VKDS, and only one was analysed"


def source_of(options: Options) -> str:
    """How a caption names the analysed vehicle: its TOML file, or the paper preset."""
    return f"vehicle {options.toml}" if options.toml else "the paper preset"
