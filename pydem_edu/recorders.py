"""Recorders: observers that sample quantities every k steps (like OpenMM's reporters)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from pydem_edu.errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    from pydem_edu.simulation import Simulation


class Recorder:
    """Calls each ``quantity(sim)`` every ``every`` steps and keeps the values.

    Example::

        rec = Recorder(every=100, time=lambda s: s.time,
                       kinetic=lambda s: s.energy.kinetic,
                       front=lambda s: s.bodies.position[:, 0].max())
        sim = Simulation(..., recorders=[rec]);  sim.run(duration=1.0)
        rec.as_arrays()["front"]

    ``time`` and ``step`` are always recorded.  Values may be numbers or arrays (copied).
    """

    def __init__(self, every: int = 1, **quantities: Callable[[Simulation], Any]) -> None:
        if int(every) < 1:
            raise InputError(f"every = {every!r} must be an integer >= 1 (steps between samples)")
        self.every = int(every)
        self.quantities = {"time": lambda s: s.time, "step": lambda s: s.step_count, **quantities}
        self.data: dict[str, list[Any]] = {name: [] for name in self.quantities}

    def __call__(self, sim: Simulation) -> None:
        for name, quantity in self.quantities.items():
            value = quantity(sim)
            self.data[name].append(np.array(value, copy=True) if isinstance(value, np.ndarray) else value)

    def __len__(self) -> int:
        return len(self.data["time"])

    def as_arrays(self) -> dict[str, np.ndarray]:
        """Each quantity as an array stacked over the samples."""
        return {name: np.asarray(values) for name, values in self.data.items()}


class EnergyRecorder(Recorder):
    """Samples every term of the energy ledger (see :mod:`pydem_edu.energy`) every k steps."""

    def __init__(self, every: int = 1) -> None:
        from pydem_edu.energy import DISSIPATED, STORED

        terms = {k: (lambda s, k=k: getattr(s.energy, k)) for k in STORED + DISSIPATED}
        terms["residual"] = lambda s: s.energy.residual
        super().__init__(every, **terms)
