"""The model linearized about static equilibrium (MODEL.md §4): its matrices, read-only."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from kds.errors import InvalidInputError

__all__ = ["LinearModel"]

_F64 = npt.NDArray[np.float64]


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

    A: _F64
    B: _F64
    M: _F64
    C: _F64
    K: _F64
    G: _F64
    S: _F64
    H_l: _F64
    x_eq: _F64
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
        return int(self.A.shape[0])

    def state_index(self, name: str) -> int:
        """Position of state ``name`` in the state vector."""
        try:
            return self._index[name]
        except KeyError:
            raise InvalidInputError.of(
                "state", f"unknown state {name!r}; states are {', '.join(self.state_names)}"
            ) from None

    def eigenvalues(self) -> npt.NDArray[np.complex128]:
        """Eigenvalues of ``A`` (1/s), sorted by ``|λ|``."""
        lam: npt.NDArray[np.complex128] = np.linalg.eigvals(self.A).astype(np.complex128)
        return lam[np.argsort(np.abs(lam), kind="stable")]
