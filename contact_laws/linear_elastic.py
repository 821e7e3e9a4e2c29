"""Linear elastic normal law, paper eq 4."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from contact_laws.base import ContactBatch, History, NormalLaw


class LinearElastic(NormalLaw):
    r"""Linear spring in the normal direction (paper eq 4).

    .. math::  F_n = K_n \, U_n \quad (U_n > 0), \qquad F_n = 0 \text{ otherwise}

    Parameters: none (K_n [N/m] comes from the two materials in series, eq 1).
    History per contact: none.  Conservative: one normal impact returns (V_f/V_i)^2 = 1, and a
    contact lasts T = pi * sqrt(m_eff / K_n).
    """

    def normal_force(self, batch: ContactBatch, history: History) -> tuple[np.ndarray, History]:
        return batch.kn * np.maximum(batch.overlap, 0.0), history

    def stored_energy(self, batch: ContactBatch, normal_force: np.ndarray, history: History) -> np.ndarray:
        # E = F^2 / (2 K_n) = K_n U^2 / 2
        return 0.5 * normal_force * normal_force / batch.kn

    def expected_energy_ratio(self) -> float:
        return 1.0

    def scalar_twin(self) -> tuple[Callable[..., tuple[float, float]], tuple[()]]:
        return linear_elastic_contact, ()


def linear_elastic_contact(overlap: float, overlap_increment: float, normal_rate: float, kn: float,
                           effective_mass: float, dt: float) -> tuple[float, float]:
    """One contact of :meth:`LinearElastic.normal_force`, for the compiled engine (same equation).

    No parameters, no history.  Returns (F_n [N], stored energy [J]).
    """
    force = kn * max(overlap, 0.0)
    return force, 0.5 * force * force / kn
