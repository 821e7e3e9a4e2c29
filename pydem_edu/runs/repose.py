"""Run the angle-of-repose test (section 4.2), over a few random packings, and calibrate phi_m.

``run_repose(scenario)`` builds, settles, releases and measures one pile (procedure in
:mod:`pydem_edu.scenarios.repose`) and returns its measurement (JSON-ready) and the heap itself
(:class:`Heap`, to draw); ``repose_study(scenario, seeds)`` repeats it over seeds and reports the
mean and spread; ``calibrate_friction(scenario, target_deg)`` looks for the phi_m whose mean repose
angle is ``target_deg`` by bisection, and says so when the target lies outside the angles the
range of phi_m can give.  ``run_heap(scenario, out)`` is the heap kind's driver (one heap, its
``metrics.json`` and figure: ``pydem-edu run heap-glass``, sweeps of heaps);
``write_repose_study`` and ``write_calibration`` write what ``pydem-edu repose`` writes.
"""

from __future__ import annotations

import statistics
import time as wallclock
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pydem_edu.damping import CundallLocalDamping, NoDamping
from pydem_edu.errors import InputError
from pydem_edu.measure.flow import rms_speed
from pydem_edu.measure.repose import repose_angle
from pydem_edu.runs import driver
from pydem_edu.runs.driver import Checkpoint, SampledRun, TimeSeries, drive, load_checkpoint
from pydem_edu.runs.outputs import log_line
from pydem_edu.scenarios.preparation import settle
from pydem_edu.scenarios.repose import PAPER_REPOSE, ReposeScenario, build_pile
from pydem_edu.walls import Wall


@dataclass
class Heap:
    """A heap at rest, to draw: its discs' ``centres`` (n, 2) [m] and ``radii`` (n,) [m] (the base and
    the grains left in the hopper excluded), the ``walls``, and the pour's time ``series``."""

    centres: np.ndarray
    radii: np.ndarray
    walls: list[Wall]
    series: dict = field(default_factory=dict)


class HeapRow:
    """The heap's time series row at a sample: the rms speed and the kinetic energy."""

    def __call__(self, run: SampledRun) -> dict[str, float]:
        return {"time_s": run.time, "rms_speed_mps": rms_speed(run.sim), "kinetic_J": run.sim.energy.kinetic}


class HeapAtRest:
    """Stops with "at rest" once the rms speed is below ``speed`` [m/s], ``after`` [s] from the opening."""

    def __init__(self, speed: float, after: float = 0.3) -> None:
        self.speed = speed
        self.after = after

    def __call__(self, run: SampledRun) -> str | None:
        return "at rest" if run.time > self.after and run.series["rms_speed_mps"][-1] < self.speed else None


#: what a heap checkpoint holds besides the run, its observers and stop rules
CHECKPOINT_EXTRA = ("wall_before",)


def run_repose(scenario: ReposeScenario, log: Callable[[str], None] | None = None, *,
               checkpoint_path: Path | None = None, resume: bool = False) -> tuple[dict, Heap]:
    """One heap: settle in the hopper, open it, run to rest, measure.  Returns (measurement, heap).

    The pour goes through the common driver (:mod:`pydem_edu.runs.driver`), sampled every 0.01 s
    (the time series ``series`` of the measurement: rms speed, kinetic energy) and stopped at rest
    (rms speed below ``rest_speed``, from 0.3 s after the opening).  With ``checkpoint_path``,
    Ctrl-C saves the pour there and ``resume=True`` continues it.
    """
    started = wallclock.perf_counter()
    if resume:
        saved = load_checkpoint(checkpoint_path, scenario, CHECKPOINT_EXTRA)
        run, observers, stop_rules, wall_before = (saved[k] for k in ("run", "observers", "stop_rules", "wall_before"))
        if log:
            log(f"resuming {scenario.name} at t = {run.time:.3f} s after the opening")
    else:
        wall_before = 0.0
        sim, sides = build_pile(scenario)
        settle(sim, damping_chi=scenario.settle_damping, speed=scenario.settle_speed,
               max_time=scenario.max_settle_time, check_interval=0.01, earliest=0.05)
        check = max(1, round(0.01 / sim.dt))  # the pour is sampled (and its rest tested) every 0.01 s
        sim.damping = CundallLocalDamping(scenario.pour_damping) if scenario.pour_damping > 0.0 else NoDamping()
        sim.remove_walls(sides)
        run = SampledRun(sim, sample_steps=check, max_duration=scenario.max_duration)
        observers, stop_rules = [TimeSeries(HeapRow())], [HeapAtRest(scenario.rest_speed)]
    checkpoint = None
    if checkpoint_path is not None:
        checkpoint = Checkpoint(checkpoint_path, scenario, {"wall_before": wall_before + wallclock.perf_counter() - started})
    drive(run, observers, stop_rules, progress=False, checkpoint=checkpoint)
    sim = run.sim
    body_y = sim.bodies.position[:, 1]
    in_heap = ~sim.bodies.fixed & (body_y < scenario.heap_ceiling)  # not left in the hopper
    mobile = in_heap[sim.discs.body]
    centres, radii = sim.disc_positions[mobile], sim.discs.radius[mobile]
    fit = repose_angle(centres, radii, base=scenario.base_radius, bin_width=2.0 * scenario.disc_radius,
                       flanks=("right",) if scenario.is_wedge else ("left", "right"))
    at_rest = run.stop_reason == "at rest"
    result = {"angle_deg": fit["angle_deg"],
              "left_deg": fit["left"]["angle_deg"] if fit["left"] else None,
              "right_deg": fit["right"]["angle_deg"] if fit["right"] else None,
              "height_m": fit["height_m"], "at_rest": at_rest,
              "left_in_hopper": int(np.sum(~sim.bodies.fixed & ~in_heap)), "time_after_release_s": run.time,
              "dt_s": sim.dt, "steps": sim.step_count, "wall_time_s": wall_before + wallclock.perf_counter() - started,
              "scenario": scenario.as_dict(), "fit": fit}
    if log:
        log(f"  {scenario.material} phi_m = {scenario.friction_deg:g} deg, seed {scenario.seed}: repose "
            f"{result['angle_deg']:.2f} deg (left {_fmt(result['left_deg'])}, right {_fmt(result['right_deg'])}), "
            f"{'at rest' if at_rest else 'NOT at rest'} after {result['time_after_release_s']:.2f} s, "
            f"{result['wall_time_s']:.1f} s wall")
    return result, Heap(centres, radii, sim.walls, run.series)


