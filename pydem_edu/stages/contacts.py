"""The contact stages: one per kind of pair (disc-disc, disc-wall), each owning its candidates.

A contact stage holds, one row per candidate of the Verlet list:

* the candidate itself and its **key** (a stable integer that names the pair across rebuilds:
  ``a * n_discs + b`` for discs a < b, ``disc * n_surfaces + surface`` for a disc and a wall
  surface), kept sorted;
* the **pair properties** of eqs 1-3: K_n, K_s in series, tan(phi_m) of the smaller friction
  angle (for a wall, min(phi_m, delta)), the effective mass, the radii;
* the **history** of every contact (:class:`~pydem_edu.contacts.history.PairHistory`): the laws'
  own fields, the last overlap, and with the energy ledger the applied forces and stored
  energies; a rebuild carries the survivors' rows over by key;
* the **contacts in force** at the last evaluation (by key, with their forces, normals and
  points: ``Simulation.contacts``).

Each step, :meth:`ContactStage.forces` (NumPy, the reference text) or
:meth:`ContactStage.add_compiled_forces` (one compiled loop, :mod:`pydem_edu.compiled.step_template`)
runs the narrow phase, builds the batch of eqs 4-9 for the contacts, calls the contact model,
books the energy and returns (or adds) the forces and moments on the bodies.  The two kinds
differ only where their geometry differs: a pair has a second body, a wall contact a surface
whose walls are searched for the deepest overlap.
"""

from __future__ import annotations

from collections.abc import Callable
from types import ModuleType

import numpy as np

from contact_laws.base import ContactBatch, series_stiffness
from contact_laws.model import ContactModel
from pydem_edu.compiled import geometry as compiled_geometry
from pydem_edu.contacts import cell_list, narrow_phase
from pydem_edu.contacts.history import PairHistory, is_ascending
from pydem_edu.contacts.narrow_phase import ContactGeometry
from pydem_edu.contacts.neighbours import pair_keys
from pydem_edu.energy import EnergyLedger
from pydem_edu.errors import SimulationError
from pydem_edu.state import BodyArrays, DiscArrays
from pydem_edu.walls import WallArrays

#: engine-kept history of every contact (beside the laws' own fields): the overlap of the last
#: step (for dU_n), and, for the energy ledger, the applied forces and stored energies
ENGINE_FIELDS = ("overlap",)
LEDGER_FIELDS = ("applied_normal_force", "applied_shear_force", "stored_normal", "stored_shear")
_EMPTY = np.zeros(0)


def contact_kinematics(velocity: np.ndarray, omega: np.ndarray, body_a: np.ndarray, reach_a: np.ndarray,
                       body_b: np.ndarray | None, reach_b: np.ndarray | None, normal_x: np.ndarray,
                       normal_y: np.ndarray, disc_a: np.ndarray, disc_b: np.ndarray | None,
                       arm_x: np.ndarray | None, arm_y: np.ndarray | None):
    """Arms (centre of mass -> contact point) of both bodies and the relative velocity there.

    The contact point lies on the normal, ``reach_a`` from disc a's centre (and ``reach_b``
    from disc b's), mid-way through the overlap.  Returns (a_x, a_y, b_x, b_y, v_x, v_y) [m, m/s]
    with v = (v_a + omega_a x arm_a) - (v_b + omega_b x arm_b); b's terms are None for a wall.
    """
    a_x, a_y = -normal_x * reach_a, -normal_y * reach_a
    if arm_x is not None:
        a_x, a_y = a_x + arm_x[disc_a], a_y + arm_y[disc_a]
    w = omega[body_a]
    v_x = velocity[body_a, 0] - w * a_y
    v_y = velocity[body_a, 1] + w * a_x
    if body_b is None:
        return a_x, a_y, None, None, v_x, v_y
    b_x, b_y = normal_x * reach_b, normal_y * reach_b
    if arm_x is not None:
        b_x, b_y = b_x + arm_x[disc_b], b_y + arm_y[disc_b]
    w = omega[body_b]
    v_x = v_x - (velocity[body_b, 0] - w * b_y)
    v_y = v_y - (velocity[body_b, 1] + w * b_x)
    return a_x, a_y, b_x, b_y, v_x, v_y


