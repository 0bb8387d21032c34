"""The exceptions kds raises.

Every error of the Rust core arrives as one of these classes, with the core's fields as
attributes, so a caller can catch by kind and still read the culprit::

    KdsError
    ├── InvalidParameterError (also ValueError)  .name .value .reason
    ├── InvalidInputError     (also ValueError)  .what .reason
    ├── IntegrationError      (also RuntimeError) .t .dt .reason
    └── ConvergenceError      (also RuntimeError) .region .reason
"""

from __future__ import annotations

__all__ = [
    "KdsError",
    "InvalidParameterError",
    "InvalidInputError",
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
    reason : str
        The rule it broke, e.g. ``"must be > 0"``.
    """

    name: str = ""
    value: float = float("nan")
    reason: str = ""

    @classmethod
    def of(cls, name: str, message: str, value: float = float("nan")) -> InvalidParameterError:
        """An error about parameter (or key) ``name`` with the full ``message``."""
        err = cls(message)
        err.name, err.value, err.reason = name, value, message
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
