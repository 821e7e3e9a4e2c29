"""A contact model = a normal law + a tangential law (+ an optional bond law)."""

from __future__ import annotations

import numpy as np

from contact_laws.base import ContactBatch, History, NormalLaw, TangentialLaw
from contact_laws.bond import Bond
from contact_laws.coulomb import Coulomb

#: which normal force bounds the shear force in the slip test (eq 6); see :class:`ContactModel`
SLIP_LIMIT_FORCES = ("applied", "elastic")


class ContactModel:
    r"""Composition of independent sub-laws, as LAMMPS's granular sub-models.

    Parameters
    ----------
    normal : a :class:`~contact_laws.base.NormalLaw` (e.g. ``HystereticCR(CR=0.2)``).
    tangential : a :class:`~contact_laws.base.TangentialLaw`, default ``Coulomb()``.
    bond : a :class:`~contact_laws.bond.Bond` for bonded pairs (clusters), default ``Bond()``
        (unbreakable); only the particle model's bond is used.
    slip_limit_force : which normal force F the slip test of eq 6, \|F_s\| <= F tan(phi), uses:

        * ``"applied"`` (default): the force the normal law applies to the bodies (for eqs 8-9
          on unloading, the secant CR K_n U_n);
        * ``"elastic"``: the linear spring's K_n max(U_n, 0), whatever the normal law applies.

        The two coincide for a linear spring and for CR = 1.  The paper (section 2) says its
        corrections of eqs 8-9 were *added* to PFC2D's contact forces as external forces, without
        changing "the global scheme of resolution implemented in PFC2D"; read that way, PFC2D's own
        linear contact, with its normal force K_n U_n, did the slip test, while the bodies felt
        the corrected force: the ``"elastic"`` reading.  The text does not say it outright, so
        both are offered (docs/paper-notes.md, rebound law).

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
        slip_limit_force: str = "applied",
    ) -> None:
        if not isinstance(normal, NormalLaw):
            raise TypeError(f"normal must be a NormalLaw (e.g. HystereticCR(CR=0.5)), got {normal!r}")
        tangential = Coulomb() if tangential is None else tangential
        if not isinstance(tangential, TangentialLaw):
            raise TypeError(f"tangential must be a TangentialLaw (e.g. Coulomb()), got {tangential!r}")
        bond = Bond() if bond is None else bond
        if not isinstance(bond, Bond):
            raise TypeError(f"bond must be a Bond, got {bond!r}")
        if slip_limit_force not in SLIP_LIMIT_FORCES:
            from pydem_edu.errors import InputError  # here, not at the top: see contact_laws.base.require_in_range

            raise InputError(f"slip_limit_force = {slip_limit_force!r}; allowed: {', '.join(map(repr, SLIP_LIMIT_FORCES))}")
        self.normal = normal
        self.tangential = tangential
        self.bond = bond
        self.slip_limit_force = slip_limit_force

    def __repr__(self) -> str:
        slip = "" if self.slip_limit_force == "applied" else f", slip_limit_force={self.slip_limit_force!r}"
        return f"ContactModel(normal={self.normal!r}, tangential={self.tangential!r}, bond={self.bond!r}{slip})"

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
        shear_force, tangential_history = self.tangential.shear_force(batch, self.slip_normal_force(batch, normal_force),
                                                                      tangential_history)
        new = {f"normal.{k}": v for k, v in normal_history.items()}
        new.update({f"tangential.{k}": v for k, v in tangential_history.items()})
        return normal_force, shear_force, new

    def slip_normal_force(self, batch: ContactBatch, normal_force: np.ndarray) -> np.ndarray:
        """The normal force [N] the tangential law's slip test uses (``slip_limit_force``)."""
        if self.slip_limit_force == "elastic":
            return batch.kn * np.maximum(batch.overlap, 0.0)
        return normal_force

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