class ContactStage:
    """Candidates of one kind of pair, their properties and history, and the contacts in force.

    ``model`` the contact model of this kind; ``track_energy`` keep the ledger's history fields;
    ``compiled`` use the compiled helpers (carry-over, pair properties); ``max_overlap_fraction``
    the overlap / smaller radius past which a step stops with a SimulationError; ``clock()``
    returns the (step, time) an error names.
    """

    #: the compiled kernel's switch: a wall contact has no second body
    is_wall = False

    def __init__(self, model: ContactModel, track_energy: bool, compiled: bool, max_overlap_fraction: float,
                 clock: Callable[[], tuple[int, float]]) -> None:
        self.model = model
        self.track_energy = track_energy
        self.compiled = compiled
        self.max_overlap_fraction = max_overlap_fraction
        self.clock = clock
        self.history = PairHistory(model.history_fields + ENGINE_FIELDS + (LEDGER_FIELDS if track_energy else ()),
                                   compiled=compiled)
        self.first = np.zeros(0, dtype=np.int64)  # disc rows
        self.second = np.zeros(0, dtype=np.int64)  # disc rows (pairs) or surfaces (walls)
        self.keys = np.zeros(0, dtype=np.int64)  # key of every candidate row, ascending
        self.kn = self.ks = self.tan_friction = self.effective_mass = np.zeros(0)
        self.radius_sum = self.smaller_radius = self.radius_first = np.zeros(0)
        self.body_first = self.body_second = np.zeros(0, dtype=np.int64)
        self.stored = (0.0, 0.0)  # total stored normal and shear energy at the last step [J]
        self.active_keys = np.zeros(0, dtype=np.int64)  # keys of the contacts in force at the last step
        self.last: dict[str, np.ndarray] = {}  # their numbers, in the order of active_keys

    def __len__(self) -> int:
        return len(self.first)

    # ------------------------------------------------------------------ candidates
    def _carry_over(self, keys: np.ndarray, first: np.ndarray, second: np.ndarray) -> None:
        self.history.remap(keys)
        self.keys, self.first, self.second = keys, first, second

    def rows_in_force(self) -> np.ndarray:
        """Candidate rows (ascending) of the contacts in force at the last evaluation that are still
        candidates (a rebuild may have dropped some: their history went with them)."""
        if not len(self.keys):
            return np.zeros(0, dtype=np.int64)
        rows = np.minimum(np.searchsorted(self.keys, self.active_keys), len(self.keys) - 1)
        return rows[self.keys[rows] == self.active_keys]

    # ------------------------------------------------------------------ per kind
    def geometry(self, x: np.ndarray, y: np.ndarray, walls: WallArrays, signed_overlap: bool = False) -> ContactGeometry:
        """The narrow phase (NumPy): the candidates in contact, their overlaps and normals."""
        raise NotImplementedError

    def _compiled_contacts(self, x: np.ndarray, y: np.ndarray, arm_x: np.ndarray, arm_y: np.ndarray,
                           bodies: BodyArrays, walls: WallArrays, dt: float, increment_dt: float,
                           kernel_module: ModuleType, law_arguments: tuple, force: np.ndarray,
                           moment: np.ndarray) -> tuple:
        """This set's narrow phase and laws in the kernel (history updated in place, the forces added to
        the bodies'): (rows, U, n_x, n_y, wall touched or None, F_n, F_s, point x, point y, normal work,
        shear work, stored normal, stored shear, index of the worst overlap or -1)."""
        raise NotImplementedError

    def _second_body(self, rows: np.ndarray, overlap: np.ndarray, radius_a: np.ndarray):
        """(body rows, disc rows, reach) of the second body, or (None, None, None) for a wall."""
        raise NotImplementedError

    def describe_other(self, row: int, k: int, g: ContactGeometry) -> str:
        raise NotImplementedError

    # ------------------------------------------------------------------ forces
    def forces(self, x: np.ndarray, y: np.ndarray, arm_x: np.ndarray | None, arm_y: np.ndarray | None,
               bodies: BodyArrays, walls: WallArrays, dt: float, increment_dt: float, ledger: EnergyLedger):
        """The contact forces (NumPy, the reference text); returns (body rows, f_x, f_y, moment) contributions.

        Per contact: U_n, n from the narrow phase; the contact point mid-way through the overlap;
        the relative velocity there; the batch of eqs 4-9 (dU_n from the last overlap, the normal
        rate, dU_s = v.t dt over the displacement since the last evaluation); the contact model's
        forces; the overlap check; the ledger; then F = F_n n + F_s t on the first body and -F on
        the second, with their moments r x F.
        """
        g = self.geometry(x, y, walls, signed_overlap=self.track_energy)
        rows, overlap, n_x, n_y = g.rows, g.overlap, g.normal_x, g.normal_y
        history = self.history
        previous = history.gather(rows)
        first = self.first[rows]
        body_a = self.body_first[rows]
        radius_a = self.radius_first[rows]
        body_b, second, reach_b = self._second_body(rows, overlap, radius_a)
        a_x, a_y, b_x, b_y, v_x, v_y = contact_kinematics(
            bodies.velocity, bodies.angular_velocity, body_a, radius_a - 0.5 * overlap, body_b, reach_b, n_x, n_y,
            first, second, arm_x, arm_y)
        batch = ContactBatch(
            overlap=overlap,
            overlap_increment=overlap - np.maximum(previous["overlap"], 0.0),
            normal_rate=-(v_x * n_x + v_y * n_y),
            shear_increment=(n_x * v_y - n_y * v_x) * increment_dt,  # v . t with t = (-n_y, n_x)
            kn=self.kn[rows],
            ks=self.ks[rows],
            tan_friction=self.tan_friction[rows],
            effective_mass=self.effective_mass[rows],
            dt=dt,
        )
        normal_force, shear_force, new_history = self.model.forces(batch, previous)
        if np.any(overlap > self.max_overlap_fraction * self.smaller_radius[rows]):
            self.overlap_error(g)
        new_history["overlap"] = overlap
        if self.track_energy:
            new_history["applied_normal_force"] = normal_force
            new_history["applied_shear_force"] = shear_force
            stored_n, stored_s = self.model.stored_energy(batch, normal_force, shear_force, new_history)
            new_history["stored_normal"], new_history["stored_shear"] = stored_n, stored_s
            self._book_energy(g, batch, normal_force, shear_force, previous, stored_n, stored_s, ledger)
        history.scatter(rows, new_history)
        if g.signed_overlap is not None:
            # keep the gap (< 0) of every candidate: the ledger's work in the step a contact
            # closes then uses the true displacement
            history.set("overlap", g.signed_overlap)
        self.record_in_force(rows, overlap, normal_force, shear_force, n_x, n_y,
                        x[first] + a_x - (arm_x[first] if arm_x is not None else 0.0),
                        y[first] + a_y - (arm_y[first] if arm_y is not None else 0.0), g.wall)

        f_x = normal_force * n_x - shear_force * n_y
        f_y = normal_force * n_y + shear_force * n_x
        moment_a = a_x * f_y - a_y * f_x
        if body_b is None:
            return body_a, f_x, f_y, moment_a
        moment_b = b_y * f_x - b_x * f_y
        return (np.concatenate([body_a, body_b]), np.concatenate([f_x, -f_x]),
                np.concatenate([f_y, -f_y]), np.concatenate([moment_a, moment_b]))

    def _book_energy(self, g: ContactGeometry, batch: ContactBatch, normal_force: np.ndarray,
                     shear_force: np.ndarray, previous: dict[str, np.ndarray], stored_n: np.ndarray,
                     stored_s: np.ndarray, ledger: EnergyLedger) -> None:
        """Dissipation of this step = work done on the contacts - change of their stored energy."""
        data = self.history.data
        # normal work over every candidate that was or is in contact (opened contacts included)
        old_force = data["applied_normal_force"]
        new_force = np.zeros(len(old_force))
        new_force[g.rows] = normal_force
        was_or_is = np.flatnonzero((old_force != 0.0) | (new_force != 0.0))
        work_n = 0.5 * np.sum((old_force[was_or_is] + new_force[was_or_is])
                              * (g.signed_overlap[was_or_is] - data["overlap"][was_or_is]))
        work_s = -0.5 * np.sum((previous["applied_shear_force"] + shear_force) * batch.shear_increment)
        stored_new = (float(np.sum(stored_n)), float(np.sum(stored_s)))
        ledger.book_contacts(work_n, work_s, self.stored, stored_new)
        self.stored = stored_new

    def add_compiled_forces(self, x: np.ndarray, y: np.ndarray, arm_x: np.ndarray | None,
                            arm_y: np.ndarray | None, bodies: BodyArrays, walls: WallArrays, dt: float,
                            increment_dt: float, kernel_module: ModuleType, law_arguments: tuple,
                            ledger: EnergyLedger, force: np.ndarray, moment: np.ndarray) -> None:
        """:meth:`forces` through the compiled loop; adds to ``force`` and ``moment`` in place.

        ``kernel_module`` and ``law_arguments`` come from the simulation's
        :class:`~pydem_edu.compiled.kernel_cache.CompiledKernel` (the module compiled for its laws,
        and this set's (normal parameters, tangential parameters, slip from the elastic force,
        normal and tangential history fields)); a parallel kernel's module computes the particle pairs
        on Numba's threads (the same result bit for bit).  The history is updated in place.
        """
        arm_x = _EMPTY if arm_x is None else arm_x
        arm_y = _EMPTY if arm_y is None else arm_y
        (rows, overlap, n_x, n_y, wall, normal_force, shear_force, point_x, point_y, work_n, work_s, stored_n,
         stored_s, worst) = self._compiled_contacts(x, y, arm_x, arm_y, bodies, walls, dt, increment_dt, kernel_module,
                                                    law_arguments, force, moment)
        if worst >= 0:
            self.overlap_error(ContactGeometry(rows, overlap, n_x, n_y, wall=wall))
        if self.track_energy:
            ledger.book_contacts(work_n, work_s, self.stored, (stored_n, stored_s))
            self.stored = (stored_n, stored_s)
        self.record_in_force(rows, overlap, normal_force, shear_force, n_x, n_y, point_x, point_y, wall)

    def compiled_arrays(self) -> tuple:
        """The per-candidate arrays the compiled loop reads, in its order."""
        return (self.first, self.second, self.body_first, self.body_second, self.radius_first, self.radius_sum,
                self.smaller_radius, self.kn, self.ks, self.tan_friction, self.effective_mass)

    def record_in_force(self, rows: np.ndarray, overlap: np.ndarray, normal_force: np.ndarray, shear_force: np.ndarray,
                   n_x: np.ndarray, n_y: np.ndarray, point_x: np.ndarray, point_y: np.ndarray,
                   wall: np.ndarray | None) -> None:
        """Record the contacts in force (``Simulation.contacts``)."""
        self.active_keys = self.keys[rows]
        self.last = {"overlap": overlap, "normal_force": normal_force, "shear_force": shear_force,
                     "normal_x": n_x, "normal_y": n_y, "point_x": point_x, "point_y": point_y}
        if wall is not None:
            self.last["wall"] = wall

    def overlap_error(self, g: ContactGeometry) -> None:
        """Raise the SimulationError of the deepest overlap past max_overlap_fraction."""
        ratio = g.overlap / self.smaller_radius[g.rows]
        k = int(np.argmax(ratio))
        row = g.rows[k]
        body = int(self.body_first[row])
        step, time = self.clock()
        raise SimulationError(
            f"overlap of {g.overlap[k]:.4g} m = {ratio[k]:.3g} of the radius between body {body} and "
            f"{self.describe_other(row, k, g)} exceeds max_overlap_fraction = {self.max_overlap_fraction:g}: "
            "contacts too soft for these speeds, or dt too large",
            step=step, time=time, body=body,
        )


