"""Checked conversions of the solver's arguments; every failure is an :class:`~granfabric.errors.NSCDError`."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..errors import NSCDError

__all__ = ["as_float", "as_float_array"]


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
