"""Ctrl-C (SIGINT) and SIGTERM, the two ways a run is asked to stop, as one exception at a safe point.

A person stops a run with Ctrl-C; a batch scheduler (Slurm, PBS, a cloud's preemption) with SIGTERM,
a grace period, then SIGKILL.  Both should end a run the same way: its checkpoint written, then the
process gone with the signal's exit status (130 for SIGINT, 143 for SIGTERM, 128 + the number).

* :class:`RunInterrupted` is the exception both become.  It is a ``KeyboardInterrupt``, so code that
  already stops on Ctrl-C stops on SIGTERM too; ``signal_number`` says which signal it was.
* :class:`DeferredInterrupts` (used by the run driver) only *remembers* the signal while a run is
  stepping, and the driver raises :class:`RunInterrupted` itself where the simulation is whole
  (:mod:`pydem_edu.runs.driver`).
* :func:`sigterm_raises` (used by the command line for its whole life) turns SIGTERM, outside a
  run's stepping, into :class:`RunInterrupted` raised at once, as Python already does for SIGINT:
  ``finally`` blocks run and temporary files are removed, where the default action would end the
  process on the spot.

Handlers are installed only in the main thread (the one Python delivers signals to) and only over
the default ones: a process that ignores a signal, or handles it its own way, keeps doing so.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType

#: the signals a run stops on, with the handlers Python starts with (SIGINT raises KeyboardInterrupt)
STOP_SIGNALS = {signal.SIGINT: signal.default_int_handler, signal.SIGTERM: signal.SIG_DFL}


class RunInterrupted(KeyboardInterrupt):
    """A run stopped by a signal (``signal_number``: SIGINT for Ctrl-C, SIGTERM from a scheduler)."""

    def __init__(self, signal_number: int = signal.SIGINT) -> None:
        super().__init__(signal.Signals(signal_number).name)
        self.signal_number = int(signal_number)

    @property
    def exit_status(self) -> int:
        """The shell's convention for a process ended by a signal: 128 + its number."""
        return 128 + self.signal_number


def exit_status(interrupt: KeyboardInterrupt) -> int:
    """130 for a plain KeyboardInterrupt (Ctrl-C), 128 + the signal's number for a :class:`RunInterrupted`."""
    return interrupt.exit_status if isinstance(interrupt, RunInterrupted) else 128 + signal.SIGINT


def _can_install(signal_number: int) -> bool:
    return (threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal_number) is STOP_SIGNALS[signal_number])


class DeferredInterrupts:
    """SIGINT and SIGTERM remembered instead of acted on at once, while the ``with`` block runs.

    Python raises KeyboardInterrupt wherever the main thread is when SIGINT arrives: most often
    just as a call of the compiled steps returns, which has advanced the bodies in place while the
    clock, the step count, the contact history and the energy ledger are still to be updated.  A
    checkpoint of that simulation would resume from a state no run passes through (and SIGTERM's
    default action would end the process with nothing saved).  Here either signal only sets
    ``signal_number``; the loop asks :meth:`stop_requested` every ``check_every`` steps (the
    ``until`` of ``Simulation.run``) and after each sample, and raises :class:`RunInterrupted`
    there (:meth:`raise_if_requested`).
    """

    def __init__(self) -> None:
        self.signal_number: int | None = None
        self._previous: dict[int, object] = {}

    @property
    def requested(self) -> bool:
        return self.signal_number is not None

    def __enter__(self) -> DeferredInterrupts:
        for signal_number in STOP_SIGNALS:
            if _can_install(signal_number) or signal.getsignal(signal_number) is _raise_at_once:
                self._previous[signal_number] = signal.signal(signal_number, self._remember)
        return self

    def __exit__(self, *exception: object) -> None:
        for signal_number, previous in self._previous.items():
            signal.signal(signal_number, previous)
        self._previous.clear()

    def _remember(self, signal_number: int, frame: FrameType | None) -> None:
        if self.signal_number is None:  # the first one decides the exit status
            self.signal_number = signal_number

    def stop_requested(self, sim: object = None) -> bool:
        """True once a stop signal arrived (for ``Simulation.run(until=...)``)."""
        return self.requested

    def raise_if_requested(self) -> None:
        if self.signal_number is not None:
            raise RunInterrupted(self.signal_number)


def _raise_at_once(signal_number: int, frame: FrameType | None) -> None:
    raise RunInterrupted(signal_number)


@contextlib.contextmanager
def sigterm_raises() -> Iterator[None]:
    """While the ``with`` block runs, SIGTERM raises :class:`RunInterrupted` (as SIGINT raises
    KeyboardInterrupt), unless the process ignores or handles SIGTERM its own way."""
    installed = _can_install(signal.SIGTERM)
    previous = signal.signal(signal.SIGTERM, _raise_at_once) if installed else None
    try:
        yield
    finally:
        if installed:
            signal.signal(signal.SIGTERM, previous)
