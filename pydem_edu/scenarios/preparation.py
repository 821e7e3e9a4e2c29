"""The preparation stage every kind shares: settle a packed mass under gravity behind its walls.

A REDF packing (:mod:`pydem_edu.packing.redf`) is built without gravity; before release the mass
settles under gravity with Cundall's local damping (eq 7), a preparation step only, until its
root-mean-square speed is below ``speed`` (checked every ``check_interval`` s, not before
``earliest`` s) or ``max_time`` s have passed.  The kinds differ only in these numbers, which
they keep as fields or constants of their own:

=========== ================= ============== ========== ==========================
kind        damping chi       check interval earliest   speed, max time
=========== ================= ============== ========== ==========================
avalanche   ``settle_damping`` 0.05 s        0.5 s      ``settle_speed``, ``max_settle_time``
chute       ``settle_damping`` 0.01 s        0.05 s     ``settle_speed``, ``max_settle_time``
heap        ``settle_damping`` 0.01 s        0.05 s     ``settle_speed``, ``max_settle_time``
=========== ================= ============== ========== ==========================

After settling, the caller sets the damping of the run (none in the paper's runs) and removes
the walls that held the mass (the release).

Before any of it, when a scenario is built, it refuses a ``dt_safety`` that the simulation built
after the packing would refuse, from :func:`particles_time_step_report`, so a scenario file or a
sweep point with one is refused before anything is packed.
"""

from __future__ import annotations

import numpy as np

from contact_laws.model import ContactModel
from pydem_edu import timestep
from pydem_edu.bodies.shapes import ParticleShape
from pydem_edu.damping import CundallLocalDamping
from pydem_edu.materials import Material
from pydem_edu.measure.flow import rms_speed
from pydem_edu.simulation import Simulation, preflight_report
from pydem_edu.walls import Segment


def particles_time_step_report(shape: ParticleShape, material: Material, wall_material: Material,
                               particle_model: ContactModel, wall_model: ContactModel) -> timestep.TimeStepReport:
    """The pre-flight analysis (:func:`~pydem_edu.simulation.preflight_report`, the Simulation's own) of two
    particles of ``shape`` and ``material`` (in contact through ``particle_model``) and one wall of
    ``wall_material`` (``wall_model``), at the shape's given size.

    Its ``steps_at_stability_limit`` / dt_safety are the steps per contact of a simulation of any
    number of such particles at any sizes on such walls, exactly: the contact period and the stability
    limit both scale as sqrt(m/K) (:attr:`~pydem_edu.timestep.TimeStepReport.steps_at_stability_limit`).
    A scenario knows from it, before anything is packed, the steps per contact of the simulation it
    will build, and refuses a ``dt_safety`` that simulation would refuse
    (:func:`~pydem_edu.timestep.require_dt_safety`).
    """
    bond = particle_model.bond if shape.kind == "cluster" else None
    bodies = [shape.make(material, 1.0, (4.0 * shape.reach * k, 0.0), bond=bond) for k in range(2)]
    wall = Segment((-shape.reach, -2.0 * shape.reach), (8.0 * shape.reach, -2.0 * shape.reach), wall_material)
    # a stiffness near the largest float overflows eq 1's k_i k_j here as in the Simulation: the steps
    # are then nan, which require_dt_safety lets through for the Simulation to judge
    with np.errstate(over="ignore", invalid="ignore"):
        return preflight_report(bodies, [wall], particle_model, wall_model)


def settle(sim: Simulation, *, damping_chi: float, speed: float, max_time: float, check_interval: float,
           earliest: float, progress: bool = False) -> float:
    """Settle ``sim`` under gravity with Cundall damping ``damping_chi`` (module docstring); returns the
    rms speed [m/s] at the end.  The damping is left in place: the caller sets the run's."""
    sim.damping = CundallLocalDamping(damping_chi)
    check = max(1, round(check_interval / sim.dt))
    sim.run(until=lambda s: s.time > earliest and rms_speed(s) < speed, check_every=check, max_duration=max_time,
            progress=progress)
    return rms_speed(sim)
