"""Run one section 3 avalanche to rest and write everything a reader of the paper would compare.

``run_avalanche(scenario, out)``: pack (REDF), settle, release, run until at rest, measure, and
write into ``out``:

* ``metrics.json`` -- Table 2's quantities (L, F, G, sigma, Lf, Tf, X_front, X_rear; t_s, N_d, V_m,
  zeta; N_c), the paper's values beside them when the scenario is a Table 2 model, the stop
  reason, the packing report, the energy ledger and the wall times.  SI units, angles in deg.
* ``timeseries.csv`` -- every ``sample_interval``: energies, frictional work rate (Figure 5), front
  and rear, mean speed, number of contacts, particles in the flow window (when the flow passes
  it: a choice of ``flow_time`` for a site of your own).
* ``profile.csv`` -- the velocity profile in the 20 m window at t_s.
* ``final_state.npz`` -- the discs (centres, radii, velocities, particle index) at the end.
* ``vtk/`` -- one ``.vtu`` per frame and ``frames.vtu.series`` (ParaView).
* ``avalanche.png`` (Figures 4, 6, 8), ``timeseries.png`` (Figure 5, front/rear, energy ledger),
  ``animation.gif`` or ``.mp4``.

Stopping criterion (docs/section3.md): every sample, the deposit is the particles between X_rear
and X_front (gap rules); the run is at rest once, over the last ``rest_window`` seconds, the
*median* speed of the deposit's particles has stayed below ``rest_speed`` and the deposit's
centre of mass has moved less than one mean disc diameter (the median, because perfect discs
roll on a flat bed without losing energy: a few keep rolling for ever); it is cut at
``max_duration`` seconds after release otherwise (``at_rest: false`` in metrics.json).

Ctrl-C saves ``checkpoint.pkl`` (the whole simulation and the records so far);
``run_avalanche(..., resume=True)`` (``pydem-edu run ... --resume``) continues from it.  The run
stops where the simulation is whole (at ``Simulation.run``'s next check, every 100 steps, or
after the sample being taken: :class:`DeferredCtrlC`), and the samples are scheduled by step
number, so the resumed run takes the same samples at the same steps as an uninterrupted one and
writes the same ``timeseries.csv`` and ``metrics.json`` (bit for bit, the wall times apart).

A run stopped by a :class:`~pydem_edu.errors.SimulationError` (an overlap past
``max_overlap_fraction``, a non-finite state) keeps what it recorded: ``timeseries.csv`` (the
samples up to the failure), ``vtk/`` (the frames so far, when asked for) and ``failure.json``
(the error, its step and time, the scenario); no ``metrics.json``, which marks a finished run
(:mod:`pydem_edu.runs.failure`).  The error is raised again with a note naming the directory
and the files.
"""

from __future__ import annotations

import os
import pickle
import signal
import threading
import time as wallclock
from dataclasses import asdict, dataclass, field
from pathlib import Path
from types import FrameType

import numpy as np

from pydem_edu.errors import InputError, InputFileError, SimulationError
from pydem_edu.io.files import require_directory_path, write_csv, write_json
from pydem_edu.measure.deposit import deposit_metrics, gap_rule_extent
from pydem_edu.measure.flow import SlopeWindow, flow_statistics, particle_view, velocity_profile
from pydem_edu.plot.snapshots import save_figure
from pydem_edu.progress import ProgressBar
from pydem_edu.runs.failure import FAILURE_FILE, keep_partial_record
from pydem_edu.runs.outputs import log_line, machine, new_frames, take_frame, write_final_state, write_vtk_frames
from pydem_edu.runs.rest import DepositAtRest
from pydem_edu.scenarios.avalanche import AvalancheParameters, PreparedAvalanche, pack, prepare
from pydem_edu.simulation import Simulation

#: the metrics compared with Table 2, in the order of the table
TABLE2_QUANTITIES = ("L", "F", "G", "sigma", "Lf", "Tf", "t_s", "zeta", "N_d", "V_m", "N_c")


