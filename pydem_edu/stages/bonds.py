"""The bond stage: the bonds that join the discs of clusters (:class:`~contact_laws.bond.Bond`).

A bond acts between two discs of one cluster like a contact that also resists tension and
bending: its batch holds the stretch U_n - U_rest (the rest overlap is the overlap at assembly),
the shear increment v.t dt and the rotation increment (omega_a - omega_b) dt.  The bond law
returns the normal and shear forces, the bending moment and whether the bond holds; broken
bonds are removed and their discs become ordinary contact candidates.  The stage keeps the last
step's forces for the energy ledger (the work done on the bonds by the trapezoid rule).
"""

from __future__ import annotations

import numpy as np

from contact_laws.bond import Bond, BondBatch
from pydem_edu.energy import EnergyLedger
from pydem_edu.stages.contacts import contact_kinematics
from pydem_edu.state import BodyArrays, BondArrays, DiscArrays


class BondStage:
    """The intact bonds (``bonds``: :class:`~pydem_edu.state.BondArrays`) and their laws (one per bond group)."""

    def __init__(self, bonds: BondArrays, laws: list[Bond], track_energy: bool) -> None:
        self.bonds = bonds
        self.laws = laws
        self.track_energy = track_energy
        self.broken = 0  # bonds broken since the start
        self._state: dict[str, np.ndarray] | None = None  # last step's forces, for the ledger

    def __len__(self) -> int:
        return len(self.bonds)

    def set_rest_lengths(self, positions: np.ndarray, discs: DiscArrays) -> None:
        """The rest overlap of every bond: its discs' overlap at ``positions`` (n_discs, 2) [m]."""
        a, b = self.bonds.disc_a, self.bonds.disc_b
        distance = np.hypot(*(positions[a] - positions[b]).T)
        self.bonds.rest_overlap = discs.radius[a] + discs.radius[b] - distance

    def forces(self, x: np.ndarray, y: np.ndarray, arm_x: np.ndarray | None, arm_y: np.ndarray | None,
               bodies: BodyArrays, discs: DiscArrays, increment_dt: float, ledger: EnergyLedger):
        """Forces and moments of the intact bonds; breaks those past their strength.

        Returns ((body rows, f_x, f_y, moment) contributions, whether a bond broke).
        """
        bonds = self.bonds
        a, b = bonds.disc_a, bonds.disc_b
        d_x, d_y = x[a] - x[b], y[a] - y[b]
        distance = np.sqrt(d_x * d_x + d_y * d_y)
        n_x, n_y = d_x / distance, d_y / distance
        radius_a, radius_b = discs.radius[a], discs.radius[b]
        overlap = radius_a + radius_b - distance
        body_a, body_b = discs.body[a], discs.body[b]
        omega = bodies.angular_velocity
        a_x, a_y, b_x, b_y, v_x, v_y = contact_kinematics(
            bodies.velocity, omega, body_a, radius_a - 0.5 * overlap, body_b, radius_b - 0.5 * overlap, n_x, n_y,
            a, b, arm_x, arm_y)
        batch = BondBatch(
            stretch=overlap - bonds.rest_overlap,
            shear_increment=(n_x * v_y - n_y * v_x) * increment_dt,
            rotation_increment=(omega[body_a] - omega[body_b]) * increment_dt,
            kn=bonds.kn, ks=bonds.ks, radius=bonds.radius,
        )
        normal_force, shear_force, moment = np.empty(len(bonds)), np.empty(len(bonds)), np.empty(len(bonds))
        intact = np.empty(len(bonds), dtype=bool)
        stored = np.zeros(len(bonds))
        for k, law in enumerate(self.laws):  # one pass per distinct bond law (usually one)
            rows = np.flatnonzero(bonds.law == k)
            sub = BondBatch(**{f: getattr(batch, f)[rows] for f in batch.__dataclass_fields__})
            fn, fs, m, ok, history = law.bond_forces(sub, {"shear_force": bonds.shear_force[rows],
                                                           "moment": bonds.moment[rows]})
            normal_force[rows], shear_force[rows], moment[rows], intact[rows] = fn, fs, m, ok
            bonds.shear_force[rows], bonds.moment[rows] = history["shear_force"], history["moment"]
            if self.track_energy:
                stored[rows] = law.stored_energy(sub, fn, fs, m)
        if self.track_energy:
            self._book_energy(batch, normal_force, shear_force, moment, stored, intact, ledger)
        f_x = normal_force * n_x - shear_force * n_y
        f_y = normal_force * n_y + shear_force * n_x
        moment_a = a_x * f_y - a_y * f_x + moment
        moment_b = b_y * f_x - b_x * f_y - moment
        result = (np.concatenate([body_a, body_b]), np.concatenate([f_x, -f_x]),
                  np.concatenate([f_y, -f_y]), np.concatenate([moment_a, moment_b]))
        broke = not np.all(intact)
        if broke:
            self.broken += int(np.sum(~intact))
            bonds.keep(intact)
            if self.track_energy:
                self._state = {k: v[intact] for k, v in self._state.items()}
        return result, broke

    def _book_energy(self, batch: BondBatch, normal_force: np.ndarray, shear_force: np.ndarray,
                     moment: np.ndarray, stored: np.ndarray, intact: np.ndarray, ledger: EnergyLedger) -> None:
        state = self._state
        if state is None or len(state["normal_force"]) != len(normal_force):
            state = {"normal_force": np.zeros(len(normal_force)), "shear_force": np.zeros(len(normal_force)),
                     "moment": np.zeros(len(normal_force)), "stretch": batch.stretch.copy(), "stored": stored.copy()}
        # work done on the bonds by the bodies in this step (trapezoid rule)
        work = 0.5 * np.sum((state["normal_force"] + normal_force) * (batch.stretch - state["stretch"]))
        work -= 0.5 * np.sum((state["shear_force"] + shear_force) * batch.shear_increment)
        work -= 0.5 * np.sum((state["moment"] + moment) * batch.rotation_increment)
        ledger.strain_bond = float(np.sum(stored[intact]))
        # the energy of bonds that broke in this step is released: booked as bond dissipation
        ledger.dissipated_bond += work - (ledger.strain_bond - float(np.sum(state["stored"])))
        self._state = {"normal_force": normal_force, "shear_force": shear_force, "moment": moment,
                       "stretch": batch.stretch, "stored": stored}
