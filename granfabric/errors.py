"""Exceptions raised by granfabric.

Every error derives from :class:`GranfabricError`; most are also builtin
exceptions (``ValueError``) so that generic handlers keep working.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

__all__ = [
    "ContactDataError",
    "FormatError",
    "GranfabricError",
    "InputTypeError",
    "InsufficientDataError",
    "MissingColumnError",
    "MissingFieldError",
    "NSCDConvergenceWarning",
    "NSCDError",
    "OptionError",
    "UsageError",
]


class GranfabricError(Exception):
    """Base class of every exception raised by granfabric."""


class ContactDataError(ValueError, GranfabricError):
    """Contact (or particle) arrays that are inconsistent or invalid.

    Attributes
    ----------
    field : str or None
        Name of the offending argument (``"normal"``, ``"volume"``, ...).
    index : int or None
        Index of the first offending contact, when one contact is at fault.
    """

    def __init__(self, message: str, *, field: str | None = None, index: int | None = None) -> None:
        super().__init__(message)
        self.field = field
        self.index = index


class MissingFieldError(ValueError, GranfabricError):
    """A quantity needs a field that the data does not carry.

    For example a tangential-force anisotropy asked of a contact set read from
    a file that stores only normal-force magnitudes.

    Attributes
    ----------
    field : str
        The missing field.
    needed_by : str or None
        The quantity that needed it.
    """

    def __init__(self, field: str, needed_by: str | None = None, hint: str | None = None) -> None:
        msg = f"missing field {field!r}"
        if needed_by:
            msg += f": {needed_by} needs it"
        if hint:
            msg += f" ({hint})"
        super().__init__(msg)
        self.field = field
        self.needed_by = needed_by


class InsufficientDataError(ValueError, GranfabricError):
    """The data cannot support the requested quantity.

    Raised instead of returning NaN or zero, e.g. anisotropies of an empty
    contact set, or q/p when the mean stress is zero.
    """


class FormatError(ValueError, GranfabricError):
    """A file is not what its reader expects.

    Attributes
    ----------
    path : str or None
        The file.
    line : int or None
        1-based line number, when known.
    column : str or None
        Column name, when known.
    expected : str or None
        What the reader expected to find.
    """

    def __init__(
        self,
        message: str,
        *,
        path: str | None = None,
        line: int | None = None,
        column: str | None = None,
        expected: str | None = None,
    ) -> None:
        where = []
        if path is not None:
            where.append(str(path))
        if line is not None:
            where.append(f"line {line}")
        if column is not None:
            where.append(f"column {column!r}")
        full = (", ".join(where) + ": " if where else "") + message
        if expected is not None:
            full += f" (expected {expected})"
        super().__init__(full)
        self.path = path
        self.line = line
        self.column = column
        self.expected = expected


class OptionError(ValueError, GranfabricError):
    """An argument of a public function has a value it does not accept.

    Raised for a choice outside the documented ones (``method="bogus"``), a
    number out of its range (a non-positive volume) or options that
    contradict each other.  The message names the argument, the value and
    the valid choices.

    Attributes
    ----------
    option : str or None
        Name of the argument.
    value : object
        The value given.
    choices : tuple or None
        The accepted values, when they are a finite set.
    """

    def __init__(
        self,
        message: str,
        *,
        option: str | None = None,
        value: Any = None,
        choices: Iterable[Any] | None = None,
    ) -> None:
        super().__init__(message)
        self.option = option
        self.value = value
        self.choices = None if choices is None else tuple(choices)


class InputTypeError(TypeError, GranfabricError):
    """An argument of a public function is of a type it does not take.

    For example a plain array where a :class:`~granfabric.ContactSet` or a
    :class:`~granfabric.Frame` is expected.

    Attributes
    ----------
    option : str or None
        Name of the argument.
    """

    def __init__(self, message: str, *, option: str | None = None) -> None:
        super().__init__(message)
        self.option = option


class MissingColumnError(KeyError, GranfabricError):
    """A table lacks a column that an argument names or that a quantity needs.

    A ``KeyError``, as for a missing column of a :class:`pandas.DataFrame`;
    its message is printed as given (a plain ``KeyError`` quotes it).

    Attributes
    ----------
    column : str or None
        The missing column.
    """

    def __init__(self, message: str, *, column: str | None = None) -> None:
        super().__init__(message)
        self.column = column

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class UsageError(OptionError):
    """A command-line argument that does not make sense (the command exits with code 2)."""


class NSCDError(OptionError):
    """Invalid input to the contact-dynamics solver (:mod:`granfabric.nscd`).

    An :class:`OptionError` (hence a ``ValueError``) like every bad argument.
    """


class NSCDConvergenceWarning(UserWarning):
    """Some Gauss-Seidel solves of the contact-dynamics solver stopped at the iteration cap unconverged."""


def check_choice(option: str, value: Any, choices: Iterable[Any]) -> None:
    """Raise :class:`OptionError` unless ``value`` is one of ``choices``.

    Parameters
    ----------
    option : str
        Name of the argument, for the message.
    value : object
        The value given.
    choices : iterable
        The accepted values.

    Raises
    ------
    OptionError
        When ``value`` is not among ``choices`` (or cannot be compared with
        them).  The message reads ``method must be one of 'exact', 'linear';
        got 'bogus'``.
    """
    choices = tuple(choices)
    try:
        ok = value in choices
    except TypeError:  # unhashable or incomparable value
        ok = False
    if not ok:
        listed = ", ".join(repr(c) for c in choices)
        raise OptionError(
            f"{option} must be one of {listed}; got {value!r}", option=option, value=value, choices=choices
        )
