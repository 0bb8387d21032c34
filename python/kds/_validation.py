"""The argument checks every module of kds shares (one place, one wording).

Each returns the clean value or raises :class:`~kds.errors.InvalidInputError` naming the
argument, the rule and the value, in the core's words: ``"dt: must be finite and > 0 s, got 0"``.
Booleans are never numbers here (``True`` is not a mass), and a float is never silently
truncated to an integer.
"""

from __future__ import annotations

import math
import numbers
import os
from array import array
from collections.abc import Iterable, Sequence
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

from kds.errors import InvalidInputError

__all__ = [
    "choice",
    "finite",
    "integer",
    "nonnegative",
    "positive",
    "read_csv",
    "read_text",
    "real",
    "reserve",
    "seed",
    "seeds",
    "threads",
    "vector",
]

_T = TypeVar("_T")

#: Seeds are 64-bit unsigned integers (the core's xoshiro streams are seeded with them).
SEED_LIMIT = 2**64
#: The most threads one call may ask for (the core refuses more).
MAX_THREADS = 1024


def _with_unit(unit: str) -> str:
    return f" {unit}" if unit and unit != "1" else ""


def real(value: Any) -> float:
    """``value`` as a float if it is a real number (not a bool, not a string) within float
    range; else ``ValueError`` whose message is the reason, for the caller to raise as its own
    error class (parameters and arguments are reported differently)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"must be a real number, got {_shown(value)}")
    try:
        return float(value)
    except OverflowError:
        raise ValueError(f"is too large for a float, got {_shown(value)}") from None


def _shown(value: Any) -> str:
    """``repr(value)``, shortened: a 400-digit integer is shown by its size, a long string cut."""
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        # By its bit length: str() of a 5000-digit integer raises in Python >= 3.11.
        bits = abs(int(value)).bit_length()
        if bits > 64:
            return f"an integer of about {round(bits * math.log10(2))} digits"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _real(what: str, value: Any, unit: str) -> float:
    try:
        return real(value)
    except ValueError as exc:
        in_unit = f" (in {unit})" if _with_unit(unit) else ""
        raise InvalidInputError.of(what, f"{exc}{in_unit}") from None


def finite(what: str, value: Any, unit: str = "") -> float:
    """``value`` as a finite float."""
    v = _real(what, value, unit)
    if not math.isfinite(v):
        raise InvalidInputError.of(what, f"must be finite{_with_unit(unit)}, got {v}")
    return v


def positive(what: str, value: Any, unit: str = "") -> float:
    """``value`` as a finite float > 0."""
    v = _real(what, value, unit)
    if not (math.isfinite(v) and v > 0):
        raise InvalidInputError.of(what, f"must be finite and > 0{_with_unit(unit)}, got {v}")
    return v


def nonnegative(what: str, value: Any, unit: str = "") -> float:
    """``value`` as a finite float ≥ 0."""
    v = _real(what, value, unit)
    if not (math.isfinite(v) and v >= 0):
        raise InvalidInputError.of(what, f"must be finite and >= 0{_with_unit(unit)}, got {v}")
    return v


def integer(what: str, value: Any, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as an int in ``[lo, hi]`` (either end open when None). Python and NumPy
    integers only: ``2.0``, ``"2"`` and ``True`` are refused, not converted."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InvalidInputError.of(what, f"must be an integer, got {_shown(value)}")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        lo_s = "-inf" if lo is None else str(lo)
        hi_s = "inf" if hi is None else str(hi)
        raise InvalidInputError.of(what, f"must be an integer in [{lo_s}, {hi_s}], got {_shown(v)}")
    return v


def choice(what: str, value: Any, options: Sequence[_T]) -> _T:
    """``value`` if it is one of ``options``."""
    for option in options:
        if type(value) is type(option) and value == option:
            return option
    listed = ", ".join(repr(o) for o in options)
    raise InvalidInputError.of(what, f"must be one of {listed}, got {_shown(value)}")


def seed(value: Any, what: str = "seed") -> int:
    """A seed: an integer in [0, 2**64)."""
    return integer(what, value, 0, SEED_LIMIT - 1)


def seeds(values: Iterable[Any], what: str = "seeds") -> list[int]:
    """A list of distinct seeds (a repeated seed would repeat a run and shrink the spread)."""
    if isinstance(values, (str, bytes)):
        raise InvalidInputError.of(what, f"must be integers, got the string {values!r}")
    out = [seed(v, what) for v in values]
    if len(set(out)) != len(out):
        dup = next(s for s in out if out.count(s) > 1)
        raise InvalidInputError.of(what, f"must be distinct, got {dup} more than once")
    return out


def reserve(what: str, count: float, bytes_each: int = 8) -> int:
    """Check, before allocating, that ``count`` items of ``bytes_each`` bytes fit the memory
    limit of one request (``kds.memory_limit()``); the count rounded up, else a
    ``MemoryLimitError`` that says how big the request would have been."""
    from kds import _core

    return _core.reserve(what, float(count), bytes_each)


def threads(value: Any) -> int | None:
    """A thread count for the core's per-call pool: None (all cores, or ``RAYON_NUM_THREADS``)
    or an integer in [1, 1024]."""
    if value is None:
        return None
    return integer("threads", value, 1, MAX_THREADS)


def vector(
    what: str,
    value: Any,
    length: int | None = None,
    *,
    dtype: type = np.float64,
    check_finite: bool = True,
) -> npt.NDArray[Any]:
    """``value`` as a C-contiguous 1-D array (of ``length`` entries when given), finite unless
    ``check_finite`` is off (where the core checks each entry and names it). A 2-D array is
    refused, not flattened."""
    try:
        a: npt.NDArray[Any] = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError):
        raise InvalidInputError.of(
            what, f"must be an array of numbers, got {_shown(value)}"
        ) from None
    if a.ndim != 1:
        raise InvalidInputError.of(what, f"must be 1-D, got shape {a.shape}")
    if length is not None and a.size != length:
        raise InvalidInputError.of(what, f"must have {length} entries, got {a.size}")
    if check_finite and not np.all(np.isfinite(a)):
        k = int(np.argmax(~np.isfinite(a)))
        raise InvalidInputError.of(what, f"must be finite, got {a[k]} at index {k}")
    return np.ascontiguousarray(a)


#: Bytes read at a time from a file: a bounded read never asks for its whole limit at once.
_READ_CHUNK = 1 << 20


def read_text(path: str | os.PathLike[str], max_bytes: int, kind: str) -> str:
    """The UTF-8 text of the file at ``path`` (a BOM is allowed), read at most ``max_bytes``
    bytes far (``/dev/zero`` never ends). Errors are ``InvalidInputError`` naming the file, and
    for a byte that is not UTF-8 its line: ``"p.csv, line 3: is not UTF-8 text"``. ``kind``
    names the file in messages ("a vehicle file")."""
    source = os.fspath(path)
    chunks: list[bytes] = []
    size = 0
    try:
        with open(path, "rb") as f:
            while size <= max_bytes:
                chunk = f.read(min(_READ_CHUNK, max_bytes + 1 - size))
                if not chunk:
                    break
                chunks.append(chunk)
                size += len(chunk)
    except OSError as exc:
        raise InvalidInputError.of(source, f"cannot read: {exc.strerror or exc}") from None
    if size > max_bytes:
        raise InvalidInputError.of(source, f"is larger than {max_bytes} bytes: not {kind}")
    raw = b"".join(chunks)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise InvalidInputError.of(
            f"{source}, line {line}", f"is not UTF-8 text (byte {raw[exc.start]:#04x})"
        ) from None


def read_csv(
    path: str | os.PathLike[str], columns: Sequence[str], max_bytes: int
) -> npt.NDArray[np.float64]:
    """The rows of a CSV file of numbers with the named ``columns``, as an (n, len(columns))
    array. One header line (not numbers) and blank lines are allowed; a row with another
    number of fields, a field that is not a number, or one that is not finite is an
    ``InvalidInputError`` naming the file and the line."""
    source = os.fspath(path)
    text = read_text(path, max_bytes, "a CSV file of numbers")
    return _csv_rows(text.splitlines(), 1, source, columns, header_allowed=True)


def read_csv_table(
    path: str | os.PathLike[str], max_bytes: int
) -> tuple[list[str], npt.NDArray[np.float64]]:
    """A CSV file of numbers whose first (non-blank) line names its columns: the names and
    the rows, checked as :func:`read_csv` checks them."""
    source = os.fspath(path)
    lines = read_text(path, max_bytes, "a CSV file of numbers").splitlines()
    first = next((i for i, line in enumerate(lines) if line.strip()), None)
    if first is None:
        raise InvalidInputError.of(source, "is empty: it needs a header line of column names")
    columns = [name.strip() for name in lines[first].split(",")]
    values = _csv_rows(lines[first + 1 :], first + 2, source, columns, header_allowed=False)
    return columns, values


def _csv_rows(
    lines: Sequence[str], first_number: int, source: str, columns: Sequence[str],
    header_allowed: bool,
) -> npt.NDArray[np.float64]:  # fmt: skip
    flat = array("d")  # 8 bytes a number: Python lists of floats would take ~5 times that
    for number, line in enumerate(lines, start=first_number):
        if not line.strip():
            continue
        fields = [field.strip() for field in line.split(",")]
        where = f"{source}, line {number}"
        try:
            values = [float(field) for field in fields]
        except ValueError:
            if header_allowed:
                header_allowed = False
                continue
            bad = next(f for f in fields if not _is_number(f))
            raise InvalidInputError.of(where, f"{bad[:40]!r} is not a number") from None
        header_allowed = False
        if len(values) != len(columns):
            raise InvalidInputError.of(
                where,
                f"has {len(values)} fields, expected {len(columns)} columns ({', '.join(columns)})",
            )
        if not all(math.isfinite(v) for v in values):
            raise InvalidInputError.of(
                where, f"must be finite (no NaN or inf), got {', '.join(fields)}"
            )
        flat.extend(values)
    return np.frombuffer(flat, dtype=np.float64).reshape(-1, len(columns)).copy()


def _is_number(field: str) -> bool:
    try:
        float(field)
    except ValueError:
        return False
    return True
