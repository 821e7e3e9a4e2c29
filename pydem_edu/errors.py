"""Exceptions raised by pydem-edu (all subclasses of :class:`PydemError`)."""

from __future__ import annotations


class PydemError(Exception):
    """Base of every pydem-edu error."""


class PreflightError(PydemError, ValueError):
    """The set-up would not give a meaningful simulation (checked before the first step)."""


class SimulationError(PydemError, RuntimeError):
    """A run stopped because the state became non-physical (non-finite, excessive overlap)."""

    def __init__(self, message: str, *, step: int, time: float, body: int | None = None) -> None:
        where = f"step {step}, t = {time:.6g} s" + (f", body {body}" if body is not None else "")
        super().__init__(f"{message} (at {where})")
        self.message = message
        self.step = step
        self.time = time
        self.body = body

    def __reduce__(self):
        # picklable (keyword-only arguments): the error crosses process boundaries in sweeps
        return (_rebuild_simulation_error, (self.message, self.step, self.time, self.body))


def _rebuild_simulation_error(message: str, step: int, time: float, body: int | None) -> SimulationError:
    return SimulationError(message, step=step, time=time, body=body)
