"""What kds' analysis modules read of a vehicle.

:class:`kds.Vehicle` is the one implementation. The modules below it (modal, simulation,
scenarios, ride, road) are typed against this protocol instead of importing ``kds.vehicle``,
so that ``Vehicle.modes`` and ``Vehicle.simulate`` can import them without an import cycle.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol

from kds import _core
from kds.linear import LinearModel

__all__ = ["VehicleLike"]


class VehicleLike(Protocol):
    """A vehicle as the analysis modules see it (implemented by :class:`kds.Vehicle`)."""

    @property
    def core(self) -> _core.Model:
        """The validated Rust model."""
        ...

    @property
    def suspension(self) -> str:
        """``"kds"`` or ``"conventional"``."""
        ...

    @property
    def params(self) -> Mapping[str, float]:
        """Parameter values by name (SI)."""
        ...

    @property
    def state_names(self) -> list[str]:
        """Names of the states, in the core's order."""
        ...

    def linearize(self) -> LinearModel:
        """The linear model about equilibrium."""
        ...

    def hydraulic_constants(self) -> dict[str, float]:
        """Derived hydraulic constants (SI)."""
        ...

    def replace(self, **changes: Any) -> VehicleLike:
        """A new vehicle with some parameters changed."""
        ...
