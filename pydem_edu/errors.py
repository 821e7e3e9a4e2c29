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
        self.step = step
        self.time = time
        self.body = body
