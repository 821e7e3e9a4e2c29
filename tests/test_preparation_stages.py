"""Changing the system between steps (walls removed, bodies scaled, friction switched, damping
swapped): the run goes on as a simulation freshly built in the new state would."""

import math

import numpy as np
import pytest

from contact_laws import ContactModel, Coulomb, Frictionless, LinearElastic
from pydem_edu import Clump, CundallLocalDamping, Disc, Material, NoDamping, Segment, Simulation, VelocityVerlet

ROCK = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=40.0)
R = 0.3
ELASTIC = ContactModel(LinearElastic(), Frictionless())


def _one_step_velocity(sim: Simulation) -> np.ndarray:
    sim.step()
    return sim.bodies.velocity[0].copy()


def test_remove_walls_restarts_velocity_verlet():
    """A disc squeezed between two walls (no gravity, net force zero) loses the right wall: its next
    step must be the one a simulation with the left wall only takes from there (before: the cached
    acceleration of the balanced state, 0, made the first half-kick miss the wall's push)."""
    squeeze = 1e-4
    walls = [Segment((-R + squeeze, -1.0), (-R + squeeze, 1.0), ROCK), Segment((R - squeeze, -1.0), (R - squeeze, 1.0), ROCK)]
    sim = Simulation([Disc(R, ROCK)], walls, ELASTIC, integrator=VelocityVerlet(), gravity=(0.0, 0.0),
                     initial_overlap_tolerance=0.01)
    sim.run(steps=3)
    sim.remove_walls([1])
    fresh = Simulation([Disc(R, ROCK, position=sim.bodies.position[0], velocity=sim.bodies.velocity[0])], walls[:1],
                       ELASTIC, integrator=VelocityVerlet(), gravity=(0.0, 0.0), dt=sim.dt)
    expected = _one_step_velocity(fresh)
    assert expected[0] > 0.0
    np.testing.assert_allclose(_one_step_velocity(sim), expected, rtol=1e-12, atol=1e-15)


def test_scale_bodies_restarts_velocity_verlet():
    """A disc at rest on the floor grown by 0.1 % (REDF's expansion): its next step is a fresh
    simulation's with the grown disc (the cached acceleration had the old overlap and mass)."""
    floor = [Segment((-2.0, 0.0), (2.0, 0.0), ROCK)]
    sim = Simulation([Disc(R, ROCK, position=(0.0, R))], floor, ELASTIC, integrator=VelocityVerlet())
    sim.run(steps=5)
    sim.scale_bodies(1.001)
    fresh = Simulation([Disc(R * 1.001, ROCK, position=sim.bodies.position[0], velocity=sim.bodies.velocity[0])],
                       floor, ELASTIC, integrator=VelocityVerlet(), dt=sim.dt)
    np.testing.assert_allclose(_one_step_velocity(sim), _one_step_velocity(fresh), rtol=1e-12, atol=1e-15)


def test_set_friction_restarts_velocity_verlet():
    """A clump held by friction on a 30 deg incline; the friction drops to 10 deg: in the very next
    step it slides at g (sin a - cos a tan 10 deg), v = a dt (before: a dt / 2, the first half-kick
    used the cached acceleration of the clump at rest)."""
    a = math.radians(30.0)
    down, normal = np.array([math.cos(a), -math.sin(a)]), np.array([math.sin(a), math.cos(a)])
    bed = Material(kn=1.5e8, ks=1.5e8, friction_deg=40.0)
    clump = Clump([(-0.18, 0.0, R), (0.18, 0.0, R)], ROCK, position=(R - 1e-4) * normal, angle=-a)
    sim = Simulation([clump], [Segment(-20.0 * down, 20.0 * down, bed)], ContactModel(LinearElastic(), Coulomb()),
                     integrator=VelocityVerlet(), damping=CundallLocalDamping(0.7))
    sim.run(duration=0.3)  # settled, held by friction
    sim.damping = NoDamping()
    sim.run(steps=10)
    assert abs(sim.bodies.velocity[0] @ down) < 1e-4
    v0 = float(sim.bodies.velocity[0] @ down)
    sim.set_friction(wall_deg=10.0)
    steps = 1
    sim.run(steps=steps)
    expected = 9.81 * (math.sin(a) - math.cos(a) * math.tan(math.radians(10.0)))
    assert (float(sim.bodies.velocity[0] @ down) - v0) / (steps * sim.dt) == pytest.approx(expected, rel=0.03)


def test_assigned_damping_and_integrator_are_checked():
    sim = Simulation([Disc(R, ROCK, position=(0.0, 1.0))])
    with pytest.raises(TypeError, match=r"damping must be a Damping .* got 0\.3"):
        sim.damping = 0.3
    with pytest.raises(TypeError, match=r"integrator must be an Integrator .* got 'verlet'"):
        sim.integrator = "verlet"
    sim.damping = CundallLocalDamping(0.2)
    sim.damping = NoDamping()
    sim.integrator = VelocityVerlet()
    sim.run(steps=2)
