"""Walton-Braun hysteretic normal law: the continuous twin of eqs 8-9."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from contact_laws.base import ContactBatch, History, NormalLaw, require_in_range


class WaltonBraun(NormalLaw):
    r"""Walton & Braun (1986) partially latching spring, set from a coefficient of rebound CR.

    .. math::
        F_n = \min\bigl(K_1 U_n,\; K_2 (U_n - U_0)\bigr)^+,\qquad
        K_1 = K_n,\quad K_2 = K_n / CR,\quad U_0 = (1 - CR)\,U_{max}

    Loading follows K_1; unloading (and reloading up to the virgin curve) follows the stiffer
    K_2 from the largest overlap U_max reached, so the force is continuous (no drop, unlike
    :class:`HystereticCR`) and the energy returned is CR times the energy stored:
    (V_f/V_i)^2 = CR, as in eq 10.  Contact duration: (pi/2) sqrt(m_eff/K_n) (1 + CR^(1/2)).

    Parameters
    ----------
    CR : coefficient of rebound in (0, 1].

    Notes
    -----
    The unloading stiffness is K_n/CR, so the stable time step shrinks by sqrt(CR)
    (:meth:`stiffness_factor` = 1/CR).
    History per contact: ``max_overlap`` U_max [m].
    """

    history_fields = ("max_overlap",)
    rebound_parameter = "CR"

    def __init__(self, CR: float = 0.5) -> None:
        self.CR = require_in_range("CR", CR, 0.0, 1.0, low_inclusive=False)

    def get_params(self) -> dict[str, object]:
        return {"CR": self.CR}

    def normal_force(self, batch: ContactBatch, history: History) -> tuple[np.ndarray, History]:
        overlap = batch.overlap
        max_overlap = np.maximum(history["max_overlap"], overlap)
        unloading_stiffness = batch.kn / self.CR
        latched = (1.0 - self.CR) * max_overlap  # U_0
        force = np.minimum(batch.kn * overlap, unloading_stiffness * (overlap - latched))
        return np.maximum(force, 0.0), {"max_overlap": max_overlap}

    def stored_energy(self, batch: ContactBatch, normal_force: np.ndarray, history: History) -> np.ndarray:
        # energy returned on unloading with K_2 = K_n / CR: F^2 / (2 K_2)
        return 0.5 * normal_force * normal_force * self.CR / batch.kn

    def stiffness_factor(self) -> float:
        return 1.0 / self.CR

    def expected_energy_ratio(self) -> float:
        return self.CR

    def scalar_twin(self) -> tuple[Callable[..., tuple[float, float, float]], tuple[float]]:
        return walton_braun_contact, (self.CR,)


def walton_braun_contact(CR: float, overlap: float, overlap_increment: float, normal_rate: float, kn: float,
                         effective_mass: float, dt: float, max_overlap_before: float) -> tuple[float, float, float]:
    """One contact of :meth:`WaltonBraun.normal_force`, for the compiled engine (same equations).

    Returns (F_n [N], the history ``max_overlap`` U_max [m], stored energy [J]).
    """
    max_overlap = max(max_overlap_before, overlap)
    force = max(min(kn * overlap, kn / CR * (overlap - (1.0 - CR) * max_overlap)), 0.0)
    return force, max_overlap, 0.5 * force * force * CR / kn
