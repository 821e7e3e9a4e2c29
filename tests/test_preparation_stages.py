"""Changing the system between steps (walls removed, bodies scaled, friction switched, damping
swapped): the run goes on as a simulation freshly built in the new state would."""

import math

import numpy as np
import pytest

from contact_laws import ContactModel, Coulomb, Frictionless, LinearElastic
from pydem_edu import Clump, CundallLocalDamping, Disc, Material, NoDamping, Segment, Simulation, VelocityVerlet
from pydem_edu.errors import AccuracyWarning, PreflightError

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


def test_shrinking_bodies_is_checked_for_the_steps_per_contact_as_the_constructor_checks_them():
    """A contact period scales as sqrt(m), as the bodies' size, with dt kept: shrinking the default
    disc (27.2 steps per contact) by 0.2 leaves 5.44 steps, which Simulation(dt=sim.dt) refuses; the
    scaling is refused too, and leaves the disc as it was.  By 0.3 (8.16 steps) it is warned, as
    the constructor warns; the report is the shrunk disc's.  min_steps_per_contact = 0 lets a study
    shrink further, still warned."""
    floor = [Segment((-2.0, 0.0), (2.0, 0.0), ROCK)]
    sim = Simulation([Disc(R, ROCK, position=(0.0, 1.0))], floor, ELASTIC)
    with pytest.raises(PreflightError, match=r"5\.44 steps per contact"):
        Simulation([Disc(0.2 * R, ROCK, position=(0.0, 1.0))], floor, ELASTIC, dt=sim.dt)
    with pytest.raises(PreflightError, match=r"scale_bodies\(factor = 0\.2\).*5\.44 steps per contact"):
        sim.scale_bodies(0.2)
    assert sim.discs.radius[0] == R and sim.preflight_report.steps_per_contact == pytest.approx(27.2, abs=0.01)
    with pytest.warns(AccuracyWarning, match=r"8\.16 steps per contact") as warned:
        sim.scale_bodies(0.3)
    assert warned[0].filename == __file__  # the warning points at the call, not into the engine
    assert sim.discs.radius[0] == pytest.approx(0.3 * R)
    assert sim.preflight_report.steps_per_contact == pytest.approx(8.16, abs=0.01)
    study = Simulation([Disc(R, ROCK, position=(0.0, 1.0))], floor, ELASTIC, min_steps_per_contact=0.0)
    with pytest.warns(AccuracyWarning, match=r"5\.44 steps per contact"):
        study.scale_bodies(0.2)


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


def test_a_change_that_changes_nothing_leaves_the_run_as_it_was():
    """set_friction to the same angles, VelocityVerlet: the restart re-evaluates the forces at the
    same positions, with no shear increment (it added one step's dU_s: F_s -180.8 -> -164.8 N)."""
    runs = []
    for touch in (False, True):
        rock = Material(density=2500.0, kn=1e7, ks=1e7, friction_deg=45.0)
        floor = Segment((-5.0, 0.0), (5.0, 0.0), rock)
        # kicked sideways, the disc sticks and its shear spring oscillates (no sliding)
        sim = Simulation([Disc(0.1, rock, position=(0.0, 0.0999), velocity=(0.02, 0.0))], [floor],
                         ContactModel(LinearElastic(), Coulomb()), integrator=VelocityVerlet())
        sim.run(steps=37)
        if touch:
            sim.set_friction(45.0, 45.0)
        sim.run(steps=5)
        runs.append((sim.contacts.shear_force.copy(), sim.bodies.position.copy(), sim.energy.residual))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])


@pytest.mark.parametrize("tangential", [Coulomb(), Frictionless()])
def test_removing_one_wall_keeps_the_contacts_with_the_others(tangential):
    """Deleting a wall far from a disc sliding on the floor: its floor contact goes on (same shear
    spring, no energy booked as lost; before, the contact restarted and its 0.025 J of stored
    energy was booked as dissipated while still stored)."""
    runs = []
    for remove in (False, True):
        rock = Material(density=2500.0, kn=1e7, ks=1e7, friction_deg=30.0)
        walls = [Segment((-5.0, 0.0), (5.0, 0.0), rock), Segment((3.0, 0.0), (3.0, 2.0), rock)]
        sim = Simulation([Disc(0.1, rock, position=(0.0, 0.0999), velocity=(0.5, 0.0))], walls,
                         ContactModel(LinearElastic(), tangential))
        sim.run(steps=2000)
        if remove:
            sim.remove_walls([1])
        sim.run(steps=20)
        runs.append(sim)
    kept, removed = runs
    np.testing.assert_array_equal(removed.bodies.position, kept.bodies.position)
    np.testing.assert_array_equal(removed.contacts.shear_force, kept.contacts.shear_force)
    assert removed.energy.dissipated_normal == pytest.approx(kept.energy.dissipated_normal, abs=1e-12)
    assert removed.energy.residual == pytest.approx(kept.energy.residual, abs=1e-9)