def _fmt(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def repose_study(scenario: ReposeScenario, seeds: Sequence[int] = (0, 1, 2),
                 log: Callable[[str], None] | None = None) -> tuple[dict, list[Heap]]:
    """The repose angle over several random packings: (the study: mean, standard deviation, every
    run's measurement; the heaps, in the order of ``seeds``)."""
    if not len(seeds):
        raise InputError(f"seeds = {seeds!r} is empty: at least one packing seed is needed")
    runs, heaps = zip(*(run_repose(scenario.replace(seed=int(seed)), log=log) for seed in seeds), strict=True)
    angles = [r["angle_deg"] for r in runs]
    study = {"material": scenario.material, "phi_m": scenario.friction_deg, "seeds": list(seeds),
             "angles_deg": angles, "mean_deg": statistics.fmean(angles),
             "std_deg": statistics.stdev(angles) if len(angles) > 1 else 0.0, "runs": list(runs)}
    return study, list(heaps)


def calibrate_friction(scenario: ReposeScenario, target_deg: float, low: float = 5.0, high: float = 45.0,
                       tolerance_deg: float = 0.5, max_iterations: int = 8, seeds: Sequence[int] = (0, 1),
                       log: Callable[[str], None] | None = None) -> dict:
    """phi_m [deg] in [low, high] whose mean repose angle (over ``seeds``) is within ``tolerance_deg`` of the target.

    Bisection on phi_m, which assumes that the repose angle rises with interparticle friction.  The
    bracket is checked first: the heaps at ``low`` and ``high`` must stand on either side of the
    target, otherwise no phi_m in the range can give it and the search stops there
    (``reachable: False``), instead of bisecting towards one end.  Then at most ``max_iterations``
    midpoints, until one is within the tolerance.

    Returns ``target_deg``; ``phi_m`` and ``angle_deg``, the best evaluation; ``converged`` (within
    the tolerance); ``reachable``; ``message``, one sentence saying which; and ``history``, every
    evaluation in order (``phi_m``, ``mean_deg``, ``std_deg``).
    """
    if not 0.0 <= low < high < 90.0:
        raise InputError(f"low = {low!r} and high = {high!r} deg must satisfy 0 <= low < high < 90")
    if not 0.0 < target_deg < 90.0:
        raise InputError(f"target_deg = {target_deg!r} must lie in (0, 90) deg")
    history: list[dict] = []

    def evaluate(phi_m: float) -> float:
        study, _ = repose_study(scenario.replace(phi_m=phi_m), seeds=seeds, log=log)
        history.append({"phi_m": phi_m, "mean_deg": study["mean_deg"], "std_deg": study["std_deg"]})
        return study["mean_deg"] - target_deg

    def result(reachable: bool, message: str) -> dict:
        best = min(history, key=lambda h: abs(h["mean_deg"] - target_deg))
        return {"target_deg": target_deg, "phi_m": best["phi_m"], "angle_deg": best["mean_deg"],
                "converged": abs(best["mean_deg"] - target_deg) <= tolerance_deg, "reachable": reachable,
                "message": message, "history": history}

    error_low, error_high = evaluate(low), evaluate(high)
    for phi_m, error in ((low, error_low), (high, error_high)):
        if abs(error) <= tolerance_deg:
            return result(True, f"phi_m = {phi_m:g} deg gives {target_deg + error:.2f} deg, within {tolerance_deg:g} deg")
    ends = f"the heaps stand at {target_deg + error_low:.2f} and {target_deg + error_high:.2f} deg"
    if error_low > 0.0 and error_high < 0.0:
        return result(False, f"the angle falls from phi_m = {low:g} to {high:g} deg ({ends}); the bisection needs it to rise")
    if error_low > 0.0 or error_high < 0.0:
        side = "below" if error_high < 0.0 else "above"
        return result(False, f"not reachable in [{low:g}, {high:g}] deg: {ends}, both {side} the target {target_deg:g} deg")
    for _ in range(max_iterations):
        middle = 0.5 * (low + high)
        error = evaluate(middle)
        if abs(error) <= tolerance_deg:
            return result(True, f"phi_m = {middle:.2f} deg gives {target_deg + error:.2f} deg, within {tolerance_deg:g} deg")
        if error > 0:
            high = middle
        else:
            low = middle
    return result(True, f"not within {tolerance_deg:g} deg after {max_iterations} bisection steps (the angle is noisy "
                        f"or not monotonic in phi_m); the best is listed")


def _heap_figure(heap: Heap, fit: dict, title: str, path: Path) -> None:
    from pydem_edu.plot.section4 import repose_figure
    from pydem_edu.plot.snapshots import save_figure

    save_figure(repose_figure(heap.centres, heap.radii, heap.walls, fit, title=title), path)


def run_heap(scenario: ReposeScenario, out: str | Path, *, cache_dir: str | Path | None = None,
             progress: bool = True, vtk: bool = True, animation: bool = True, figures: bool = True,
             resume: bool = False) -> dict:
    """The heap kind's driver: one heap (the scenario's seed) into ``out`` (which must exist).

    Writes ``metrics.json``: ``ours`` (angle_deg, left_deg, right_deg, height_m), ``paper`` (the
    paper's angle, where phi_m is the paper's calibrated value), ``at_rest``, ``stop_reason`` and the
    measurement's details; ``timeseries.csv`` (the pour's rms speed and kinetic energy every 0.01 s);
    and ``repose.png``.  Ctrl-C during the pour saves ``checkpoint.npz``; ``resume=True`` continues
    it.  ``cache_dir``, ``vtk`` and ``animation`` are accepted for the common driver signature; a
    heap has no packing cache, VTK frames or animation yet.
    """
    from pydem_edu.io import write_json
    from pydem_edu.io.files import require_directory_path, require_writable_directory, write_csv

    out = require_directory_path(out)
    checkpoint_file = driver.checkpoint_path(out)
    if checkpoint_file.exists() or not resume:  # (a missing checkpoint: load_checkpoint says so)
        require_writable_directory(out)  # refused now, not after the run
    measurement, heap = run_repose(scenario, log=log_line if progress else None, checkpoint_path=checkpoint_file,
                                   resume=resume)
    write_csv(out / "timeseries.csv", heap.series)
    paper = PAPER_REPOSE[scenario.material]
    metrics = {
        "scenario": measurement["scenario"],
        "ours": {key: measurement[key] for key in ("angle_deg", "left_deg", "right_deg", "height_m")},
        "paper": {"angle_deg": paper["angle_deg"]} if scenario.friction_deg == paper["phi_m"] else {},
        "at_rest": measurement["at_rest"],
        "stop_reason": "at rest" if measurement["at_rest"] else f"max_duration = {scenario.max_duration:g} s reached",
        "simulated_time_after_release_s": measurement["time_after_release_s"],
        **{key: measurement[key] for key in ("left_in_hopper", "dt_s", "steps", "fit")},
        "wall_time_s": {"total": measurement["wall_time_s"]},
    }
    write_json(out / "metrics.json", metrics)
    checkpoint_file.unlink(missing_ok=True)
    if figures:
        _heap_figure(heap, measurement["fit"], f"{scenario.name}, phi_m = {scenario.friction_deg:g} deg, "
                     f"seed {scenario.seed}", out / "repose.png")
    return metrics


def write_repose_study(scenario: ReposeScenario, seeds: Sequence[int], out: Path,
                       log: Callable[[str], None] | None = None) -> dict:
    """:func:`repose_study` into ``out``: ``repose.json`` (the study) and ``repose.png`` (the first heap)."""
    from pydem_edu.io import write_json

    study, heaps = repose_study(scenario, seeds=seeds, log=log)
    _heap_figure(heaps[0], study["runs"][0]["fit"], f"{scenario.material}, phi_m = {scenario.friction_deg:g} deg",
                 out / "repose.png")
    write_json(out / "repose.json", study)
    return study


def write_calibration(scenario: ReposeScenario, target_deg: float, seeds: Sequence[int], out: Path,
                      log: Callable[[str], None] | None = None) -> dict:
    """:func:`calibrate_friction` into ``out``: ``calibration.json`` and ``calibration.png``."""
    from pydem_edu.io import write_json
    from pydem_edu.plot.section4 import calibration_figure
    from pydem_edu.plot.snapshots import save_figure

    result = calibrate_friction(scenario, target_deg, seeds=seeds, log=log)
    write_json(out / "calibration.json", result)
    save_figure(calibration_figure(result, PAPER_REPOSE[scenario.material],
                                   title=f"{scenario.material}: phi_m for a {target_deg:g} deg heap"),
                out / "calibration.png")
    return result
