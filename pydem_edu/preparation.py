"""Changes to a simulation between its stages: what a packing or a run protocol does to the system.

REDF grows the bodies (:func:`scale_bodies`) and lowers the friction while it packs
(:func:`set_friction`); a release removes the walls of the box (:func:`remove_walls`).  Each
change is made between two time steps: the Verlet list is rebuilt, the contacts keep their
history where the pair still exists, and the integrator forgets what it carried over
(``Simulation._restart_integrator``).  The public methods of
:class:`~pydem_edu.simulation.Simulation` of the same names call these functions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from pydem_edu import timestep
from pydem_edu.errors import PreflightError
from pydem_edu.validation import require_in_range, require_positive
from pydem_edu.walls import WallArrays

if TYPE_CHECKING:
    from pydem_edu.simulation import Simulation


def scale_bodies(sim: Simulation, factor: float, scale_time_step: bool = False) -> None:
    """Scale every body about its centre of mass by ``factor`` > 0 (REDF's radius expansion).

    Disc radii and offsets are multiplied by ``factor``, masses by factor^2 and moments of
    inertia by factor^4 (same density, unit thickness); positions, angles and velocities are
    kept, so contacts overlap more (factor > 1) and push the bodies apart on the next steps.
    Bond rest overlaps and widths scale with the discs.  The time step is kept, or with
    ``scale_time_step`` multiplied by the ratio of the new stability limit to the old (dt/dt_crit is
    kept: dt_crit = 2/omega_max grows as sqrt(m/k), by ``factor`` for a uniform scaling), and the scaled
    bodies are checked as the constructor checks them, before anything changes (a refused scaling,
    PreflightError, leaves the simulation as it was): against the new stability limit and the
    self-weight overlap, and, when they shrink (factor < 1), for the steps per contact.  A contact
    period scales as sqrt(m) = factor, so a shrink by 0.2 takes the default 27 steps per contact
    to 5.4, fewer than ``min_steps_per_contact`` (refused); below 10 it is warned (AccuracyWarning).
    Growing bodies only adds steps and raises the limit.
    """
    factor = require_positive("factor", factor)
    b, d = sim.bodies, sim.discs
    report = sim._analyse_timestep(replace(b, mass=b.mass * factor**2, inertia=b.inertia * factor**4, reach=b.reach * factor),
                                   replace(d, radius=d.radius * factor))
    dt = sim.dt * report.stability_limit / sim.preflight_report.stability_limit if scale_time_step else sim.dt
    report.dt = dt
    try:
        timestep.check(report, dt, sim.max_self_weight_overlap)
        if factor < 1.0:
            # a Simulation saved before the accuracy check has no min_steps_per_contact: the default
            minimum = getattr(sim, "min_steps_per_contact", timestep.MIN_STEPS_PER_CONTACT)
            timestep.check_accuracy(report, minimum, stacklevel=4)  # the warning names the caller of sim.scale_bodies
    except PreflightError as error:
        raise PreflightError(f"scale_bodies(factor = {factor:g}) refused, the bodies left as they were: {error}") from None
    d.radius *= factor
    d.offset *= factor
    b.mass *= factor**2
    b.inertia *= factor**4
    b.inverse_mass = np.where(b.fixed, 0.0, 1.0 / b.mass)
    b.inverse_inertia = np.where(b.fixed, 0.0, 1.0 / b.inertia)
    b.reach *= factor
    sim.bonds.rest_overlap *= factor
    sim.bonds.radius *= factor
    sim.preflight_report = report
    sim.dt = dt
    largest = float(sim.discs.radius.max())
    walls = sim._wall_arrays
    if any(np.any(kind.array_too_tight(walls, rows, largest) != kind.array_too_tight(walls, rows, largest / factor))
           for kind, rows in walls.kinds(np.arange(len(walls)))):
        # a wall is too tight for the new largest disc and was not for the old (an arc): links may change
        walls = WallArrays.from_walls(sim.walls, smallest_linked_arc=largest)
        if not np.array_equal(walls.surface, sim._wall_arrays.surface):
            walls.tan_friction = sim._wall_arrays.tan_friction
            sim._wall_arrays = walls
            sim._carry_wall_contacts(np.arange(len(sim.walls)))
    sim._rebuild(sim._disc_positions())
    sim._restart_integrator()


def set_friction(sim: Simulation, particle_deg: float | None = None, wall_deg: float | None = None) -> None:
    """Override the friction angles [deg] of every disc (phi_m) and/or every wall (delta).

    REDF lowers the friction while it packs; a run can also switch friction between its
    stages.  Angles in [0, 90).  The materials of the bodies and walls are left untouched.
    """
    if particle_deg is not None:
        angle = require_in_range("particle_deg", particle_deg, 0.0, 90.0, high_inclusive=False)
        sim.discs.tan_friction[:] = math.tan(math.radians(angle))
    if wall_deg is not None:
        angle = require_in_range("wall_deg", wall_deg, 0.0, 90.0, high_inclusive=False)
        sim._wall_arrays.tan_friction[:] = math.tan(math.radians(angle))
    sim._rebuild(sim._disc_positions())
    sim._restart_integrator()


def remove_walls(sim: Simulation, indices: Sequence[int]) -> None:
    """Delete walls (e.g. the box around a settled mass); their contacts vanish, the contacts
    with the other walls go on with their history."""
    drop = {int(i) for i in indices}
    for i in drop:
        if not 0 <= i < len(sim.walls):
            raise IndexError(f"wall index {i} out of range: the simulation has {len(sim.walls)} walls")
    kept = [k for k in range(len(sim.walls)) if k not in drop]
    new_index = np.full(len(sim.walls), -1, dtype=np.int64)
    new_index[kept] = np.arange(len(kept))
    tan_friction = sim._wall_arrays.tan_friction[kept]  # keeps a set_friction override
    sim.walls = [sim.walls[k] for k in kept]
    sim._wall_arrays = WallArrays.from_walls(sim.walls, smallest_linked_arc=float(sim.discs.radius.max()))
    sim._wall_arrays.tan_friction = tan_friction
    sim._carry_wall_contacts(new_index)
    sim._rebuild(sim._disc_positions())
    sim._restart_integrator()
