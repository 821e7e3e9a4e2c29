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

The run after release goes through the common driver (:mod:`pydem_edu.runs.driver`): a time series
row (:class:`AvalancheRow`), Figure 6's snapshot once at t_s (:class:`FlowSnapshot`) and the
frames are its observers, the rest rule its stop rule.  Ctrl-C or SIGTERM saves ``checkpoint.npz`` (the whole
simulation and the records so far); ``run_avalanche(..., resume=True)`` (``pydem-edu run ...
--resume``) continues from it, and writes the same ``timeseries.csv`` and ``metrics.json`` as an
uninterrupted run (bit for bit, the wall times apart).

A run stopped by a :class:`~pydem_edu.errors.SimulationError` (an overlap past
``max_overlap_fraction``, a non-finite state) keeps what it recorded: ``timeseries.csv`` (the
samples up to the failure), ``vtk/`` (the frames so far, when asked for) and ``failure.json``
(the error, its step and time, the scenario); no ``metrics.json``, which marks a finished run
(:mod:`pydem_edu.runs.failure`).  The error is raised again with a note naming the directory
and the files.
"""

from __future__ import annotations

import time as wallclock
from dataclasses import asdict
from pathlib import Path

import numpy as np

from pydem_edu.errors import SimulationError
from pydem_edu.io.files import require_directory_path, require_writable_directory
from pydem_edu.measure.deposit import deposit_metrics, front_position, rear_position
from pydem_edu.measure.flow import SlopeWindow, flow_statistics, particle_view, velocity_profile
from pydem_edu.runs.driver import (
    AtRest,
    Checkpoint,
    Frames,
    Once,
    SampledRun,
    TimeSeries,
    checkpoint_path,
    drive,
    load_checkpoint,
)
from pydem_edu.runs.failure import FAILURE_FILE, keep_partial_record
from pydem_edu.runs.outputs import AnimationView, log_line, machine, write_run_outputs
from pydem_edu.runs.rest import DepositAtRest
from pydem_edu.scenarios.avalanche import AvalancheParameters, PreparedAvalanche, pack, prepare
from pydem_edu.simulation import Simulation
from pydem_edu.walls import Segment

#: the metrics compared with Table 2, in the order of the table
TABLE2_QUANTITIES = ("L", "F", "G", "sigma", "Lf", "Tf", "t_s", "zeta", "N_d", "V_m", "N_c")
#: the unit of each of metrics.json's "ours" (Table 2's columns and the deposit's ends): "1" for a
#: number without one (zeta: contacts per particle), "particles" for a count
UNITS = {"L": "m", "F": "deg", "G": "deg", "sigma": "m", "Lf": "m", "Tf": "m", "t_s": "s", "zeta": "1",
         "N_d": "particles", "V_m": "m/s", "N_c": "particles", "X_front": "m", "X_rear": "m"}


class AvalancheRow:
    """The time series' row at a sample (a :class:`~pydem_edu.runs.driver.TimeSeries` row): energies,
    frictional work rate (Figure 5), front and rear by the gap rules, speeds, contacts, particles in
    the window."""

    def __init__(self, mean_diameter: float, window: SlopeWindow) -> None:
        self.mean_diameter = mean_diameter
        self.window = window

    def __call__(self, run: SampledRun) -> dict[str, float]:
        sim = run.sim
        t = run.time
        view = particle_view(sim)
        x = view.position[:, 0]
        x_rear, x_front = rear_position(x, self.mean_diameter), front_position(x, self.mean_diameter)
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
            "window_particles": int(np.count_nonzero(self.window.contains(view.position))),
            "max_overlap_fraction": float(np.max(contacts.overlap / sim.discs.radius[contacts.disc_a]))
            if len(contacts) else 0.0,
            "kinetic_J": e.kinetic, "gravitational_J": e.gravitational,
            "strain_J": e.strain_normal + e.strain_shear + e.strain_bond,
            "dissipated_friction_J": e.dissipated_friction, "dissipated_normal_J": e.dissipated_normal,
            "dissipated_damping_J": e.dissipated_damping, "residual_J": e.residual,
        }
        series = run.series
        previous = series.get("dissipated_friction_J", [])
        row["friction_power_W"] = ((row["dissipated_friction_J"] - previous[-1]) / (t - series["time_s"][-1])
                                   if previous else 0.0)
        return row


class FlowSnapshot:
    """Figure 6's look at the flow (the window's N_d, V_m, zeta, velocity vectors and profile), taken
    once at t_s (through :class:`~pydem_edu.runs.driver.Once`)."""

    def __init__(self, window: SlopeWindow, mean_diameter: float) -> None:
        self.window = window
        self.mean_diameter = mean_diameter
        self.flow: dict | None = None
        self.window_state: dict | None = None

    def __call__(self, run: SampledRun) -> None:
        sim = run.sim
        view = particle_view(sim)
        contacts = sim.contacts
        self.flow = flow_statistics(view, self.window, contacts.disc_a, contacts.disc_b, run.time).as_dict()
        profile = velocity_profile(view, self.window, bin_width=max(0.5, self.mean_diameter))
        inside = self.window.contains(view.position)
        self.window_state = {"position": view.position[inside], "velocity": view.velocity[inside],
                             "radius": view.radius[inside], "profile": profile}


def rest_rule(scenario: AvalancheParameters, mean_diameter: float) -> DepositAtRest:
    """The stopping criterion of the module docstring."""
    return DepositAtRest(window=scenario.rest_window, speed=scenario.rest_speed, centre_tolerance=mean_diameter,
                         earliest=max(scenario.rest_window, 1.0) + 1.0)  # not in the first seconds after release


#: what an avalanche checkpoint holds besides the run, its observers and stop rules
CHECKPOINT_EXTRA = ("prepared", "wall_prepare", "initial_centre")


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
    checkpoint_file = checkpoint_path(out)
    if checkpoint_file.exists() or not resume:  # (a missing checkpoint: load_checkpoint says so below)
        require_writable_directory(out)  # refused now, not after the run
    started = wallclock.perf_counter()
    if resume:
        saved = load_checkpoint(checkpoint_file, scenario, CHECKPOINT_EXTRA)
        prepared, wall_prepare, initial_centre = (saved[key] for key in CHECKPOINT_EXTRA)
        run, observers, stop_rules = saved["run"], saved["observers"], saved["stop_rules"]
        log_line(f"resuming {scenario.name} at t = {run.time:.2f} s after release")
    else:
        log = log_line if progress else None
        t0 = wallclock.perf_counter()
        packing = pack(scenario, cache_dir=cache_dir, progress=None, log=log)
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
        mean_diameter = 2.0 * float(np.mean(sim.discs.radius))
        initial_centre = np.average(view.position, axis=0, weights=view.mass)
        sim.remove_walls(prepared.box_walls)
        wall_prepare = wallclock.perf_counter() - t0
        run = SampledRun(sim, sample_steps=max(1, round(scenario.sample_interval / sim.dt)),
                         max_duration=scenario.max_duration)
        observers = [TimeSeries(AvalancheRow(mean_diameter, window)),
                     Once(scenario.flow_time, FlowSnapshot(window, mean_diameter)), Frames(scenario.frame_interval)]
        stop_rules = [AtRest(rest_rule(scenario, mean_diameter))]

    checkpoint = Checkpoint(checkpoint_file, scenario, {"prepared": prepared, "wall_prepare": wall_prepare,
                                              "initial_centre": initial_centre})
    try:
        drive(run, observers, stop_rules, progress=progress, checkpoint=checkpoint)
    except SimulationError as error:
        sim = run.sim
        keep_partial_record(out, error, asdict(scenario), phase="after release", series=run.series,
                            frames=run.frames, release_time=run.release_time, radius=sim.discs.radius,
                            particle=sim.bodies.group[sim.discs.body], vtk=vtk)
        raise
    series_observer, flow_observer, _ = observers
    snapshot = flow_observer.action
    metrics = _metrics(prepared, run, snapshot, series_observer.row.mean_diameter, initial_centre, wall_prepare)
    metrics["wall_time_s"]["total"] = wallclock.perf_counter() - started
    if progress and metrics["runout_limited_by_end_stop"]:
        log_line(f"{scenario.name}: warning: {END_STOP_WARNING.format(count=metrics['particles_at_end_stop'])}")
    _write_outputs(prepared, run, snapshot, metrics, out, vtk=vtk, animation=animation, figures=figures)
    checkpoint_file.unlink(missing_ok=True)
    (out / FAILURE_FILE).unlink(missing_ok=True)  # of an earlier attempt
    return metrics


def _metrics(prepared: PreparedAvalanche, run: SampledRun, snapshot: FlowSnapshot, mean_diameter: float,
             initial_centre: np.ndarray, wall_prepare: float) -> dict:
    sim, scenario = prepared.sim, prepared.scenario
    view = particle_view(sim)
    # Tf over the particles resting on something: a grain still bouncing (CR = 1) is not deposit
    contacts = sim.contacts
    touching = view.touching(contacts.disc_a, contacts.disc_b)
    deposit = deposit_metrics(view.position, view.radius, mean_diameter, initial_centre,
                              prepared.corner, scenario.bed_walls(), masses=view.mass,
                              thickness_mask=touching)
    ours = {**deposit.as_dict(), **(snapshot.flow or {}), "N_c": len(view)}
    airborne = int(np.sum(~touching))
    at_end_stop = particles_at_end_stop(sim, scenario.end_stop())
    paper = scenario.paper_results()
    ledger = sim.energy.as_dict()
    dissipated = max(sim.energy.dissipated, 1e-300)
    return {
        "scenario": asdict(scenario),
        "ours": {k: ours.get(k) for k in TABLE2_QUANTITIES} | {"X_front": deposit.X_front, "X_rear": deposit.X_rear},
        "units": {key: UNITS[key] for key in (*TABLE2_QUANTITIES, "X_front", "X_rear")},
        "paper": paper,
        "difference": ({k: (ours[k] - paper[k]) for k in TABLE2_QUANTITIES if k in paper and ours.get(k) is not None}
                       if paper else None),
        "at_rest": run.stop_reason == "at rest",
        "stop_reason": run.stop_reason,
        "simulated_time_after_release_s": run.time,
        "max_overlap_fraction_seen": max(run.series["max_overlap_fraction"]),
        "particles_without_contact_at_end": airborne,
        "particles_at_end_stop": at_end_stop,
        "runout_limited_by_end_stop": at_end_stop > 0,
        "settle_time_s": prepared.settle_time,
        "dt_s": sim.dt,
        "steps": sim.step_count,
        "bodies": len(sim.bodies), "discs": len(sim.discs), "bonds": len(sim.bonds),
        "packing": prepared.packing.summary(),
        "window": {"center_m": snapshot.window.center, "width_m": snapshot.window.width,
                   "height_fraction": scenario.window_height_fraction},
        "energy_J": ledger,
        "balance_residual_over_dissipated": sim.energy.residual / dissipated,
        "wall_time_s": {"prepare": wall_prepare, "run": run.wall_run},
        "machine": machine(),
        "definitions": "see pydem_edu/measure/deposit.py and pydem_edu/measure/flow.py; stopping criterion: "
                       "pydem_edu/runs/avalanche.py",
    }


#: said on the console and in the snapshots' title when particles rest against the end stop
END_STOP_WARNING = ("{count} particle(s) rest against the end stop, the domain's edge: L is limited by the domain, "
                    "not the flow's (lengthen the flat or the profile)")


def particles_at_end_stop(sim: Simulation, end_stop: Segment) -> int:
    """How many particles touch the end stop (the vertical wall that closes the domain beyond the
    run-out, ``end_stop()`` of the site) at the end: if any do, the deposit was stopped by the edge
    of the domain, not by the ground, and its L (and X_front) is the domain's, not the flow's."""
    rows = [k for k, wall in enumerate(sim.walls) if isinstance(wall, Segment)
            and np.array_equal(wall.start, end_stop.start) and np.array_equal(wall.end, end_stop.end)]
    contacts = sim.contacts
    touching = np.isin(contacts.wall, rows) & (contacts.wall >= 0)
    return int(np.unique(sim.bodies.group[contacts.body_a[touching]]).size) if rows else 0


def _write_outputs(prepared: PreparedAvalanche, run: SampledRun, snapshot: FlowSnapshot, metrics: dict, out: Path, *,
                   vtk: bool, animation: bool, figures: bool) -> None:
    sim, scenario = prepared.sim, prepared.scenario
    profile = snapshot.window_state["profile"] if snapshot.window_state else None
    tables = {} if profile is None else {
        "profile.csv": {"height_above_bed_m": profile["height"], "mean_downslope_velocity_mps": profile["velocity"],
                        "particles": profile["count"]}}
    title = (f"{scenario.name}: type {scenario.particle_type}, phi_m = {scenario.phi_m:g}, delta = {scenario.delta:g} deg, "
             f"CRd = {scenario.CRd:g}, CRs = {scenario.CRs:g}")
    if metrics["runout_limited_by_end_stop"]:
        title += f"\n{END_STOP_WARNING.format(count=metrics['particles_at_end_stop'])}"

    def snapshots():
        from pydem_edu.plot.section3 import avalanche_snapshots

        return avalanche_snapshots(run.frames, sim.discs.radius, sim.walls, snapshot.window, snapshot.window_state,
                                   snapshot.flow, title=title, paper=metrics["paper"], ours=metrics["ours"])

    def series():
        from pydem_edu.plot.section3 import timeseries_figure

        return timeseries_figure(run.series, title=title)

    corner = prepared.corner
    view = AnimationView(scenario.name, xlim=(float(corner[0]) - 30.0, max(float(np.max(run.series["X_front_m"])) + 60.0, 50.0)),
                         ylim=(scenario.bed_floor() - 20.0, float(corner[1]) + 40.0)) if animation else None
    write_run_outputs(out, run, metrics, vtk=vtk, tables=tables,
                      figures={"avalanche.png": snapshots, "timeseries.png": series} if figures else None,
                      animation=view)
