"""The energy ledger: where the energy of a run is, and where it went.

Stored (state) terms, all in J per metre of thickness:
  kinetic_translation  sum m |v|^2 / 2       kinetic_rotation  sum I omega^2 / 2
  gravitational        -sum m g.x  (zero at the origin)
  strain_normal, strain_shear   energy the contact springs would give back if unloaded now
  strain_bond                   energy in the cluster bonds
Cumulative dissipation since the start:
  dissipated_normal    hysteresis (HystereticCR, WaltonBraun) or dashpot (LinearDashpot)
  dissipated_friction  Coulomb sliding (eq 6) and shear energy lost when contacts open
  dissipated_damping   work of the damping forces (CundallLocalDamping, eq 7)
  dissipated_bond      energy released by broken bonds
Each contact's dissipation in a step is the work done on it, (F^{n-1} + F^n)/2 * (U^n - U^{n-1})
for the normal spring and the same with -dU_s for the shear spring, minus the change of its
stored energy.  ``residual`` = (stored + dissipated) - initial total: zero for exact
bookkeeping, so its size measures the time-integration error.

Energy created.  The bookkeeping balances the step's work, so the residual stays small even when the
time integration itself makes energy (too few steps per contact): that energy appears as a
dissipation term that *decreases* (the README's elastic disc, 9.1 kJ dropped at 5.4 steps per
contact, books dissipated_normal = -2490 J after 10 s and -3360 J after 60 s, the residual -0.012 J).  No dissipation term
decreases in exact arithmetic; :class:`DissipationWatch` reads the terms at the checks of a run and
reports one that has fallen below its largest value by more than ``ENERGY_CREATED_TOLERANCE`` of the
energy in play.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from pydem_edu.state import BodyArrays

STORED = ("kinetic_translation", "kinetic_rotation", "gravitational", "strain_normal", "strain_shear", "strain_bond")
DISSIPATED = ("dissipated_normal", "dissipated_friction", "dissipated_damping", "dissipated_bond")

#: how far a dissipation term may fall below its largest value, as a fraction of the energy in play,
#: before :class:`DissipationWatch` calls it energy created.  Not rounding (1e-16 of the terms summed):
#: the time integration is exact to second order only, and at the automatic 27 steps per contact one
#: impact's energy is right to 0.3 %, either way.  A purely elastic contact books that error as
#: dissipation, and it adds up like a random walk: dissipated_normal of the README's elastic disc, bouncing
#: at the default dt with all its energy in each impact, falls 0.5 % of the energy in play below its
#: largest value in 10 s (ten bounces), 1.2 % in 60 s, 2 % at 98 s (measured at checks every 100 steps).
#: At 13.6 steps per contact it passes 2 % at 3.3 s, at 5.4 steps in its second bounce (1.4 s).  In a
#: crowd the errors of many contacts cancel against a larger energy in play: the small avalanche with
#: CR = 1 (no true normal dissipation) stays within 5e-5 at the default dt.
ENERGY_CREATED_TOLERANCE = 0.02


@dataclass
class EnergyLedger:
    """Energy terms [J]; see the module docstring.  ``initial_total`` is set at the first step."""

    kinetic_translation: float = 0.0
    kinetic_rotation: float = 0.0
    gravitational: float = 0.0
    strain_normal: float = 0.0
    strain_shear: float = 0.0
    strain_bond: float = 0.0
    dissipated_normal: float = 0.0
    dissipated_friction: float = 0.0
    dissipated_damping: float = 0.0
    dissipated_bond: float = 0.0
    initial_total: float | None = None

    @property
    def kinetic(self) -> float:
        return self.kinetic_translation + self.kinetic_rotation

    @property
    def stored(self) -> float:
        return sum(getattr(self, k) for k in STORED)

    @property
    def dissipated(self) -> float:
        return sum(getattr(self, k) for k in DISSIPATED)

    @property
    def total(self) -> float:
        """stored + dissipated: constant in exact arithmetic and time."""
        return self.stored + self.dissipated

    @property
    def residual(self) -> float:
        """total - initial total [J]."""
        return 0.0 if self.initial_total is None else self.total - self.initial_total

    def book_contacts(self, work_normal: float, work_shear: float, stored_before: tuple[float, float],
                      stored_after: tuple[float, float]) -> None:
        """One contact stage's step: dissipated = work done on its springs - change of their stored energy [J]."""
        self.dissipated_normal += work_normal - (stored_after[0] - stored_before[0])
        self.dissipated_friction += work_shear - (stored_after[1] - stored_before[1])

    def book_state(self, bodies: BodyArrays, velocity: np.ndarray, omega: np.ndarray, potential: float,
                   strain_normal: float, strain_shear: float) -> None:
        """The stored terms after a step: kinetic energy of the mobile bodies at ``velocity``, ``omega``
        (the mid-step values for leapfrog), the potential energy at the forces' positions, the springs."""
        mobile = ~bodies.fixed
        self.kinetic_translation = float(0.5 * np.sum(bodies.mass[mobile, None] * velocity[mobile] ** 2))
        self.kinetic_rotation = float(0.5 * np.sum(bodies.inertia[mobile] * omega[mobile] ** 2))
        self.gravitational = potential
        self.strain_normal = strain_normal
        self.strain_shear = strain_shear

    def book_step(self, bodies: BodyArrays, velocity_before: np.ndarray, omega_before: np.ndarray,
                  velocities_at_half_step: bool, potential: float, strain_normal: float,
                  strain_shear: float) -> tuple[np.ndarray, np.ndarray]:
        """The stored terms after a step (:meth:`book_state`) at the velocities of the step's time: for a
        scheme that stores half-step velocities (leapfrog), the mean of those before and after the step.
        Returns the velocities and angular velocities used."""
        if velocities_at_half_step:
            velocity = 0.5 * (velocity_before + bodies.velocity)
            omega = 0.5 * (omega_before + bodies.angular_velocity)
        else:
            velocity, omega = bodies.velocity, bodies.angular_velocity
        self.book_state(bodies, velocity, omega, potential, strain_normal, strain_shear)
        return velocity, omega

    def book_damping(self, dt: float, damping_force: np.ndarray, damping_moment: np.ndarray, velocity: np.ndarray,
                     omega: np.ndarray) -> None:
        """The work of the damping forces over one step of ``dt`` [s] at the mid-step velocities."""
        self.dissipated_damping -= dt * float(np.sum(damping_force * velocity) + np.sum(damping_moment * omega))
        if self.initial_total is None:
            # the first step's ledger (time dt/2 for leapfrog) fixes the reference
            self.initial_total = self.total

    def as_dict(self) -> dict[str, float]:
        d = asdict(self)
        d.update(kinetic=self.kinetic, stored=self.stored, dissipated=self.dissipated,
                 total=self.total, residual=self.residual)
        return d

    def __str__(self) -> str:
        rows = [f"{k:22s} {getattr(self, k): .6e} J" for k in STORED + DISSIPATED]
        rows.append(f"{'residual':22s} {self.residual: .6e} J")
        return "\n".join(rows)


