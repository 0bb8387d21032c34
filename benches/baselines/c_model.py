"""Compile ``c_model.c`` with gcc at bench time (into a temporary folder, never committed) and
call it through ctypes.

:func:`load` raises :class:`CompilerUnavailable` when gcc (or OpenMP) is missing; the benches
turn that into a skip message.
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from .model_constants import N_CONSTANTS

SOURCE = Path(__file__).with_name("c_model.c")
FLAGS = ["-O3", "-march=native", "-ffp-contract=off", "-fopenmp", "-shared", "-fPIC"]

_double_p = ctypes.POINTER(ctypes.c_double)
_long = ctypes.c_long


class CompilerUnavailable(RuntimeError):
    """gcc is not on PATH or could not build the C port."""


class CModel:
    """The compiled C port: RHS, RK4 run and an OpenMP batch (arrays as in numba_model)."""

    def __init__(self, library: ctypes.CDLL, path: Path) -> None:
        self.path = path
        self._lib = library
        library.kds_rhs.argtypes = [_double_p] * 4
        library.kds_rhs.restype = None
        library.kds_rk4.argtypes = [_double_p] * 4 + [_long, ctypes.c_double, _long, _long]
        library.kds_rk4.argtypes += [_double_p, _double_p]
        library.kds_rk4.restype = None
        library.kds_rk4_batch.argtypes = [_long] + [_double_p] * 4
        library.kds_rk4_batch.argtypes += [_long, ctypes.c_double, _long, _long]
        library.kds_rk4_batch.argtypes += [_double_p, _double_p, _long, ctypes.c_int]
        library.kds_rk4_batch.restype = None
        if library.kds_n_constants() != N_CONSTANTS:
            raise CompilerUnavailable("c_model.c and model_constants.py disagree on the layout")

    def rhs(self, c: np.ndarray, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        dx = np.empty_like(x)
        self._lib.kds_rhs(_ptr(c), _ptr(x), _ptr(u), _ptr(dx))
        return dx

    def rk4_run(
        self,
        c: np.ndarray,
        times: np.ndarray,
        values: np.ndarray,
        slopes: np.ndarray,
        dt: float,
        steps: int,
        stride: int,
        x0: np.ndarray,
        out: np.ndarray,
    ) -> None:
        """As :func:`numba_model.rk4_run` (``out``: samples × n, C-contiguous)."""
        _check(out, c, values, slopes, x0)
        self._lib.kds_rk4(
            _ptr(c), _ptr(times), _ptr(values), _ptr(slopes), times.size, dt, steps, stride,
            _ptr(x0), _ptr(out),
        )  # fmt: skip

    def rk4_batch(
        self,
        c: np.ndarray,
        times: np.ndarray,
        values: np.ndarray,
        slopes: np.ndarray,
        dt: float,
        steps: int,
        stride: int,
        x0: np.ndarray,
        out: np.ndarray,
        threads: int,
    ) -> None:
        """As :func:`numba_model.rk4_batch`, over ``threads`` OpenMP threads (all runs of one
        suspension: the state size is the first run's)."""
        _check(out, c, values, slopes, x0)
        if len({c.shape[0], values.shape[0], x0.shape[0], out.shape[0]}) != 1:
            raise ValueError("c, values, x0 and out need one row per run")
        self._lib.kds_rk4_batch(
            c.shape[0], _ptr(c), _ptr(times), _ptr(values), _ptr(slopes), times.size, dt,
            steps, stride, _ptr(x0), _ptr(out), out.shape[1], threads,
        )  # fmt: skip


def _ptr(a: np.ndarray) -> ctypes._Pointer:  # type: ignore[type-arg]
    return a.ctypes.data_as(_double_p)


def _check(*arrays: np.ndarray) -> None:
    for a in arrays:
        if a.dtype != np.float64 or not a.flags.c_contiguous:
            raise ValueError("the C port takes C-contiguous float64 arrays")


def load() -> CModel:
    """Compile ``c_model.c`` in a temporary folder and load it (the folder is removed at once:
    the loaded library stays mapped)."""
    with tempfile.TemporaryDirectory(prefix="kds_c_model_") as folder:
        return _build(Path(folder) / "c_model.so")


def _build(library: Path) -> CModel:
    gcc = shutil.which("gcc")
    if gcc is None:
        raise CompilerUnavailable("gcc is not on PATH")
    proc = subprocess.run(
        [gcc, *FLAGS, str(SOURCE), "-o", str(library), "-lm"],
        capture_output=True,
        text=True,
    )
    if proc.returncode != 0:
        raise CompilerUnavailable(f"gcc failed: {proc.stderr.strip()}")
    return CModel(ctypes.CDLL(str(library)), library)


def compiler_version() -> str:
    """The first line of ``gcc --version`` (for the bench header)."""
    gcc = shutil.which("gcc")
    if gcc is None:
        return "no gcc"
    out = subprocess.run([gcc, "--version"], capture_output=True, text=True).stdout
    return out.splitlines()[0] if out else "gcc"
