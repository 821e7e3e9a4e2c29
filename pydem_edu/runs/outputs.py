"""What every run driver records and writes the same way: log lines, snapshots of the discs, the
machine's description, the final state, the VTK frames, and (``write_run_outputs``) every file of
a finished run in one order.

Snapshots (``frames``) are a dict of lists: ``time`` [s after release], ``centres`` (n, 2) and
``velocities`` (n, 2) of every disc, in float32 (a few hundred frames of thousands of discs stay
small).  A disc's velocity is its body's, v + omega x (disc centre - body centre), so a spinning
clump's discs move apart in the frames as they do in the simulation.
"""

from __future__ import annotations

import os
import platform
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pydem_edu.errors import OutputError
from pydem_edu.simulation import Simulation

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from pydem_edu.runs.driver import SampledRun


def log_line(message: str) -> None:
    """``message`` on stderr, flushed (the drivers' progress lines; stdout carries the results)."""
    sys.stderr.write(message + "\n")
    sys.stderr.flush()


def new_frames() -> dict[str, list]:
    """An empty set of snapshots (module docstring)."""
    return {"time": [], "centres": [], "velocities": []}


def disc_velocities(sim: Simulation) -> np.ndarray:
    """The velocity (n_discs, 2) [m/s] of every disc centre: v + omega x arm of its body."""
    body = sim.discs.body
    arm = sim.disc_positions - sim.bodies.position[body]
    omega = sim.bodies.angular_velocity[body]
    return sim.bodies.velocity[body] + omega[:, None] * np.column_stack([-arm[:, 1], arm[:, 0]])


def take_frame(frames: dict[str, list], sim: Simulation, release_time: float) -> None:
    """Append the discs' state now to ``frames``, timed from ``release_time`` [s]."""
    frames["time"].append(sim.time - release_time)
    frames["centres"].append(sim.disc_positions.astype(np.float32))
    frames["velocities"].append(disc_velocities(sim).astype(np.float32))


def machine() -> dict[str, object]:
    """The machine a run ran on, for its metrics.json."""
    return {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
            "cpu_count": os.cpu_count(), "python": platform.python_version()}


def write_final_state(out: Path, sim: Simulation, frames: dict[str, list], release_time: float) -> None:
    """``final_state.npz``: the discs' centres, radii, particle index and the last frame's velocities,
    and the time after release; written to a temporary file first, so it is never half written."""
    from pydem_edu.io.files import atomic_output

    with atomic_output(out / "final_state.npz") as temporary:
        np.savez_compressed(temporary, centres=sim.disc_positions, radii=sim.discs.radius, particle=particle_index(sim),
                            velocities=frames["velocities"][-1], time_after_release=sim.time - release_time)


def particle_index(sim: Simulation) -> np.ndarray:
    """Each disc's particle (its body's group: the discs of one clump or cluster share it)."""
    return sim.bodies.group[sim.discs.body]


def write_vtk_frames(out: Path, sim: Simulation, frames: dict[str, list]) -> None:
    """The frames as a ParaView series in ``out/vtk``, with the walls and the last step's contact
    network beside them (:mod:`pydem_edu.io.vtk`)."""
    from pydem_edu.io.vtk import write_vtk_contacts, write_vtk_series, write_vtk_walls

    write_vtk_series(out / "vtk", frames["time"], frames["centres"], sim.discs.radius, frames["velocities"],
                     particle_index(sim))
    write_vtk_walls(out / "vtk" / "walls.vtu", sim.walls)
    write_vtk_contacts(out / "vtk" / "contacts_final.vtu", sim.contacts, sim.disc_positions)


@dataclass(frozen=True)
class AnimationView:
    """How a run's animation frames the flow: its ``title``, the axes' limits [m], frames per second
    (None: the writer's default)."""

    title: str
    xlim: tuple[float, float]
    ylim: tuple[float, float]
    fps: int | None = None


def write_run_outputs(out: Path, run: SampledRun, metrics: dict, *, vtk: bool,
                      tables: Mapping[str, dict] | None = None,
                      figures: Mapping[str, Callable[[], Figure]] | None = None,
                      animation: AnimationView | None = None) -> None:
    """Every file of a finished run, in one order: first the records, ``timeseries.csv``, the kind's
    other ``tables`` (file name -> columns), ``final_state.npz`` and ``metrics.json`` (its presence
    marks a run whose results are complete); then the views, ``vtk/`` (if ``vtk``), each of
    ``figures`` (file name -> a function drawing it; called only here, so matplotlib is imported
    only when asked) and the animation (if ``animation``).

    Each file is written atomically (:func:`~pydem_edu.io.files.atomic_output`).  If the machine
    refuses a write (a full disk, a quota): a record that fails stops the writing; a view that
    fails does not stop the others; either way :class:`~pydem_edu.errors.OutputError` then names
    what failed, why, and which files were kept."""
    from pydem_edu.io.files import write_csv, write_json

    sim = run.sim
    records: list[tuple[str, Callable[[], object]]] = [("timeseries.csv", lambda: write_csv(out / "timeseries.csv", run.series))]
    records += [(name, lambda name=name, columns=columns: write_csv(out / name, columns))
                for name, columns in (tables or {}).items()]
    records += [("final_state.npz", lambda: write_final_state(out, sim, run.frames, run.release_time)),
                ("metrics.json", lambda: write_json(out / "metrics.json", metrics))]
    views: list[tuple[str, Callable[[], object]]] = []
    if vtk:
        views.append(("vtk/", lambda: write_vtk_frames(out, sim, run.frames)))
    if figures:
        from pydem_edu.plot.snapshots import save_figure

        views += [(name, lambda name=name, draw=draw: save_figure(draw(), out / name, dpi=110))
                  for name, draw in figures.items()]
    if animation is not None:
        views.append(("animation", lambda: _write_run_animation(out, run, sim, animation)))
    kept: list[str] = []
    for name, write in records:
        try:
            write()
        except OSError as error:
            _refused(error, out, name, kept)
        kept.append(name)
    failed: list[tuple[str, OSError]] = []
    for name, write in views:
        try:
            write()
        except OSError as error:
            if not _machine_refused(error):
                raise
            failed.append((name, error))
            continue
        kept.append(name)
    if failed:
        reasons = "; ".join(f"{name}: {error.strerror or error}" for name, error in failed)
        raise OutputError(f"the run's results are complete in {out}/ ({', '.join(kept)}), but not all its views "
                          f"could be written ({reasons})")


def _machine_refused(error: OSError) -> bool:
    from pydem_edu.io.files import is_write_refusal

    return is_write_refusal(error)


def _refused(error: OSError, out: Path, name: str, kept: list[str]) -> None:
    """OutputError for a record of the run that could not be written (or the error itself, if it is
    not the machine refusing a write)."""
    if not _machine_refused(error):
        raise error
    kept_text = f"kept: {', '.join(kept)}" if kept else "nothing was written"
    raise OutputError(f"{out / name} could not be written ({error.strerror or error}): the run's results are "
                      f"incomplete ({kept_text}; no metrics.json); free space and run it again") from None


def _write_run_animation(out: Path, run: SampledRun, sim: Simulation, animation: AnimationView) -> None:
    from pydem_edu.plot.animation import write_animation

    speeds = [np.hypot(*v.T) for v in run.frames["velocities"]]
    options = {} if animation.fps is None else {"fps": animation.fps}
    write_animation(out / "animation", run.frames["time"], run.frames["centres"], sim.discs.radius, speeds,
                    sim.walls, title=animation.title, xlim=animation.xlim, ylim=animation.ylim, **options)
