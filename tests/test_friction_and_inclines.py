"""The Coulomb bound (eqs 5-6), sliding and rolling on an incline."""

import math

import numpy as np
import pytest

from contact_laws import ContactModel, Coulomb, HystereticCR, LinearElastic
from pydem_edu import Clump, Disc, Material, Segment, Simulation
from pydem_edu.scenarios import column_collapse

G = 9.81


@pytest.mark.parametrize("rs", [0.0, 2000.0])
def test_shear_force_never_exceeds_coulomb_bound(rs):
    """|F_s| <= max(R_s, F_n tan phi_m) at every contact and step of a collapse with two materials.

    Half the discs have phi = 15 deg, half 35 deg, the floor delta = 20 deg: pairs must use the
    smaller angle (eq 3), wall contacts the smaller of the disc's phi and the wall's delta.
    """
    sim = column_collapse(8, 8, model=ContactModel(HystereticCR(CR=0.5), Coulomb(Rs=rs)))
    tan_disc = np.where(np.arange(len(sim.discs)) % 2 == 0, math.tan(math.radians(15.0)), math.tan(math.radians(35.0)))
    sim.discs.tan_friction[:] = tan_disc
    sim._wall_arrays.tan_friction[:] = math.tan(math.radians(20.0))
    sim._rebuild(sim.disc_positions)
    sliding = 0
    for _ in range(1500):
        sim.step()
        c = sim.contacts
        if not len(c):
            continue
        tan_phi = np.where(c.is_wall, np.minimum(tan_disc[c.disc_a], math.tan(math.radians(20.0))),
                           np.minimum(tan_disc[c.disc_a], tan_disc[np.maximum(c.disc_b, 0)]))
        limit = np.maximum(rs, c.normal_force * tan_phi)
        assert np.all(np.abs(c.shear_force) <= limit * (1 + 1e-12) + 1e-9)
        sliding += int(np.sum(np.abs(c.shear_force) >= limit * (1 - 1e-9)))
    assert sliding > 0, "some contacts must reach the bound for the test to mean anything"


def _incline(alpha_deg: float, delta_deg: float):
    a = math.radians(alpha_deg)
    bed = Material(kn=1.5e8, ks=1.5e8, friction_deg=delta_deg)
    down = np.array([math.cos(a), -math.sin(a)])
    normal = np.array([math.sin(a), math.cos(a)])
    wall = Segment(-60.0 * down, 60.0 * down, bed)
    return a, down, normal, wall


def _acceleration_along(sim: Simulation, down: np.ndarray) -> float:
    """Fit v(t) along the slope over 0.2-0.8 s (after the contact has settled)."""
    times, speeds = [], []
    sim.run(duration=0.2)
    for _ in range(30):
        sim.run(duration=0.02)
        times.append(sim.time)
        speeds.append(float(sim.bodies.velocity[0] @ down))
    return float(np.polyfit(times, speeds, 1)[0])


@pytest.mark.parametrize("alpha, delta", [(30.0, 20.0), (40.0, 25.0)])
def test_clump_slides_at_coulomb_acceleration(alpha, delta):
    a, down, normal, wall = _incline(alpha, delta)
    rock = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=40.0)
    r = 0.3
    clump = Clump([(-0.18, 0.0, r), (0.18, 0.0, r)], rock, position=(r - 1e-4) * normal,
                  angle=-a)
    sim = Simulation([clump], [wall], ContactModel(LinearElastic(), Coulomb()), dt_safety=0.1,
                     initial_overlap_tolerance=0.01)
    measured = _acceleration_along(sim, down)
    expected = G * (math.sin(a) - math.cos(a) * math.tan(math.radians(delta)))
    assert measured == pytest.approx(expected, rel=0.01)
    # friction at the base tilts it onto its front disc by ~ (mu m g r / d) / K_n / d ~ 1e-3 rad, no more
    assert abs(sim.bodies.angle[0] + a) < 5e-3, "a flat two-disc clump slides without turning over"


@pytest.mark.parametrize("kernel", ["numpy", "compiled"])
def test_substratum_friction_is_the_smaller_of_phi_and_delta(kernel):
    """Eqs 1-3 with the substratum in place of particle j: the contact angle is min(phi_m, delta).

    A clump with phi_m = 10 deg on a 20 deg incline whose delta is 30 deg slides at
    g (sin a - cos a tan 10 deg) = 1.73 m/s^2; with delta alone (30 deg > 20 deg) it would stick.
    """
    a, down, normal, wall = _incline(20.0, 30.0)
    slippery = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=10.0)
    clump = Clump([(-0.18, 0.0, 0.3), (0.18, 0.0, 0.3)], slippery, position=(0.3 - 1e-4) * normal, angle=-a)
    sim = Simulation([clump], [wall], ContactModel(LinearElastic(), Coulomb()), kernel=kernel)
    expected = G * (math.sin(a) - math.cos(a) * math.tan(math.radians(10.0)))
    assert _acceleration_along(sim, down) == pytest.approx(expected, rel=0.01)


@pytest.mark.parametrize("alpha, delta", [(20.0, 25.0), (30.0, 12.0)])
def test_disc_rolls_without_slip(alpha, delta):
    """tan(alpha) <= 3 tan(delta): pure rolling, a = (2/3) g sin(alpha) (I = m R^2 / 2)."""
    assert math.tan(math.radians(alpha)) <= 3.0 * math.tan(math.radians(delta))
    a, down, normal, wall = _incline(alpha, delta)
    rock = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=40.0)
    disc = Disc(0.3, rock, position=(0.3 - 1e-4) * normal)
    sim = Simulation([disc], [wall], ContactModel(LinearElastic(), Coulomb()))
    assert _acceleration_along(sim, down) == pytest.approx(2.0 / 3.0 * G * math.sin(a), rel=0.01)
    v = float(sim.bodies.velocity[0] @ down)
    assert -sim.bodies.angular_velocity[0] * 0.3 == pytest.approx(v, rel=0.01), "no slip: v = omega R"


def test_disc_rolls_and_slips_on_steep_incline():
    """tan(alpha) > 3 tan(delta): the disc slides while it spins up, a = g (sin a - cos a tan delta)."""
    alpha, delta = 60.0, 10.0
    a, down, normal, wall = _incline(alpha, delta)
    rock = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=40.0)
    sim = Simulation([Disc(0.3, rock, position=(0.3 - 1e-4) * normal)], [wall], ContactModel(LinearElastic(), Coulomb()))
    expected = G * (math.sin(a) - math.cos(a) * math.tan(math.radians(delta)))
    assert _acceleration_along(sim, down) == pytest.approx(expected, rel=0.01)
