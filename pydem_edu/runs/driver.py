"""One driver for every kind's run after release: samples through observers, stops by rules, and
survives Ctrl-C.

A kind's run (an avalanche, a chute, a heap) is prepared by its own code (pack, settle, open the
gate), then handed here as a :class:`SampledRun`: the simulation, the steps between samples and
the longest it may run.  :func:`drive` then advances it sample by sample, like OpenMM's reporters
or HOOMD's writers::

    run = SampledRun(sim, sample_steps=round(0.1 / sim.dt), max_duration=150.0)
    observers = [TimeSeries(avalanche_row), Frames(interval=1.0), Once(15.0, flow_snapshot)]
    drive(run, observers, stop_rules=[AtRest(DepositAtRest(...))], checkpoint=Checkpoint(path, ...))

At each sample (the first at release, then every ``sample_steps`` steps, scheduled by step number)
each observer is called in order with the run, then each stop rule; the first rule that returns a
reason ends the run, and ``max_duration`` after release ends it otherwise.  Observers keep what
they record in themselves or in ``run.series`` / ``run.frames``; they are plain objects of
module-level classes, so a checkpoint can pickle them with the simulation.

Ctrl-C (SIGINT) is deferred (:class:`DeferredCtrlC`): the run stops where the simulation is whole,
at ``Simulation.run``'s next check (every 100 steps) or after the sample being taken, and the
:class:`Checkpoint` is written (the run, its observers and rules, and whatever the kind adds).
:func:`load_checkpoint` reads it back; because samples are scheduled by step number, the resumed run takes
the same samples at the same steps as an uninterrupted one, and writes the same files bit for bit.
"""

from __future__ import annotations

import os
import pickle
import signal
import threading
import time as wallclock
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Protocol

from pydem_edu.errors import InputError, InputFileError, SimulationError
from pydem_edu.progress import ProgressBar
from pydem_edu.runs.outputs import log_line, new_frames, take_frame
from pydem_edu.runs.rest import DepositAtRest
from pydem_edu.simulation import Simulation

#: what a checkpoint file holds, besides the kind's own entries
CHECKPOINT_KEYS = ("run", "observers", "stop_rules", "scenario", "layout")

#: the layout of the objects a checkpoint pickles (the Simulation's stages and their attributes); a
#: checkpoint of another layout is refused by name, instead of failing in the middle of the resumed
#: run.  2: the Simulation composed of the stages of ``pydem_edu/stages/`` (2026-12-22).
CHECKPOINT_LAYOUT = 2


@dataclass
class SampledRun:
    """A run after release (all SI; times since release).

    ``next_sample_step`` is the ``sim.step_count`` at which the next sample is due: kept in steps
    (not recomputed from the time, nor taken as "one interval after wherever the simulation is"),
    so that a run resumed from a checkpoint finishes the interrupted interval and samples where
    an uninterrupted run does.  The first sample is due at release.
    """

    sim: Simulation
    sample_steps: int
    max_duration: float
    release_time: float = field(default=float("nan"))
    next_sample_step: int = -1
    series: dict[str, list[float]] = field(default_factory=dict)
    frames: dict[str, list] = field(default_factory=new_frames)
    stop_reason: str = ""
    wall_run: float = 0.0

    def __post_init__(self) -> None:
        if int(self.sample_steps) < 1:
            raise InputError(f"sample_steps = {self.sample_steps!r} must be an integer >= 1")
        if self.release_time != self.release_time:  # NaN: released now
            self.release_time = self.sim.time
        if self.next_sample_step < 0:
            self.next_sample_step = self.sim.step_count

    @property
    def time(self) -> float:
        """Time since release [s]."""
        return self.sim.time - self.release_time

    def steps_since_release(self) -> int:
        return round(self.time / self.sim.dt)


class Observer(Protocol):
    """Called at each sample with the run."""

    def __call__(self, run: SampledRun) -> None: ...


class StopRule(Protocol):
    """Called at each sample, after the observers: a reason to stop (str), or None to go on."""

    def __call__(self, run: SampledRun) -> str | None: ...


class TimeSeries:
    """Appends ``row(run)`` (a dict of numbers) to ``run.series`` at every sample."""

    def __init__(self, row: Callable[[SampledRun], dict[str, float]]) -> None:
        self.row = row

    def __call__(self, run: SampledRun) -> None:
        for key, value in self.row(run).items():
            run.series.setdefault(key, []).append(float(value))