@dataclass
class RunRecord:
    """What is kept while the avalanche runs (all SI; times since release).

    ``next_sample_step`` is the ``sim.step_count`` at which the next sample is due: kept in steps
    (not recomputed from the time, nor taken as "one interval after wherever the simulation is"),
    a run resumed from a checkpoint finishes the interrupted interval and samples where an
    uninterrupted run does.
    """

    release_time: float
    mean_diameter: float
    initial_centre: np.ndarray
    window: SlopeWindow
    next_sample_step: int
    series: dict[str, list[float]] = field(default_factory=dict)
    frames: dict[str, list] = field(default_factory=new_frames)
    flow: dict | None = None
    window_state: dict | None = None
    stop_reason: str = ""
    next_frame: float = 0.0
    wall_run: float = 0.0


def _sample(prepared: PreparedAvalanche, record: RunRecord) -> None:
    sim = prepared.sim
    t = sim.time - record.release_time
    view = particle_view(sim)
    x_rear, x_front = _extent(view.position[:, 0], record.mean_diameter)
    in_deposit = (view.position[:, 0] >= x_rear) & (view.position[:, 0] <= x_front)
    speed = np.hypot(*view.velocity.T)
    contacts = sim.contacts
    e = sim.energy
    row = {
        "time_s": t, "X_front_m": x_front, "X_rear_m": x_rear,
        "deposit_mean_speed_mps": float(speed[in_deposit].mean()),
        "deposit_median_speed_mps": float(np.median(speed[in_deposit])), "max_speed_mps": float(speed.max()),
        "deposit_centre_x_m": float(np.average(view.position[in_deposit, 0], weights=view.mass[in_deposit])),
        "centre_x_m": float(np.average(view.position[:, 0], weights=view.mass)),
        "centre_y_m": float(np.average(view.position[:, 1], weights=view.mass)),
        "contacts": len(contacts),
        "window_particles": int(np.count_nonzero(record.window.contains(view.position))),
        "max_overlap_fraction": float(np.max(contacts.overlap / sim.discs.radius[contacts.disc_a])) if len(contacts) else 0.0,
        "kinetic_J": e.kinetic, "gravitational_J": e.gravitational,
        "strain_J": e.strain_normal + e.strain_shear + e.strain_bond,
        "dissipated_friction_J": e.dissipated_friction, "dissipated_normal_J": e.dissipated_normal,
        "dissipated_damping_J": e.dissipated_damping, "residual_J": e.residual,
    }
    series = record.series
    previous = series.get("dissipated_friction_J", [])
    rate = ((row["dissipated_friction_J"] - previous[-1]) / (t - series["time_s"][-1])) if previous else 0.0
    row["friction_power_W"] = rate
    for key, value in row.items():
        series.setdefault(key, []).append(float(value))


def _extent(x: np.ndarray, mean_diameter: float) -> tuple[float, float]:
    return gap_rule_extent(x, 7.5 * mean_diameter)[0], gap_rule_extent(x, 40.0 * mean_diameter)[1]


def _frame(prepared: PreparedAvalanche, record: RunRecord) -> None:
    take_frame(record.frames, prepared.sim, record.release_time)


def _flow_snapshot(prepared: PreparedAvalanche, record: RunRecord) -> None:
    sim = prepared.sim
    view = particle_view(sim)
    contacts = sim.contacts
    stats = flow_statistics(view, record.window, contacts.disc_a, contacts.disc_b, sim.time - record.release_time)
    record.flow = stats.as_dict()
    profile = velocity_profile(view, record.window, bin_width=max(0.5, record.mean_diameter))
    inside = record.window.contains(view.position)
    record.window_state = {"position": view.position[inside], "velocity": view.velocity[inside],
                           "radius": view.radius[inside], "profile": profile}


def at_rest(record: RunRecord, scenario: AvalancheParameters) -> bool:
    """The stopping criterion of the module docstring, on the samples recorded so far."""
    rule = DepositAtRest(window=scenario.rest_window, speed=scenario.rest_speed, centre_tolerance=record.mean_diameter,
                         earliest=max(scenario.rest_window, 1.0) + 1.0)  # not in the first seconds after release
    return rule(record.series)


