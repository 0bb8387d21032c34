"""The one progress bar of kds: tqdm on a terminal, silent elsewhere.

Every long computation (the Monte-Carlo ride, speed sweeps, ``kds reproduce`` sections,
studies) takes ``progress: bool = True`` and makes its bar here. ``progress=True`` shows the
bar only when its stream (standard error) is a terminal — a log file, a pipe, a notebook
cell captured by a test stay clean — and ``progress=False`` never shows it.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, TypeVar

import numpy as np
from tqdm import tqdm

from kds.errors import InvalidInputError

__all__ = ["bar", "check_progress"]

_T = TypeVar("_T")


def check_progress(progress: object) -> bool:
    """``progress`` as a bool; anything but True or False is refused (naming the argument)."""
    if not isinstance(progress, (bool, np.bool_)):
        raise InvalidInputError.of("progress", f"must be True or False, got {progress!r}")
    return bool(progress)


def bar(
    iterable: Iterable[_T] | None = None,
    *,
    progress: bool = True,
    desc: str,
    unit: str = "it",
    total: float | None = None,
    leave: bool = True,
    **options: Any,
) -> tqdm[Any]:
    """A tqdm bar, shown when ``progress`` and standard error is a terminal.

    Parameters
    ----------
    iterable : iterable, optional
        What to iterate (or None, and :meth:`tqdm.update` by hand with ``total``).
    progress : bool
        False: never shown. True: shown on a terminal only (tqdm's ``disable=None``).
    desc, unit, total, leave, **options
        As :class:`tqdm.tqdm`. A bar nested in another should pass ``leave=False``.

    Examples
    --------
    >>> from kds._progress import bar
    >>> sum(bar(range(3), desc="demo"))   # not a terminal here: no bar, same values
    3
    """
    disable = None if check_progress(progress) else True
    shown: tqdm[Any] = tqdm(
        iterable, desc=desc, unit=unit, total=total, leave=leave, disable=disable, **options
    )
    return shown
