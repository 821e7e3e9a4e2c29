"""Run the angle-of-repose test (section 4.2), over a few random packings, and calibrate phi_m.

``run_repose(scenario)`` builds, settles, releases and measures one pile (procedure in
:mod:`pydem_edu.scenarios.repose`); ``repose_study(scenario, seeds)`` repeats it over seeds and
reports the mean and spread; ``calibrate_friction(scenario, target_deg)`` looks for the phi_m whose
mean repose angle is ``target_deg`` by bisection, and says so when the target lies outside the
angles the range of phi_m can give.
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
                     dt_safety=scenario.dt_safety, skin=scenario.disc_radius)
    return sim, list(range(len(lid)))


def run_repose(scenario: ReposeScenario, log: Callable[[str], None] | None = None) -> dict:
    """One heap: settle in the hopper, open it, run to rest, measure.  Returns the measurement and the heap."""
    started = wallclock.perf_counter()
    sim, sides = build_pile(scenario)
    sim.damping = CundallLocalDamping(scenario.settle_damping)
    check = max(1, round(0.01 / sim.dt))
    sim.run(until=lambda s: s.time > 0.05 and rms_speed(s) < scenario.settle_speed, check_every=check,
            max_duration=scenario.max_settle_time)
    sim.damping = CundallLocalDamping(scenario.pour_damping) if scenario.pour_damping > 0.0 else NoDamping()
    sim.remove_walls(sides)
    release = sim.time
    sim.run(until=lambda s: s.time - release > 0.3 and rms_speed(s) < scenario.rest_speed, check_every=check,
            max_duration=scenario.max_duration)
    body_y = sim.bodies.position[:, 1]
    in_heap = ~sim.bodies.fixed & (body_y < scenario.base_radius + scenario.outlet_height)  # not left in the hopper
    mobile = in_heap[sim.discs.body]
    centres, radii = sim.disc_positions[mobile], sim.discs.radius[mobile]
    fit = repose_angle(centres, radii, base=scenario.base_radius, bin_width=2.0 * scenario.disc_radius)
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
    if not len(seeds):
        raise ValueError(f"seeds = {seeds!r} is empty: at least one packing seed is needed")
    runs = [run_repose(scenario.replace(seed=int(seed)), log=log) for seed in seeds]
    angles = [r["angle_deg"] for r in runs]
    return {"material": scenario.material, "phi_m": scenario.friction_deg, "seeds": list(seeds),
            "angles_deg": angles, "mean_deg": statistics.fmean(angles),
            "std_deg": statistics.stdev(angles) if len(angles) > 1 else 0.0, "runs": runs}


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
        raise ValueError(f"low = {low!r} and high = {high!r} deg must satisfy 0 <= low < high < 90")
    if not 0.0 < target_deg < 90.0:
        raise ValueError(f"target_deg = {target_deg!r} must lie in (0, 90) deg")
    history: list[dict] = []

    def evaluate(phi_m: float) -> float:
        study = repose_study(scenario.replace(phi_m=phi_m), seeds=seeds, log=log)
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


def stderr_log(message: str) -> None:
    sys.stderr.write(message + "\n")
    sys.stderr.flush()