class Frames:
    """A frame (:func:`~pydem_edu.runs.outputs.take_frame`) every ``interval`` seconds: at the sample
    nearest each frame's time, the first at release."""

    def __init__(self, interval: float) -> None:
        self.interval = float(interval)
        self.next_frame = 0.0

    def __call__(self, run: SampledRun) -> None:
        if run.time >= self.next_frame - 0.5 * run.sample_steps * run.sim.dt:
            take_frame(run.frames, run.sim, run.release_time)
            self.next_frame += self.interval

    def finish(self, run: SampledRun) -> None:
        """A last frame at the end, if the last sample was not one."""
        if run.frames["time"][-1] < run.time - 1e-9:
            take_frame(run.frames, run.sim, run.release_time)


class Once:
    """``action(run)`` once, at the first sample at or after ``time`` s after release (or at the end,
    through :meth:`finish`, if the run stops before)."""

    def __init__(self, time: float, action: Callable[[SampledRun], None]) -> None:
        self.time = float(time)
        self.action = action
        self.done = False

    def __call__(self, run: SampledRun) -> None:
        if not self.done and run.time >= self.time:
            self.action(run)
            self.done = True

    def finish(self, run: SampledRun) -> None:
        if not self.done:
            self.action(run)
            self.done = True


class AtRest:
    """Stops with "at rest" once ``rule(run.series)`` holds (a :class:`~pydem_edu.runs.rest.DepositAtRest`)."""

    def __init__(self, rule: DepositAtRest) -> None:
        self.rule = rule

    def __call__(self, run: SampledRun) -> str | None:
        return "at rest" if self.rule(run.series) else None


class DeferredCtrlC:
    """Ctrl-C (SIGINT) remembered instead of raised at once, while the ``with`` block runs.

    Python raises KeyboardInterrupt wherever the main thread is when the signal arrives: most
    often just as a call of the compiled steps returns, which has advanced the bodies in place
    while the clock, the step count, the contact history and the energy ledger are still to be
    updated.  A checkpoint of that simulation would resume from a state no run passes through.
    Here Ctrl-C only sets ``requested``; the loop asks it every ``check_every`` steps
    (:meth:`stop_requested`, the ``until`` of ``Simulation.run``) and after each sample, and
    raises KeyboardInterrupt itself there.

    The handler is installed only in the main thread (the one Python delivers signals to) and
    only over Python's default one: a process that ignores SIGINT, or handles it its own way,
    keeps doing so.
    """

    def __init__(self) -> None:
        self.requested = False
        self._previous_handler = None

    def __enter__(self) -> DeferredCtrlC:
        if (threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGINT) is signal.default_int_handler):
            self._previous_handler = signal.signal(signal.SIGINT, self._remember)
        return self

    def __exit__(self, *exception: object) -> None:
        if self._previous_handler is not None:
            signal.signal(signal.SIGINT, self._previous_handler)
            self._previous_handler = None

    def _remember(self, signal_number: int, frame: FrameType | None) -> None:
        self.requested = True

    def stop_requested(self, sim: Simulation) -> bool:
        """True once Ctrl-C was pressed (for ``Simulation.run(until=...)``)."""
        return self.requested


@dataclass
class Checkpoint:
    """Where Ctrl-C saves a run, the ``scenario`` it runs (a resumed run must ask for the same), what
    else to save with it (``extra``: the kind's prepared state, any picklable values), and the
    command that resumes it (for the message)."""

    path: Path
    scenario: object
    extra: dict = field(default_factory=dict)
    resume_command: str = ""

    def save(self, run: SampledRun, observers: Sequence[Observer], stop_rules: Sequence[StopRule]) -> None:
        temporary = Path(f"{self.path}.tmp")
        with open(temporary, "wb") as handle:
            pickle.dump({"run": run, "observers": list(observers), "stop_rules": list(stop_rules),
                         "scenario": self.scenario, "layout": CHECKPOINT_LAYOUT, **self.extra}, handle)
        os.replace(temporary, self.path)


