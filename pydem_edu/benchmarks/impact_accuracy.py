"""How one impact's restitution depends on the steps per contact, for the built-in normal laws.

    python -m pydem_edu.benchmarks.impact_accuracy               # the table of docs/concepts.md, time step
    python -m pydem_edu.benchmarks.impact_accuracy --phases 16   # more positions of the touch in a step

A disc of radius 0.3 m and density 2650 kg/m^3 hits a wall of its stiffness (k_n = 1e8 N/m, so
K_n = 5e7 N/m in series, eq 1) at 2 m/s, without gravity or friction, at dt = T / n: T is the
contact period the pre-flight check counts, pi sqrt(m_eff / (f K_n)) with f the law's stiffest
branch (1, or 1/CR for Walton-Braun's unloading), and n the steps per contact
(:attr:`pydem_edu.timestep.TimeStepReport.steps_per_contact`).  The error depends on where the touch
falls inside a step and on the fraction of a step the contact lasts beyond a whole number (at a
whole n the errors of touch and separation cancel: 0.02 % at n = 27 against 0.2 % at n = 27.2), so
each n is run at ``--phases`` positions of the touch times 4 values spread over [n - 1/2, n + 1/2).
Printed: a markdown table, per n, of the largest |(V_f/V_i)^2 / expected - 1| of each law, and the
most energy any of the rate-independent laws created (the disc left with more than the law's
expected ratio), as a fraction of the impact energy.  The pre-flight's refusal and warning are
turned off for the study (``min_steps_per_contact=0``).
"""

from __future__ import annotations

import argparse
import math
import warnings

from contact_laws import ContactModel, Frictionless, HystereticCR, LinearDashpot, LinearElastic, WaltonBraun
from contact_laws.base import NormalLaw
from pydem_edu import Disc, Material, Segment, Simulation
from pydem_edu.errors import AccuracyWarning
from pydem_edu.timestep import contact_duration

RADIUS = 0.3  # m
SPEED = 2.0  # m/s
MATERIAL = Material(density=2650.0, kn=1e8, ks=1e8, friction_deg=0.0)
CONTACT_STIFFNESS = 0.5 * MATERIAL.kn  # K_n [N/m], eq 1
MASS = MATERIAL.density * math.pi * RADIUS**2  # kg per metre of thickness
#: the steps per contact of the table (a disc's stability limit is 2.72; 27.2 is the default dt)
STEPS = (4, 5, 6, 8, 10, 12, 14, 20, 27)
#: positions of the contact's length beyond a whole number of steps, over [n - 1/2, n + 1/2)
OFFSETS = 4


def laws() -> list[NormalLaw]:
    """The built-in normal laws, at the coefficients of the table (the rate-independent ones, then the dashpot)."""
    return [LinearElastic(), HystereticCR(CR=0.05), HystereticCR(CR=0.2), HystereticCR(CR=0.5), HystereticCR(CR=0.9),
            WaltonBraun(CR=0.05), WaltonBraun(CR=0.2), WaltonBraun(CR=0.5), WaltonBraun(CR=0.9),
            LinearDashpot(e=0.5), LinearDashpot(e=0.9)]


def one_impact(law: NormalLaw, steps_per_contact: float, phase: float) -> float:
    """(V_f/V_i)^2 of one impact at dt = pi sqrt(m / (f K_n)) / ``steps_per_contact``, the touch at
    ``phase`` in [0, 1) of a step (0 if the disc stays latched in the overlap)."""
    dt = math.pi * math.sqrt(MASS / (max(law.stiffness_factor(), 1.0) * CONTACT_STIFFNESS)) / steps_per_contact
    gap = SPEED * dt * (2.0 + phase)  # the surfaces touch (2 + phase) steps after the start
    model = ContactModel(law, Frictionless())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AccuracyWarning)  # few steps per contact: the point of the study
        sim = Simulation([Disc(RADIUS, MATERIAL, position=(0.0, RADIUS + gap), velocity=(0.0, -SPEED))],
                         [Segment((-1.0, 0.0), (1.0, 0.0), MATERIAL)], model, model, gravity=(0.0, 0.0), dt=dt,
                         min_steps_per_contact=0.0, on_energy_created="ignore")
    duration = contact_duration(MASS, CONTACT_STIFFNESS, law.stiffness_factor(), law.rest_stiffness_fraction())
    sim.run(steps=int(2.0 * duration / dt) + 10)
    if len(sim.contacts):  # a slow rebound, or a disc latched at rest in the overlap
        sim.run(until=lambda s: not len(s.contacts), check_every=10, max_duration=20.0 * duration)
    return (max(float(sim.bodies.velocity[0, 1]), 0.0) / SPEED) ** 2


def measure(law: NormalLaw, steps_per_contact: float, phases: int) -> tuple[float, float]:
    """(largest |ratio / expected - 1|, largest (ratio - expected), the energy created / impact energy)
    over ``phases`` positions of the touch and ``OFFSETS`` steps per contact in [n - 1/2, n + 1/2)."""
    expected = law.expected_energy_ratio()
    worst_error, most_created = 0.0, 0.0
    for j in range(OFFSETS):
        n = steps_per_contact + (j + 0.5) / OFFSETS - 0.5
        for k in range(phases):
            ratio = one_impact(law, n, (k + 0.5) / phases)
            worst_error = max(worst_error, abs(ratio / expected - 1.0))
            most_created = max(most_created, ratio - expected)
    return worst_error, most_created


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--phases", type=int, default=8, help="positions of the touch inside a step (default 8)")
    args = parser.parse_args(argv)
    if args.phases < 1:
        parser.error(f"--phases = {args.phases} must be at least 1")
    print(f"disc on a wall at {SPEED} m/s, K_n = {CONTACT_STIFFNESS:.3g} N/m, m = {MASS:.4g} kg; "
          f"{args.phases} x {OFFSETS} impacts per cell; largest |(V_f/V_i)^2 / expected - 1| [%]")
    names = {"LinearElastic": "elastic", "HystereticCR": "eqs 8-9", "WaltonBraun": "W-B", "LinearDashpot": "dashpot"}
    header = [f"{names[type(law).__name__]} {next(iter(law.get_params().values()), '') if law.get_params() else ''}".strip()
              for law in laws()]
    print("| n | " + " | ".join(header) + " | most created [% of E] |")
    print("|" + " --- |" * (len(header) + 2))
    for n in STEPS:
        cells, created = [], 0.0
        for law in laws():
            error, gained = measure(law, n, args.phases)
            cells.append(f"{100 * error:.2f}")
            if not isinstance(law, LinearDashpot):
                created = max(created, gained)
        print(f"| {n} | " + " | ".join(cells) + f" | {100 * created:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
