"""Run the angle-of-repose test (section 4.2), over a few random packings, and calibrate phi_m.

``run_repose(scenario)`` builds, settles, releases and measures one pile (procedure in
:mod:`pydem_edu.scenarios.repose`); ``repose_study(scenario, seeds)`` repeats it over seeds and
reports the mean and spread; ``calibrate_friction(scenario, target_deg)`` finds the phi_m whose
mean repose angle is ``target_deg`` by bisection (the angle rises with phi_m).
"""

from __future__ import annotations

import statistics
import sys
import time as wallclock
from collections.abc import Callable, Sequence

import numpy as np

from pydem_edu.damping import CundallLocalDamping, NoDamping
from pydem_edu.measure.flow import rms_speed
from pydem_edu.measure.repose import repose_angle
from pydem_edu.packing.redf import redf_pack
from pydem_edu.scenarios.repose import ReposeScenario
from pydem_edu.simulation import Simulation


def build_pile(scenario: ReposeScenario) -> tuple[Simulation, list[int]]:
    """The packed hopper above the fixed base; returns (simulation, index of the outlet lid)."""
    wall_material = scenario.outlet_lid()[0].material
    packing = redf_pack(scenario.hopper(), scenario.shape, scenario.particle, porosity=scenario.porosity,
                        dispersity=scenario.dispersity, count=scenario.count, seed=scenario.seed,
                        wall_material=wall_material)
    bodies = packing.make_bodies(scenario.particle) + scenario.base()
    model = scenario.contact_model()
    lid = scenario.outlet_lid()
    sim = Simulation(bodies, lid + scenario.hopper_walls() + scenario.end_walls(), particle_model=model,
                     wall_model=model, damping=NoDamping(), gravity=(0.0, -9.81), initial_overlap_tolerance=0.05,
                     dt_safety=scenario.dt_safety, skin=scenario.base_radius)
    return sim, list(range(len(lid)))


def run_repose(scenario: ReposeScenario, log: Callable[[str], None] | None = None) -> dict:
    """One heap: settle in the hopper, open it, run to rest, measure.  Returns the measurement and the heap."""
    started = wallclock.perf_counter()
    sim, sides = build_pile(scenario)
    sim.damping = CundallLocalDamping(scenario.settle_damping)
    check = max(1, round(0.01 / sim.dt))
    sim.run(until=lambda s: s.time > 0.05 and rms_speed(s) < scenario.settle_speed, check_every=check,
            max_duration=scenario.max_settle_time)
    sim.damping = NoDamping()
    sim.remove_walls(sides)
    release = sim.time
    sim.run(until=lambda s: s.time - release > 0.3 and rms_speed(s) < scenario.rest_speed, check_every=check,
            max_duration=scenario.max_duration)
    body_y = sim.bodies.position[:, 1]
    in_heap = ~sim.bodies.fixed & (body_y < scenario.base_radius + scenario.outlet_height)  # not left in the hopper
    mobile = in_heap[sim.discs.body]
    centres, radii = sim.disc_positions[mobile], sim.discs.radius[mobile]
    fit = repose_angle(centres, radii, base=scenario.base_radius, bin_width=2.0 * scenario.base_radius)
    at_rest = rms_speed(sim) < scenario.rest_speed
    result = {"angle_deg": fit["angle_deg"],
              "left_deg": fit["left"]["angle_deg"] if fit["left"] else None,
              "right_deg": fit["right"]["angle_deg"] if fit["right"] else None,
              "height_m": fit["height_m"], "at_rest": at_rest,
              "left_in_hopper": int(np.sum(~sim.bodies.fixed & ~in_heap)), "time_after_release_s": sim.time - release,
              "dt_s": sim.dt, "steps": sim.step_count, "wall_time_s": wallclock.perf_counter() - started,
              "scenario": scenario.as_dict(), "fit": fit, "centres": centres, "radii": radii,
              "walls": sim.walls}
    if log:
        log(f"  {scenario.material} phi_m = {scenario.friction_deg:g} deg, seed {scenario.seed}: repose "
            f"{result['angle_deg']:.2f} deg (left {_fmt(result['left_deg'])}, right {_fmt(result['right_deg'])}), "
            f"{'at rest' if at_rest else 'NOT at rest'} after {result['time_after_release_s']:.2f} s, "
            f"{result['wall_time_s']:.1f} s wall")
    return result


def _fmt(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def repose_study(scenario: ReposeScenario, seeds: Sequence[int] = (0, 1, 2),
                 log: Callable[[str], None] | None = None) -> dict:
    """The repose angle over several random packings: mean, standard deviation, every run."""
    runs = [run_repose(scenario.replace(seed=int(seed)), log=log) for seed in seeds]
    angles = [r["angle_deg"] for r in runs]
    return {"material": scenario.material, "phi_m": scenario.friction_deg, "seeds": list(seeds),
            "angles_deg": angles, "mean_deg": statistics.fmean(angles),
            "std_deg": statistics.stdev(angles) if len(angles) > 1 else 0.0, "runs": runs}


def calibrate_friction(scenario: ReposeScenario, target_deg: float, low: float = 5.0, high: float = 45.0,
                       tolerance_deg: float = 0.5, max_iterations: int = 8, seeds: Sequence[int] = (0, 1),
                       log: Callable[[str], None] | None = None) -> dict:
    """phi_m [deg] in [low, high] whose mean repose angle (over ``seeds``) is within ``tolerance_deg`` of the target.

    Bisection on phi_m: the repose angle rises with interparticle friction.  Stops at the
    tolerance or after ``max_iterations``; returns the best phi_m found and every evaluation.
    """
    if not 0.0 <= low < high < 90.0:
        raise ValueError(f"low = {low!r} and high = {high!r} deg must satisfy 0 <= low < high < 90")
    history = []
    best = None
    for _ in range(max_iterations):
        middle = 0.5 * (low + high)
        study = repose_study(scenario.replace(phi_m=middle), seeds=seeds, log=log)
        error = study["mean_deg"] - target_deg
        history.append({"phi_m": middle, "mean_deg": study["mean_deg"], "std_deg": study["std_deg"]})
        if best is None or abs(error) < abs(best["mean_deg"] - target_deg):
            best = history[-1]
        if abs(error) <= tolerance_deg:
            break
        if error > 0:
            high = middle
        else:
            low = middle
    return {"target_deg": target_deg, "phi_m": best["phi_m"], "angle_deg": best["mean_deg"], "history": history}


def stderr_log(message: str) -> None:
    sys.stderr.write(message + "\n")
    sys.stderr.flush()
