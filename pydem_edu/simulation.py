"""The Simulation: bodies + walls + contact models + integrator + damping, and the time loop.

One time step, as data flowing one way (see docs/concepts.md):

    body state --> disc world positions --> [Verlet list, rebuilt when needed]
      --> narrow phase (overlap, normal, contact point, relative velocity per contact)
      --> contact laws (forces from geometry + history arrays)
      --> reduce to body forces and moments (np.bincount) + gravity --> damping
      --> integrator (v, x, omega, theta) --> checks, energy ledger, recorders

Every stage is a vectorized NumPy expression over arrays of discs or contacts.
"""

from __future__ import annotations

import math
import time as wallclock
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from contact_laws.base import ContactBatch, series_stiffness, stale_twin_reason
from contact_laws.bond import Bond, BondBatch
from contact_laws.coulomb import Coulomb
from contact_laws.linear_elastic import LinearElastic
from contact_laws.model import ContactModel
from pydem_edu import compiled_steps, timestep
from pydem_edu.bodies.base import Body
from pydem_edu.contacts import cell_list, narrow_phase
from pydem_edu.contacts import compiled as _compiled  # Numba, a required dependency
from pydem_edu.contacts.history import PairHistory, is_ascending
from pydem_edu.contacts.narrow_phase import ContactGeometry
from pydem_edu.contacts.neighbours import NeighbourList, pair_keys
from pydem_edu.damping import CundallLocalDamping, Damping, NoDamping
from pydem_edu.energy import EnergyLedger
from pydem_edu.errors import PreflightError, SimulationError
from pydem_edu.integrators import Integrator, Leapfrog
from pydem_edu.progress import ProgressBar
from pydem_edu.recorders import Recorder
from pydem_edu.state import BodyArrays, assemble
from pydem_edu.validation import require_in_range, require_positive, require_vector
from pydem_edu.walls import Wall, WallArrays

#: engine-kept history of every contact (beside the laws' own fields): the overlap of the last
#: step (for dU_n), and, for the energy ledger, the applied forces and stored energies
_ENGINE_FIELDS = ("overlap",)
_LEDGER_FIELDS = ("applied_normal_force", "applied_shear_force", "stored_normal", "stored_shear")
_EMPTY = np.zeros(0)


@dataclass
class ContactArrays:
    """The contacts in force at the last step (one row per contact).

    body_a, body_b : body rows (body_b = -1 for a wall contact); wall : wall row or -1;
    disc_a, disc_b : disc rows (disc_b = -1 for a wall); overlap [m]; normal_force,
    shear_force [N]; normal (n, 2) unit vector from b (or the wall) to a; point (n, 2) [m].
    """

    body_a: np.ndarray
    body_b: np.ndarray
    wall: np.ndarray
    disc_a: np.ndarray
    disc_b: np.ndarray
    overlap: np.ndarray
    normal_force: np.ndarray
    shear_force: np.ndarray
    normal: np.ndarray
    point: np.ndarray

    def __len__(self) -> int:
        return int(self.overlap.shape[0])

    @property
    def pairs(self) -> np.ndarray:
        """(n, 2) body rows of each contact (-1 for a wall)."""
        return np.column_stack([self.body_a, self.body_b])

    @property
    def is_wall(self) -> np.ndarray:
        return self.wall >= 0


class _ContactSet:
    """Candidate pairs of one kind (particle-particle or particle-wall) and their history.

    Particle pairs: ``first``, ``second`` are the two disc rows of each candidate.  Particle-wall
    contacts are kept per (disc, surface) (:class:`~pydem_edu.walls.WallArrays`): ``first`` is the
    disc, ``second`` the surface, and the candidate's walls are the geometry rows ``row_disc``,
    ``row_wall`` from ``run_start[k]`` to the next run's start.
    """

    def __init__(self, model: ContactModel, track_energy: bool, compiled: bool = False) -> None:
        self.model = model
        self.history = PairHistory(model.history_fields + _ENGINE_FIELDS + (_LEDGER_FIELDS if track_energy else ()),
                                   compiled=compiled)
        self.first = np.zeros(0, dtype=np.int64)  # disc rows
        self.second = np.zeros(0, dtype=np.int64)  # disc rows (pairs) or wall rows (walls)
        self.kn = self.ks = self.tan_friction = self.effective_mass = np.zeros(0)
        self.radius_sum = self.smaller_radius = self.radius_first = np.zeros(0)
        self.body_first = self.body_second = np.zeros(0, dtype=np.int64)
        self.stored = (0.0, 0.0)  # total stored normal and shear energy at the last step [J]
        self.active_keys = np.zeros(0, dtype=np.int64)  # keys of the contacts in force at the last step
        self.last: dict[str, np.ndarray] = {}  # their numbers, in the order of active_keys
        self.keys = np.zeros(0, dtype=np.int64)  # pair key of every candidate row
        self.row_disc = self.row_wall = self.run_start = np.zeros(0, dtype=np.int64)  # wall candidates only

    def __len__(self) -> int:
        return len(self.first)