class DiscPairContacts(ContactStage):
    """Contacts between discs of different bodies: ``first`` < ``second`` are the two disc rows."""

    def set_candidates(self, first: np.ndarray, second: np.ndarray, discs: DiscArrays,
                       inverse_mass: np.ndarray) -> None:
        """New candidates (from a rebuild): sort by key, carry the history over, set eqs 1-3's numbers."""
        keys = pair_keys(first, second, len(discs))
        if not is_ascending(keys):  # the cell list gives them in order already
            order = np.argsort(keys)
            keys, first, second = keys[order], first[order], second[order]
        self._carry_over(keys, first, second)
        d = discs
        if self.compiled:  # the same numbers in one compiled pass
            (self.body_first, self.body_second, self.radius_first, self.radius_sum, self.smaller_radius, self.kn,
             self.ks, self.tan_friction, self.effective_mass) = cell_list.pair_properties(
                first, second, d.body, d.radius, d.kn, d.ks, d.tan_friction, inverse_mass)
            return
        self.body_first = d.body[first]
        self.radius_first = d.radius[first]
        self.body_second = d.body[second]
        self.kn = series_stiffness(d.kn[first], d.kn[second])  # eqs 1-2
        self.ks = series_stiffness(d.ks[first], d.ks[second])
        self.tan_friction = np.minimum(d.tan_friction[first], d.tan_friction[second])  # eq 3
        self.effective_mass = 1.0 / (inverse_mass[d.body[first]] + inverse_mass[d.body[second]])
        self.radius_sum = d.radius[first] + d.radius[second]
        self.smaller_radius = np.minimum(d.radius[first], d.radius[second])

    def geometry(self, x: np.ndarray, y: np.ndarray, walls: WallArrays, signed_overlap: bool = False) -> ContactGeometry:
        return narrow_phase.disc_pairs(x, y, self.first, self.second, self.radius_sum, signed_overlap)

    def _compiled_contacts(self, x, y, arm_x, arm_y, bodies, walls, dt, increment_dt, kernel_module, law_arguments,
                           force, moment):
        """The pairs through the kernel's ``pair_forces`` (its parts, as its time loop computes them)."""
        normal_parameters, tangential_parameters, slip_from_elastic, normal_fields, tangential_fields = law_arguments
        (rows, overlap, n_x, n_y, normal_force, shear_force, point_x, point_y, work_n, work_s, stored_n, stored_s,
         worst) = kernel_module.pair_forces(
            x, y, *self.compiled_arrays(), arm_x, arm_y, bodies.velocity, bodies.angular_velocity,
            self.history.values, self.rows_in_force(), normal_fields, tangential_fields, self.track_energy,
            normal_parameters, tangential_parameters, slip_from_elastic, dt, increment_dt, self.max_overlap_fraction,
            force, moment)
        return (rows, overlap, n_x, n_y, None, normal_force, shear_force, point_x, point_y, work_n, work_s, stored_n,
                stored_s, worst)

    def _second_body(self, rows: np.ndarray, overlap: np.ndarray, radius_a: np.ndarray):
        return self.body_second[rows], self.second[rows], self.radius_sum[rows] - radius_a - 0.5 * overlap

    def describe_other(self, row: int, k: int, g: ContactGeometry) -> str:
        return f"body {int(self.body_second[row])}"

    def contact_discs(self, n_discs: int, n_surfaces: int) -> tuple[np.ndarray, np.ndarray]:
        """(disc a, disc b) of the contacts in force: a key is a * n_discs + b."""
        return np.divmod(self.active_keys, n_discs)


