"""The time integrators converge at second order, from any start; the stability limit is where the
pre-flight check puts it.

The problem is a harmonic oscillator with an exact solution: two discs of one cluster joined by a
bond (a linear spring K_n along the line of centres, no gravity), released from rest with the bond
stretched by A, so the separation is s(t) = s_0 + A cos(omega t) with
omega = sqrt(K_n (1/m_a + 1/m_b)).  Released from rest, the force at t = 0 is not zero, which
is what tells a second-order start from a first-order one.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from contact_laws import Bond, ContactModel, Coulomb, LinearElastic
from pydem_edu import Cluster, Disc, Leapfrog, Material, Segment, Simulation, VelocityVerlet
from pydem_edu.errors import AccuracyWarning, PreflightError

ROCK = Material(density=2650.0, kn=1e8, ks=1e8)
STRETCH = 1e-3  # A [m]


def _separation_error(integrator_class, steps_per_period: int) -> float:
    """|s - s_exact| [m] after 5.1 periods at dt = period / steps_per_period."""
    model = ContactModel(LinearElastic(), Coulomb(), bond=Bond())
    cluster = Cluster([(-0.3, 0.0, 0.3), (0.3, 0.0, 0.3)], ROCK, bond=Bond())
    sim = Simulation([cluster], [], particle_model=model, gravity=(0.0, 0.0), integrator=integrator_class())
    mass, kn = sim.bodies.mass, float(sim.bonds.kn[0])
    omega = math.sqrt(kn * (1.0 / mass[0] + 1.0 / mass[1]))
    period = 2.0 * math.pi / omega
    sim.dt = period / steps_per_period
    rest = float(sim.bodies.position[1, 0] - sim.bodies.position[0, 0])
    sim.bodies.position[0, 0] -= STRETCH / 2  # the bond's rest length was set at construction
    sim.bodies.position[1, 0] += STRETCH / 2
    steps = round(5.1 * steps_per_period)
    sim.run(steps=steps)
    exact = rest + STRETCH * math.cos(omega * steps * sim.dt)
    return abs(float(sim.bodies.position[1, 0] - sim.bodies.position[0, 0]) - exact)


@pytest.mark.parametrize("integrator_class", [Leapfrog, VelocityVerlet])
def test_second_order_convergence_on_a_harmonic_oscillator(integrator_class):
    """Halving dt divides the error by 4 (2^2) at 40, 80, 160 steps per period.

    The ratio tends to 4 as dt -> 0, its leading correction of relative order (omega dt)^2
    (0.025 at 40 steps per period): 4.3, 4.08, 4.02 measured.  Leapfrog started by taking the
    given velocities as v^{-1/2} (PFC's convention) gave 2.9, 2.4, 2.2: first order.
    """
    errors = np.array([_separation_error(integrator_class, n) for n in (20, 40, 80, 160)])
    ratios = errors[:-1] / errors[1:]
    assert np.all(ratios[1:] == pytest.approx(4.0, abs=0.15)), ratios
    assert errors[-1] < 2e-3 * STRETCH  # and the error itself is small


def test_leapfrog_starts_with_a_half_kick():
    """From rest, the first step moves a body by (F/m) dt^2 / 2, as the exact motion does to that
    order, and then the steps continue with full kicks."""
    model = ContactModel(LinearElastic(), Coulomb(), bond=Bond())
    sim = Simulation([Cluster([(-0.3, 0.0, 0.3), (0.3, 0.0, 0.3)], ROCK, bond=Bond())], [],
                     particle_model=model, gravity=(0.0, -9.81))
    assert sim.integrator.starting
    y0, dt = sim.bodies.position[:, 1].copy(), sim.dt
    sim.step()
    assert sim.bodies.position[:, 1] - y0 == pytest.approx(-0.5 * 9.81 * dt * dt, rel=1e-9)
    assert not sim.integrator.starting
    sim.step()
    assert sim.bodies.position[:, 1] - y0 == pytest.approx(-(0.5 + 1.5) * 9.81 * dt * dt, rel=1e-9)


# ---------------------------------------------------------------- the stability limit

DISC_RADIUS, DISC_DENSITY, STIFFNESS = 0.3, 2650.0, 1e8


def _disc_at_rest_on_a_floor(**simulation_options) -> Simulation:
    """One disc resting on a floor at its static overlap, with a tangential nudge of 1e-9 m/s.

    The friction angle of 89 deg keeps the tangential spring elastic (no slip) while the nudge grows,
    so the contact's highest mode, the tangential spring turning and moving the disc, is linear."""
    material = Material(density=DISC_DENSITY, kn=STIFFNESS, ks=STIFFNESS, friction_deg=89.0)
    mass = DISC_DENSITY * math.pi * DISC_RADIUS**2
    static_overlap = mass * 9.81 / (STIFFNESS / 2)
    disc = Disc(DISC_RADIUS, material, position=(0.0, DISC_RADIUS - static_overlap), velocity=(1e-9, 0.0))
    floor = Segment((-5.0, 0.0), (5.0, 0.0), material)
    return Simulation([disc], [floor], ContactModel(LinearElastic(), Coulomb()), **simulation_options)


def _hand_stability_limit() -> float:
    """2 / omega with omega^2 = K / m_eff: K = k/2 (disc and floor in series, eq 1), and the
    tangential force at the contact point moves the disc and turns it, 1/m_eff = 1/m + R^2/I = 3/m."""
    mass = DISC_DENSITY * math.pi * DISC_RADIUS**2
    return 2.0 / math.sqrt((STIFFNESS / 2) * 3.0 / mass)


def test_the_stability_limit_of_one_disc_on_a_wall_is_the_hand_value():
    report = _disc_at_rest_on_a_floor().preflight_report
    assert report.stability_limit == pytest.approx(_hand_stability_limit(), rel=1e-12)


def test_just_below_the_limit_a_run_stays_bounded_and_just_above_it_is_refused_or_blows_up():
    """At 0.98 dt_crit the nudge stays a nudge; at 1.02 dt_crit the simulation refuses the dt, and
    with the pre-flight bypassed (dt set after construction) the nudge grows a billion times in
    2000 steps until friction caps it: the limit is sharp where the pre-flight puts it.

    0.98 dt_crit is 2.78 steps per contact, far too few for an accurate impact, which the pre-flight
    refuses by default (min_steps_per_contact = 6): this test is a study of the scheme's stability,
    so it turns the refusal off and the warning (AccuracyWarning) must still say so."""
    limit = _hand_stability_limit()
    with pytest.raises(PreflightError, match="above the stability limit"):
        _disc_at_rest_on_a_floor(dt=1.02 * limit, min_steps_per_contact=0.0)
    for fraction, bounded in ((0.98, True), (1.02, False)):
        with pytest.warns(AccuracyWarning, match="2.78 steps per contact"):
            sim = _disc_at_rest_on_a_floor(dt=0.98 * limit, min_steps_per_contact=0.0)
        sim.dt = fraction * limit  # the bypass: the pre-flight check runs at construction
        spin = []
        for _ in range(20):
            sim.run(steps=100)
            spin.append(abs(float(sim.bodies.angular_velocity[0])))
        initial_spin = 1e-9 / DISC_RADIUS  # the nudge's rolling rate, about 3e-9 rad/s
        if bounded:
            assert max(spin) < 100 * initial_spin, spin
        else:
            assert max(spin) > 1e9 * initial_spin, spin
