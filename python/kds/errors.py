"""The exceptions kds raises.

Every error of the Rust core arrives as one of these classes, with the core's fields as
attributes, so a caller can catch by kind and still read the culprit::

    KdsError
    ├── InvalidParameterError (also ValueError)  .name .value .unit .reason
    ├── InvalidInputError     (also ValueError)  .what .reason
    │   ├── MemoryLimitError  (also MemoryError) .what .reason .bytes .limit
    │   └── UnknownChannelError (also KeyError)  .what .reason .channel
    ├── IntegrationError      (also RuntimeError) .t .dt .reason
    └── ConvergenceError      (also RuntimeError) .region .reason

Errors raised in Python fill the same fields, through the ``of`` constructors, and word their
messages as the core does: ``"m_s must be > 0, got -1 kg"``, ``"dt: must be finite and > 0 s"``.
"""

from __future__ import annotations

import math

from kds.parameters import PARAMETERS

__all__ = [
    "KdsError",
    "InvalidParameterError",
    "InvalidInputError",
    "MemoryLimitError",
    "UnknownChannelError",
    "IntegrationError",
    "ConvergenceError",
]


class KdsError(Exception):
    """Base class of every error raised by kds."""


class InvalidParameterError(KdsError, ValueError):
    """A vehicle parameter is unknown, missing, not finite or out of its physical range.

    Attributes
    ----------
    name : str
        The parameter (MODEL.md symbol in ASCII, e.g. ``"I_bar"``) or TOML key.
    value : float
        The offending value (NaN when the parameter is missing or not a number).
    unit : str
        The parameter's SI unit from the catalogue (``""`` for a key that is not a parameter).
    reason : str
        The rule it broke, e.g. ``"must be > 0"``.
    """

    name: str = ""
    value: float = math.nan
    unit: str = ""
    reason: str = ""

    @classmethod
    def of(cls, name: str, reason: str, value: float = math.nan) -> InvalidParameterError:
        """The error for parameter (or key) ``name``: ``"<name> <reason>, got <value> <unit>"``
        (the value part only when ``value`` is a number), the unit from the catalogue."""
        unit = PARAMETERS[name].unit if name in PARAMETERS else ""
        shown = ""
        if not math.isnan(value):
            shown = f", got {value:g}" + (f" {unit}" if unit not in ("", "1") else "")
        err = cls(f"{name} {reason}{shown}")
        err.name, err.value, err.unit, err.reason = name, float(value), unit, reason
        return err


class InvalidInputError(KdsError, ValueError):
    """A state, input signal, scenario, option or array is unusable.

    Attributes
    ----------
    what : str
        What was wrong (e.g. ``"state P_a1"``, ``"input z_gA"``).
    reason : str
        Why.
    """

    what: str = ""
    reason: str = ""

    @classmethod
    def of(cls, what: str, reason: str) -> InvalidInputError:
        """The error for ``what`` (an argument, a state, a file and line): "<what>: <reason>"."""
        err = cls(f"{what}: {reason}")
        err.what, err.reason = what, reason
        return err


class MemoryLimitError(InvalidInputError, MemoryError):
    """A request would need more memory than the limit of one request (``kds.memory_limit()``,
    4 GiB unless ``KDS_MEMORY_LIMIT`` or ``kds.set_memory_limit`` says otherwise); refused
    before anything is allocated.

    Attributes
    ----------
    what : str
        The request (e.g. ``"trajectory samples"``, ``"road points"``).
    reason : str
        The whole message, with the size it would have taken.
    bytes : float
        The estimated size in bytes (a float: it may exceed any integer).
    limit : int
        The limit in force, in bytes.
    """

    bytes: float = math.nan
    limit: int = 0


class UnknownChannelError(InvalidInputError, KeyError):
    """A channel asked of a result that does not have it: a typo, a hydraulic channel of a
    conventional vehicle, an energy channel of a run without ``energy=True``. The message says
    which, with the closest names and every available one.

    Attributes
    ----------
    what : str
        ``'channel "<name>"'``.
    reason : str
        Why, the close matches and the available channels.
    channel : str
        The name asked for.
    """

    channel: str = ""

    def __str__(self) -> str:
        # The message itself, not KeyError's repr of it.
        return Exception.__str__(self)


class IntegrationError(KdsError, RuntimeError):
    """A time integration could not go on: a step over the stability limit, NaN/Inf, an
    emptied chamber, a negative pressure or a collapsed step size.

    Attributes
    ----------
    t : float
        Simulation time (s) at which the problem appeared.
    dt : float
        Step size (s) in use then.
    reason : str
        The cause, with the relevant limit.
    """

    t: float = float("nan")
    dt: float = float("nan")
    reason: str = ""


class ConvergenceError(KdsError, RuntimeError):
    """An iterative search (a root of det(sI − Â(s)), a contour count) did not converge or
    could not be certified.

    Attributes
    ----------
    region : str
        Where in the complex plane (or which search) it failed.
    reason : str
        What did not add up.
    """

    region: str = ""
    reason: str = ""