class Simulation:
    """A 2-D DEM simulation composed from its parts.

    Parameters
    ----------
    bodies : the bodies (:class:`Disc`, :class:`Clump`, :class:`Cluster`).
    walls : the fixed walls (:class:`Segment`, :class:`Arc`), default none.
    particle_model : contact model between bodies (the paper's CRd), default
        ``ContactModel(LinearElastic(), Coulomb())``.  Its ``bond`` joins cluster discs.
    wall_model : contact model between a body and a wall (CRs), default ``particle_model``.
    integrator : :class:`Leapfrog` (default, PFC's scheme) or :class:`VelocityVerlet`.
    damping : :class:`NoDamping` (default) or :class:`CundallLocalDamping`.
    gravity : (g_x, g_y) [m/s^2], default (0, -9.81).
    dt : time step [s]; ``None`` chooses ``dt_safety`` x the stability limit.  A dt above the
        stability limit is refused (PreflightError, with the limit in the message).
    dt_safety : fraction of the stability limit for the automatic dt, in (0, 1], default 0.1
        (about 30 steps per loading half of a contact, which keeps one impact's (V_f/V_i)^2
        within 3 % of CR for the hysteretic laws; see docs/concepts.md).
    skin : Verlet skin [m], default 0.4 x the mean disc radius.
    track_energy : keep the energy ledger (``sim.energy``), default True (about 15 % slower).
    max_overlap_fraction : stop with SimulationError when an overlap exceeds this fraction of
        the smaller radius, in (0, 2], default 0.5 (above 1 only makes sense against one-sided
        walls, whose discs cannot pass through).
    initial_overlap_tolerance : refuse bodies that start overlapping by more than this
        fraction of the smaller radius, in [0, 1), default 0.01.
    max_self_weight_overlap : pre-flight limit on m g / K_n as a fraction of the radius, default
        0.05 (the printed Table 1 stiffness gives about 40 and is refused).
    recorders : observers called every k steps (:class:`~pydem_edu.recorders.Recorder`).
    kernel : how the contact forces are computed: ``"numpy"`` (the reference text, whole-array
        NumPy passes), ``"compiled"`` (one Numba-compiled loop over the contacts with the laws'
        one-contact twins, :mod:`pydem_edu.contacts.compiled`; same results to rounding, several
        times faster), or ``"auto"`` (default: compiled when every law of both models has a
        twin of its own class, :func:`contact_laws.base.own_scalar_twin`, else NumPy).  The chosen
        one is ``sim.kernel``.
    """

    def __init__(
        self,
        bodies: Sequence[Body],
        walls: Sequence[Wall] = (),
        particle_model: ContactModel | None = None,
        wall_model: ContactModel | None = None,
        integrator: Integrator | None = None,
        damping: Damping | None = None,
        gravity: Sequence[float] = (0.0, -9.81),
        dt: float | None = None,
        dt_safety: float = 0.1,
        skin: float | None = None,
        track_energy: bool = True,
        max_overlap_fraction: float = 0.5,
        initial_overlap_tolerance: float = 0.01,
        max_self_weight_overlap: float = 0.05,
        recorders: Sequence[Recorder] = (),
        kernel: str = "auto",
    ) -> None:
        bodies = list(bodies)
        if not bodies:
            raise ValueError("bodies must contain at least one Body")
        for k, body in enumerate(bodies):
            if not isinstance(body, Body):
                raise TypeError(f"bodies[{k}] must be a Disc, Clump or Cluster, got {body!r}")
        self.walls = list(walls)
        for k, wall in enumerate(self.walls):
            if not isinstance(wall, Wall):
                raise TypeError(f"walls[{k}] must be a Segment or Arc, got {wall!r}")
        self.particle_model = particle_model or ContactModel(LinearElastic(), Coulomb())
        self.wall_model = wall_model or self.particle_model
        for name, model in (("particle_model", self.particle_model), ("wall_model", self.wall_model)):
            if not isinstance(model, ContactModel):
                raise TypeError(f"{name} must be a ContactModel, got {model!r}")
        self.integrator = integrator or Leapfrog()
        self.damping = damping or NoDamping()
        self.gravity = require_vector("gravity", gravity)
        self.track_energy = bool(track_energy)
        self.max_overlap_fraction = require_in_range("max_overlap_fraction", max_overlap_fraction, 0.0, 2.0, low_inclusive=False)
        initial_overlap_tolerance = require_in_range(
            "initial_overlap_tolerance", initial_overlap_tolerance, 0.0, 1.0, high_inclusive=False
        )
        self.max_self_weight_overlap = require_positive("max_self_weight_overlap", max_self_weight_overlap)
        dt_safety = require_in_range("dt_safety", dt_safety, 0.0, 1.0, low_inclusive=False)
        self.recorders = list(recorders)
        self.kernel = self._choose_kernel(kernel)

        self.bodies, self.discs, self.bonds, bond_laws = assemble(bodies)
        self._bond_laws: list[Bond] = [law or self.particle_model.bond for law in bond_laws]
        self._wall_arrays = WallArrays.from_walls(self.walls, smallest_linked_arc=float(self.discs.radius.max()))
        self._has_offsets = bool(np.any(self.discs.offset != 0.0))
        self._disc_fixed = self.bodies.fixed[self.discs.body]
        self.skin = (
            0.4 * float(self.discs.radius.mean()) if skin is None else require_positive("skin", skin, "m")
        )
        compiled = self.kernel == "compiled"
        self._neighbours = NeighbourList(self.skin, search="cells" if compiled else "kdtree")
        self._pairs = _ContactSet(self.particle_model, self.track_energy, compiled)
        self._wall_contacts = _ContactSet(self.wall_model, self.track_energy, compiled)

        self.time = 0.0
        self.step_count = 0
        self._increment_dt = 0.0  # dt of the displacement since the last force evaluation
        self.energy = EnergyLedger()
        self._damping_force = np.zeros((len(self.bodies), 2))
        self._damping_moment = np.zeros(len(self.bodies))
        self._potential = 0.0

        self.preflight_report = self._analyse_timestep()
        self.dt = dt_safety * self.preflight_report.stability_limit if dt is None else require_positive("dt", dt, "s")
        if not math.isfinite(self.dt):
            raise PreflightError("no mobile body: nothing to integrate (every body is fixed)")
        self.preflight_report.dt = self.dt
        timestep.check(self.preflight_report, self.dt, self.max_self_weight_overlap)

        self.broken_bonds = 0
        self._bond_state: dict[str, np.ndarray] | None = None
        self._one_disc_per_body = len(self.discs) == len(self.bodies) and bool(
            np.all(self.discs.body == np.arange(len(self.bodies))))
        self._gravity_on_mobile = self.gravity[None, :] * (~self.bodies.fixed)[:, None]
        positions = self._disc_positions()
        self._set_bond_rest_lengths(positions)
        self._rebuild(positions)
        self._check_initial_overlaps(initial_overlap_tolerance)

    # ------------------------------------------------------------------ public API
    @property
    def integrator(self) -> Integrator:
        """The time integrator; assigning another one (between stages) is checked as at construction."""
        return self._integrator

    @integrator.setter
    def integrator(self, integrator: Integrator) -> None:
        if not isinstance(integrator, Integrator):
            raise TypeError(f"integrator must be an Integrator (Leapfrog(), VelocityVerlet()), got {integrator!r}")
        self._integrator = integrator
        if hasattr(self, "_increment_dt"):
            self._restart_integrator()

    @property
    def damping(self) -> Damping:
        """The damping of the equations of motion; assigning another one is checked as at construction."""
        return self._damping

    @damping.setter
    def damping(self, damping: Damping) -> None:
        if not isinstance(damping, Damping):
            raise TypeError(f"damping must be a Damping (NoDamping(), CundallLocalDamping(chi)), got {damping!r}")
        self._damping = damping
        if hasattr(self, "_increment_dt"):
            self._restart_integrator()  # cached accelerations were damped the old way

    @property
    def contacts(self) -> ContactArrays:
        """Contacts in force at the last force evaluation (particle pairs, then wall contacts)."""
        parts = []
        for contact_set, is_wall in ((self._pairs, False), (self._wall_contacts, True)):
            last = contact_set.last
            if not last:
                continue
            # a contact's key names its discs: a * n_discs + b (pairs), disc * n_surfaces + surface (walls)
            divisor = self._wall_arrays.n_surfaces if is_wall else len(self.discs)
            disc_a, second = np.divmod(contact_set.active_keys, divisor)
            parts.append(
                dict(
                    body_a=self.discs.body[disc_a],
                    body_b=np.full(len(disc_a), -1) if is_wall else self.discs.body[second],
                    wall=last["wall"] if is_wall else np.full(len(disc_a), -1),
                    disc_a=disc_a,
                    disc_b=np.full(len(disc_a), -1) if is_wall else second,
                    overlap=last["overlap"],
                    normal_force=last["normal_force"],
                    shear_force=last["shear_force"],
                    normal=np.column_stack([last["normal_x"], last["normal_y"]]),
                    point=np.column_stack([last["point_x"], last["point_y"]]),
                )
            )
        if not parts:
            empty = np.zeros(0)
            ints = np.zeros(0, dtype=np.int64)
            return ContactArrays(ints, ints, ints, ints, ints, empty, empty, empty, np.zeros((0, 2)), np.zeros((0, 2)))
        return ContactArrays(**{k: np.concatenate([p[k] for p in parts]) for k in parts[0]})

    @property
    def disc_positions(self) -> np.ndarray:
        """World positions (n_discs, 2) of every disc [m]."""
        return self._disc_positions()

    def step(self) -> None:
        """Advance by one time step dt."""
        self._advance(1)

    def _advance(self, steps: int) -> None:
        """Advance by ``steps`` time steps, calling the recorders that fall due.

        In the common configuration (compiled kernel, Leapfrog, no or Cundall damping, no bonds:
        :meth:`_compiled_loop_applies`) the steps run in compiled chunks
        (:mod:`pydem_edu.compiled_steps`) that end at a Verlet-list rebuild or a recorder's step;
        otherwise one Python step at a time (:meth:`_python_step`).  Both give the same trajectory.
        """
        remaining = int(steps)
        while remaining > 0:
            if not self._compiled_loop_applies() or (self.track_energy and self.energy.initial_total is None):
                self._python_step()
                remaining -= 1
                continue
            chunk = remaining
            for recorder in self.recorders:
                chunk = min(chunk, recorder.every - self.step_count % recorder.every)
            remaining -= self._compiled_chunk(chunk)
            for recorder in self.recorders:
                if self.step_count % recorder.every == 0:
                    recorder(self)

    def _compiled_loop_applies(self) -> bool:
        return (self.kernel == "compiled" and type(self.integrator) is Leapfrog and not len(self.bonds)
                and type(self.damping) in (NoDamping, CundallLocalDamping))

    def _compiled_chunk(self, max_steps: int) -> int:
        """Up to ``max_steps`` steps in one compiled call, rebuilding the Verlet list as needed; returns the steps done."""
        done_total = 0
        while done_total < max_steps:
            if self._neighbours._reference is None or self._neighbours._reference.shape[0] != len(self.discs):
                self._rebuild(self._disc_positions())
            done, status = self._run_compiled_steps(max_steps - done_total)
            done_total += done
            if status == compiled_steps.REBUILD:
                self._rebuild(self._disc_positions())
            elif status == compiled_steps.NOT_FINITE:
                self._check_finite()  # raises, naming the body
            elif status != compiled_steps.DONE:
                raise AssertionError(f"compiled steps returned status {status}")  # overlaps raise inside
        return done_total

    def _run_compiled_steps(self, max_steps: int) -> tuple[int, int]:
        b, d, w = self.bodies, self.discs, self._wall_arrays
        pairs, walls = self._pairs, self._wall_contacts

        def contact_set_arrays(contact_set: _ContactSet) -> tuple:
            return (contact_set.first, contact_set.second, contact_set.body_first, contact_set.body_second,
                    contact_set.radius_first, contact_set.radius_sum, contact_set.smaller_radius, contact_set.kn,
                    contact_set.ks, contact_set.tan_friction, contact_set.effective_mass)

        def law(contact_set: _ContactSet, name: str) -> tuple:
            normal_code, (p0, p1), tangential_code, q0 = self._law_codes[name]
            model = contact_set.model
            return (normal_code, p0, p1, tangential_code, q0, model.slip_limit_force == "elastic",
                    len(model.normal.history_fields), len(model.tangential.history_fields))

        e = self.energy
        ledger = np.array([e.dissipated_normal, e.dissipated_friction, e.dissipated_damping])
        stored = np.array([*pairs.stored, *walls.stored], dtype=float)
        chi = self.damping.chi if isinstance(self.damping, CundallLocalDamping) else 0.0
        direct = self._one_disc_per_body and not self._has_offsets
        (done, status, pair_history, wall_history, pair_last, wall_last, potential, velocity_before,
         omega_before) = compiled_steps.leapfrog_steps(
            max_steps, self.dt, self._increment_dt,
            b.position, b.velocity, b.angle, b.angular_velocity, b.mass, b.inverse_mass, b.inverse_inertia,
            self._gravity_on_mobile, ~b.fixed, self.gravity, d.body, d.offset, direct, self._has_offsets,
            self._neighbours._reference, 0.5 * self.skin, chi, self.track_energy, self.max_overlap_fraction,
            contact_set_arrays(pairs), pairs.history.values, law(pairs, "particle_model"),
            (*contact_set_arrays(walls), walls.row_disc, walls.row_wall, walls.run_start), walls.history.values,
            law(walls, "wall_model"),
            (w.kind, w.p0, w.p1, w.angle0, w.span, w.caps, w.side, w.neighbour, w.neighbour_end, w.corner),
            ledger, stored)
        for status_set, contact_set, last, is_wall in ((compiled_steps.OVERLAP_PAIRS, pairs, pair_last, False),
                                                       (compiled_steps.OVERLAP_WALLS, walls, wall_last, True)):
            if status == status_set:
                rows, overlap, n_x, n_y = last[:4]
                self._overlap_error(contact_set, ContactGeometry(rows, overlap, n_x, n_y,
                                                                 wall=last[8] if is_wall else None), is_wall)
        if done == 0:
            return 0, status
        pairs.history.values, walls.history.values = pair_history, wall_history
        for contact_set, last, is_wall in ((pairs, pair_last, False), (walls, wall_last, True)):
            rows, overlap, n_x, n_y, normal_force, shear_force, point_x, point_y = last[:8]
            contact_set.active_keys = contact_set.keys[rows]
            contact_set.last = {"overlap": overlap, "normal_force": normal_force, "shear_force": shear_force,
                                "normal_x": n_x, "normal_y": n_y, "point_x": point_x, "point_y": point_y}
            if is_wall:
                contact_set.last["wall"] = last[8]
        for _ in range(done):  # the same floating-point sum as one step at a time
            self.time += self.dt
        self.step_count += done
        self.integrator.steps += done
        self.integrator.force_evaluations += done
        self._increment_dt = self.dt
        if self.track_energy:
            e.dissipated_normal, e.dissipated_friction, e.dissipated_damping = (float(v) for v in ledger)
            pairs.stored, walls.stored = (float(stored[0]), float(stored[1])), (float(stored[2]), float(stored[3]))
            self._potential = float(potential)
            self._set_state_energy(velocity_before, omega_before)
        return done, status

    def _python_step(self) -> None:
        """One time step, stage by stage in Python (the reference text of the loop)."""
        velocity_before = self.bodies.velocity.copy() if self.track_energy else None
        omega_before = self.bodies.angular_velocity.copy() if self.track_energy else None
        self.integrator.step(self.bodies, self._compute_forces, self.dt)
        self.time += self.dt
        self.step_count += 1
        self._check_finite()
        if self.track_energy:
            self._update_energy(velocity_before, omega_before)
        for recorder in self.recorders:
            if self.step_count % recorder.every == 0:
                recorder(self)

    def run(
        self,
        duration: float | None = None,
        *,
        steps: int | None = None,
        until: Callable[[Simulation], bool] | None = None,
        check_every: int = 100,
        progress: bool = False,
        max_duration: float | None = None,
    ) -> Simulation:
        """Run for ``duration`` [s] or ``steps`` steps, or until ``until(sim)`` is True.

        ``until`` is evaluated every ``check_every`` steps; with ``until`` alone, give
        ``max_duration`` [s] as a guard (a TimeoutError-free stop: the run just ends there).
        ``progress=True`` prints a bar with simulated time and ETA to stderr.
        """
        if duration is None and steps is None and until is None:
            raise ValueError("run needs duration [s], steps, or until=callable")
        target_steps = None
        if duration is not None:
            target_steps = round(require_positive("duration", duration, "s") / self.dt)
        if steps is not None:
            target_steps = int(steps) if target_steps is None else min(target_steps, int(steps))
        if max_duration is not None:
            guard = round(require_positive("max_duration", max_duration, "s") / self.dt)
            target_steps = guard if target_steps is None else min(target_steps, guard)
        start_step, start_wall = self.step_count, wallclock.perf_counter()
        bar = ProgressBar(self, target_steps) if progress else None
        done = 0
        while target_steps is None or done < target_steps:
            chunk = check_every - done % check_every  # up to the next check
            if target_steps is not None:
                chunk = min(chunk, target_steps - done)
            self._advance(chunk)
            done += chunk
            if done % check_every == 0:
                if bar is not None:
                    bar.update(done, wallclock.perf_counter() - start_wall)
                if until is not None and until(self):
                    break
        if bar is not None:
            bar.finish(self.step_count - start_step, wallclock.perf_counter() - start_wall)
        return self

    def kinetic_energy(self) -> float:
        """Kinetic energy [J] of the stored velocities (translation + rotation)."""
        b = self.bodies
        return float(0.5 * np.sum(b.mass[:, None] * b.velocity**2 * (~b.fixed)[:, None])
                     + 0.5 * np.sum(b.inertia * b.angular_velocity**2 * ~b.fixed))

    def remove_walls(self, indices: Sequence[int]) -> None:
        """Delete walls (e.g. the box around a settled mass); their contacts vanish, the contacts
        with the other walls go on with their history."""
        drop = {int(i) for i in indices}
        for i in drop:
            if not 0 <= i < len(self.walls):
                raise IndexError(f"wall index {i} out of range: the simulation has {len(self.walls)} walls")
        kept = [k for k in range(len(self.walls)) if k not in drop]
        new_index = np.full(len(self.walls), -1, dtype=np.int64)
        new_index[kept] = np.arange(len(kept))
        tan_friction = self._wall_arrays.tan_friction[kept]  # keeps a set_friction override
        self.walls = [self.walls[k] for k in kept]
        self._wall_arrays = WallArrays.from_walls(self.walls, smallest_linked_arc=float(self.discs.radius.max()))
        self._wall_arrays.tan_friction = tan_friction
        self._carry_wall_contacts(new_index)
        self._rebuild(self._disc_positions())
        self._restart_integrator()

    def _carry_wall_contacts(self, new_index: np.ndarray) -> None:
        """Re-key the wall contacts in force for the new wall arrays (``new_index``: old wall row ->
        new row, -1 if deleted); the next rebuild moves their history to the new rows.  The
        energy still stored in the deleted walls' contacts is lost with them (booked as dissipated)."""
        contacts = self._wall_contacts
        new_keys = np.full(len(contacts.keys), -1, dtype=np.int64)  # -1: matches no new candidate
        if len(contacts.active_keys):
            wall = new_index[contacts.last["wall"]]
            stays = wall >= 0
            rows = np.searchsorted(contacts.keys, contacts.active_keys[stays])  # the keys are ascending
            new_keys[rows] = (contacts.first[rows].astype(np.int64) * self._wall_arrays.n_surfaces
                              + self._wall_arrays.surface[wall[stays]])
            contacts.active_keys = new_keys[rows]
            contacts.last = {k: v[stays] for k, v in contacts.last.items()}
            contacts.last["wall"] = wall[stays]
        if self.track_energy:
            data = contacts.history.data
            lost = new_keys < 0
            lost_normal, lost_shear = float(np.sum(data["stored_normal"][lost])), float(np.sum(data["stored_shear"][lost]))
            self.energy.dissipated_normal += lost_normal
            self.energy.dissipated_friction += lost_shear
            contacts.stored = (contacts.stored[0] - lost_normal, contacts.stored[1] - lost_shear)
        contacts.history.keys = new_keys
        contacts.keys = new_keys

    def _restart_integrator(self) -> None:
        """After a change of the system between steps: the integrator forgets what it carried over,
        and if it evaluates the forces again at the current positions, that evaluation sees no
        displacement (no shear or bond increment)."""
        self.integrator.reset()
        if self.integrator.reevaluates_after_reset:
            self._increment_dt = 0.0

    def scale_bodies(self, factor: float) -> None:
        """Scale every body about its centre of mass by ``factor`` > 0 (REDF's radius expansion).

        Disc radii and offsets are multiplied by ``factor``, masses by factor^2 and moments of
        inertia by factor^4 (same density, unit thickness); positions, angles and velocities are
        kept, so contacts overlap more (factor > 1) and push the bodies apart on the next steps.
        Bond rest overlaps and widths scale with the discs.  The time step is kept; it is
        checked again against the new stability limit (a larger body only raises the limit).
        """
        factor = require_positive("factor", factor)
        b, d = self.bodies, self.discs
        d.radius *= factor
        d.offset *= factor
        b.mass *= factor**2
        b.inertia *= factor**4
        b.inverse_mass = np.where(b.fixed, 0.0, 1.0 / b.mass)
        b.inverse_inertia = np.where(b.fixed, 0.0, 1.0 / b.inertia)
        b.reach *= factor
        self.bonds.rest_overlap *= factor
        self.bonds.radius *= factor
        report = self._analyse_timestep()
        report.dt = self.dt
        timestep.check(report, self.dt, self.max_self_weight_overlap)
        self.preflight_report = report
        largest = float(self.discs.radius.max())
        arcs = self._wall_arrays.p1[self._wall_arrays.kind == 1, 0]
        if np.any((arcs >= min(largest, largest / factor)) & (arcs <= max(largest, largest / factor))):
            # an arc's radius lies between the old and the new largest disc: its links may change
            walls = WallArrays.from_walls(self.walls, smallest_linked_arc=largest)
            if not np.array_equal(walls.surface, self._wall_arrays.surface):
                walls.tan_friction = self._wall_arrays.tan_friction
                self._wall_arrays = walls
                self._carry_wall_contacts(np.arange(len(self.walls)))
        self._rebuild(self._disc_positions())
        self._restart_integrator()

    def set_friction(self, particle_deg: float | None = None, wall_deg: float | None = None) -> None:
        """Override the friction angles [deg] of every disc (phi_m) and/or every wall (delta).

        REDF lowers the friction while it packs; a run can also switch friction between its
        stages.  Angles in [0, 90).  The materials of the bodies and walls are left untouched.
        """
        if particle_deg is not None:
            angle = require_in_range("particle_deg", particle_deg, 0.0, 90.0, high_inclusive=False)
            self.discs.tan_friction[:] = math.tan(math.radians(angle))
        if wall_deg is not None:
            angle = require_in_range("wall_deg", wall_deg, 0.0, 90.0, high_inclusive=False)
            self._wall_arrays.tan_friction[:] = math.tan(math.radians(angle))
        self._rebuild(self._disc_positions())
        self._restart_integrator()

    def __repr__(self) -> str:
        return (
            f"Simulation({len(self.bodies)} bodies, {len(self.discs)} discs, {len(self.bonds)} bonds, "
            f"{len(self.walls)} walls, dt={self.dt:.3g} s, t={self.time:.4g} s)"
        )

    def _analyse_timestep(self) -> timestep.TimeStepReport:
        return timestep.analyse(
            self.bodies.mass, self.bodies.inertia, self.bodies.reach, self.bodies.fixed,
            self.discs.body, self.discs.radius, self.discs.kn, self.discs.ks,
            self._wall_arrays.kn, self._wall_arrays.ks,
            self.particle_model.stiffness_factor(), self.wall_model.stiffness_factor(),
            float(np.hypot(*self.gravity)), len(self.bonds) > 0,
            self.particle_model.rest_stiffness_fraction(), self.wall_model.rest_stiffness_fraction(),
        )

    # ------------------------------------------------------------------ geometry
    def _disc_positions(self) -> np.ndarray:
        x, y = self._disc_coordinates()
        return np.column_stack([x, y])

    def _disc_coordinates(self) -> tuple[np.ndarray, np.ndarray]:
        """x and y [m] of every disc centre (1-D arrays)."""
        x, y, _, _ = self._disc_coordinates_and_arms()
        return x, y

    def _disc_coordinates_and_arms(self):
        """(x, y, arm_x, arm_y): disc centres [m] and their arms from the body's centre (None if all zero)."""
        position = self.bodies.position
        if self._one_disc_per_body and not self._has_offsets:
            return position[:, 0], position[:, 1], None, None
        body = self.discs.body
        x, y = position[body, 0], position[body, 1]
        arm_x, arm_y = self._disc_arms()
        if arm_x is not None:
            x, y = x + arm_x, y + arm_y
        return x, y, arm_x, arm_y

    def _disc_arms(self) -> tuple[np.ndarray, np.ndarray] | tuple[None, None]:
        """Disc centres relative to their body's centre of mass, in world axes; (None, None) if all zero."""
        if not self._has_offsets:
            return None, None
        angle = self.bodies.angle[self.discs.body]
        c, s = np.cos(angle), np.sin(angle)
        off = self.discs.offset
        return c * off[:, 0] - s * off[:, 1], s * off[:, 0] + c * off[:, 1]

    def _set_bond_rest_lengths(self, positions: np.ndarray) -> None:
        a, b = self.bonds.disc_a, self.bonds.disc_b
        distance = np.hypot(*(positions[a] - positions[b]).T)
        self.bonds.rest_overlap = self.discs.radius[a] + self.discs.radius[b] - distance

    def _rebuild(self, positions: np.ndarray) -> None:
        n = len(self.discs)
        excluded = pair_keys(self.bonds.disc_a, self.bonds.disc_b, n)
        candidates = self._neighbours.build(
            positions, self.discs.radius, self.discs.body, self._disc_fixed, excluded, self._wall_arrays
        )
        d, inverse_mass = self.discs, self.bodies.inverse_mass
        for contact_set, first, second, is_wall in (
            (self._pairs, candidates.disc_a, candidates.disc_b, False),
            (self._wall_contacts, candidates.wall_disc, candidates.wall, True),
        ):
            if is_wall:  # one candidate per (disc, surface): a run of (disc, wall) rows
                first, second = self._wall_runs(contact_set, first, second)
                keys = first.astype(np.int64) * self._wall_arrays.n_surfaces + second
            else:  # sorted by key: the history carry-over needs no sort, and gathers run in memory order
                keys = pair_keys(first, second, n)
                if not is_ascending(keys):  # the cell list gives them in order already
                    order = np.argsort(keys)
                    keys, first, second = keys[order], first[order], second[order]
            contact_set.history.remap(keys)
            contact_set.keys = keys
            contact_set.first, contact_set.second = first, second
            if is_wall:
                contact_set.body_first = d.body[first]
                contact_set.radius_first = d.radius[first]
                walls = self._wall_arrays
                wall = contact_set.row_wall[contact_set.run_start]  # a surface has one material
                contact_set.body_second = np.full(len(first), -1)
                contact_set.kn = series_stiffness(d.kn[first], walls.kn[wall])
                contact_set.ks = series_stiffness(d.ks[first], walls.ks[wall])
                # eq 3 with the substratum's delta in place of phi_mj: min(phi_m, delta)
                contact_set.tan_friction = np.minimum(d.tan_friction[first], walls.tan_friction[wall])
                contact_set.effective_mass = 1.0 / inverse_mass[d.body[first]]
                contact_set.radius_sum = d.radius[first]
                contact_set.smaller_radius = d.radius[first]
            elif self.kernel == "compiled":  # the same numbers in one compiled pass
                (contact_set.body_first, contact_set.body_second, contact_set.radius_first, contact_set.radius_sum,
                 contact_set.smaller_radius, contact_set.kn, contact_set.ks, contact_set.tan_friction,
                 contact_set.effective_mass) = cell_list.pair_properties(
                    first, second, d.body, d.radius, d.kn, d.ks, d.tan_friction, inverse_mass)
            else:
                contact_set.body_first = d.body[first]
                contact_set.radius_first = d.radius[first]
                contact_set.body_second = d.body[second]
                contact_set.kn = series_stiffness(d.kn[first], d.kn[second])
                contact_set.ks = series_stiffness(d.ks[first], d.ks[second])
                contact_set.tan_friction = np.minimum(d.tan_friction[first], d.tan_friction[second])  # eq 3
                contact_set.effective_mass = 1.0 / (inverse_mass[d.body[first]] + inverse_mass[d.body[second]])
                contact_set.radius_sum = d.radius[first] + d.radius[second]
                contact_set.smaller_radius = np.minimum(d.radius[first], d.radius[second])

    def _wall_runs(self, contact_set: _ContactSet, disc: np.ndarray, wall: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Group the broad phase's (disc, wall) rows into runs of one disc and one surface.

        Stores the rows (ordered by disc, surface, wall) and the runs' starts in ``contact_set``;
        returns the disc and the surface of each run.
        """
        surface = self._wall_arrays.surface
        order = np.lexsort((wall, surface[wall], disc))
        disc, wall = disc[order], wall[order]
        key = disc.astype(np.int64) * self._wall_arrays.n_surfaces + surface[wall]
        run_start = np.flatnonzero(np.r_[True, key[1:] != key[:-1]]) if len(key) else np.zeros(0, dtype=np.int64)
        contact_set.row_disc, contact_set.row_wall, contact_set.run_start = disc, wall, run_start
        return disc[run_start], surface[wall[run_start]]

    def _geometry(self, contact_set: _ContactSet, x: np.ndarray, y: np.ndarray, is_wall: bool,
                  signed_overlap: bool = False) -> ContactGeometry:
        if is_wall:
            return narrow_phase.disc_walls(x, y, contact_set.row_disc, contact_set.row_wall, contact_set.run_start,
                                           contact_set.radius_sum, self._wall_arrays, signed_overlap)
        return narrow_phase.disc_pairs(x, y, contact_set.first, contact_set.second, contact_set.radius_sum,
                                       signed_overlap)

    def _check_initial_overlaps(self, tolerance: float) -> None:
        x, y = self._disc_coordinates()
        for contact_set, is_wall in ((self._pairs, False), (self._wall_contacts, True)):
            g = self._geometry(contact_set, x, y, is_wall)
            ratio = g.overlap / contact_set.smaller_radius[g.rows]
            if np.any(ratio > tolerance):
                k = int(np.argmax(ratio))
                row = g.rows[k]
                body_a = int(contact_set.body_first[row])
                other = f"wall {int(g.wall[k])}" if is_wall else f"body {int(contact_set.body_second[row])}"
                raise ValueError(
                    f"bodies start overlapping: body {body_a} and {other} overlap by {g.overlap[k]:.4g} m = "
                    f"{ratio[k]:.3g} of the smaller radius (allowed: initial_overlap_tolerance = {tolerance:g}); "
                    f"{int(np.sum(ratio > tolerance))} such pair(s)"
                )

    # ------------------------------------------------------------------ forces
    def _choose_kernel(self, kernel: str) -> str:
        if kernel not in ("auto", "numpy", "compiled"):
            raise ValueError(f"kernel = {kernel!r} is not one of 'auto', 'numpy', 'compiled'")
        if kernel == "numpy":
            return "numpy"
        codes = {}
        for name, model in (("particle_model", self.particle_model), ("wall_model", self.wall_model)):
            codes[name] = _compiled.law_codes(model.normal, model.tangential)
            if codes[name] is None and kernel == "compiled":
                stale = stale_twin_reason(model.normal) or stale_twin_reason(model.tangential)
                why = stale if stale else "scalar_twin() returns None"
                raise ValueError(
                    f"kernel='compiled': {name} = {model!r} has a law without a compiled twin "
                    f"({why}); use kernel='numpy' or 'auto'")
        if any(c is None for c in codes.values()):
            return "numpy"
        self._law_codes = codes
        return "compiled"

    def _compute_forces(self, state: BodyArrays) -> tuple[np.ndarray, np.ndarray]:
        x, y, arm_x, arm_y = self._disc_coordinates_and_arms()
        if self._neighbours.needs_rebuild(x, y):
            self._rebuild(np.column_stack([x, y]))
        n = len(state)
        if self.kernel == "compiled":
            force = np.zeros((n, 2))
            moment = np.zeros(n)
            self._compiled_contact_forces(self._pairs, x, y, arm_x, arm_y, False, force, moment)
            self._compiled_contact_forces(self._wall_contacts, x, y, arm_x, arm_y, True, force, moment)
            if len(self.bonds):
                bodies, f_x, f_y, m = self._bond_forces(x, y, arm_x, arm_y)
                force[:, 0] += np.bincount(bodies, weights=f_x, minlength=n)
                force[:, 1] += np.bincount(bodies, weights=f_y, minlength=n)
                moment += np.bincount(bodies, weights=m, minlength=n)
        else:
            pieces = [
                self._contact_forces(self._pairs, x, y, arm_x, arm_y, is_wall=False),
                self._contact_forces(self._wall_contacts, x, y, arm_x, arm_y, is_wall=True),
            ]
            if len(self.bonds):
                pieces.append(self._bond_forces(x, y, arm_x, arm_y))
            bodies = np.concatenate([p[0] for p in pieces])
            force = np.empty((n, 2))
            force[:, 0] = np.bincount(bodies, weights=np.concatenate([p[1] for p in pieces]), minlength=n)
            force[:, 1] = np.bincount(bodies, weights=np.concatenate([p[2] for p in pieces]), minlength=n)
            moment = np.bincount(bodies, weights=np.concatenate([p[3] for p in pieces]), minlength=n).astype(float)
        force += state.mass[:, None] * self._gravity_on_mobile
        if self.track_energy:
            mobile = ~state.fixed
            self._potential = -float(np.sum(state.mass[mobile] * (state.position[mobile] @ self.gravity)))
        damped_force, damped_moment = self.damping.apply(force, moment, state.velocity, state.angular_velocity)
        if self.track_energy:
            self._damping_force = damped_force - force
            self._damping_moment = damped_moment - moment
        self._increment_dt = self.dt
        return damped_force, damped_moment

    def _contact_kinematics(self, body_a: np.ndarray, reach_a: np.ndarray,
                            body_b: np.ndarray | None, reach_b: np.ndarray | None, normal_x: np.ndarray,
                            normal_y: np.ndarray, disc_a: np.ndarray, disc_b: np.ndarray | None,
                            arm_x: np.ndarray | None, arm_y: np.ndarray | None):
        """Arms (centre of mass -> contact point) of both bodies and the relative velocity there.

        The contact point lies on the normal, ``reach_a`` from disc a's centre (and ``reach_b``
        from disc b's), mid-way through the overlap.  Returns
        (a_x, a_y, b_x, b_y, v_x, v_y) with v = (v_a + omega_a x arm_a) - (v_b + omega_b x arm_b).
        """
        velocity, omega = self.bodies.velocity, self.bodies.angular_velocity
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

    def _contact_forces(self, contact_set: _ContactSet, x: np.ndarray, y: np.ndarray,
                        arm_x: np.ndarray | None, arm_y: np.ndarray | None, is_wall: bool):
        """Forces of one contact set; returns (body rows, f_x, f_y, moment) contributions."""
        g = self._geometry(contact_set, x, y, is_wall, signed_overlap=self.track_energy)
        rows, overlap, n_x, n_y = g.rows, g.overlap, g.normal_x, g.normal_y
        history = contact_set.history
        previous = history.gather(rows)
        first = contact_set.first[rows]
        body_a = contact_set.body_first[rows]
        radius_a = contact_set.radius_first[rows]
        if is_wall:
            body_b = second = reach_b = None
        else:
            body_b = contact_set.body_second[rows]
            second = contact_set.second[rows]
            reach_b = contact_set.radius_sum[rows] - radius_a - 0.5 * overlap
        a_x, a_y, b_x, b_y, v_x, v_y = self._contact_kinematics(
            body_a, radius_a - 0.5 * overlap, body_b, reach_b, n_x, n_y, first, second, arm_x, arm_y)
        batch = ContactBatch(
            overlap=overlap,
            overlap_increment=overlap - np.maximum(previous["overlap"], 0.0),
            normal_rate=-(v_x * n_x + v_y * n_y),
            shear_increment=(n_x * v_y - n_y * v_x) * self._increment_dt,  # v . t with t = (-n_y, n_x)
            kn=contact_set.kn[rows],
            ks=contact_set.ks[rows],
            tan_friction=contact_set.tan_friction[rows],
            effective_mass=contact_set.effective_mass[rows],
            dt=self.dt,
        )
        normal_force, shear_force, new_history = contact_set.model.forces(batch, previous)
        if np.any(overlap > self.max_overlap_fraction * contact_set.smaller_radius[rows]):
            self._overlap_error(contact_set, g, is_wall)
        new_history["overlap"] = overlap
        if self.track_energy:
            new_history["applied_normal_force"] = normal_force
            new_history["applied_shear_force"] = shear_force
            stored_n, stored_s = contact_set.model.stored_energy(batch, normal_force, shear_force, new_history)
            new_history["stored_normal"], new_history["stored_shear"] = stored_n, stored_s
            self._book_contact_energy(contact_set, g, batch, normal_force, shear_force, previous, stored_n, stored_s)
        history.scatter(rows, new_history)
        if g.signed_overlap is not None:
            # keep the gap (< 0) of every candidate: the ledger's work in the step a contact
            # closes then uses the true displacement
            history.set("overlap", g.signed_overlap)
        contact_set.active_keys = contact_set.keys[rows]
        contact_set.last = {"overlap": overlap, "normal_force": normal_force, "shear_force": shear_force,
                            "normal_x": n_x, "normal_y": n_y,
                            "point_x": x[first] + a_x - (arm_x[first] if arm_x is not None else 0.0),
                            "point_y": y[first] + a_y - (arm_y[first] if arm_y is not None else 0.0)}
        if is_wall:
            contact_set.last["wall"] = g.wall

        f_x = normal_force * n_x - shear_force * n_y
        f_y = normal_force * n_y + shear_force * n_x
        moment_a = a_x * f_y - a_y * f_x
        if is_wall:
            return body_a, f_x, f_y, moment_a
        moment_b = b_y * f_x - b_x * f_y
        return (np.concatenate([body_a, body_b]), np.concatenate([f_x, -f_x]),
                np.concatenate([f_y, -f_y]), np.concatenate([moment_a, moment_b]))

    def _compiled_contact_forces(self, contact_set: _ContactSet, x: np.ndarray, y: np.ndarray,
                                 arm_x: np.ndarray | None, arm_y: np.ndarray | None, is_wall: bool,
                                 force: np.ndarray, moment: np.ndarray) -> None:
        """:meth:`_contact_forces` through the compiled loop; adds to ``force`` and ``moment`` in place."""
        track = self.track_energy
        if is_wall:
            w = self._wall_arrays
            rows, overlap, n_x, n_y, wall, signed = _compiled.disc_walls(
                x, y, contact_set.row_disc, contact_set.row_wall, contact_set.run_start, contact_set.radius_sum,
                w.kind, w.p0, w.p1, w.angle0, w.span, w.caps, w.side, w.neighbour, w.neighbour_end, w.corner, track)
        else:
            wall = None
            rows, overlap, n_x, n_y, signed = _compiled.disc_pairs(
                x, y, contact_set.first, contact_set.second, contact_set.radius_sum, track)
        history = contact_set.history
        model = contact_set.model
        normal_code, (p0, p1), tangential_code, q0 = self._law_codes["wall_model" if is_wall else "particle_model"]
        (new, normal_force, shear_force, point_x, point_y, work_n, work_s, stored_n, stored_s,
         worst) = _compiled.contact_forces(
            is_wall, rows, overlap, n_x, n_y, signed,
            contact_set.first, contact_set.second, contact_set.body_first, contact_set.body_second,
            contact_set.radius_first, contact_set.radius_sum, contact_set.smaller_radius,
            contact_set.kn, contact_set.ks, contact_set.tan_friction, contact_set.effective_mass,
            x, y, _EMPTY if arm_x is None else arm_x, _EMPTY if arm_y is None else arm_y,
            self.bodies.velocity, self.bodies.angular_velocity,
            history.values, len(model.normal.history_fields), len(model.tangential.history_fields), track,
            normal_code, p0, p1, tangential_code, q0, model.slip_limit_force == "elastic",
            self.dt, self._increment_dt, self.max_overlap_fraction, force, moment)
        if worst >= 0:
            self._overlap_error(contact_set, ContactGeometry(rows, overlap, n_x, n_y, wall=wall if is_wall else None),
                                is_wall)
        history.values = new
        if track:
            stored_n_old, stored_s_old = contact_set.stored
            self.energy.dissipated_normal += work_n - (stored_n - stored_n_old)
            self.energy.dissipated_friction += work_s - (stored_s - stored_s_old)
            contact_set.stored = (stored_n, stored_s)
        contact_set.active_keys = contact_set.keys[rows]
        contact_set.last = {"overlap": overlap, "normal_force": normal_force, "shear_force": shear_force,
                            "normal_x": n_x, "normal_y": n_y, "point_x": point_x, "point_y": point_y}
        if is_wall:
            contact_set.last["wall"] = wall

    def _overlap_error(self, contact_set: _ContactSet, g: ContactGeometry, is_wall: bool) -> None:
        ratio = g.overlap / contact_set.smaller_radius[g.rows]
        k = int(np.argmax(ratio))
        row = g.rows[k]
        body = int(contact_set.body_first[row])
        other = f"wall {int(g.wall[k])}" if is_wall else f"body {int(contact_set.body_second[row])}"
        raise SimulationError(
            f"overlap of {g.overlap[k]:.4g} m = {ratio[k]:.3g} of the radius between body {body} and {other} "
            f"exceeds max_overlap_fraction = {self.max_overlap_fraction:g}: contacts too soft for these speeds, "
            "or dt too large",
            step=self.step_count, time=self.time, body=body,
        )

    def _book_contact_energy(self, contact_set: _ContactSet, g: ContactGeometry, batch: ContactBatch,
                             normal_force: np.ndarray, shear_force: np.ndarray, previous: dict[str, np.ndarray],
                             stored_n: np.ndarray, stored_s: np.ndarray) -> None:
        """Dissipation of this step = work done on the contacts - change of their stored energy."""
        data = contact_set.history.data
        # normal work over every candidate that was or is in contact (opened contacts included)
        old_force = data["applied_normal_force"]
        new_force = np.zeros(len(old_force))
        new_force[g.rows] = normal_force
        was_or_is = np.flatnonzero((old_force != 0.0) | (new_force != 0.0))
        work_n = 0.5 * np.sum((old_force[was_or_is] + new_force[was_or_is])
                              * (g.signed_overlap[was_or_is] - data["overlap"][was_or_is]))
        work_s = -0.5 * np.sum((previous["applied_shear_force"] + shear_force) * batch.shear_increment)
        stored_n_old, stored_s_old = contact_set.stored
        stored_n_new, stored_s_new = float(np.sum(stored_n)), float(np.sum(stored_s))
        self.energy.dissipated_normal += work_n - (stored_n_new - stored_n_old)
        self.energy.dissipated_friction += work_s - (stored_s_new - stored_s_old)
        contact_set.stored = (stored_n_new, stored_s_new)

    def _bond_forces(self, x: np.ndarray, y: np.ndarray, arm_x: np.ndarray | None, arm_y: np.ndarray | None):
        """Forces and moments of the intact bonds; breaks those past their strength."""
        bonds = self.bonds
        a, b = bonds.disc_a, bonds.disc_b
        d_x, d_y = x[a] - x[b], y[a] - y[b]
        distance = np.sqrt(d_x * d_x + d_y * d_y)
        n_x, n_y = d_x / distance, d_y / distance
        radius_a, radius_b = self.discs.radius[a], self.discs.radius[b]
        overlap = radius_a + radius_b - distance
        body_a, body_b = self.discs.body[a], self.discs.body[b]
        a_x, a_y, b_x, b_y, v_x, v_y = self._contact_kinematics(
            body_a, radius_a - 0.5 * overlap, body_b, radius_b - 0.5 * overlap, n_x, n_y, a, b, arm_x, arm_y)
        omega = self.bodies.angular_velocity
        batch = BondBatch(
            stretch=overlap - bonds.rest_overlap,
            shear_increment=(n_x * v_y - n_y * v_x) * self._increment_dt,
            rotation_increment=(omega[body_a] - omega[body_b]) * self._increment_dt,
            kn=bonds.kn, ks=bonds.ks, radius=bonds.radius,
        )
        normal_force, shear_force, moment = np.empty(len(bonds)), np.empty(len(bonds)), np.empty(len(bonds))
        intact = np.empty(len(bonds), dtype=bool)
        stored = np.zeros(len(bonds))
        for k, law in enumerate(self._bond_laws):  # one pass per distinct bond law (usually one)
            rows = np.flatnonzero(bonds.law == k)
            sub = BondBatch(**{f: getattr(batch, f)[rows] for f in batch.__dataclass_fields__})
            fn, fs, m, ok, history = law.bond_forces(sub, {"shear_force": bonds.shear_force[rows],
                                                           "moment": bonds.moment[rows]})
            normal_force[rows], shear_force[rows], moment[rows], intact[rows] = fn, fs, m, ok
            bonds.shear_force[rows], bonds.moment[rows] = history["shear_force"], history["moment"]
            if self.track_energy:
                stored[rows] = law.stored_energy(sub, fn, fs, m)
        if self.track_energy:
            self._book_bond_energy(batch, normal_force, shear_force, moment, stored, intact)
        f_x = normal_force * n_x - shear_force * n_y
        f_y = normal_force * n_y + shear_force * n_x
        moment_a = a_x * f_y - a_y * f_x + moment
        moment_b = b_y * f_x - b_x * f_y - moment
        result = (np.concatenate([body_a, body_b]), np.concatenate([f_x, -f_x]),
                  np.concatenate([f_y, -f_y]), np.concatenate([moment_a, moment_b]))
        if not np.all(intact):
            self.broken_bonds += int(np.sum(~intact))
            bonds.keep(intact)
            if self.track_energy:
                self._bond_state = {k: v[intact] for k, v in self._bond_state.items()}
            self._neighbours.invalidate()  # the freed pairs become ordinary contacts
        return result

    def _book_bond_energy(self, batch: BondBatch, normal_force: np.ndarray, shear_force: np.ndarray,
                          moment: np.ndarray, stored: np.ndarray, intact: np.ndarray) -> None:
        state = self._bond_state
        if state is None or len(state["normal_force"]) != len(normal_force):
            state = {"normal_force": np.zeros(len(normal_force)), "shear_force": np.zeros(len(normal_force)),
                     "moment": np.zeros(len(normal_force)), "stretch": batch.stretch.copy(), "stored": stored.copy()}
        # work done on the bonds by the bodies in this step (trapezoid rule)
        work = 0.5 * np.sum((state["normal_force"] + normal_force) * (batch.stretch - state["stretch"]))
        work -= 0.5 * np.sum((state["shear_force"] + shear_force) * batch.shear_increment)
        work -= 0.5 * np.sum((state["moment"] + moment) * batch.rotation_increment)
        self.energy.strain_bond = float(np.sum(stored[intact]))
        # the energy of bonds that broke in this step is released: booked as bond dissipation
        self.energy.dissipated_bond += work - (self.energy.strain_bond - float(np.sum(state["stored"])))
        self._bond_state = {"normal_force": normal_force, "shear_force": shear_force, "moment": moment,
                            "stretch": batch.stretch, "stored": stored}

    # ------------------------------------------------------------------ checks and energy
    def _check_finite(self) -> None:
        b = self.bodies
        total = float(np.sum(b.position)) + float(np.sum(b.velocity)) + float(np.sum(b.angular_velocity))
        if math.isfinite(total):
            return
        bad = ~(np.all(np.isfinite(b.position), axis=1) & np.all(np.isfinite(b.velocity), axis=1)
                & np.isfinite(b.angular_velocity))
        body = int(np.flatnonzero(bad)[0])
        raise SimulationError(
            f"body {body} has a non-finite position or velocity (position={b.position[body]}, "
            f"velocity={b.velocity[body]}); {int(bad.sum())} bodies affected",
            step=self.step_count, time=self.time, body=body,
        )

    def _update_energy(self, velocity_before: np.ndarray, omega_before: np.ndarray) -> None:
        velocity, omega = self._set_state_energy(velocity_before, omega_before)
        e = self.energy
        e.dissipated_damping -= self.dt * float(
            np.sum(self._damping_force * velocity) + np.sum(self._damping_moment * omega)
        )
        if e.initial_total is None:
            # the first step's ledger (time dt/2 for leapfrog) fixes the reference
            e.initial_total = e.total

    def _set_state_energy(self, velocity_before: np.ndarray, omega_before: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Kinetic, gravitational and strain energy of the last step; returns the velocities they used."""
        b = self.bodies
        if self.integrator.velocities_at_half_step:
            velocity = 0.5 * (velocity_before + b.velocity)
            omega = 0.5 * (omega_before + b.angular_velocity)
        else:
            velocity, omega = b.velocity, b.angular_velocity
        mobile = ~b.fixed
        e = self.energy
        e.kinetic_translation = float(0.5 * np.sum(b.mass[mobile, None] * velocity[mobile] ** 2))
        e.kinetic_rotation = float(0.5 * np.sum(b.inertia[mobile] * omega[mobile] ** 2))
        e.gravitational = self._potential
        e.strain_normal = self._pairs.stored[0] + self._wall_contacts.stored[0]
        e.strain_shear = self._pairs.stored[1] + self._wall_contacts.stored[1]
        return velocity, omega

