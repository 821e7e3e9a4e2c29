"""The 2-D granular column collapse, the problem of the throughput benchmark (``pydem-edu bench``).

nx x ny discs (radius uniform in [0.85, 1.15] x 0.3 m, areal density 3283 kg/m^2) on a
hexagonal lattice of spacing a = 2 r_max x 1.001 (no initial overlap), centred on x = 0, the
bottom row at y = a/2 just above a floor y = 0; gravity collapses it to both sides.  Contacts:
linear spring K_n = K_s = 1.5e8 N/m (particle and floor stiffness 3e8 N/m in series, eq 1),
viscous normal dashpot for e = 0.5, Coulomb friction mu = tan 25 deg; dt = 0.2 sqrt(m_min/K_n).
The benchmark's LAMMPS side builds the same column from its own input (``lammps_collapse2d.in``,
GRANULAR ``gran/hooke/history``), kept with its driver script outside the package
(:mod:`pydem_edu.benchmarks.throughput`).
"""

from __future__ import annotations

import math

import numpy as np

from contact_laws import ContactModel, Coulomb, LinearDashpot
from pydem_edu.bodies import Disc
from pydem_edu.errors import InputError
from pydem_edu.integrators import Integrator, Leapfrog
from pydem_edu.materials import Material
from pydem_edu.simulation import Simulation
from pydem_edu.walls import Segment

MEAN_RADIUS = 0.3
DISPERSITY = 0.15
DENSITY = 3283.0
CONTACT_STIFFNESS = 1.5e8


def column_collapse(
    nx: int = 30,
    ny: int = 30,
    seed: int = 4928459,
    restitution: float = 0.5,
    friction_deg: float = 25.0,
    integrator: Integrator | None = None,
    track_energy: bool = False,
    dt: float | None = None,
    skin: float = 0.45,
    model: ContactModel | None = None,
    **simulation_options: object,
) -> Simulation:
    """Build the benchmark's column collapse (see the module docstring); returns the Simulation.

    ``model`` replaces the benchmark's contact model (for particles and floor alike).
    """
    if nx < 1 or ny < 1:
        raise InputError(f"nx = {nx!r} and ny = {ny!r} must be integers >= 1")
    rng = np.random.default_rng(seed)
    r_max = MEAN_RADIUS * (1.0 + DISPERSITY)
    spacing = 2.0 * r_max * 1.001
    row = np.repeat(np.arange(ny), nx)
    col = np.tile(np.arange(nx), ny)
    x = (col - 0.5 * (nx - 1) + 0.5 * (row % 2) - 0.25) * spacing
    y = 0.5 * spacing + row * spacing * math.sqrt(3.0) / 2.0
    radii = MEAN_RADIUS * (1.0 + DISPERSITY * (2.0 * rng.random(nx * ny) - 1.0))
    particle = Material(density=DENSITY, kn=2 * CONTACT_STIFFNESS, ks=2 * CONTACT_STIFFNESS, friction_deg=friction_deg)
    floor = Material(kn=2 * CONTACT_STIFFNESS, ks=2 * CONTACT_STIFFNESS, friction_deg=friction_deg)
    bodies = [Disc(r, particle, position=(px, py)) for r, px, py in zip(radii, x, y, strict=True)]
    width = nx * spacing
    walls = [Segment((-3.0 * width, 0.0), (3.0 * width, 0.0), floor)]
    model = model or ContactModel(LinearDashpot(e=restitution), Coulomb())
    if dt is None:
        m_min = DENSITY * math.pi * (MEAN_RADIUS * (1.0 - DISPERSITY)) ** 2
        dt = 0.2 * math.sqrt(m_min / CONTACT_STIFFNESS)
    return Simulation(
        bodies, walls, particle_model=model, wall_model=model,
        integrator=integrator or Leapfrog(), dt=dt, skin=skin, track_energy=track_energy,
        **simulation_options,
    )