class DeferredCtrlC:
    """Ctrl-C (SIGINT) remembered instead of raised at once, while the ``with`` block runs.

    Python raises KeyboardInterrupt wherever the main thread is when the signal arrives: most
    often just as a call of the compiled steps returns, which has advanced the bodies in place
    while the clock, the step count, the contact history and the energy ledger are still to be
    updated.  A checkpoint of that simulation would resume from a state no run passes through.
    Here Ctrl-C only sets ``requested``; the avalanche loop asks it every ``check_every`` steps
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


def run_avalanche(
    scenario: AvalancheParameters,
    out: str | Path,
    *,
    cache_dir: str | Path | None = None,
    progress: bool = True,
    vtk: bool = True,
    animation: bool = True,
    figures: bool = True,
    resume: bool = False,
) -> dict:
    """Run ``scenario`` to rest and write its outputs into ``out`` (which must exist); returns the metrics."""
    out = require_directory_path(out)
    if cache_dir is not None:
        require_directory_path(cache_dir, "packing cache")
    checkpoint = out / "checkpoint.pkl"
    started = wallclock.perf_counter()
    if resume:
        if not checkpoint.exists():
            raise FileNotFoundError(f"no checkpoint to resume from: {checkpoint} does not exist")
        prepared, record, wall_prepare = _load_checkpoint(checkpoint)
        saved_fields, requested_fields = asdict(prepared.scenario), asdict(scenario)
        if saved_fields != requested_fields:
            differences = ", ".join(f"{key} = {saved_fields[key]!r} there, {requested_fields[key]!r} here"
                                    for key in saved_fields if saved_fields[key] != requested_fields[key])
            raise InputError(f"{checkpoint} belongs to another scenario: {prepared.scenario.name!r}, not this run's "
                             f"{scenario.name!r} ({differences}); run without --resume, or with the same scenario")
        log_line(f"resuming {scenario.name} at t = {prepared.sim.time - record.release_time:.2f} s after release")
    else:
        log = log_line if progress else None
        t0 = wallclock.perf_counter()
        packing = pack(scenario, cache_dir=cache_dir, progress=None)
        if log:
            log(f"{scenario.name}: REDF packing of {len(packing)} type-{scenario.particle_type} particles, porosity "
                f"{packing.porosity:.3f}, boundary pressure {packing.pressure:.3g} Pa ({packing.wall_time:.1f} s)")
        try:
            prepared = prepare(scenario, packing, progress=False)
        except SimulationError as error:
            keep_partial_record(out, error, asdict(scenario), phase="settling in the box (before release)")
            raise
        sim = prepared.sim
        if log:
            log(f"{scenario.name}: {sim}; settled in {prepared.settle_time:.2f} s (rms speed "
                f"{prepared.settle_speed:.3g} m/s); releasing")
        view = particle_view(sim)
        window = scenario.flow_window()
        record = RunRecord(release_time=sim.time, mean_diameter=2.0 * float(np.mean(sim.discs.radius)),
                           initial_centre=np.average(view.position, axis=0, weights=view.mass), window=window,
                           next_sample_step=sim.step_count + _steps_per_sample(scenario, sim))
        sim.remove_walls(prepared.box_walls)
        wall_prepare = wallclock.perf_counter() - t0
        _sample(prepared, record)
        _frame(prepared, record)
        record.next_frame = scenario.frame_interval

    sim = prepared.sim
    sample_steps = _steps_per_sample(scenario, sim)
    total_steps = round(scenario.max_duration / sim.dt)
    bar = ProgressBar(sim, total_steps) if progress else None
    run_start = wallclock.perf_counter()
    try:
        with DeferredCtrlC() as ctrl_c:
            while not record.stop_reason:  # a checkpoint taken at the last sample has it already
                # resumed: the rest of the interrupted interval (none if its sample is still to be taken)
                steps_to_sample = record.next_sample_step - sim.step_count
                if steps_to_sample > 0:
                    sim.run(steps=steps_to_sample, until=ctrl_c.stop_requested)
                if sim.step_count == record.next_sample_step:  # not stopped short by Ctrl-C
                    _sample(prepared, record)
                    record.next_sample_step += sample_steps
                    t = sim.time - record.release_time
                    if record.flow is None and t >= scenario.flow_time:
                        _flow_snapshot(prepared, record)
                    if t >= record.next_frame - 0.5 * sample_steps * sim.dt:  # the sample nearest the frame's time
                        _frame(prepared, record)
                        record.next_frame += scenario.frame_interval
                    if bar is not None:
                        bar.update(round(t / sim.dt), record.wall_run + wallclock.perf_counter() - run_start)
                    if at_rest(record, scenario):
                        record.stop_reason = "at rest"
                    elif t >= scenario.max_duration:
                        record.stop_reason = f"max_duration = {scenario.max_duration:g} s reached before rest"
                if ctrl_c.requested:
                    raise KeyboardInterrupt
    except KeyboardInterrupt:
        record.wall_run += wallclock.perf_counter() - run_start
        with open(f"{checkpoint}.tmp", "wb") as handle:
            pickle.dump({"prepared": prepared, "record": record, "wall_prepare": wall_prepare}, handle)
        os.replace(f"{checkpoint}.tmp", checkpoint)
        log_line(f"\ninterrupted at t = {sim.time - record.release_time:.2f} s after release; state saved in {checkpoint}.\n"
             f"resume with: pydem-edu run {scenario.name} --out {out} --resume  (same scenario options)")
        raise
    except SimulationError as error:
        record.wall_run += wallclock.perf_counter() - run_start
        if bar is not None:
            bar.abort()
        keep_partial_record(out, error, asdict(scenario), phase="after release", series=record.series,
                            frames=record.frames, release_time=record.release_time, radius=sim.discs.radius,
                            particle=sim.bodies.group[sim.discs.body], vtk=vtk)
        raise
    record.wall_run += wallclock.perf_counter() - run_start
    if bar is not None:
        bar.finish(round((sim.time - record.release_time) / sim.dt), record.wall_run)
    if record.flow is None:  # the run ended before t_s
        _flow_snapshot(prepared, record)
    if record.frames["time"][-1] < sim.time - record.release_time - 1e-9:
        _frame(prepared, record)

    metrics = _metrics(prepared, record, wall_prepare)
    metrics["wall_time_s"]["total"] = wallclock.perf_counter() - started
    _write_outputs(prepared, record, metrics, out, vtk=vtk, animation=animation, figures=figures)
    if checkpoint.exists():
        checkpoint.unlink()
    (out / FAILURE_FILE).unlink(missing_ok=True)  # of an earlier attempt
    return metrics


def _steps_per_sample(scenario: AvalancheParameters, sim: Simulation) -> int:
    """The steps from one sample of the time series to the next (``sample_interval``, at least one step)."""
    return max(1, round(scenario.sample_interval / sim.dt))


def _load_checkpoint(path: Path) -> tuple[PreparedAvalanche, RunRecord, float]:
    """(prepared, record, wall_prepare) from a ``checkpoint.pkl``; InputFileError naming it if it is not one."""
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
    if not isinstance(saved, dict) or not {"prepared", "record", "wall_prepare"} <= set(saved):
        raise InputFileError(f"{path} is not a pydem-edu checkpoint: run without --resume to start again")
    if not isinstance(saved["record"], RunRecord) or "next_sample_step" not in vars(saved["record"]):
        raise InputFileError(f"{path} was written by an earlier version of pydem-edu (no sample schedule in steps): "
                             "run without --resume to start again")
    return saved["prepared"], saved["record"], saved["wall_prepare"]


def _metrics(prepared: PreparedAvalanche, record: RunRecord, wall_prepare: float) -> dict:
    sim, scenario = prepared.sim, prepared.scenario
    view = particle_view(sim)
    # Tf over the particles resting on something: a grain still bouncing (CR = 1) is not deposit
    contacts = sim.contacts
    touching = np.zeros(len(view), dtype=bool)
    touching[view.disc_particle[contacts.disc_a]] = True
    touching[view.disc_particle[contacts.disc_b[contacts.disc_b >= 0]]] = True
    deposit = deposit_metrics(view.position, view.radius, record.mean_diameter, record.initial_centre,
                              prepared.corner, scenario.bed_walls(), masses=view.mass,
                              thickness_mask=touching)
    ours = {**deposit.as_dict(), **(record.flow or {}), "N_c": len(view)}
    airborne = int(np.sum(~touching))
    paper = scenario.paper_results()
    ledger = sim.energy.as_dict()
    dissipated = max(sim.energy.dissipated, 1e-300)
    return {
        "scenario": asdict(scenario),
        "ours": {k: ours.get(k) for k in TABLE2_QUANTITIES} | {"X_front": deposit.X_front, "X_rear": deposit.X_rear},
        "paper": paper,
        "difference": ({k: (ours[k] - paper[k]) for k in TABLE2_QUANTITIES if k in paper and ours.get(k) is not None}
                       if paper else None),
        "at_rest": record.stop_reason == "at rest",
        "stop_reason": record.stop_reason,
        "simulated_time_after_release_s": sim.time - record.release_time,
        "max_overlap_fraction_seen": max(record.series["max_overlap_fraction"]),
        "particles_without_contact_at_end": airborne,
        "settle_time_s": prepared.settle_time,
        "dt_s": sim.dt,
        "steps": sim.step_count,
        "bodies": len(sim.bodies), "discs": len(sim.discs), "bonds": len(sim.bonds),
        "packing": prepared.packing.summary(),
        "window": {"center_m": record.window.center, "width_m": record.window.width,
                   "height_fraction": scenario.window_height_fraction},
        "energy_J": ledger,
        "balance_residual_over_dissipated": sim.energy.residual / dissipated,
        "wall_time_s": {"prepare": wall_prepare, "run": record.wall_run},
        "machine": machine(),
        "definitions": "see pydem_edu/measure/deposit.py and pydem_edu/measure/flow.py; stopping criterion: "
                       "pydem_edu/runs/avalanche.py",
    }


def _write_outputs(prepared: PreparedAvalanche, record: RunRecord, metrics: dict, out: Path, *, vtk: bool,
                   animation: bool, figures: bool) -> None:
    sim, scenario = prepared.sim, prepared.scenario
    write_csv(out / "timeseries.csv", record.series)
    profile = record.window_state["profile"] if record.window_state else None
    if profile is not None:
        write_csv(out / "profile.csv", {"height_above_bed_m": profile["height"],
                                        "mean_downslope_velocity_mps": profile["velocity"], "particles": profile["count"]})
    write_final_state(out, sim, record.frames, record.release_time)
    if vtk:
        write_vtk_frames(out, sim, record.frames)
    if figures or animation:
        from pydem_edu.plot.section3 import avalanche_snapshots, timeseries_figure

        title = (f"{scenario.name}: type {scenario.particle_type}, phi_m = {scenario.phi_m:g}, delta = {scenario.delta:g} deg, "
                 f"CRd = {scenario.CRd:g}, CRs = {scenario.CRs:g}")
        if figures:
            figure = avalanche_snapshots(record.frames, sim.discs.radius, sim.walls, record.window, record.window_state,
                                         record.flow, title=title, paper=metrics["paper"], ours=metrics["ours"])
            save_figure(figure, out / "avalanche.png", dpi=110)
            figure = timeseries_figure(record.series, title=title)
            save_figure(figure, out / "timeseries.png", dpi=110)
        if animation:
            from pydem_edu.plot.animation import write_animation

            speeds = [np.hypot(*v.T) for v in record.frames["velocities"]]
            write_animation(out / "animation", record.frames["time"], record.frames["centres"], sim.discs.radius,
                            speeds, sim.walls, title=scenario.name,
                            xlim=(float(prepared.corner[0]) - 30.0, max(float(np.max(record.series["X_front_m"])) + 60.0, 50.0)),
                            ylim=(scenario.bed_floor() - 20.0, float(prepared.corner[1]) + 40.0))
    write_json(out / "metrics.json", metrics)

