"""Which kernel computes the contact forces, and on how many threads: checked when a Simulation is built.

``"numpy"`` is the reference text (whole-array NumPy passes); ``"compiled"`` runs the same
arithmetic in Numba-compiled loops, which needs a compiled twin of every law of both contact
models (:func:`contact_laws.base.own_scalar_twin`) and of every wall kind's geometry;
``"auto"`` takes the compiled kernel when it can.  docs/concepts.md, "Two kernels".
"""

from __future__ import annotations

from collections.abc import Sequence

from contact_laws.base import stale_twin_reason
from contact_laws.model import ContactModel
from pydem_edu.contacts import compiled as _compiled
from pydem_edu.errors import InputError
from pydem_edu.walls import Wall

KERNELS = ("auto", "numpy", "compiled")


def choose_kernel(kernel: str, walls: Sequence[Wall], models: dict[str, ContactModel]) -> tuple[str, dict | None]:
    """(the kernel, the compiled law codes of each model or None) for the requested ``kernel``.

    ``models`` maps a parameter name ("particle_model", "wall_model") to its model; the name is
    what an error names.  ``kernel="compiled"`` with a law or wall kind that has no compiled twin
    raises InputError naming it; ``"auto"`` falls back to NumPy.
    """
    if kernel not in KERNELS:
        raise InputError(f"kernel = {kernel!r} is not one of 'auto', 'numpy', 'compiled'")
    if kernel == "numpy":
        return "numpy", None
    foreign = [w for w in walls if w.kind not in _compiled.WALL_KIND_CODES]
    if foreign:  # a wall kind of the user's own: its geometry has no compiled twin
        if kernel == "compiled":
            raise InputError(f"kernel='compiled': wall {foreign[0]!r} is of a kind without a compiled twin "
                             f"(the compiled narrow phase knows Segment and Arc); use kernel='numpy' or 'auto'")
        return "numpy", None
    codes = {}
    for name, model in models.items():
        codes[name] = _compiled.law_codes(model.normal, model.tangential)
        if codes[name] is None and kernel == "compiled":
            stale = stale_twin_reason(model.normal) or stale_twin_reason(model.tangential)
            why = stale if stale else "scalar_twin() returns None"
            raise InputError(
                f"kernel='compiled': {name} = {model!r} has a law without a compiled twin "
                f"({why}); use kernel='numpy' or 'auto'")
    if any(c is None for c in codes.values()):
        return "numpy", None
    return "compiled", codes


def check_threads(threads: int, kernel: str) -> int:
    """``threads`` if it is an integer from 1 to Numba's thread count and the kernel can use it."""
    import numba

    available = numba.config.NUMBA_NUM_THREADS
    if isinstance(threads, bool) or not isinstance(threads, int) or not 1 <= threads <= available:
        raise InputError(f"threads = {threads!r} must be an integer from 1 to {available} (NUMBA_NUM_THREADS)")
    if threads > 1 and kernel != "compiled":
        raise InputError(f"threads = {threads} needs the compiled kernel (kernel = {kernel!r} was chosen)")
    return threads
