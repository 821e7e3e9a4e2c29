"""Exceptions raised by pydem-edu (all subclasses of :class:`PydemError`)."""

from __future__ import annotations


class PydemError(Exception):
    """Base of every pydem-edu error."""


class PreflightError(PydemError, ValueError):
    """The set-up would not give a meaningful simulation (checked before the first step)."""


class InputFileError(PydemError, ValueError):
    """A file given as input cannot be used: it is a directory, unreadable, or not valid TOML / JSON /
    SQLite / a checkpoint.  The message names the file (and the line, for a syntax error)."""


class UnknownNameError(PydemError, KeyError):
    """A name that is not one of the valid ones (a preset, a scenario key, a swept parameter, a metric).

    A KeyError, for the callers that catch one; unlike KeyError, ``str()`` is the message itself
    (not its repr in quotes).  The message lists the valid names.
    """

    def __str__(self) -> str:
        return str(self.args[0]) if len(self.args) == 1 else super().__str__()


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
        # picklable (keyword-only arguments): the error crosses process boundaries in sweeps; the
        # instance's __dict__ goes too, with its notes (add_note: where a run's partial records are)
        return (_rebuild_simulation_error, (self.message, self.step, self.time, self.body), self.__dict__)


def _rebuild_simulation_error(message: str, step: int, time: float, body: int | None) -> SimulationError:
    return SimulationError(message, step=step, time=time, body=body)
