"""The memory limit of one request.

Every call that allocates in proportion to what it is asked for — the samples of a trajectory,
the points of a road, a landscape's grid, the seeds of a Monte Carlo — estimates the bytes first
and refuses a request above the limit with a :class:`kds.errors.MemoryLimitError` (a
``ValueError`` and a ``MemoryError``) that says how big it would have been, instead of letting
the allocation abort the process. The limit is 4 GiB per request unless the environment variable
``KDS_MEMORY_LIMIT`` (bytes, or with a suffix K, M, G, T for powers of 1024: ``16G``) or
:func:`set_memory_limit` says otherwise.

>>> import kds
>>> kds.set_memory_limit("16G"); kds.memory_limit()
17179869184
>>> kds.set_memory_limit(None)   # back to KDS_MEMORY_LIMIT or the default
"""

from __future__ import annotations

from kds import _core

__all__ = ["DEFAULT_MEMORY_LIMIT", "memory_limit", "set_memory_limit"]

DEFAULT_MEMORY_LIMIT: int = _core.DEFAULT_MEMORY_LIMIT


def memory_limit() -> int:
    """The memory limit of one request, in bytes."""
    return _core.memory_limit()


def set_memory_limit(limit: int | str | None) -> None:
    """Set the memory limit of one request (for this process): bytes as an int, a string such
    as ``"512M"`` or ``"16G"``, or None to return to ``KDS_MEMORY_LIMIT`` or the default."""
    _core.set_memory_limit(limit)
