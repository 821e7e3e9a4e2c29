"""Breakable elastic bond joining the discs of a cluster (the paper's "rigid contact laws")."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from contact_laws.base import ContactLaw, History, require_in_range


@dataclass
class BondBatch:
    """Kinematics of a batch of bonds (one entry per intact bond).

    stretch : U_n - U_n0 [m], overlap relative to the overlap at bonding (< 0: tension).
    shear_increment : dU_s [m], relative tangential displacement of this step.
    rotation_increment : (omega_i - omega_j) dt [rad], relative rotation of this step.
    kn, ks : K_n, K_s [N/m] (series, eqs 1-2).  radius : bond half-width r_b [m] (smaller disc).
    """

    stretch: np.ndarray
    shear_increment: np.ndarray
    rotation_increment: np.ndarray
    kn: np.ndarray
    ks: np.ndarray
    radius: np.ndarray

    def __len__(self) -> int:
        return int(self.stretch.shape[0])


class Bond(ContactLaw):
    r"""Elastic bond with tensile strength R_t and shear strength R_s; breaks beyond them.

    Normal, shear and bending springs act at the bond point on the line of centres:

    .. math::
        F_n = K_n (U_n - U_{n0}), \qquad dF_s = -K_s\,dU_s, \qquad
        dM = -k_r\,d\theta_{ij}, \qquad k_r = K_n r_b^2 / 3

    k_r is the bending stiffness of a strip of width w = 2 r_b with the normal stiffness spread
    uniformly over it (K_n w^2 / 12); without it two bonded discs could roll round each other
    and a cluster would not keep its shape.  The bond breaks, for good, when

    .. math::  -F_n + 3|M|/r_b > R_t \quad\text{(tension at the strip's edge)}
               \qquad\text{or}\qquad |F_s| > R_s \quad\text{(eq 6 with } \varphi_m = 0)

    after which the two discs interact through the ordinary particle contact model.

    Parameters
    ----------
    Rt : tensile strength [N], > 0 (``inf``, the default: never breaks in tension).
    Rs : shear strength [N], > 0 (``inf``, the default).
    bending : bool, default True: include the bending spring k_r.

    History per bond: ``shear_force`` F_s [N], ``moment`` M [N m].
    """

    history_fields = ("shear_force", "moment")

    def __init__(self, Rt: float = np.inf, Rs: float = np.inf, bending: bool = True) -> None:
        self.Rt = require_in_range("Rt", Rt, 0.0, np.inf, low_inclusive=False, unit="N")
        self.Rs = require_in_range("Rs", Rs, 0.0, np.inf, low_inclusive=False, unit="N")
        self.bending = bool(bending)

    def get_params(self) -> dict[str, object]:
        return {"Rt": self.Rt, "Rs": self.Rs, "bending": self.bending}

    def bending_stiffness(self, batch: BondBatch) -> np.ndarray:
        """k_r = K_n r_b^2 / 3 [N m / rad] (zero when ``bending`` is False)."""
        if not self.bending:
            return np.zeros_like(batch.kn)
        return batch.kn * batch.radius * batch.radius / 3.0

    def bond_forces(
        self, batch: BondBatch, history: History
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, History]:
        """Return (F_n, F_s, M, intact, history) for the batch; ``intact`` is False where it broke."""
        normal = batch.kn * batch.stretch
        shear = history["shear_force"] - batch.ks * batch.shear_increment
        moment = history["moment"] - self.bending_stiffness(batch) * batch.rotation_increment
        tension = -normal + 3.0 * np.abs(moment) / batch.radius
        intact = (tension <= self.Rt) & (np.abs(shear) <= self.Rs)
        return normal, shear, moment, intact, {"shear_force": shear, "moment": moment}

    def stored_energy(
        self, batch: BondBatch, normal: np.ndarray, shear: np.ndarray, moment: np.ndarray
    ) -> np.ndarray:
        """F_n^2/(2K_n) + F_s^2/(2K_s) + M^2/(2k_r) [J] per bond."""
        energy = 0.5 * normal * normal / batch.kn + 0.5 * shear * shear / batch.ks
        if self.bending:
            energy = energy + 0.5 * moment * moment / self.bending_stiffness(batch)
        return energy
