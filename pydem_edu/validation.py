"""Parameter checks shared by the engine: each error names the parameter, the value and the range.

Every refusal is an :class:`~pydem_edu.errors.InputError` (a ValueError): the value came from the
user (a scenario field, a command-line option, an argument), so the command line prints it as one
line instead of a traceback.  :func:`require_in_range` is :mod:`contact_laws`' own (the laws use it).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from contact_laws.base import require_in_range
from pydem_edu.errors import InputError

__all__ = ["require_bool", "require_count", "require_in_range", "require_positive", "require_vector"]


def require_positive(name: str, value: float, unit: str = "") -> float:
    """``float(value)`` if finite and > 0 (in ``unit``), else InputError naming the parameter and the range."""
    return require_in_range(name, value, 0.0, np.inf, low_inclusive=False, high_inclusive=False, unit=unit)


def require_count(name: str, value: object, minimum: int = 1) -> int:
    """``value`` if it is an integer >= ``minimum`` (a number of workers, seeds, steps), else InputError naming it."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise InputError(f"{name} = {value!r} must be an integer >= {minimum}")
    return int(value)


def require_vector(name: str, value: Sequence[float] | np.ndarray, size: int = 2) -> np.ndarray:
    """A finite float vector of length ``size`` (e.g. gravity [m/s^2]), else InputError naming the parameter."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):  # not numbers (or a ragged list): the same refusal, not NumPy's message
        raise InputError(f"{name} must be {size} finite numbers, got {value!r}") from None
    if array.shape != (size,) or not np.all(np.isfinite(array)):
        raise InputError(f"{name} must be {size} finite numbers, got {value!r}")
    return array


def require_number(name: str, value: object, unit: str = "") -> float:
    """``float(value)`` if ``value`` is a real number (a Python or NumPy int or float; not a bool, not a
    string that reads as one), else InputError naming the parameter: ``duration = '0.5'`` is a slip
    of the caller, not half a second."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.integer | np.floating):
        u = f" [{unit}]" if unit else ""
        raise InputError(f"{name} = {value!r} must be a number{u}")
    return float(value)


def require_bool(name: str, value: object) -> bool:
    """``value`` if it is True or False (a NumPy bool too), else InputError naming it.

    Python reads any value as a truth value (``bool("no")`` is True, so is ``bool("False")``): a
    flag given as a string or a number would be taken silently, the wrong way round for some."""
    if isinstance(value, bool | np.bool_):
        return bool(value)
    raise InputError(f"{name} = {value!r} must be True or False")

