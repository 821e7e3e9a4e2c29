"""Run one section 4 chute experiment to rest and write what a reader of the paper would compare.

``run_chute(scenario, out)``: pack the triangle (REDF), settle behind the gate, release, run
until at rest without damping, and write into ``out``:

* ``metrics.json`` -- ``runout_m`` (final front position along the run-out from the foot of the
  curved part, x = 0), ``deposit_length_m``, ``t_flat_s`` (first time the front reaches x = 0),
  ``t_rest_s``, the deposit's shape (``asymmetry``: skewness of the deposit's mass along x,
  ``peak_x_m``: where it is thickest), ``flowing_airborne_fraction`` (the share of particles
  touching nothing, averaged from t_flat to t_rest: the ejected particles of experiment 97) and
  ``max_airborne_fraction``, the paper's numbers where the text gives them, the energy ledger and
  the wall times.  SI units, angles in degrees.
* ``timeseries.csv`` -- every ``sample_interval``: front, rear, speeds, airborne fraction, energies.
* ``final_state.npz`` -- the discs (centres, radii, velocities, particle index) at the end; ``vtk/``
  (ParaView series); ``chute.png`` (Figures 9, 11, 12: the mass at
  successive travel times), ``edges.png`` (Figure 10: leading and trailing edges against time);
  ``animation.gif`` or ``.mp4``.

A run stopped by a SimulationError keeps ``timeseries.csv`` and ``vtk/`` so far and writes
``failure.json`` instead of ``metrics.json`` (:mod:`pydem_edu.runs.failure`).

Front and rear: the section 3 gap rules (40 and 7.5 mean particle diameters) on the x of the
particles' centres (Figure 10 plots positions along the chute's horizontal axis).
At rest (docs/section4.md): over the last ``rest_window`` s, the median particle speed has stayed
below ``rest_speed`` and the deposit's centre has moved less than one mean diameter.  ``t_rest_s``
is the first sample time from which the median speed stays below ``rest_speed`` to the end.
"""

from __future__ import annotations

import time as wallclock
from pathlib import Path

import numpy as np

from pydem_edu.damping import NoDamping
from pydem_edu.errors import SimulationError
from pydem_edu.io.files import require_directory_path, require_writable_directory
from pydem_edu.measure.deposit import front_position, rear_position
from pydem_edu.measure.flow import particle_view
from pydem_edu.packing.redf import Packing
from pydem_edu.runs.driver import (
    AtRest,
    Checkpoint,
    Frames,
    SampledRun,
    TimeSeries,
    checkpoint_path,
    drive,
    load_checkpoint,
)
from pydem_edu.runs.failure import FAILURE_FILE, keep_partial_record
from pydem_edu.runs.outputs import AnimationView, log_line, machine, write_run_outputs
from pydem_edu.runs.rest import DepositAtRest
from pydem_edu.scenarios.chute import ChuteScenario, build_chute, pack_chute
from pydem_edu.scenarios.preparation import settle
from pydem_edu.simulation import Simulation

#: the quantities of docs/results/section4.csv for a chute case
SECTION4_QUANTITIES = ("runout_m", "deposit_length_m", "t_flat_s", "t_rest_s")


class ChuteRow:
    """The time series' row at a sample: front and rear by the gap rules, speeds, the airborne
    fraction, contacts, energies."""

    def __init__(self, mean_diameter: float) -> None:
        self.mean_diameter = mean_diameter

    def __call__(self, run: SampledRun) -> dict[str, float]:
        sim = run.sim
        view = particle_view(sim)
        x = view.position[:, 0]
        x_rear, x_front = rear_position(x, self.mean_diameter), front_position(x, self.mean_diameter)
        in_deposit = (x >= x_rear) & (x <= x_front)
        speed = np.hypot(*view.velocity.T)
        contacts = sim.contacts
        touching = view.touching(contacts.disc_a, contacts.disc_b)
        e = sim.energy
        return {"time_s": run.time, "X_front_m": x_front, "X_rear_m": x_rear,
                "median_speed_mps": float(np.median(speed)), "max_speed_mps": float(speed.max()),
                "deposit_centre_x_m": float(np.average(x[in_deposit], weights=view.mass[in_deposit])),
                "airborne_fraction": float(np.mean(~touching)), "contacts": len(contacts),
                "kinetic_J": e.kinetic, "gravitational_J": e.gravitational,
                "dissipated_friction_J": e.dissipated_friction, "dissipated_normal_J": e.dissipated_normal,
                "residual_J": e.residual}


def chute_rest_rule(scenario: ChuteScenario, mean_diameter: float) -> DepositAtRest:
    """The stopping criterion of the module docstring."""
    return DepositAtRest(window=scenario.rest_window, speed=scenario.rest_speed, centre_tolerance=mean_diameter,
                         earliest=2.0 * scenario.rest_window, speed_column="median_speed_mps")




