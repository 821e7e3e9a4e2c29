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
module-level classes of pydem-edu, so a checkpoint can save them with the simulation.

Ctrl-C (SIGINT) and SIGTERM (a batch scheduler's stop) are deferred
(:class:`~pydem_edu.runs.interrupts.DeferredInterrupts`): the run stops where the simulation is
whole, at ``Simulation.run``'s next check (every 100 steps) or after the sample being taken, and
the :class:`Checkpoint` is written (the run, its observers and rules, and whatever the kind adds)
as data, never as a pickle (:mod:`pydem_edu.io.object_graph`: no file can run code when read).
:func:`load_checkpoint` reads it back, checking its checksum; because samples are scheduled by step
number, the resumed run takes the same samples at the same steps as an uninterrupted one, and
writes the same files bit for bit.
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

from pydem_edu.errors import InputError, InputFileError, SimulationError
from pydem_edu.io.object_graph import load_object_graph, save_object_graph
from pydem_edu.progress import ProgressBar
from pydem_edu.runs.interrupts import DeferredInterrupts
from pydem_edu.runs.outputs import log_line, new_frames, take_frame
from pydem_edu.runs.rest import DepositAtRest
from pydem_edu.simulation import Simulation

#: what a checkpoint file holds, besides the kind's own entries
CHECKPOINT_KEYS = ("run", "observers", "stop_rules", "scenario", "layout")

#: the layout of the objects a checkpoint holds (the Simulation's stages and their attributes); a
#: checkpoint of another layout is refused by name, instead of failing in the middle of the resumed
#: run.  2: the Simulation composed of the stages of ``pydem_edu/stages/`` (2026-12-22); 3: the
#: same objects saved as data (:mod:`pydem_edu.io.object_graph`), no longer as a pickle.
CHECKPOINT_LAYOUT = 3

#: a run's checkpoint in its output directory, and the pickle earlier versions wrote there (never read)
CHECKPOINT_FILE, PICKLED_CHECKPOINT_FILE = "checkpoint.npz", "checkpoint.pkl"


def checkpoint_path(out: Path) -> Path:
    """Where a run writing into ``out`` keeps its checkpoint."""
    return Path(out) / CHECKPOINT_FILE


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


@dataclass
class Checkpoint:
    """Where a stop signal saves a run, the ``scenario`` it runs (a resumed run must ask for the same)
    and what else to save with it (``extra``: the kind's prepared state; pydem-edu objects, arrays and
    plain values, :mod:`pydem_edu.io.object_graph`)."""

    path: Path
    scenario: object
    extra: dict = field(default_factory=dict)

    def save(self, run: SampledRun, observers: Sequence[Observer], stop_rules: Sequence[StopRule]) -> None:
        """Write the checkpoint as data (never a pickle), atomically: the file is whole or absent."""
        save_object_graph(self.path, {"run": run, "observers": list(observers), "stop_rules": list(stop_rules),
                                      "scenario": self.scenario, "layout": CHECKPOINT_LAYOUT, **self.extra})


def drive(run: SampledRun, observers: Sequence[Observer], stop_rules: Sequence[StopRule] = (), *,
          progress: bool = True, checkpoint: Checkpoint | None = None) -> None:
    """Advance ``run`` sample by sample until a stop rule or ``max_duration`` ends it (module docstring).

    On Ctrl-C or SIGTERM the checkpoint (if any) is written and
    :class:`~pydem_edu.runs.interrupts.RunInterrupted` (a KeyboardInterrupt) raised; if the
    checkpoint cannot be written (a full disk) one line says so and the interrupt is raised all
    the same.  On a SimulationError the progress bar is closed and the error raised again (the run
    keeps what it recorded, for the kind to write).  At the end, each observer's ``finish(run)``
    is called if it has one.
    """
    sim = run.sim
    total_steps = round(run.max_duration / sim.dt)
    bar = ProgressBar(sim, total_steps, limit=bool(stop_rules)) if progress else None
    started = wallclock.perf_counter()
    try:
        with DeferredInterrupts() as interrupts:
            while not run.stop_reason:  # a checkpoint taken at the last sample has it already
                # resumed: the rest of the interrupted interval (none if its sample is still to be taken)
                steps_to_sample = run.next_sample_step - sim.step_count
                if steps_to_sample > 0:
                    sim.run(steps=steps_to_sample, until=interrupts.stop_requested)
                if sim.step_count == run.next_sample_step:  # not stopped short by a signal
                    _take_sample(run, observers, stop_rules)
                    if bar is not None:
                        bar.update(run.steps_since_release(), run.wall_run + wallclock.perf_counter() - started)
                interrupts.raise_if_requested()
    except KeyboardInterrupt as interrupt:
        run.wall_run += wallclock.perf_counter() - started
        if checkpoint is not None:
            _save_on_interrupt(checkpoint, run, observers, stop_rules, interrupt)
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


def _save_on_interrupt(checkpoint: Checkpoint, run: SampledRun, observers: Sequence[Observer],
                       stop_rules: Sequence[StopRule], interrupt: KeyboardInterrupt) -> None:
    """The checkpoint of an interrupted run, and one line saying where it is (or why it is not)."""
    what = f"\ninterrupted ({interrupt.args[0] if interrupt.args else 'SIGINT'}) at t = {run.time:.2f} s after release"
    try:
        checkpoint.save(run, observers, stop_rules)
    except OSError as error:
        log_line(f"{what}; the checkpoint could not be written ({checkpoint.path}: {error.strerror or error}): "
                 "the run cannot be resumed")
        return
    log_line(f"{what}; state saved in {checkpoint.path} (resume: the same command with --resume)")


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
    ``scenario`` and the kind's ``extra_keys``); InputFileError naming the file if it is not one (or
    is damaged: its checksum), InputError naming the differing fields if its scenario is not
    ``scenario`` (when given).  A pickled checkpoint of an earlier version beside it is never read."""
    path = Path(path)
    if not path.exists():
        pickled = path.with_name(PICKLED_CHECKPOINT_FILE)
        if pickled.exists():
            raise InputFileError(f"{pickled} is a checkpoint of an earlier pydem-edu, in Python's pickle format, which "
                                 "can run code when it is read; it is not read: run without --resume (and with "
                                 "--overwrite) to start again")
        raise FileNotFoundError(f"no checkpoint to resume from: {path} does not exist")
    saved = load_object_graph(path, what="checkpoint", advice="run without --resume (and with --overwrite) to start again")
    needed = set(CHECKPOINT_KEYS) | set(extra_keys)
    if isinstance(saved, dict) and "run" in saved and saved.get("layout") != CHECKPOINT_LAYOUT:
        raise InputFileError(f"{path} was written by another version of pydem-edu (checkpoint layout "
                             f"{saved.get('layout', 1)}, this version reads {CHECKPOINT_LAYOUT}): run without --resume "
                             "to start again")
    if not isinstance(saved, dict) or not needed <= set(saved):
        raise InputFileError(f"{path} is not a pydem-edu checkpoint of this kind of run (or was written by an "
                             "earlier version of pydem-edu): run without --resume to start again")
    if not isinstance(saved["run"], SampledRun) or not isinstance(saved["run"].sim, Simulation):
        raise InputFileError(f"{path} is not a pydem-edu checkpoint (its run is not a run): run without --resume to "
                             "start again")
    if scenario is not None:
        if type(saved["scenario"]) is not type(scenario):
            raise InputFileError(f"{path} holds a {type(saved['scenario']).__name__}, not this run's "
                                 f"{type(scenario).__name__}: run without --resume, or with the same scenario")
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
