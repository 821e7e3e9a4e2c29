"""Hysteretic normal law with a coefficient of rebound CR, paper eqs 8-9 (PFC2D user law)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from contact_laws.base import ContactBatch, History, NormalLaw, require_in_range


class HystereticCR(NormalLaw):
    r"""Incremental loading, secant unloading: the paper's rebound law (eqs 8-9; docs/paper-notes.md, rebound law).

    .. math::
        dF_n = K_n \, dU_n \quad \text{if } dU_n \ge 0 \quad \text{(loading, eq 8)}

        F_n = CR \, K_n \, U_n \quad \text{if } dU_n < 0 \quad \text{(unloading, eq 9)}

    On the first unloading step the force drops from K_n U_max to CR K_n U_max; the energy given
    back along the secant is CR times the energy stored, so one isolated normal impact returns
    (V_f/V_i)^2 = CR (eq 10; Re = sqrt(CR)).  The contact lasts
    (pi/2) sqrt(m_eff/K_n) (1 + CR^(-1/2)): a quarter period of the loading spring plus a quarter
    period of the softer unloading one.

    Parameters
    ----------
    CR : coefficient of rebound in (0, 1] (CRd between particles, CRs with the substratum).
    resolve_turning_point : bool, default True.
        The step in which the overlap stops growing contains the force drop somewhere inside it.
        Plain eqs 8-9 apply it up to a step late: the loading force outlives the turning point by
        tau <= dt, and its excess (1 - CR) K_n U_max does work over the outward distance
        (1/2) (K_n U_max / m_eff) tau^2, at most (1 - CR) (omega dt)^2 / CR of the energy given
        back (omega = sqrt(K_n/m_eff)): an error in (V_f/V_i)^2 of second order in dt (the
        impulse is misplaced to first order, but where the speed is near zero), large at small
        CR.  At the automatic time step of two discs (omega dt = 0.115), over the positions of
        the turn in a step: up to +5 % at CR = 0.2 (mean +1.8 %), +25 % at CR = 0.05 (mean +9 %),
        both within that bound; dt/2 quarters them.  When
        True, the law extrapolates the approach rate dU_n/dt with its change over the last step
        (which includes every force on the bodies: gravity, the other contacts); if the rate is
        predicted to reach zero within the coming step, at the fraction
        phi = (dU_n/dt) / (-(change of dU_n/dt over the last step)), it applies the
        time-weighted force phi F_load + (1 - phi) CR K_n U_n for that one step.  Everywhere else
        the force is eqs 8-9 exactly, so a lasting contact (a grain resting on the bed) is not
        blended towards the secant.  False gives the plain eqs 8-9 for comparison.

    History per contact: ``force`` (the loading-branch F_n [N] of the previous step, the
    starting point of eq 8's increment) and ``normal_rate`` (dU_n/dt [m/s] of the previous step,
    for the turning-point prediction).
    """

    history_fields = ("force", "normal_rate")
    rebound_parameter = "CR"

    def __init__(self, CR: float = 0.5, resolve_turning_point: bool = True) -> None:
        self.CR = require_in_range("CR", CR, 0.0, 1.0, low_inclusive=False)
        self.resolve_turning_point = bool(resolve_turning_point)

    def get_params(self) -> dict[str, object]:
        return {"CR": self.CR, "resolve_turning_point": self.resolve_turning_point}

    def normal_force(self, batch: ContactBatch, history: History) -> tuple[np.ndarray, History]:
        overlap = np.maximum(batch.overlap, 0.0)
        secant = self.CR * batch.kn * overlap  # eq 9
        loading = batch.overlap_increment >= 0.0
        # eq 8, incremental from the previous force, never below the secant
        loaded = np.maximum(history["force"] + batch.kn * batch.overlap_increment, secant)
        force = np.where(loading, loaded, secant)
        applied = force
        if self.resolve_turning_point and self.CR < 1.0:
            rate = batch.normal_rate
            change = rate - history["normal_rate"]  # over the last step, from every force on the bodies
            # the contact existed in the last step (a new one has no rate history) and the rate
            # is predicted to cross zero within the coming step
            turns = loading & (history["force"] > 0.0) & (rate > 0.0) & (rate + change < 0.0)
            phi = np.where(turns, rate / np.where(turns, -change, 1.0), 1.0)
            applied = np.where(turns, phi * loaded + (1.0 - phi) * secant, force)
        return applied, {"force": force, "normal_rate": batch.normal_rate.copy()}

    def stored_energy(self, batch: ContactBatch, normal_force: np.ndarray, history: History) -> np.ndarray:
        # energy returned if unloaded now along the secant: CR K_n U^2 / 2
        overlap = np.maximum(batch.overlap, 0.0)
        return 0.5 * self.CR * batch.kn * overlap * overlap

    def expected_energy_ratio(self) -> float:
        return self.CR

    def rest_stiffness_fraction(self) -> float:
        # a contact can rest on the secant of eq 9: U = F_n / (CR K_n)
        return self.CR

    def scalar_twin(self) -> tuple[Callable[..., tuple[float, float, float, float]], tuple[float, float]]:
        return hysteretic_cr_contact, (self.CR, float(self.resolve_turning_point))


def hysteretic_cr_contact(CR: float, resolve_turning_point: float, overlap: float, overlap_increment: float,
                          normal_rate: float, kn: float, effective_mass: float, dt: float,
                          force_before: float, rate_before: float) -> tuple[float, float, float, float]:
    """One contact of :meth:`HystereticCR.normal_force`, for the compiled engine (same equations).

    Returns (applied F_n [N], the history ``force`` [N], the history ``normal_rate`` [m/s],
    stored energy [J]).
    """
    overlap = max(overlap, 0.0)
    secant = CR * kn * overlap  # eq 9
    loading = overlap_increment >= 0.0
    loaded = max(force_before + kn * overlap_increment, secant)  # eq 8
    force = loaded if loading else secant
    applied = force
    if resolve_turning_point != 0.0 and CR < 1.0 and loading and force_before > 0.0 and normal_rate > 0.0:
        change = normal_rate - rate_before
        if normal_rate + change < 0.0:
            phi = normal_rate / -change
            applied = phi * loaded + (1.0 - phi) * secant
    return applied, force, normal_rate, 0.5 * CR * kn * overlap * overlap