class DiscWallContacts(ContactStage):
    """Contacts between a disc and a wall surface (walls joined smoothly or at convex corners).

    One candidate per (disc, surface) (:class:`~pydem_edu.walls.WallArrays`): ``first`` is the
    disc, ``second`` the surface, and the candidate's walls are the geometry rows ``row_disc``,
    ``row_wall`` from ``run_start[k]`` to the next run's start; the contact is with the wall of
    largest overlap, so its history carries over from one wall of a profile to the next.
    """

    is_wall = True

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.row_disc = self.row_wall = self.run_start = np.zeros(0, dtype=np.int64)

    def set_candidates(self, disc: np.ndarray, wall: np.ndarray, discs: DiscArrays, inverse_mass: np.ndarray,
                       walls: WallArrays) -> None:
        """New (disc, wall) candidates: grouped into runs of one disc and one surface, keyed, carried over."""
        surface = walls.surface
        order = np.lexsort((wall, surface[wall], disc))
        disc, wall = disc[order], wall[order]
        key = disc.astype(np.int64) * walls.n_surfaces + surface[wall]
        run_start = np.flatnonzero(np.r_[True, key[1:] != key[:-1]]) if len(key) else np.zeros(0, dtype=np.int64)
        self.row_disc, self.row_wall, self.run_start = disc, wall, run_start
        first, second = disc[run_start], surface[wall[run_start]]
        self._carry_over(first.astype(np.int64) * walls.n_surfaces + second, first, second)
        d = discs
        wall = self.row_wall[self.run_start]  # a surface has one material
        self.body_first = d.body[first]
        self.radius_first = d.radius[first]
        self.body_second = np.full(len(first), -1)
        self.kn = series_stiffness(d.kn[first], walls.kn[wall])
        self.ks = series_stiffness(d.ks[first], walls.ks[wall])
        # eq 3 with the substratum's delta in place of phi_mj: min(phi_m, delta)
        self.tan_friction = np.minimum(d.tan_friction[first], walls.tan_friction[wall])
        self.effective_mass = 1.0 / inverse_mass[d.body[first]]
        self.radius_sum = d.radius[first]
        self.smaller_radius = d.radius[first]

    def geometry(self, x: np.ndarray, y: np.ndarray, walls: WallArrays, signed_overlap: bool = False) -> ContactGeometry:
        return narrow_phase.disc_walls(x, y, self.row_disc, self.row_wall, self.run_start, self.radius_sum, walls,
                                       signed_overlap)

    def _compiled_contacts(self, x, y, arm_x, arm_y, bodies, walls, dt, increment_dt, kernel_module, law_arguments,
                           force, moment):
        """The wall contacts: the compiled narrow phase, then the kernel's ``contact_forces`` over all rows."""
        normal_parameters, tangential_parameters, slip_from_elastic, normal_fields, tangential_fields = law_arguments
        w = walls
        rows, overlap, n_x, n_y, wall, signed = compiled_geometry.disc_walls(
            x, y, self.row_disc, self.row_wall, self.run_start, self.radius_sum, w.kind, w.p0, w.p1, w.angle0, w.span,
            w.caps, w.side, w.neighbour, w.neighbour_end, w.corner, self.track_energy)
        (_, normal_force, shear_force, point_x, point_y, work_n, work_s, stored_n, stored_s,
         worst) = kernel_module.contact_forces(
            True, rows, overlap, n_x, n_y, signed, *self.compiled_arrays(), x, y, arm_x, arm_y, bodies.velocity,
            bodies.angular_velocity, self.history.values, self.rows_in_force(), normal_fields, tangential_fields,
            self.track_energy, normal_parameters, tangential_parameters, slip_from_elastic, dt, increment_dt,
            self.max_overlap_fraction, force, moment, 0, self.history.values.shape[1])
        return (rows, overlap, n_x, n_y, wall, normal_force, shear_force, point_x, point_y, work_n, work_s, stored_n,
                stored_s, worst)

    def _second_body(self, rows: np.ndarray, overlap: np.ndarray, radius_a: np.ndarray):
        return None, None, None

    def describe_other(self, row: int, k: int, g: ContactGeometry) -> str:
        return f"wall {int(g.wall[k])}"

    def contact_discs(self, n_discs: int, n_surfaces: int) -> tuple[np.ndarray, np.ndarray]:
        """(disc, surface) of the contacts in force: a key is disc * n_surfaces + surface."""
        return np.divmod(self.active_keys, n_surfaces)

    def rekey_for_new_walls(self, new_index: np.ndarray, walls: WallArrays, ledger: EnergyLedger) -> None:
        """Re-key the contacts in force for new wall arrays (``new_index``: old wall row -> new row, -1 if
        deleted); the next rebuild moves their history to the new rows.  The energy still stored in
        the deleted walls' contacts is lost with them (booked as dissipated)."""
        new_keys = np.full(len(self.keys), -1, dtype=np.int64)  # -1: matches no new candidate
        if len(self.active_keys):
            wall = new_index[self.last["wall"]]
            stays = wall >= 0
            rows = np.searchsorted(self.keys, self.active_keys[stays])  # the keys are ascending
            new_keys[rows] = self.first[rows].astype(np.int64) * walls.n_surfaces + walls.surface[wall[stays]]
            self.active_keys = new_keys[rows]
            self.last = {k: v[stays] for k, v in self.last.items()}
            self.last["wall"] = wall[stays]
        if self.track_energy:
            data = self.history.data
            lost = new_keys < 0
            lost_normal, lost_shear = float(np.sum(data["stored_normal"][lost])), float(np.sum(data["stored_shear"][lost]))
            ledger.dissipated_normal += lost_normal
            ledger.dissipated_friction += lost_shear
            self.stored = (self.stored[0] - lost_normal, self.stored[1] - lost_shear)
        self.history.keys = new_keys
        self.keys = new_keys
