"""Which kernel computes the contact forces, and on how many threads: checked when a Simulation is built.

``"numpy"`` is the reference text (whole-array NumPy passes); ``"compiled"`` runs the same
arithmetic in Numba-compiled loops, which needs the one-contact function of every law of both
contact models (:meth:`contact_laws.base.NormalLaw.scalar_twin`, of the law's own class:
:func:`contact_laws.base.own_scalar_twin`) and a compiled geometry for every wall kind; any law
that has one, built-in or the user's, runs in the same loop (:mod:`pydem_edu.compiled.kernel_cache`).
``"auto"`` takes the compiled kernel when it can.  docs/concepts.md, "Two kernels".
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence

from contact_laws.model import ContactModel
from pydem_edu.compiled import geometry, kernel_cache
from pydem_edu.errors import InputError
from pydem_edu.walls import Wall

KERNELS = ("auto", "numpy", "compiled")


def choose_kernel(kernel: str, walls: Sequence[Wall], models: dict[str, ContactModel]) -> str:
    """The kernel that runs for the requested ``kernel``: "numpy" or "compiled".

    ``models`` maps a parameter name ("particle_model", "wall_model") to its model; the name is
    what an error names.  ``kernel="compiled"`` with a law or wall kind that has no compiled twin
    raises InputError naming it; ``"auto"`` falls back to NumPy.  A law whose one-contact function
    cannot be compiled into a kernel (not at the top level of a module, or with the wrong number of
    arguments) is refused with either choice: it is a mistake in the law, not a missing feature.
    """
    if kernel not in KERNELS:
        raise InputError(f"kernel = {kernel!r} is not one of 'auto', 'numpy', 'compiled'")
    if kernel == "numpy":
        return "numpy"
    foreign = [w for w in walls if w.kind not in geometry.WALL_KIND_CODES]
    if foreign:  # a wall kind of the user's own: its geometry has no compiled twin
        if kernel == "compiled":
            raise InputError(f"kernel='compiled': wall {foreign[0]!r} is of a kind without a compiled twin "
                             f"(the compiled narrow phase knows Segment and Arc); use kernel='numpy' or 'auto'")
        return "numpy"
    for name, model in models.items():
        if kernel_cache.model_functions(model) is None:
            if kernel == "compiled":
                raise InputError(
                    f"kernel='compiled': {name} = {model!r} has a law without a compiled twin "
                    f"({kernel_cache.missing_twin_reason(model)}); use kernel='numpy' or 'auto'")
            return "numpy"
    return "compiled"


def check_threads(threads: int, kernel: str) -> int:
    """``threads`` if it is an integer from 1 to Numba's thread count and the kernel can use it."""
    import numba

    available = numba.config.NUMBA_NUM_THREADS
    if isinstance(threads, bool) or not isinstance(threads, int) or not 1 <= threads <= available:
        raise InputError(f"threads = {threads!r} must be an integer from 1 to {available} (NUMBA_NUM_THREADS)")
    if threads > 1 and kernel != "compiled":
        raise InputError(f"threads = {threads} needs the compiled kernel (kernel = {kernel!r} was chosen)")
    limit = os.environ.get("OMP_NUM_THREADS", "")
    if threads > 1 and limit.isdigit() and int(limit) < threads and numba.config.THREADING_LAYER in ("default", "omp"):
        warnings.warn(f"threads = {threads}, but OMP_NUM_THREADS={limit} holds Numba's OpenMP threading layer to "
                      f"{limit} thread(s): the run takes the same steps, no faster.  Unset OMP_NUM_THREADS or set it "
                      f"to {threads} (or choose NUMBA_THREADING_LAYER=workqueue)", stacklevel=3)
    return threads


def use_threads(threads: int) -> None:
    """Give Numba's parallel loops ``threads`` threads (before a parallel kernel's call: a process may run
    simulations of several thread counts)."""
    if threads > 1:
        import numba

        numba.set_num_threads(threads)
