"""Exceptions raised by pydem-edu (all subclasses of :class:`PydemError`).

Which is which::

    PydemError
    +-- InputError (a ValueError)       a parameter, an option or a file's value is not allowed
    |   +-- InputFileError              a file given as input cannot be used at all
    |   +-- PreflightError              the parameters together would not give a meaningful run
    +-- UnknownNameError (a KeyError)   a name that is not one of the valid ones
    +-- SimulationError (RuntimeError)  a run that became non-physical
    +-- OutputError (OSError)           a run's results could not be written (a full disk)

    PydemWarning (a UserWarning)        the run goes on, but a result may be wrong
    +-- AccuracyWarning                 a time step allowed, but with few steps per contact
        +-- EnergyCreatedWarning        a dissipation term of the energy ledger decreased

The first three and UnknownNameError are the user's to fix (the command line prints them as one
line); a SimulationError is a run that failed, an OutputError one whose files could not all be
written (one line too, saying which files were kept).  A plain ValueError, KeyError or TypeError raised
inside pydem-edu is none of these: it is a bug, and the command line shows its traceback.
"""

from __future__ import annotations


class PydemError(Exception):
    """Base of every pydem-edu error."""


class InputError(PydemError, ValueError):
    """A parameter or argument outside its allowed range or choices; the message names it, its value
    and what is allowed (``phi_m = 95.0 deg is outside the allowed range [0, 90) deg``).

    A ValueError, so code that catches ValueError (and ``pytest.raises(ValueError)``) keeps working;
    unlike a bare ValueError it says that the *input* is wrong, not the code.
    """


class InputFileError(InputError):
    """A file given as input cannot be used: it is a directory, unreadable, not valid TOML / JSON /
    SQLite / a checkpoint, or holds nothing the command can use (a sweep index with no run).  The
    message names the file (and the line, for a syntax error)."""


class PreflightError(InputError):
    """The set-up would not give a meaningful simulation (checked before the first step): each value
    may be in its range, but together they are not (a time step above the stability limit, a
    stiffness too low for the grains' weight).  The message names the values and the limit."""


class UnknownNameError(PydemError, KeyError):
    """A name that is not one of the valid ones (a preset, a scenario key, a swept parameter, a metric).

    A KeyError, for the callers that catch one; unlike KeyError, ``str()`` is the message itself
    (not its repr in quotes).  The message lists the valid names.
    """

    def __str__(self) -> str:
        return str(self.args[0]) if len(self.args) == 1 else super().__str__()


class OutputError(PydemError, OSError):
    """A file of a run's results could not be written (no space left, a quota, a read-only or vanished
    folder).  The message names the file, the reason and which files of the run were kept; no
    half-written or temporary file is left behind (every output is written to a temporary name and
    renamed)."""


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


class PydemWarning(UserWarning):
    """Base of every pydem-edu warning: the run goes on, but a result may be wrong.

    ``warnings.simplefilter("error", PydemWarning)`` turns them into exceptions (a test, a sweep that
    must not go on); ``"ignore"`` silences them.
    """


class AccuracyWarning(PydemWarning):
    """The set-up is allowed but coarse: fewer time steps per contact than an accurate impact needs
    (:func:`pydem_edu.timestep.check_accuracy`).  The message names the steps and the dt that gives enough."""


class EnergyCreatedWarning(AccuracyWarning):
    """A dissipation term of the energy ledger decreased by more than its tolerance during a run: energy
    was created, by the time integration (too few steps per contact) or by a law that is not passive.
    The message names the term, the amount [J], the step and time and the steps per contact
    (:class:`pydem_edu.energy.DissipationWatch`; ``Simulation(on_energy_created=...)``)."""


def _rebuild_simulation_error(message: str, step: int, time: float, body: int | None) -> SimulationError:
    return SimulationError(message, step=step, time=time, body=body)
