"""Incremental shear spring with Coulomb slip, paper eqs 5-6."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from contact_laws.base import ContactBatch, History, TangentialLaw, require_in_range


class Coulomb(TangentialLaw):
    r"""Shear spring with a Coulomb slider (Cundall & Strack 1979; paper eqs 5-6).

    .. math::
        dF_s = -K_s \, dU_s \quad \text{(eq 5)}, \qquad
        |F_s| \le F_s^{max} = \max\bigl[R_s,\; F_n \tan\varphi_m\bigr] \quad \text{(eq 6)}

    The trial force F_s + dF_s is scaled back onto the bound when it exceeds it (sliding).
    phi_m is eq 3's min(phi_mi, phi_mj) for particle pairs and the wall's delta for a
    particle-wall contact; it comes in the batch as ``tan_friction``.

    Parameters
    ----------
    Rs : shear strength [N] independent of the normal force, >= 0 (paper: Rs = 0, no cohesion).

    History per contact: ``shear_force`` F_s [N] (the spring's force, a scalar along the contact
    tangent, which turns with the contact normal in 2-D).
    Energy: the spring stores F_s^2 / (2 K_s); the work lost while sliding is what the engine's
    ledger books as friction.
    """

    history_fields = ("shear_force",)

    def __init__(self, Rs: float = 0.0) -> None:
        self.Rs = require_in_range("Rs", Rs, 0.0, np.inf, unit="N")

    def get_params(self) -> dict[str, object]:
        return {"Rs": self.Rs}

    def shear_limit(self, batch: ContactBatch, normal_force: np.ndarray) -> np.ndarray:
        return np.maximum(self.Rs, np.maximum(normal_force, 0.0) * batch.tan_friction)

    def shear_force(
        self, batch: ContactBatch, normal_force: np.ndarray, history: History
    ) -> tuple[np.ndarray, History]:
        trial = history["shear_force"] - batch.ks * batch.shear_increment
        limit = self.shear_limit(batch, normal_force)
        magnitude = np.abs(trial)
        scale = np.where(magnitude > limit, limit / np.where(magnitude > 0.0, magnitude, 1.0), 1.0)
        force = trial * scale
        return force, {"shear_force": force}

    def stored_energy(self, batch: ContactBatch, shear_force: np.ndarray, history: History) -> np.ndarray:
        return 0.5 * shear_force * shear_force / batch.ks

    def scalar_twin(self) -> tuple[Callable[..., tuple[float, float, float]], tuple[float]]:
        return coulomb_contact, (self.Rs,)


def coulomb_contact(Rs: float, shear_increment: float, ks: float, tan_friction: float, normal_force: float,
                    shear_force_before: float) -> tuple[float, float, float]:
    """One contact of :meth:`Coulomb.shear_force`, for the compiled engine (same equations).

    Returns (F_s [N], the history ``shear_force`` [N], stored energy [J]).
    """
    trial = shear_force_before - ks * shear_increment  # eq 5
    limit = max(Rs, max(normal_force, 0.0) * tan_friction)  # eq 6
    magnitude = abs(trial)
    force = trial * (limit / magnitude) if magnitude > limit else trial
    return force, force, 0.5 * force * force / ks
