"""Linear spring with a viscous normal dashpot set from a target restitution e."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from contact_laws.base import ContactBatch, History, NormalLaw, require_in_range


class LinearDashpot(NormalLaw):
    r"""Linear spring-dashpot ("hooke" in LAMMPS, the peers' default normal law).

    .. math::
        F_n = K_n U_n + c_n \dot U_n, \qquad
        c_n = 2 \zeta \sqrt{m_{eff} K_n}, \qquad
        \zeta = \frac{-\ln e}{\sqrt{\pi^2 + \ln^2 e}}

    so that an isolated normal impact of two bodies of effective mass m_eff has coefficient of
    restitution e: (V_f/V_i)^2 = e^2.  Not in the paper (PFC2D's "viscous damping" is the same
    idea); it is here because LAMMPS, LIGGGHTS and YADE use it by default.

    Parameters
    ----------
    e : coefficient of restitution, in (0, 1] (e = 1: no dashpot).

    As in LAMMPS's ``gran/hooke``, the force is not clipped at zero: near the end of a contact
    the dashpot can pull slightly, which is what makes the restitution exactly e.
    History per contact: none.  Contact duration: pi / sqrt(K_n/m_eff * (1 - zeta^2)).
    """

    def __init__(self, e: float = 0.5) -> None:
        self.e = require_in_range("e", e, 0.0, 1.0, low_inclusive=False)
        log_e = math.log(self.e)
        self.damping_ratio = -log_e / math.sqrt(math.pi**2 + log_e**2)

    def get_params(self) -> dict[str, object]:
        return {"e": self.e}

    def normal_force(self, batch: ContactBatch, history: History) -> tuple[np.ndarray, History]:
        c_n = 2.0 * self.damping_ratio * np.sqrt(batch.effective_mass * batch.kn)
        return batch.kn * batch.overlap + c_n * batch.normal_rate, history

    def stored_energy(self, batch: ContactBatch, normal_force: np.ndarray, history: History) -> np.ndarray:
        # only the spring stores energy: K_n U^2 / 2
        return 0.5 * batch.kn * batch.overlap * batch.overlap

    def expected_energy_ratio(self) -> float:
        return self.e**2

    def scalar_twin(self) -> tuple[Callable[..., tuple[float, float, float, float]], tuple[float, float]]:
        return linear_dashpot_contact, (self.damping_ratio, 0.0)


def linear_dashpot_contact(damping_ratio: float, unused: float, overlap: float, overlap_increment: float,
                           normal_rate: float, kn: float, effective_mass: float, dt: float,
                           unused_history: float, unused_history_2: float) -> tuple[float, float, float, float]:
    """One contact of :meth:`LinearDashpot.normal_force`, for the compiled engine (same equation).

    Returns (F_n [N], 0, 0 (no history), stored energy [J]).
    """
    c_n = 2.0 * damping_ratio * math.sqrt(effective_mass * kn)
    return kn * overlap + c_n * normal_rate, 0.0, 0.0, 0.5 * kn * overlap * overlap
