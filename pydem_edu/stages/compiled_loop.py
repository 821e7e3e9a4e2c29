"""The compiled step loop: many time steps in one call, and its glue to :class:`~pydem_edu.simulation.Simulation`.

In the common configuration (the compiled kernel, :class:`~pydem_edu.integrators.Leapfrog`, no
or Cundall's local damping, no bonds: :func:`applies`) the stages of a step run inside one
Numba call, ``leapfrog_steps`` of the kernel compiled for the simulation's laws
(:mod:`pydem_edu.compiled.step_template`, :mod:`pydem_edu.compiled.kernel_cache`), for up to a chunk of steps.  This
module hands that call the arrays of the simulation's stages, takes back the histories, the
contacts in force, the ledger's sums and the clock, and does in Python what the call stops
for: a Verlet-list rebuild, an overlap past the limit, a value that is no longer finite.  The
trajectory is that of one Python step at a time (``Simulation._python_step``), bit for bit
(``tests/test_compiled_steps.py``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from pydem_edu import kernels, timestep
from pydem_edu.compiled import step_template
from pydem_edu.compiled.kernel_cache import CompiledKernel
from pydem_edu.contacts.narrow_phase import ContactGeometry
from pydem_edu.damping import CundallLocalDamping, NoDamping
from pydem_edu.integrators import Leapfrog

if TYPE_CHECKING:
    from pydem_edu.simulation import Simulation


def applies(sim: Simulation) -> bool:
    """Whether the simulation's configuration is one the compiled loop covers."""
    return (sim.kernel == "compiled" and type(sim.integrator) is Leapfrog and not len(sim.bonds)
            and type(sim.damping) in (NoDamping, CundallLocalDamping))


def run_chunk(sim: Simulation, max_steps: int) -> int:
    """Up to ``max_steps`` steps in compiled calls, rebuilding the Verlet list as needed; returns the steps done."""
    done_total = 0
    while done_total < max_steps:
        if not sim._neighbours.is_built_for(len(sim.discs)):
            sim._rebuild(sim._disc_positions())
        done, status = _run_steps(sim, max_steps - done_total)
        done_total += done
        if status == step_template.REBUILD:
            sim._rebuild(sim._disc_positions())
        elif status == step_template.NOT_FINITE:
            timestep.check_finite(sim.bodies, sim.step_count, sim.time)  # raises, naming the body
        elif status != step_template.DONE:
            raise AssertionError(f"compiled steps returned status {status}")  # overlaps raise inside
    return done_total


def leapfrog_steps(kernel: CompiledKernel, *arguments: object) -> tuple:
    """The kernel's compiled time loop, called with ``arguments`` (a function of its own, so that a
    test can interrupt a run where Ctrl-C usually lands: as this call returns)."""
    return kernel.module.leapfrog_steps(*arguments)


def _run_steps(sim: Simulation, max_steps: int) -> tuple[int, int]:
    """One call of the kernel's ``leapfrog_steps``; returns (steps done, why it stopped)."""
    b, d, w = sim.bodies, sim.discs, sim._wall_arrays
    pairs, walls = sim._pairs, sim._wall_contacts

    e = sim.energy
    ledger = np.array([e.dissipated_normal, e.dissipated_friction, e.dissipated_damping])
    stored = np.array([*pairs.stored, *walls.stored], dtype=float)
    chi = sim.damping.chi if isinstance(sim.damping, CundallLocalDamping) else 0.0
    positions = sim._positions
    kernel = sim.compiled_kernel()
    kernels.use_threads(sim.threads)
    (done, status, pair_history, wall_history, pair_last, wall_last, potential, velocity_before,
     omega_before) = leapfrog_steps(
        kernel, max_steps, sim.dt, sim._increment_dt,
        b.position, b.velocity, b.angle, b.angular_velocity, b.mass, b.inverse_mass, b.inverse_inertia,
        sim._gravity.on_mobile, ~b.fixed, sim._gravity.g, d.body, d.offset, positions.direct, positions.has_offsets,
        sim._neighbours.reference, 0.5 * sim.skin, chi, sim.track_energy, sim.max_overlap_fraction,
        pairs.compiled_arrays(), pairs.history.values, pairs.rows_in_force(),
        kernel.pair,
        (*walls.compiled_arrays(), walls.row_disc, walls.row_wall, walls.run_start), walls.history.values,
        walls.rows_in_force(), kernel.wall,
        (w.kind, w.p0, w.p1, w.angle0, w.span, w.caps, w.side, w.neighbour, w.neighbour_end, w.corner),
        ledger, stored)
    for status_set, stage, last in ((step_template.OVERLAP_PAIRS, pairs, pair_last),
                                    (step_template.OVERLAP_WALLS, walls, wall_last)):
        if status == status_set:
            sim._count_steps(done)  # the steps done before the one that failed, as the Python step counts them
            rows, overlap, n_x, n_y = last[:4]
            stage.overlap_error(ContactGeometry(rows, overlap, n_x, n_y, wall=last[8] if len(last) > 8 else None))
    if done == 0:
        return 0, status
    pairs.history.values, walls.history.values = pair_history, wall_history
    for stage, last in ((pairs, pair_last), (walls, wall_last)):
        rows, overlap, n_x, n_y, normal_force, shear_force, point_x, point_y = last[:8]
        stage.record_in_force(rows, overlap, normal_force, shear_force, n_x, n_y, point_x, point_y,
                              last[8] if len(last) > 8 else None)
    sim._count_steps(done)
    sim.integrator.steps += done
    sim.integrator.force_evaluations += done
    sim._increment_dt = sim.dt
    if sim.track_energy:
        e.dissipated_normal, e.dissipated_friction, e.dissipated_damping = (float(v) for v in ledger)
        pairs.stored, walls.stored = (float(stored[0]), float(stored[1])), (float(stored[2]), float(stored[3]))
        sim._potential = float(potential)
        sim._book_state_energy(velocity_before, omega_before)
    return done, status
