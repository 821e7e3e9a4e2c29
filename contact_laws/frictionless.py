"""No tangential force: the frictionless limit (phi_m = 0 without a shear spring)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from contact_laws.base import ContactBatch, History, TangentialLaw


class Frictionless(TangentialLaw):
    r"""F_s = 0 at every contact.

    Useful for conservation tests and to isolate the normal law.  History per contact: none.
    """

    def shear_force(
        self, batch: ContactBatch, normal_force: np.ndarray, history: History
    ) -> tuple[np.ndarray, History]:
        return np.zeros_like(batch.overlap), history

    def stored_energy(self, batch: ContactBatch, shear_force: np.ndarray, history: History) -> np.ndarray:
        return np.zeros_like(shear_force)

    def shear_limit(self, batch: ContactBatch, normal_force: np.ndarray) -> np.ndarray:
        return np.zeros_like(normal_force)

    def scalar_twin(self) -> tuple[Callable[..., tuple[float, float]], tuple[()]]:
        return frictionless_contact, ()


def frictionless_contact(shear_increment: float, ks: float, tan_friction: float,
                         normal_force: float) -> tuple[float, float]:
    """One contact of :meth:`Frictionless.shear_force`, for the compiled engine: F_s = 0.

    No parameters, no history.  Returns (F_s [N], stored energy [J]).
    """
    return 0.0, 0.0
