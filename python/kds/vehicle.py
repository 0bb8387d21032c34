"""Vehicles: the paper's preset, TOML files, and the model built from them."""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from kds import _core
from kds.errors import InvalidInputError, InvalidParameterError
from kds.parameters import PARAMETERS, SECTIONS, used_parameters

__all__ = ["Vehicle", "LinearModel", "SUSPENSIONS"]

#: Accepted suspension names: the VKDS and the conventional VCS.
SUSPENSIONS = ("kds", "conventional")


@dataclass(frozen=True, eq=False)
class LinearModel:
    """The model linearized about static equilibrium: ``ẋ = A (x − x_eq) + B u``.

    ``u = [z_gA, z_gB, z_gC, z_gD, M_x]`` (m, m, m, m, N m). The mechanical matrices are those
    of ``M q̈ + C q̇ + K q = G p + ...`` with ``p`` the gauge chamber pressures [ft, fb, rt, rb].

    Attributes
    ----------
    A, B : ndarray
        State and input matrices (n × n, n × 5).
    M, C, K : ndarray
        Mass, damping and stiffness matrices of the mechanical coordinates (symmetric).
    G : ndarray
        Generalized force per unit gauge chamber pressure (n_q × 4; n_q × 0 for the VCS).
    S : ndarray
        Chamber volume-reduction rate per unit q̇ (4 × n_q), ``S = −Gᵀ``.
    H_l : ndarray
        Cross-piston leakage conductance matrix (4 × 4).
    x_eq : ndarray
        The equilibrium state (pressures P_0, all else 0).
    """

    A: np.ndarray
    B: np.ndarray
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    G: np.ndarray
    S: np.ndarray
    H_l: np.ndarray
    x_eq: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    suspension: str
    _index: dict[str, int] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        for array in (self.A, self.B, self.M, self.C, self.K, self.G, self.S, self.H_l, self.x_eq):
            array.setflags(write=False)
        self._index.update({name: i for i, name in enumerate(self.state_names)})

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    def state_index(self, name: str) -> int:
        """Position of state ``name`` in the state vector."""
        try:
            return self._index[name]
        except KeyError:
            raise InvalidInputError(
                f"unknown state {name!r}; states are {', '.join(self.state_names)}"
            ) from None

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of ``A`` (1/s), sorted by |λ|."""
        lam = np.linalg.eigvals(self.A)
        return lam[np.argsort(np.abs(lam), kind="stable")]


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
        if suspension not in SUSPENSIONS:
            raise InvalidParameterError.of(
                "suspension", f"suspension must be one of {SUSPENSIONS}, got {suspension!r}"
            )
        clean: dict[str, float] = {}
        for name, value in params.items():
            if name not in PARAMETERS:
                raise InvalidParameterError.of(
                    name, f"unknown parameter {name!r} (see kds.parameters.PARAMETERS)"
                )
            try:
                clean[name] = float(value)
            except (TypeError, ValueError):
                raise InvalidParameterError.of(
                    name, f"{name} must be a real number, got {value!r}"
                ) from None
        missing = [n for n in used_parameters(suspension) if n not in clean]
        if missing:
            raise InvalidParameterError.of(
                missing[0], f"the {suspension} vehicle needs {', '.join(missing)} (missing)"
            )
        self._suspension = suspension
        self._params = MappingProxyType(clean)
        self._model = _core.Model(suspension, clean)  # validates every value
        self._linear: LinearModel | None = None

    # ---- construction -------------------------------------------------------------------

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
        section, and missing parameters of the chosen suspension are errors.
        """
        try:
            with open(path, "rb") as f:
                doc = tomllib.load(f)
        except tomllib.TOMLDecodeError as exc:
            raise InvalidInputError(f"{os.fspath(path)}: not valid TOML: {exc}") from None
        return cls._from_document(doc, os.fspath(path))

    @classmethod
    def _from_document(cls, doc: Mapping[str, Any], source: str) -> Vehicle:
        header = doc.get("vehicle", {})
        if not isinstance(header, Mapping) or "suspension" not in header:
            raise InvalidParameterError(
                f'{source}: needs [vehicle] suspension = "kds" or "conventional"'
            )
        unknown_header = set(header) - {"suspension"}
        if unknown_header:
            raise InvalidParameterError(
                f"{source}: unknown key(s) in [vehicle]: {sorted(unknown_header)}"
            )
        params: dict[str, float] = {}
        for section, table in doc.items():
            if section == "vehicle":
                continue
            if section not in SECTIONS or not isinstance(table, Mapping):
                raise InvalidParameterError(
                    f"{source}: unknown section [{section}]; sections are {list(SECTIONS)}"
                )
            for key, value in table.items():
                if key not in PARAMETERS:
                    raise InvalidParameterError.of(
                        key, f"{source}: unknown key {key!r} in [{section}]"
                    )
                if PARAMETERS[key].section != section:
                    raise InvalidParameterError.of(
                        key,
                        f"{source}: key {key!r} belongs in [{PARAMETERS[key].section}], "
                        f"not [{section}]",
                    )
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise InvalidParameterError.of(
                        key, f"{source}: {key} must be a number, got {value!r}"
                    )
                params[key] = float(value)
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

    def equilibrium(self) -> np.ndarray:
        """The static-equilibrium state (absolute pressures P_0, all else 0)."""
        return self._model.equilibrium()

    # ---- model --------------------------------------------------------------------------

    def linearize(self) -> LinearModel:
        """The linear model about equilibrium (cached; arrays are read-only)."""
        if self._linear is None:
            d = self._model.linearize()
            self._linear = LinearModel(
                **d,
                state_names=tuple(self._model.state_names),
                input_names=tuple(self._model.input_names),
                suspension=self._suspension,
            )
        return self._linear

    def rhs(self, x: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        """The nonlinear right-hand side ``ẋ = f(x, u)`` (absolute pressures in ``x``)."""
        return self._model.rhs(_as_vector(x), _as_vector(u if u is not None else np.zeros(5)))

    def energy(self, x: np.ndarray, u: np.ndarray | None = None) -> dict[str, float]:
        """Stored energy by store (J).

        Keys: kinetic, springs, tyres, bars, line_kinetic, fluid, gas, total.
        """
        return self._model.energy(_as_vector(x), _as_vector(u if u is not None else np.zeros(5)))

    def power_balance(
        self, x: np.ndarray, u: np.ndarray | None = None, u_rate: np.ndarray | None = None
    ) -> dict[str, float]:
        """The terms of ``dE/dt = input − dissipation − compressibility_flux`` (W)."""
        zeros = np.zeros(5)
        return self._model.power_balance(
            _as_vector(x),
            _as_vector(u if u is not None else zeros),
            _as_vector(u_rate if u_rate is not None else zeros),
        )

    def modes(
        self, method: str = "eig", band_hz: Any = None, lines: str = "lumped", **options: Any
    ):
        """The modes of the linear model: ``method="eig"`` (eigen-decomposition of A),
        ``"det"`` (certified roots of det(sI − Â(s))) or ``"paper"`` (Nelder–Mead on log|W(s)|).
        See :func:`kds.modal.modes`; returns a :class:`kds.modal.ModalResult`."""
        from kds.modal import modes

        return modes(self, method=method, band_hz=band_hz, lines=lines, **options)

    def simulate(
        self,
        scenario: Any,
        t_end: float | None = None,
        dt: float | None = None,
        method: str = "rk4",
        model: str = "nonlinear",
        sample_dt: float | None = None,
        **options: Any,
    ) -> Any:
        """Simulate this vehicle under ``scenario``; see :func:`kds.simulation.simulate`.

        Returns a :class:`kds.simulation.SimResult` (``result["roll"]``, ``result.to_frame()``).
        """
        from kds.simulation import simulate

        return simulate(
            self,
            scenario,
            t_end=t_end,
            dt=dt,
            method=method,
            model=model,
            sample_dt=sample_dt,
            **options,
        )

    def hydraulic_constants(self) -> dict[str, float]:
        """Derived hydraulic constants: piston areas, line inertance and resistance, gas volume
        V_g0 and accumulator compliance C_a, leakage conductance (SI)."""
        return self._model.hydraulic_constants()


def _as_vector(a: Any) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).ravel()


def _toml_float(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(float(x))
