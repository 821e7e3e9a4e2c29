"""Parameter checks shared by the engine: each error names the parameter, the value and the range.

Every refusal is an :class:`~pydem_edu.errors.InputError` (a ValueError): the value came from the
user (a scenario field, a command-line option, an argument), so the command line prints it as one
line instead of a traceback.  :func:`require_in_range` is :mod:`contact_laws`' own (the laws use it).

:func:`require_memory` refuses, before anything is allocated, a run larger than the machine: its
estimate is :data:`ENGINE_BYTES` plus :data:`BYTES_PER_DISC` for every disc.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from contact_laws.base import require_in_range
from pydem_edu.errors import InputError

__all__ = ["available_memory", "estimated_run_bytes", "require_bool", "require_count", "require_in_range",
           "require_memory", "require_positive", "require_vector"]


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


#: Memory [bytes] a run takes per disc of its particles (a clump or cluster of two discs counts
#: two), packing included.  Measured as the peak RSS (``resource.getrusage(...).ru_maxrss``) of a
#: fresh process running ``redf_pack`` into a square at porosity 0.24, dispersity 0.3: type A
#: discs, 4000 -> 248 MiB and 30 000 -> 290 MiB (1.7 kB a disc); type C pairs, 500 -> 239 MiB and
#: 4000 -> 250 MiB (3.3 kB a particle, 1.6 kB a disc); the run after packing, 29 MiB from N = 900
#: to 14 400 discs (2.25 kB a disc, docs/performance.md).  Rounded up to 4 KiB, about twice the
#: largest: a step's temporaries and the recorders' copies come on top.
BYTES_PER_DISC = 4 * 1024

#: Memory [bytes] of the engine before any particle: Python, NumPy, Numba and LLVM with the
#: compiled kernels loaded (measured: 206 MiB after the imports, 240 MiB once the kernels ran)
ENGINE_BYTES = 256 * 2**20


def estimated_run_bytes(particles: float, discs_per_particle: int) -> float:
    """The memory [bytes] a packing and run of ``particles`` particles of ``discs_per_particle``
    discs each will take (:data:`ENGINE_BYTES` + :data:`BYTES_PER_DISC` a disc); inf for inf particles."""
    return ENGINE_BYTES + float(particles) * discs_per_particle * BYTES_PER_DISC


def available_memory(meminfo: str | Path = "/proc/meminfo") -> tuple[int, str] | None:
    """(bytes, where the figure comes from) of the memory a new run can have: ``MemAvailable`` of
    ``meminfo`` (Linux: the free memory and what the kernel can reclaim without swapping), else
    the machine's physical memory (``os.sysconf``: other systems), else None (not known)."""
    try:
        with open(meminfo, encoding="ascii") as lines:
            for line in lines:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024, "MemAvailable in /proc/meminfo"  # the file's unit: kB
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"), "physical memory (os.sysconf)"
    except (AttributeError, ValueError, OSError):  # no sysconf (Windows), or not these names
        return None


def _size(nbytes: float) -> str:
    """``nbytes`` (finite) in binary units, "13.4 TiB"."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if nbytes < 1024.0 or unit == "PiB":
            return f"{nbytes:.3g} {unit}"
        nbytes /= 1024.0
    raise AssertionError("unreachable")


def require_memory(parameters: str, particles: float, discs_per_particle: int) -> None:
    """Refuse, before anything is allocated, a run of ``particles`` particles (a float: an estimate,
    possibly inf) that would need more memory than the machine has available; ``parameters``
    names the values that set the count (``"particle_scale = 0.001"``).  Where the machine's memory
    cannot be read, only a count too large for a float is refused."""
    needed = estimated_run_bytes(particles, discs_per_particle)
    machine = available_memory()
    if math.isfinite(needed) and (machine is None or needed <= machine[0]):
        return
    has = f"; this machine has {_size(machine[0])} ({machine[1]})" if machine is not None else ""
    need = f"about {_size(needed)} of memory" if math.isfinite(needed) else "more memory than a float can count"
    discs = f"{discs_per_particle} disc{'s' * (discs_per_particle != 1)} each"
    raise InputError(f"{parameters}: about {particles:.4g} particles ({discs}) would need {need} ({BYTES_PER_DISC} "
                     f"bytes a disc, measured){has}.  Use fewer or larger particles")
