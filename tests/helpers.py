"""Small scenes shared by the tests (built from the public API)."""

from __future__ import annotations

import numpy as np

from contact_laws import Bond, ContactModel, Coulomb, Frictionless, HystereticCR, LinearElastic
from pydem_edu import Clump, Cluster, Disc, Material, Segment, Simulation

ROCK = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=25.0)
BED = Material(kn=1.5e8, ks=1.5e8, friction_deg=25.0)


def mixed_bodies(rng: np.random.Generator, n_side: int = 4, spacing: float = 1.3, speed: float = 3.0,
                 offset=(0.0, 0.0), turn: float = 0.0) -> list:
    """Discs, B-type clumps and C-type clusters on a grid with random velocities and spins.

    ``offset`` and ``turn`` [rad] move and rotate the whole scene (for frame-invariance tests).
    """
    c, s = np.cos(turn), np.sin(turn)
    rot = np.array([[c, -s], [s, c]])
    bodies = []
    for k in range(n_side * n_side):
        p = rot @ np.array([(k % n_side) * spacing, (k // n_side) * spacing]) + offset
        v = rot @ (rng.uniform(-speed, speed, 2))
        w = rng.uniform(-2.0, 2.0)
        a = rng.uniform(0, np.pi) + turn
        kind = k % 3
        if kind == 0:
            bodies.append(Disc(rng.uniform(0.25, 0.35), ROCK, position=p, angle=a, velocity=v, angular_velocity=w))
        elif kind == 1:
            bodies.append(Clump([(-0.18, 0.0, 0.3), (0.18, 0.0, 0.3)], ROCK, position=p, angle=a, velocity=v,
                                angular_velocity=w))
        else:
            bodies.append(Cluster([(-0.2625, 0.0, 0.3), (0.2625, 0.0, 0.225)], ROCK, position=p, angle=a,
                                  velocity=v, angular_velocity=w))
    return bodies


def momenta(sim: Simulation) -> tuple[np.ndarray, float]:
    """Linear momentum (2,) [kg m/s] and angular momentum about the origin [kg m^2/s]."""
    b = sim.bodies
    p = (b.mass[:, None] * b.velocity).sum(axis=0)
    orbital = b.mass * (b.position[:, 0] * b.velocity[:, 1] - b.position[:, 1] * b.velocity[:, 0])
    return p, float(np.sum(orbital + b.inertia * b.angular_velocity))


def pulled_pair(speed: float, bond: Bond) -> Simulation:
    """A two-disc cluster (radii 0.3 and 0.225 m, touching) whose halves fly apart at ``speed`` and
    ``speed * m_a / m_b`` [m/s] (zero total momentum), no gravity: the bond is pulled in tension."""
    cluster = Cluster([(-0.3, 0.0, 0.3), (0.225, 0.0, 0.225)], ROCK, bond=bond)
    sim = Simulation([cluster], particle_model=ContactModel(HystereticCR(CR=0.5), Coulomb(), bond), gravity=(0.0, 0.0))
    sim.bodies.velocity[0] = (-speed, 0.0)
    sim.bodies.velocity[1] = (speed * sim.bodies.mass[0] / sim.bodies.mass[1], 0.0)
    return sim


def frictional_model(cr: float = 0.5) -> ContactModel:
    return ContactModel(HystereticCR(CR=cr), Coulomb())


def elastic_frictionless() -> ContactModel:
    return ContactModel(LinearElastic(), Frictionless())


__all__ = ["BED", "ROCK", "TINY_AVALANCHE", "Bond", "Segment", "elastic_frictionless", "frictional_model", "mixed_bodies",
           "momenta"]


#: a section 3 avalanche small and short enough for the default test run (model 2's parameters,
#: particles 5 times the paper's size, 2 s after release: not at rest)
TINY_AVALANCHE = """[scenario]
preset = "model2"
particle_scale = 5.0
porosity = 0.3
max_settle_time = 0.5
max_duration = 2.0
flow_time = 1.0
sample_interval = 0.1
frame_interval = 0.5
"""


def registered_normal_laws(rebounds: tuple[float, ...] = (0.2, 1.0)) -> list:
    """An instance of every registered normal law (built-in or from an installed package), at each of
    ``rebounds`` (its coefficient of rebound, NormalLaw.from_rebound) where it has one, else with its
    defaults: the tests iterate the registry, never a list of their own."""
    from contact_laws import registry
    from contact_laws.base import NormalLaw

    laws = []
    for name in registry.available():
        law = registry.get(name)
        if issubclass(law, NormalLaw):
            laws += [law.from_rebound(cr) for cr in rebounds] if law.rebound_parameter else [law()]
    return laws


def registered_tangential_laws() -> list:
    """An instance of every registered tangential law, with its defaults."""
    from contact_laws import registry
    from contact_laws.base import TangentialLaw

    return [registry.get(name)() for name in registry.available() if issubclass(registry.get(name), TangentialLaw)]