def first_time_at_or_after(times: np.ndarray, condition: np.ndarray) -> float | None:
    """The first time from which ``condition`` holds to the end (None if it does not hold at the end)."""
    condition = np.asarray(condition, dtype=bool)
    if not condition.size or not condition[-1]:
        return None
    failing = np.flatnonzero(~condition)
    return float(times[failing[-1] + 1]) if failing.size else float(times[0])


def deposit_shape(x: np.ndarray, mass: np.ndarray, bin_width: float) -> dict[str, float]:
    """Skewness of the mass along x (``asymmetry``; < 0: the mass leans to the rear) and the densest bin's x."""
    if len(x) < 3:
        return {"asymmetry": 0.0, "peak_x_m": float(np.mean(x))}
    centre = np.average(x, weights=mass)
    spread = np.sqrt(np.average((x - centre) ** 2, weights=mass))
    skew = float(np.average(((x - centre) / spread) ** 3, weights=mass)) if spread > 0 else 0.0
    edges = np.arange(x.min(), x.max() + bin_width, bin_width)
    if len(edges) < 2:
        return {"asymmetry": skew, "peak_x_m": float(centre)}
    histogram, edges = np.histogram(x, bins=edges, weights=mass)
    k = int(np.argmax(histogram))
    return {"asymmetry": skew, "peak_x_m": float(0.5 * (edges[k] + edges[k + 1]))}


#: what a chute checkpoint holds besides the run, its observers and stop rules
CHECKPOINT_EXTRA = ("packing", "initial", "settle_time", "wall_prepare")


def run_chute(scenario: ChuteScenario, out: str | Path, *, cache_dir: str | Path | None = None,
              progress: bool = True, vtk: bool = True, animation: bool = True, figures: bool = True,
              resume: bool = False) -> dict:
    """Run ``scenario`` to rest and write its outputs into ``out`` (which must exist); returns the metrics.

    The run after release goes through the common driver (:mod:`pydem_edu.runs.driver`): Ctrl-C
    saves ``checkpoint.npz``, and ``resume=True`` (``pydem-edu run ... --resume``) continues it."""
    out = require_directory_path(out)
    if cache_dir is not None:
        require_directory_path(cache_dir, "packing cache")
    checkpoint_file = checkpoint_path(out)
    if checkpoint_file.exists() or not resume:  # (a missing checkpoint: load_checkpoint says so below)
        require_writable_directory(out)  # refused now, not after the run
    started = wallclock.perf_counter()
    if resume:
        saved = load_checkpoint(checkpoint_file, scenario, CHECKPOINT_EXTRA)
        packing, initial, settle_time, wall_prepare = (saved[k] for k in CHECKPOINT_EXTRA)
        run, observers, stop_rules = saved["run"], saved["observers"], saved["stop_rules"]
        log_line(f"resuming {scenario.name} at t = {run.time:.3f} s after release")
    else:
        packing = pack_chute(scenario, cache_dir)
        if progress:
            log_line(f"{scenario.name}: REDF packing of {len(packing)} {scenario.material} particles, porosity "
                     f"{packing.porosity:.3f}, boundary pressure {packing.pressure:.3g} Pa ({packing.wall_time:.1f} s)")
        sim, gate = build_chute(scenario, packing)
        try:
            settle_speed = settle(sim, damping_chi=scenario.settle_damping, speed=scenario.settle_speed,
                                  max_time=scenario.max_settle_time, check_interval=0.01, earliest=0.05)
        except SimulationError as error:
            keep_partial_record(out, error, scenario.as_dict(), vtk=vtk, radius=sim.discs.radius,
                                particle=sim.bodies.group[sim.discs.body],
                                phase="settling behind the gate (before release)")
            raise
        settle_time = sim.time
        sim.damping = NoDamping()
        if progress:
            log_line(f"{scenario.name}: {sim}; settled in {settle_time:.3f} s (rms speed {settle_speed:.3g} m/s); "
                     "releasing")
        initial = particle_view(sim)
        sim.remove_walls(gate)
        wall_prepare = wallclock.perf_counter() - started
        run = SampledRun(sim, sample_steps=max(1, round(scenario.sample_interval / sim.dt)),
                         max_duration=scenario.max_duration)
        observers = [TimeSeries(ChuteRow(scenario.mean_diameter)), Frames(scenario.frame_interval)]
        stop_rules = [AtRest(chute_rest_rule(scenario, scenario.mean_diameter))]

    checkpoint = Checkpoint(checkpoint_file, scenario, {"packing": packing, "initial": initial,
                                              "settle_time": settle_time, "wall_prepare": wall_prepare})
    sim = run.sim
    try:
        drive(run, observers, stop_rules, progress=progress, checkpoint=checkpoint)
    except SimulationError as error:  # keep what was recorded, say where (runs/avalanche.py does the same)
        keep_partial_record(out, error, scenario.as_dict(), vtk=vtk, radius=sim.discs.radius,
                            particle=sim.bodies.group[sim.discs.body], phase="after release", series=run.series,
                            frames=run.frames, release_time=run.release_time)
        raise
    metrics = _metrics(sim, scenario, run, packing, initial, settle_time, wall_prepare, run.wall_run)
    metrics["wall_time_s"]["total"] = wallclock.perf_counter() - started
    _write_outputs(sim, scenario, run, metrics, out, vtk=vtk, animation=animation, figures=figures)
    checkpoint_file.unlink(missing_ok=True)
    (out / FAILURE_FILE).unlink(missing_ok=True)  # of an earlier attempt
    return metrics


