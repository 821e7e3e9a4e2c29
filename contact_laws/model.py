"""A contact model = a normal law + a tangential law (+ an optional bond law)."""

from __future__ import annotations

import numpy as np

from contact_laws.base import ContactBatch, History, NormalLaw, TangentialLaw
from contact_laws.bond import Bond
from contact_laws.coulomb import Coulomb


class ContactModel:
    """Composition of independent sub-laws, as LAMMPS's granular sub-models.

    Parameters
    ----------
    normal : a :class:`~contact_laws.base.NormalLaw` (e.g. ``HystereticCR(CR=0.2)``).
    tangential : a :class:`~contact_laws.base.TangentialLaw`, default ``Coulomb()``.
    bond : a :class:`~contact_laws.bond.Bond` for bonded pairs (clusters), default ``Bond()``
        (unbreakable); only the particle model's bond is used.

    Notes
    -----
    The model keeps no state: the history arrays of its laws are namespaced
    ``"normal.<field>"`` and ``"tangential.<field>"`` and owned by the engine.
    """

    def __init__(
        self,
        normal: NormalLaw,
        tangential: TangentialLaw | None = None,
        bond: Bond | None = None,
    ) -> None:
        if not isinstance(normal, NormalLaw):
            raise TypeError(f"normal must be a NormalLaw (e.g. HystereticCR(CR=0.5)), got {normal!r}")
        tangential = Coulomb() if tangential is None else tangential
        if not isinstance(tangential, TangentialLaw):
            raise TypeError(f"tangential must be a TangentialLaw (e.g. Coulomb()), got {tangential!r}")
        bond = Bond() if bond is None else bond
        if not isinstance(bond, Bond):
            raise TypeError(f"bond must be a Bond, got {bond!r}")
        self.normal = normal
        self.tangential = tangential
        self.bond = bond

    def __repr__(self) -> str:
        return f"ContactModel(normal={self.normal!r}, tangential={self.tangential!r}, bond={self.bond!r})"

    @property
    def history_fields(self) -> tuple[str, ...]:
        return tuple(f"normal.{f}" for f in self.normal.history_fields) + tuple(
            f"tangential.{f}" for f in self.tangential.history_fields
        )

    def new_history(self, n: int) -> History:
        return {name: np.zeros(n) for name in self.history_fields}

    def stiffness_factor(self) -> float:
        return self.normal.stiffness_factor()

    def rest_stiffness_fraction(self) -> float:
        return self.normal.rest_stiffness_fraction()

    def forces(self, batch: ContactBatch, history: History) -> tuple[np.ndarray, np.ndarray, History]:
        """(F_n, F_s, new history) for a batch; ``history`` holds the namespaced arrays."""
        normal_history = {f: history[f"normal.{f}"] for f in self.normal.history_fields}
        tangential_history = {f: history[f"tangential.{f}"] for f in self.tangential.history_fields}
        normal_force, normal_history = self.normal.normal_force(batch, normal_history)
        shear_force, tangential_history = self.tangential.shear_force(batch, normal_force, tangential_history)
        new = {f"normal.{k}": v for k, v in normal_history.items()}
        new.update({f"tangential.{k}": v for k, v in tangential_history.items()})
        return normal_force, shear_force, new

    def stored_energy(
        self, batch: ContactBatch, normal_force: np.ndarray, shear_force: np.ndarray, history: History
    ) -> tuple[np.ndarray, np.ndarray]:
        """(normal, tangential) recoverable energy [J] per contact."""
        normal_history = {f: history[f"normal.{f}"] for f in self.normal.history_fields}
        tangential_history = {f: history[f"tangential.{f}"] for f in self.tangential.history_fields}
        return (
            self.normal.stored_energy(batch, normal_force, normal_history),
            self.tangential.stored_energy(batch, shear_force, tangential_history),
        )
