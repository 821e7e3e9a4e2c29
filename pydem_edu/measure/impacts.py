"""One isolated normal impact, measured: the energy ratio (V_f/V_i)^2 (eq 10) and the duration."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from contact_laws.base import NormalLaw
from contact_laws.frictionless import Frictionless
from contact_laws.model import ContactModel
from pydem_edu.bodies import Disc
from pydem_edu.damping import Damping
from pydem_edu.materials import Material
from pydem_edu.simulation import Simulation
from pydem_edu.timestep import MIN_STEPS_PER_CONTACT
from pydem_edu.walls import Segment


@dataclass
class ImpactResult:
    """energy_ratio (V_f/V_i)^2 of the normal velocity; duration [s] of the contact; max_overlap [m];
    steps_in_contact; dt [s]; effective_mass [kg]; contact_stiffness K_n [N/m]; steps_per_contact:
    the pre-flight's count T / dt (:attr:`~pydem_edu.timestep.TimeStepReport.steps_per_contact`), what
    it refuses below ``min_steps_per_contact`` and warns about below 10."""

    energy_ratio: float
    duration: float
    max_overlap: float
    steps_in_contact: int
    dt: float
    effective_mass: float
    contact_stiffness: float
    steps_per_contact: float


def normal_impact(
    normal_law: NormalLaw,
    speed: float = 2.0,
    radius: float = 0.3,
    density: float = 3283.0,
    kn: float = 1.5e8,
    against_wall: bool = True,
    dt_safety: float = 0.1,
    dt: float | None = None,
    damping: Damping | None = None,
    min_steps_per_contact: float = MIN_STEPS_PER_CONTACT,
) -> ImpactResult:
    """A disc hits a wall (or a twin disc head-on) at ``speed`` [m/s], without gravity or friction.

    Disc and wall have the same stiffness ``kn`` [N/m], so the contact stiffness is kn/2 (eq 1);
    for two discs the approach speed is ``speed`` and m_eff = m/2.  The contact's start and end
    times are interpolated linearly inside the first and last steps with an overlap.

    ``dt_safety``, ``dt``, ``damping`` and ``min_steps_per_contact`` go to the
    :class:`~pydem_edu.simulation.Simulation`, whose pre-flight refuses fewer than
    ``min_steps_per_contact`` steps per contact (6: dt_safety above 0.45) and warns
    (AccuracyWarning) below 10 (dt_safety above 0.27).  A study of the error at coarse steps passes
    ``min_steps_per_contact=0``, and gets the warning.
    """
    material = Material(density=density, kn=kn, ks=kn, friction_deg=0.0)
    gap = 1e-3 * radius
    if against_wall:
        bodies = [Disc(radius, material, position=(0.0, radius + gap), velocity=(0.0, -speed))]
        walls = [Segment((-10.0 * radius, 0.0), (10.0 * radius, 0.0), material)]
    else:
        bodies = [Disc(radius, material, position=(0.0, radius + gap), velocity=(0.0, -0.5 * speed)),
                  Disc(radius, material, position=(0.0, -radius - gap), velocity=(0.0, 0.5 * speed))]
        walls = []
    model = ContactModel(normal_law, Frictionless())
    sim = Simulation(bodies, walls, model, model, gravity=(0.0, 0.0), dt=dt, dt_safety=dt_safety,
                     damping=damping, track_energy=False, min_steps_per_contact=min_steps_per_contact)
    mass = float(sim.bodies.mass[0])
    effective_mass = mass if against_wall else 0.5 * mass
    contact_stiffness = 0.5 * kn

    def gap_now() -> float:  # surface separation (< 0: overlap)
        y = sim.bodies.position[:, 1]
        return float(y[0] - radius) if against_wall else float(y[0] - y[1] - 2.0 * radius)

    previous_gap, start, end, steps_in, max_overlap = gap_now(), None, None, 0, 0.0
    limit = int(50 * np.pi * np.sqrt(effective_mass / contact_stiffness) / sim.dt) + 1000
    for _ in range(limit):
        sim.step()
        g = gap_now()
        if g < 0.0:
            steps_in += 1
            max_overlap = max(max_overlap, -g)
            if start is None:
                start = sim.time - sim.dt * g / (g - previous_gap)
        elif start is not None:
            end = sim.time - sim.dt * g / (g - previous_gap)
            break
        previous_gap = g
    if end is None:
        raise RuntimeError(f"the contact did not end within {limit} steps (a law that latches?)")
    normal_speed = -sim.bodies.velocity[0, 1] if against_wall else -(sim.bodies.velocity[0, 1] - sim.bodies.velocity[1, 1])
    ratio = (normal_speed / speed) ** 2 if normal_speed < 0.0 else 0.0
    return ImpactResult(float(ratio), float(end - start), max_overlap, steps_in, sim.dt, effective_mass, contact_stiffness,
                        sim.preflight_report.steps_per_contact)
