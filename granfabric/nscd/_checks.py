"""Checked conversions of the solver's arguments.

A bad value raises :class:`~granfabric.errors.NSCDError`, an argument of
the wrong kind :class:`~granfabric.errors.InputTypeError`.
"""

from __future__ import annotations

import dataclasses
import difflib
import operator
from collections.abc import Mapping
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputTypeError, NSCDError

__all__ = ["as_count", "as_float", "as_float_array", "check_rng", "settings_from"]


def as_float(name: str, value: object) -> float:
    """``value`` as a Python float; the error names the argument ``name``."""
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise NSCDError(f"{name}: expected a number, got {value!r}") from exc


def as_float_array(name: str, value: ArrayLike, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """``value`` as a new C-contiguous float64 array, optionally reshaped to ``shape``.

    Raises
    ------
    NSCDError
        If ``value`` is not numeric or has another number of elements than
        ``shape`` asks for; the message names the argument ``name``.
    """
    try:
        a = np.array(value, dtype=np.float64, order="C")
    except (TypeError, ValueError) as exc:
        raise NSCDError(f"{name}: expected numbers, got {value!r}") from exc
    if shape is not None:
        if a.size != int(np.prod(shape)):
            raise NSCDError(f"{name}: expected shape {shape}, got {a.shape}")
        a = a.reshape(shape)
    return a


def check_rng(rng: object, name: str = "rng") -> np.random.Generator:
    """``rng``, or ``np.random.default_rng(0)`` when it is None.

    Raises
    ------
    InputTypeError
        Unless ``rng`` is None or a :class:`numpy.random.Generator`.
    """
    if rng is None:
        return np.random.default_rng(0)
    if not isinstance(rng, np.random.Generator):
        raise InputTypeError(
            f"{name} must be a numpy.random.Generator (e.g. np.random.default_rng(seed)), got {type(rng).__name__}",
            option=name,
        )
    return rng


def as_count(name: str, value: object, minimum: int = 0) -> int:
    """``value`` as an int of at least ``minimum`` (integers only, not floats)."""
    try:
        n = operator.index(value)  # type: ignore[arg-type]
    except TypeError as exc:
        raise NSCDError(f"{name} must be an integer, got {value!r}") from exc
    if n < minimum:
        raise NSCDError(f"{name} must be >= {minimum}, got {n}")
    return n


S = TypeVar("S")


def settings_from(cls: type[S], settings: S | None, overrides: Mapping[str, Any], caller: str) -> S:
    """The settings record of ``caller``: ``settings`` (or the defaults) with ``overrides`` replaced.

    Raises
    ------
    InputTypeError
        If ``settings`` is not a ``cls``, or an override is not one of its fields
        (the message suggests the closest field name and lists them all).
    """
    if settings is not None and not isinstance(settings, cls):
        raise InputTypeError(
            f"{caller}: settings must be a {cls.__name__}, got {type(settings).__name__}", option="settings"
        )
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    unknown = [k for k in overrides if k not in names]
    if unknown:
        close = difflib.get_close_matches(unknown[0], names, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise InputTypeError(
            f"{caller}() got an unexpected keyword argument {unknown[0]!r}{hint} "
            f"(the settings of {caller} are the fields of {cls.__name__}: {', '.join(names)})",
            option=unknown[0],
        )
    if settings is None:
        return cls(**overrides)
    return dataclasses.replace(settings, **overrides)  # type: ignore[type-var]