def _metrics(sim: Simulation, scenario: ChuteScenario, record: SampledRun, packing: Packing, initial, settle_time: float,
             wall_prepare: float, wall_run: float) -> dict:
    series = {k: np.asarray(v) for k, v in record.series.items()}
    times = series["time_s"]
    front, rear = series["X_front_m"], series["X_rear_m"]
    reached = np.flatnonzero(front >= 0.0)
    view = particle_view(sim)
    x = view.position[:, 0]
    in_deposit = (x >= rear[-1]) & (x <= front[-1])
    t_flat = float(times[reached[0]]) if reached.size else None
    t_rest = first_time_at_or_after(times, series["median_speed_mps"] < scenario.rest_speed)
    flowing = (times >= (t_flat if t_flat is not None else 0.0)) & (times <= (t_rest if t_rest is not None else times[-1]))
    ours = {
        "runout_m": float(front[-1]), "rear_m": float(rear[-1]), "deposit_length_m": float(front[-1] - rear[-1]),
        "t_flat_s": t_flat,
        "t_rest_s": t_rest,
        **deposit_shape(x[in_deposit], view.mass[in_deposit], 4.0 * scenario.mean_diameter),
        "max_airborne_fraction": float(series["airborne_fraction"].max()),
        # the ejected particles of experiment 97: share touching nothing, averaged from t_flat to t_rest
        "flowing_airborne_fraction": float(series["airborne_fraction"][flowing].mean()) if flowing.any() else None,
        "particles_outside_deposit": int(np.sum(~in_deposit)),
        "initial_front_m": float(initial.position[:, 0].max()),
        # the front is held by the stop at the end of the run-out: the run-out is then a lower bound
        "front_at_stop": bool(front[-1] >= scenario.flat_length - 2.0 * scenario.mean_diameter),
    }
    dissipated = max(sim.energy.dissipated, 1e-300)
    return {
        "scenario": scenario.as_dict(),
        "ours": ours,
        "paper": scenario.paper_results(),
        "at_rest": record.stop_reason == "at rest",
        "stop_reason": record.stop_reason,
        "simulated_time_after_release_s": float(times[-1]),
        "settle_time_s": settle_time,
        "dt_s": sim.dt, "steps": sim.step_count, "bodies": len(sim.bodies), "discs": len(sim.discs),
        "kernel": sim.kernel,
        "mass_triangle_m": scenario.mass_triangle().tolist(),
        "packing": packing.summary(),
        "energy_J": sim.energy.as_dict(),
        "balance_residual_over_dissipated": sim.energy.residual / dissipated,
        "wall_time_s": {"prepare": wall_prepare, "run": wall_run},
        "machine": machine(),
        "definitions": "pydem_edu/runs/chute.py (module docstring) and docs/section4.md",
    }


def _write_outputs(sim: Simulation, scenario: ChuteScenario, record: SampledRun, metrics: dict, out: Path, *, vtk: bool,
                   animation: bool, figures: bool) -> None:
    title = (f"{scenario.name}: {scenario.material}, alpha = {scenario.slope_deg:g} deg, phi_m = {scenario.phi_m:g}, "
             f"delta = {scenario.delta:g} deg, CRs = {scenario.CRs:.3g}, CRd = {scenario.CRd:.3g}")

    def snapshots():
        from pydem_edu.plot.section4 import chute_snapshots

        return chute_snapshots(record.frames, sim.discs.radius, sim.walls, title=title, ours=metrics["ours"])

    def edges():
        from pydem_edu.plot.section4 import edges_figure

        return edges_figure(record.series, title=title, paper=metrics["paper"], ours=metrics["ours"])

    corner = scenario.mass_triangle()[0]
    view = AnimationView(scenario.name, fps=12,
                         xlim=(float(corner[0]) - 0.1, max(float(np.max(record.series["X_front_m"])) + 0.3, 0.5)),
                         ylim=(-0.1, float(corner[1]) + 0.1)) if animation else None
    write_run_outputs(out, record, metrics, vtk=vtk,
                      figures={"chute.png": snapshots, "edges.png": edges} if figures else None, animation=view)
