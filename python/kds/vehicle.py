"""Vehicles: the paper's preset, TOML files, and the model built from them."""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np
import numpy.typing as npt

from kds import _core
from kds._validation import read_text, real, vector
from kds.errors import InvalidInputError, InvalidParameterError
from kds.linear import LinearModel
from kds.modal import ModalResult, modes
from kds.parameters import PARAMETERS, SECTIONS, used_parameters
from kds.scenarios import Scenario
from kds.simulation import SimResult, simulate

__all__ = ["Vehicle", "LinearModel", "SUSPENSIONS"]

_F64 = npt.NDArray[np.float64]

#: The largest vehicle TOML file read (bytes); a vehicle file is a few kB.
MAX_TOML_BYTES = 1 << 20

#: Accepted suspension names: the VKDS and the conventional VCS (from the core).
SUSPENSIONS: tuple[str, ...] = tuple(_core.SUSPENSIONS)


class Vehicle:
    """A full-car model: VKDS (``suspension="kds"``) or VCS (``"conventional"``).

    Parameters are MODEL.md's symbols in ASCII, SI units (see :mod:`kds.parameters`); every
    parameter the suspension reads must be given. Vehicles are immutable: use :meth:`replace`.

    Examples
    --------
    >>> import kds
    >>> vkds = kds.Vehicle.paper()
    >>> vkds.linearize().A.shape
    (32, 32)
    >>> stiffer = vkds.replace(P_0=30e5)
    """

    __slots__ = ("_suspension", "_params", "_model", "_linear")

    def __init__(self, suspension: str = "kds", **params: float) -> None:
        if not isinstance(suspension, str) or suspension not in SUSPENSIONS:
            raise InvalidParameterError.of(
                "suspension", f"must be one of {SUSPENSIONS}, got {suspension!r}"
            )
        clean: dict[str, float] = {}
        for name, value in params.items():
            if name not in PARAMETERS:
                raise InvalidParameterError.of(
                    name, "is not a parameter (see kds.parameters.PARAMETERS)"
                )
            clean[name] = _parameter_value(name, value)
        missing = [n for n in used_parameters(suspension) if n not in clean]
        if missing:
            raise InvalidParameterError.of(
                missing[0], f"is missing: the {suspension} vehicle needs {', '.join(missing)}"
            )
        self._suspension = suspension
        self._params = MappingProxyType(clean)
        self._model = _core.Model(suspension, clean)  # validates every value
        self._linear: LinearModel | None = None

    # ---- construction -------------------------------------------------------------------

    def __reduce__(self) -> tuple[Any, tuple[str, dict[str, float]]]:
        # Pickle (multiprocessing, Dask, copy.deepcopy) as the suspension and the parameters.
        return (_rebuild, (self._suspension, dict(self._params)))

    @classmethod
    def paper(cls, suspension: str = "kds") -> Vehicle:
        """The preset of MODEL.md §5 (the paper's SUV), VKDS or VCS.

        Values from the paper's list, plus identified ones it does not give (motion ratios,
        bar arms and stiffnesses, line and valve data ...): see
        ``kds.parameters.PARAMETERS[name].provenance``.
        """
        return cls(suspension, **{n: s.paper_value for n, s in PARAMETERS.items()})

    def replace(self, **changes: Any) -> Vehicle:
        """A new vehicle with some parameters (or ``suspension=``) changed."""
        suspension = changes.pop("suspension", self._suspension)
        return Vehicle(suspension, **{**self._params, **changes})

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> Vehicle:
        """Read a vehicle written by :meth:`to_toml` (or by hand, same layout).

        The file has ``[vehicle] suspension = "kds" | "conventional"`` and one table per
        section of :data:`kds.parameters.SECTIONS`. Unknown sections or keys, keys in the wrong
        section, and missing parameters of the chosen suspension are errors, and so are a file
        that cannot be read, is not UTF-8 or is larger than :data:`MAX_TOML_BYTES`.
        """
        source = os.fspath(path)
        text = read_text(path, MAX_TOML_BYTES, "a vehicle file")
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise InvalidInputError.of(source, f"not valid TOML: {exc}") from None
        return cls._from_document(doc, source)

    @classmethod
    def _from_document(cls, doc: Mapping[str, Any], source: str) -> Vehicle:
        header = doc.get("vehicle", {})
        if not isinstance(header, Mapping) or "suspension" not in header:
            raise InvalidParameterError.of(
                "suspension", f'is missing in {source}: it needs [vehicle] suspension = "kds"'
            )
        unknown_header = sorted(set(header) - {"suspension"})
        if unknown_header:
            raise InvalidParameterError.of(
                unknown_header[0], f"is not a key of [vehicle] in {source}"
            )
        params: dict[str, float] = {}
        for section, table in doc.items():
            if section == "vehicle":
                continue
            if section not in SECTIONS or not isinstance(table, Mapping):
                raise InvalidParameterError.of(
                    f"[{section}]", f"is not a section of {source}; sections are {list(SECTIONS)}"
                )
            for key, value in table.items():
                if key not in PARAMETERS:
                    raise InvalidParameterError.of(
                        key, f"is not a parameter (in [{section}] of {source})"
                    )
                if PARAMETERS[key].section != section:
                    raise InvalidParameterError.of(
                        key,
                        f"belongs in [{PARAMETERS[key].section}], not [{section}] (in {source})",
                    )
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise InvalidParameterError.of(
                        key, f"must be a number, got {value!r} (in {source})"
                    )
                params[key] = _parameter_value(key, value)
        return cls(header["suspension"], **params)

    def to_toml(self, path: str | os.PathLike[str] | None = None) -> str:
        """Write the vehicle as TOML (every value exactly, units in comments); return the text."""
        lines = ["# kds vehicle; SI units", "", "[vehicle]", f'suspension = "{self._suspension}"']
        for section, names in SECTIONS.items():
            present = [n for n in names if n in self._params]
            if not present:
                continue
            lines += ["", f"[{section}]"]
            for name in present:
                spec = PARAMETERS[name]
                lines.append(
                    f"{name} = {_toml_float(self._params[name])}  # {spec.unit}; {spec.description}"
                )
        text = "\n".join(lines) + "\n"
        if path is not None:
            with open(path, "w", encoding="utf-8") as f:
                f.write(text)
        return text

    # ---- properties ---------------------------------------------------------------------

    @property
    def suspension(self) -> str:
        """``"kds"`` or ``"conventional"``."""
        return self._suspension

    @property
    def params(self) -> Mapping[str, float]:
        """All parameter values (read-only mapping, SI)."""
        return self._params

    def __getattr__(self, name: str) -> float:
        if name in PARAMETERS:
            try:
                return self._params[name]
            except KeyError:
                raise AttributeError(
                    f"{name} is not set on this {self._suspension} vehicle"
                ) from None
        raise AttributeError(name)

    def __repr__(self) -> str:
        return f"Vehicle(suspension={self._suspension!r}, {len(self._params)} parameters)"

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, Vehicle)
            and other._suspension == self._suspension
            and dict(other._params) == dict(self._params)
        )

    def __hash__(self) -> int:
        return hash((self._suspension, tuple(sorted(self._params.items()))))

    @property
    def core(self) -> _core.Model:
        """The validated Rust model (for kds' own modules)."""
        return self._model

    @property
    def state_names(self) -> list[str]:
        return list(self._model.state_names)

    @property
    def input_names(self) -> list[str]:
        return list(self._model.input_names)

    @property
    def n_states(self) -> int:
        """14 for the VCS, 32 for the VKDS."""
        return int(self._model.n_states)

    def equilibrium(self) -> _F64:
        """The static-equilibrium state (absolute pressures P_0, all else 0)."""
        return self._model.equilibrium()

    # ---- model --------------------------------------------------------------------------

    def linearize(self) -> LinearModel:
        """The linear model about equilibrium (cached; arrays are read-only)."""
        if self._linear is None:
            d = self._model.linearize()
            self._linear = LinearModel(
                A=d["A"],
                B=d["B"],
                M=d["M"],
                C=d["C"],
                K=d["K"],
                G=d["G"],
                S=d["S"],
                H_l=d["H_l"],
                x_eq=d["x_eq"],
                state_names=tuple(self._model.state_names),
                input_names=tuple(self._model.input_names),
                suspension=self._suspension,
            )
        return self._linear

    def rhs(self, x: npt.ArrayLike, u: npt.ArrayLike | None = None) -> _F64:
        """The nonlinear right-hand side ``ẋ = f(x, u)`` (absolute pressures in ``x``)."""
        dx = self._model.rhs(self._state(x), self._input("u", u))
        if not np.all(np.isfinite(dx)):
            k = int(np.argmax(~np.isfinite(dx)))
            raise InvalidInputError.of(
                "x",
                f"the right-hand side overflows at this state (d{self.state_names[k]}/dt = "
                f"{dx[k]}): the state is far beyond the model's range",
            )
        return dx

    def energy(self, x: npt.ArrayLike, u: npt.ArrayLike | None = None) -> dict[str, float]:
        """Stored energy by store (J).

        Keys: kinetic, springs, tyres, bars, line_kinetic, fluid, gas, total.
        """
        return _finite_terms("energy", self._model.energy(self._state(x), self._input("u", u)))

    def power_balance(
        self, x: npt.ArrayLike, u: npt.ArrayLike | None = None, u_rate: npt.ArrayLike | None = None
    ) -> dict[str, float]:
        """The terms of ``dE/dt = input − dissipation − compressibility_flux`` (W)."""
        terms = self._model.power_balance(
            self._state(x), self._input("u", u), self._input("u_rate", u_rate)
        )
        return _finite_terms("power balance", terms)

    # Shape only: the core checks length and finiteness and names the state or input.
    def _state(self, x: npt.ArrayLike) -> _F64:
        return vector("x", x, check_finite=False)

    def _input(self, what: str, u: npt.ArrayLike | None) -> _F64:
        if u is None:
            return np.zeros(len(self.input_names))
        return vector(what, u, check_finite=False)

    def modes(
        self,
        method: str = "eig",
        band_hz: float | tuple[float, float] | None = None,
        lines: str = "lumped",
        **options: Any,
    ) -> ModalResult:
        """The modes of the linear model: ``method="eig"`` (eigen-decomposition of A),
        ``"det"`` (certified roots of det(sI − Â(s))) or ``"paper"`` (Nelder–Mead on log|W(s)|).
        See :func:`kds.modal.modes`."""
        return modes(self, method=method, band_hz=band_hz, lines=lines, **options)

    def simulate(
        self,
        scenario: Scenario,
        t_end: float | None = None,
        dt: float | None = None,
        method: str = "rk4",
        dynamics: str = "nonlinear",
        sample_dt: float | None = None,
        **options: Any,
    ) -> SimResult:
        """Simulate this vehicle under ``scenario``; see :func:`kds.simulation.simulate`
        (``dynamics="nonlinear"`` or ``"linear"``)."""
        return simulate(
            self,
            scenario,
            t_end=t_end,
            dt=dt,
            method=method,
            dynamics=dynamics,
            sample_dt=sample_dt,
            **options,
        )

    def hydraulic_constants(self) -> dict[str, float]:
        """Derived hydraulic constants: piston areas, line inertance and resistance, gas volume
        V_g0 and accumulator compliance C_a, leakage conductance (SI) of the VKDS, or of a VCS
        that carries the hydraulic parameters (as the paper preset does)."""
        unset = [
            n
            for n in used_parameters("kds")
            if n not in self._params and PARAMETERS[n].section in _HYDRAULIC_SECTIONS
        ]
        if unset:
            raise InvalidInputError.of(
                "hydraulic_constants",
                f"this {self._suspension} vehicle has no hydraulics: {', '.join(unset)} unset",
            )
        return self._model.hydraulic_constants()


#: The TOML sections whose parameters form the hydraulic constants.
_HYDRAULIC_SECTIONS = ("cylinders", "fluid", "lines", "accumulators")


def _finite_terms(what: str, terms: dict[str, float]) -> dict[str, float]:
    """``terms`` if every one is finite: a valid but extreme state can overflow them."""
    bad = [f"{k} = {v}" for k, v in terms.items() if not math.isfinite(v)]
    if bad:
        raise InvalidInputError.of(
            "x",
            f"the {what} overflows at this state ({', '.join(bad)}): the state is far "
            "beyond the model's range",
        )
    return terms


def _rebuild(suspension: str, params: dict[str, float]) -> Vehicle:
    return Vehicle(suspension, **params)


def _parameter_value(name: str, value: Any) -> float:
    """A parameter's value as a float. Range and finiteness are the core's to check (it knows
    the bounds)."""
    try:
        return real(value)
    except ValueError as exc:
        raise InvalidParameterError.of(name, str(exc)) from None


def _toml_float(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(float(x))