def drive(run: SampledRun, observers: Sequence[Observer], stop_rules: Sequence[StopRule] = (), *,
          progress: bool = True, checkpoint: Checkpoint | None = None) -> None:
    """Advance ``run`` sample by sample until a stop rule or ``max_duration`` ends it (module docstring).

    On Ctrl-C the checkpoint (if any) is written and KeyboardInterrupt raised again; on a
    SimulationError the progress bar is closed and the error raised again (the run keeps what it
    recorded, for the kind to write).  At the end, each observer's ``finish(run)`` is called if it
    has one.
    """
    sim = run.sim
    total_steps = round(run.max_duration / sim.dt)
    bar = ProgressBar(sim, total_steps) if progress else None
    started = wallclock.perf_counter()
    try:
        with DeferredCtrlC() as ctrl_c:
            while not run.stop_reason:  # a checkpoint taken at the last sample has it already
                # resumed: the rest of the interrupted interval (none if its sample is still to be taken)
                steps_to_sample = run.next_sample_step - sim.step_count
                if steps_to_sample > 0:
                    sim.run(steps=steps_to_sample, until=ctrl_c.stop_requested)
                if sim.step_count == run.next_sample_step:  # not stopped short by Ctrl-C
                    _take_sample(run, observers, stop_rules)
                    if bar is not None:
                        bar.update(run.steps_since_release(), run.wall_run + wallclock.perf_counter() - started)
                if ctrl_c.requested:
                    raise KeyboardInterrupt
    except KeyboardInterrupt:
        run.wall_run += wallclock.perf_counter() - started
        if checkpoint is not None:
            checkpoint.save(run, observers, stop_rules)
            log_line(f"\ninterrupted at t = {run.time:.2f} s after release; state saved in {checkpoint.path}.\n"
                     + (f"resume with: {checkpoint.resume_command}" if checkpoint.resume_command else ""))
        raise
    except SimulationError:
        run.wall_run += wallclock.perf_counter() - started
        if bar is not None:
            bar.abort()
        raise
    run.wall_run += wallclock.perf_counter() - started
    if bar is not None:
        bar.finish(run.steps_since_release(), run.wall_run)
    for observer in observers:
        finish = getattr(observer, "finish", None)
        if finish is not None:
            finish(run)


def _take_sample(run: SampledRun, observers: Sequence[Observer], stop_rules: Sequence[StopRule]) -> None:
    for observer in observers:
        observer(run)
    run.next_sample_step += run.sample_steps
    for rule in stop_rules:
        reason = rule(run)
        if reason:
            run.stop_reason = reason
            return
    if run.time >= run.max_duration:
        run.stop_reason = f"max_duration = {run.max_duration:g} s reached before rest"


def load_checkpoint(path: Path, scenario: object | None = None, extra_keys: Sequence[str] = ()) -> dict:
    """The contents of a checkpoint written by :func:`drive` (``run``, ``observers``, ``stop_rules``,
    ``scenario`` and the kind's ``extra_keys``); InputFileError naming the file if it is not one,
    InputError naming the differing fields if its scenario is not ``scenario`` (when given)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no checkpoint to resume from: {path} does not exist")
    data = path.read_bytes()
    # a pickle of protocol >= 2 starts with PROTO (0x80) and ends with STOP ("."): garbage and truncated files do not
    if not (data[:1] == b"\x80" and data.endswith(b".")):
        raise InputFileError(f"{path} is not a pydem-edu checkpoint (or was cut short): run without --resume "
                             "(and with --overwrite) to start again")
    try:
        saved = pickle.loads(data)
    except (pickle.UnpicklingError, EOFError, AttributeError, ImportError) as error:
        raise InputFileError(f"{path} cannot be read as a checkpoint ({type(error).__name__}: {error}; written by "
                             "another version of pydem-edu?): run without --resume to start again") from None
    needed = set(CHECKPOINT_KEYS) | set(extra_keys)
    if isinstance(saved, dict) and "run" in saved and saved.get("layout") != CHECKPOINT_LAYOUT:
        raise InputFileError(f"{path} was written by another version of pydem-edu (checkpoint layout "
                             f"{saved.get('layout', 1)}, this version reads {CHECKPOINT_LAYOUT}): run without --resume "
                             "to start again")
    if not isinstance(saved, dict) or not needed <= set(saved):
        raise InputFileError(f"{path} is not a pydem-edu checkpoint of this kind of run (or was written by an "
                             "earlier version of pydem-edu): run without --resume to start again")
    if not isinstance(saved["run"], SampledRun):
        raise InputFileError(f"{path} was written by an earlier version of pydem-edu: run without --resume to start "
                             "again")
    if scenario is not None:
        _check_same_scenario(path, saved["scenario"], scenario)
    return saved


def _check_same_scenario(path: Path, saved: object, requested: object) -> None:
    """InputError naming the differing fields if the checkpoint's scenario is not the one asked for."""
    from dataclasses import asdict

    saved_fields, requested_fields = asdict(saved), asdict(requested)
    if saved_fields != requested_fields:
        differences = ", ".join(f"{key} = {saved_fields.get(key)!r} there, {requested_fields.get(key)!r} here"
                                for key in sorted(set(saved_fields) | set(requested_fields))
                                if saved_fields.get(key) != requested_fields.get(key))
        raise InputError(f"{path} belongs to another scenario: {getattr(saved, 'name', '?')!r}, not this run's "
                         f"{getattr(requested, 'name', '?')!r} ({differences}); run without --resume, or with the "
                         "same scenario")