@dataclass
class EnergyCreated:
    """What :meth:`DissipationWatch.check` found: ``amount`` [J] by which the dissipation term ``term``
    fell below its largest value, and the ``energy_in_play`` [J] it is measured against."""

    term: str
    amount: float
    energy_in_play: float

    @property
    def fraction(self) -> float:
        return self.amount / self.energy_in_play


class DissipationWatch:
    """Watches the dissipation terms of a ledger for energy created: a term that decreases.

    At each :meth:`check` it keeps each term's largest value so far (0 at the start) and the energy in
    play, the largest kinetic + strain + dissipated energy so far, i.e. total - gravitational (the
    energy that is or has been in motion or in the springs, whatever the origin of the potential).
    A term more than ``tolerance`` x the energy in play below its largest value is energy created.
    It reads ten floats: nothing measurable beside a time step.
    """

    def __init__(self, tolerance: float = ENERGY_CREATED_TOLERANCE) -> None:
        self.tolerance = tolerance
        self.largest = dict.fromkeys(DISSIPATED, 0.0)
        self.energy_in_play = 0.0
        self.reported = False  # the caller's note that it has warned

    def check(self, ledger: EnergyLedger) -> EnergyCreated | None:
        """The term that fell furthest below its largest value, if beyond the tolerance; else None."""
        if ledger.initial_total is None:
            return None
        self.energy_in_play = max(self.energy_in_play, ledger.total - ledger.gravitational)
        found = None
        for term in DISSIPATED:
            value = getattr(ledger, term)
            created = self.largest[term] - value
            if 0.0 < self.tolerance * self.energy_in_play < created and (found is None or created > found.amount):
                found = EnergyCreated(term, created, self.energy_in_play)
            self.largest[term] = max(self.largest[term], value)
        return found
