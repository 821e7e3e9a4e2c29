"""Parameter checks shared by the engine: each error names the parameter, the value and the range."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from contact_laws.base import require_in_range

__all__ = ["require_count", "require_in_range", "require_positive", "require_vector"]


def require_positive(name: str, value: float, unit: str = "") -> float:
    """``float(value)`` if finite and > 0, else ValueError naming the parameter and the range."""
    return require_in_range(name, value, 0.0, np.inf, low_inclusive=False, high_inclusive=False, unit=unit)


def require_count(name: str, value: object, minimum: int = 1) -> int:
    """``value`` if it is an integer >= ``minimum`` (a number of workers, seeds, steps), else ValueError naming it."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise ValueError(f"{name} = {value!r} must be an integer >= {minimum}")
    return int(value)


def require_vector(name: str, value: Sequence[float] | np.ndarray, size: int = 2) -> np.ndarray:
    """A finite float vector of length ``size``, else ValueError naming the parameter."""
    array = np.asarray(value, dtype=float)
    if array.shape != (size,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be {size} finite numbers, got {value!r}")
    return array
