"""The Simulation: bodies + walls + contact models + integrator + damping, and the time loop.

One time step, as data flowing one way, stage by stage (:mod:`pydem_edu.stages`, docs/concepts.md):

    body state --> disc world positions --> neighbour search [Verlet list, rebuilt when needed]
      --> contact stages, one per kind of pair (disc-disc, disc-wall): narrow phase, contact
          laws from geometry + history arrays, reduction onto body forces and moments
      --> bonds --> gravity --> damping --> integrator (v, x, omega, theta)
      --> checks, energy ledger, recorders

Every stage is a vectorized NumPy expression over arrays of discs or contacts (the reference
text); with the compiled kernel the same arithmetic runs in compiled loops, many steps per call
(:mod:`pydem_edu.compiled.step_template`).  This module composes the stages and runs the loop.
"""

from __future__ import annotations

import math
import time as wallclock
import warnings
from collections.abc import Callable, Sequence

import numpy as np

from contact_laws.coulomb import Coulomb
from contact_laws.linear_elastic import LinearElastic
from contact_laws.model import ContactModel
from pydem_edu import kernels, preparation, timestep
from pydem_edu.bodies.base import Body
from pydem_edu.compiled import kernel_cache
from pydem_edu.contacts.neighbours import NeighbourList, pair_keys
from pydem_edu.damping import Damping, NoDamping
from pydem_edu.energy import DissipationWatch, EnergyLedger
from pydem_edu.errors import EnergyCreatedWarning, InputError, PreflightError, SimulationError
from pydem_edu.integrators import Integrator, Leapfrog
from pydem_edu.progress import ProgressBar
from pydem_edu.recorders import Recorder
from pydem_edu.stages import BondStage, DiscPairContacts, DiscPositions, DiscWallContacts, Gravity, compiled_loop
from pydem_edu.stages.contacts_in_force import ContactArrays, contacts_in_force
from pydem_edu.state import BodyArrays, BondArrays, DiscArrays, assemble
from pydem_edu.validation import require_count, require_in_range, require_number, require_positive, require_vector
from pydem_edu.walls import Wall, WallArrays

__all__ = ["ContactArrays", "Simulation", "preflight_report"]

#: the choices of ``Simulation(on_energy_created=...)``
ENERGY_CREATED_ACTIONS = ("warn", "raise", "ignore")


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
        (about 27 steps per impact of two equal discs, 14 per loading half; one impact's
        (V_f/V_i)^2 is then within 0.3 % of CR for the rate-independent laws; see docs/concepts.md).
    skin : Verlet skin [m], default 1.0 x the mean disc radius: with the compiled broad phase a
        rebuild is cheap enough that a wider skin (fewer rebuilds, more candidates) pays; the
        results do not depend on it (docs/performance.md, the knobs).
    track_energy : keep the energy ledger (``sim.energy``), default True (about 15 % slower).
    max_overlap_fraction : stop with SimulationError when an overlap exceeds this fraction of
        the smaller radius, in (0, 2], default 0.5 (above 1 only makes sense against one-sided
        walls, whose discs cannot pass through).
    initial_overlap_tolerance : refuse bodies that start overlapping by more than this
        fraction of the smaller radius, in [0, 1), default 0.01.
    max_self_weight_overlap : pre-flight limit on m g / K_n as a fraction of the radius, default
        0.05 (the printed Table 1 stiffness gives about 40 and is refused).
    min_steps_per_contact : pre-flight limit on the time steps per contact period (the lightest
        body's impact on the stiffest contact, along the law's stiffest branch), >= 0, default 6:
        with fewer, one impact's (V_f/V_i)^2 is off by up to 18 % at 6 steps and 82 % at 5 and the
        integration creates energy, so the set-up is refused (PreflightError); below 10 (2.4 %) it
        is warned (AccuracyWarning).  The default dt_safety gives 27 for discs (dt_safety 0.45 gives
        6, 0.27 gives 10).  0 turns the refusal off (a study of the scheme itself).
    on_energy_created : what a run does when a dissipation term of the ledger decreases by more
        than 2 % of the energy in play (energy created, :class:`~pydem_edu.energy.DissipationWatch`,
        read after every chunk of ``check_every`` steps of :meth:`run`): ``"warn"`` (default, one
        EnergyCreatedWarning per Simulation), ``"raise"`` (SimulationError) or ``"ignore"``.
        Needs ``track_energy``.
    recorders : observers called every k steps (:class:`~pydem_edu.recorders.Recorder`).
    kernel : how the contact forces are computed: ``"numpy"`` (the reference text, whole-array
        NumPy passes), ``"compiled"`` (one Numba-compiled loop over the contacts with the laws'
        one-contact twins inlined, a kernel per combination of laws, :mod:`pydem_edu.compiled`;
        same results to rounding, several times faster), or ``"auto"`` (default: compiled when every law of both models has a
        twin of its own class, :func:`contact_laws.base.own_scalar_twin`, else NumPy).  The chosen
        one is ``sim.kernel``.
    threads : Numba threads for the compiled step, default 1.  With more, the stages of the
        compiled step (positions, the particle pairs in two parts, the update, the cell search)
        run on the threads; every loop is cut into fixed pieces whatever the count
        (:mod:`pydem_edu.compiled.chunks`), so the run is the same bit for bit for any number.
        Measured on the 2-core VM (docs/performance.md, engine v4): two threads run a dense
        3600-disc collapse 1.3-1.5x faster and the dilute paper-scale avalanche 0.84x (slower), so
        the default stays 1; a sweep that already runs one process per core gains nothing.  At
        most Numba's thread count (``NUMBA_NUM_THREADS``, the number of cores by default); with
        Numba's OpenMP layer, ``OMP_NUM_THREADS`` must not be lower (warned).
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
        min_steps_per_contact: float = timestep.MIN_STEPS_PER_CONTACT,
        on_energy_created: str = "warn",
        recorders: Sequence[Recorder] = (),
        kernel: str = "auto",
        threads: int = 1,
    ) -> None:
        bodies = list(bodies)
        if not bodies:
            raise InputError("bodies must contain at least one Body")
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
        self.min_steps_per_contact = require_in_range("min_steps_per_contact", min_steps_per_contact, 0.0, np.inf)
        if on_energy_created not in ENERGY_CREATED_ACTIONS:
            raise InputError(f"on_energy_created = {on_energy_created!r}; allowed: "
                             f"{', '.join(map(repr, ENERGY_CREATED_ACTIONS))}")
        self.on_energy_created = on_energy_created
        self.recorders = list(recorders)
        self.kernel = kernels.choose_kernel(
            kernel, self.walls, {"particle_model": self.particle_model, "wall_model": self.wall_model})
        self.threads = kernels.check_threads(threads, self.kernel)

        self.bodies, self.discs, bonds, bond_laws = assemble(bodies)
        self._bond_stage = BondStage(bonds, [law or self.particle_model.bond for law in bond_laws], self.track_energy)
        self._wall_arrays = WallArrays.from_walls(self.walls, smallest_linked_arc=float(self.discs.radius.max()))
        self._positions = DiscPositions(self.bodies, self.discs)
        self._disc_fixed = self.bodies.fixed[self.discs.body]
        self.skin = (
            1.0 * float(self.discs.radius.mean()) if skin is None else require_positive("skin", skin, "m")
        )
        compiled = self.kernel == "compiled"
        self._neighbours = NeighbourList(self.skin, search="cells" if compiled else "kdtree",
                                         parallel=self.threads > 1)
        self._pairs = DiscPairContacts(self.particle_model, self.track_energy, compiled, self.max_overlap_fraction,
                                       self._clock)
        self._wall_contacts = DiscWallContacts(self.wall_model, self.track_energy, compiled,
                                               self.max_overlap_fraction, self._clock)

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
        timestep.check_accuracy(self.preflight_report, self.min_steps_per_contact, dt_safety if dt is None else None)
        self._dissipation_watch = DissipationWatch()

        self._gravity = Gravity(self.gravity, self.bodies)
        positions = self._disc_positions()
        self._bond_stage.set_rest_lengths(positions, self.discs, self.bodies)
        self._rebuild(positions)
        x, y = self._positions.coordinates(self.bodies, self.discs)
        timestep.check_initial_overlaps((self._pairs, self._wall_contacts), x, y, self._wall_arrays,
                                        initial_overlap_tolerance)

    def compiled_kernel(self) -> kernel_cache.CompiledKernel:
        """The compiled kernel of this simulation's laws (:mod:`pydem_edu.compiled.kernel_cache`):
        its module and the laws' parameters.  Looked up, not stored, so the Simulation holds only
        data (a checkpoint is data, :mod:`pydem_edu.io.object_graph`); the lookup is a dictionary's."""
        return kernel_cache.kernel_for(self.particle_model, self.wall_model, parallel=self.threads > 1)

    def _clock(self) -> tuple[int, float]:
        """(step, time [s]): what an error raised by a stage names (a method, so a Simulation pickles)."""
        return self.step_count, self.time

    # ------------------------------------------------------------------ public API
    @property
    def integrator(self) -> Integrator:
        """The time integrator; assigning another one (between stages) is checked as at construction."""
        return self._integrator

    @integrator.setter
    def integrator(self, integrator: Integrator) -> None:
        if not isinstance(integrator, Integrator):
            raise TypeError(f"integrator must be an Integrator (Leapfrog(), VelocityVerlet()), got {integrator!r}")
        previous = getattr(self, "_integrator", None)
        self._integrator = integrator
        if previous is None or not previous.velocities_at_half_step:
            integrator.start()  # the velocities are at the positions' time: a scheme that staggers them starts up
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
    def bonds(self) -> BondArrays:
        """The intact bonds of the clusters (one row per bond)."""
        return self._bond_stage.bonds

    @property
    def broken_bonds(self) -> int:
        """How many bonds have broken since the start."""
        return self._bond_stage.broken

    @property
    def contacts(self) -> ContactArrays:
        """Contacts in force at the last force evaluation (particle pairs, then wall contacts)."""
        return contacts_in_force(self._pairs, self._wall_contacts, self.discs, self._wall_arrays.n_surfaces)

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
        (:mod:`pydem_edu.stages.compiled_loop`) that end at a Verlet-list rebuild or a recorder's step;
        otherwise one Python step at a time (:meth:`_python_step`).  Both give the same trajectory.
        """
        remaining = int(steps)
        while remaining > 0:
            if (not self._compiled_loop_applies() or self.integrator.starting
                    or (self.track_energy and self.energy.initial_total is None)):
                self._python_step()
                remaining -= 1
                continue
            chunk = remaining
            for recorder in self.recorders:
                chunk = min(chunk, recorder.every - self.step_count % recorder.every)
            remaining -= compiled_loop.run_chunk(self, chunk)
            for recorder in self.recorders:
                if self.step_count % recorder.every == 0:
                    recorder(self)

    def _compiled_loop_applies(self) -> bool:
        return compiled_loop.applies(self)

    def _count_steps(self, done: int) -> None:
        """The clock and the step count after ``done`` compiled steps (time summed as one step at a time)."""
        for _ in range(done):  # the same floating-point sum as one step at a time
            self.time += self.dt
        self.step_count += done

    def _python_step(self) -> None:
        """One time step, stage by stage in Python (the reference text of the loop)."""
        velocity_before = self.bodies.velocity.copy() if self.track_energy else None
        omega_before = self.bodies.angular_velocity.copy() if self.track_energy else None
        self.integrator.step(self.bodies, self._compute_forces, self.dt)
        self.time += self.dt
        self.step_count += 1
        timestep.check_finite(self.bodies, self.step_count, self.time)
        if self.track_energy:
            velocity, omega = self._book_state_energy(velocity_before, omega_before)
            self.energy.book_damping(self.dt, self._damping_force, self._damping_moment, velocity, omega)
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

        ``duration`` and ``max_duration`` are positive finite numbers [s] (rounded to whole steps of
        dt); ``steps`` an integer >= 0 (0: nothing to do); ``check_every`` an integer >= 1.  Anything
        else is refused with an InputError naming it (a float 2.7 is not a number of steps).
        ``until`` is evaluated every ``check_every`` steps; with ``until`` alone, give
        ``max_duration`` [s] as a guard (a TimeoutError-free stop: the run just ends there).
        ``progress=True`` prints a bar with simulated time and ETA to stderr.
        """
        if duration is None and steps is None and until is None:
            raise InputError("run needs duration [s], steps, or until=callable")
        check_every = require_count("check_every", check_every, minimum=1)
        if until is not None and not callable(until):
            raise InputError(f"until = {until!r} must be a callable taking the Simulation and returning True to stop")
        target_steps = None
        if duration is not None:
            target_steps = round(require_positive("duration", require_number("duration", duration, "s"), "s") / self.dt)
        if steps is not None:
            steps = require_count("steps", steps, minimum=0)
            target_steps = steps if target_steps is None else min(target_steps, steps)
        if max_duration is not None:
            guard = round(require_positive("max_duration", require_number("max_duration", max_duration, "s"), "s") / self.dt)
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
            self._watch_energy()
            if done % check_every == 0:
                if bar is not None:
                    bar.update(done, wallclock.perf_counter() - start_wall)
                if until is not None and until(self):
                    break
        if bar is not None:
            bar.finish(self.step_count - start_step, wallclock.perf_counter() - start_wall)
        return self

    def _watch_energy(self) -> None:
        """Energy created since the start (a dissipation term that decreased, :class:`DissipationWatch`):
        warn once, raise, or ignore it, as ``on_energy_created`` says."""
        action = getattr(self, "on_energy_created", "warn")  # a Simulation unpickled from before the watch
        if not self.track_energy or action == "ignore":
            return
        watch = self.__dict__.setdefault("_dissipation_watch", DissipationWatch())
        created = watch.check(self.energy)
        if created is None or (watch.reported and action == "warn"):
            return
        steps = self.preflight_report.steps_per_contact
        figures = f"{steps:.3g} at dt = {self.dt:.4g} s; one impact is within 0.3 % at 27, 2.4 % at 10"
        if steps < timestep.ACCURATE_STEPS_PER_CONTACT:
            cause = f"Likely cause: too few steps per contact ({figures}); lower dt_safety or dt"
        else:
            cause = (f"The steps per contact are enough for one impact ({figures}): the errors of many impacts "
                     "added up (an elastic system bouncing for long), or a contact is faster than the pre-flight's "
                     "estimate (an off-centre hit on a clump, a stiffer partner); a smaller dt_safety reduces it")
        message = (
            f"energy created: {created.term} fell {created.amount:.4g} J below its largest value, "
            f"{100 * created.fraction:.3g} % of the {created.energy_in_play:.4g} J in play (kinetic + strain + "
            f"dissipated; allowed {100 * watch.tolerance:g} %).  No dissipation term decreases in exact arithmetic: "
            f"the time integration made this energy.  {cause} (docs/concepts.md, the energy ledger)"
        )
        if action == "raise":
            raise SimulationError(message, step=self.step_count, time=self.time)
        watch.reported = True
        warnings.warn(f"{message} (by step {self.step_count}, t = {self.time:.6g} s)", EnergyCreatedWarning,
                      stacklevel=3)

    def kinetic_energy(self) -> float:
        """Kinetic energy [J] of the stored velocities (translation + rotation)."""
        b = self.bodies
        return float(0.5 * np.sum(b.mass[:, None] * b.velocity**2 * (~b.fixed)[:, None])
                     + 0.5 * np.sum(b.inertia * b.angular_velocity**2 * ~b.fixed))

    def remove_walls(self, indices: Sequence[int]) -> None:
        """Delete walls (e.g. the box around a settled mass); their contacts vanish, the contacts
        with the other walls go on with their history (:func:`pydem_edu.preparation.remove_walls`)."""
        preparation.remove_walls(self, indices)

    def _carry_wall_contacts(self, new_index: np.ndarray) -> None:
        self._wall_contacts.rekey_for_new_walls(new_index, self._wall_arrays, self.energy)

    def _restart_integrator(self) -> None:
        """After a change of the system between steps: the integrator forgets what it carried over,
        and if it evaluates the forces again at the current positions, that evaluation sees no
        displacement (no shear or bond increment)."""
        self.integrator.reset()
        if self.integrator.reevaluates_after_reset:
            self._increment_dt = 0.0

    def scale_bodies(self, factor: float, scale_time_step: bool = False) -> None:
        """Scale every body about its centre of mass by ``factor`` > 0 (REDF's radius expansion):
        radii and offsets x factor, masses x factor^2, inertias x factor^4, the time step kept (or,
        with ``scale_time_step``, scaled with the stability limit: dt/dt_crit kept) and checked again
        as at construction, stability, self-weight and (shrinking) the steps per contact, before
        anything changes (:func:`pydem_edu.preparation.scale_bodies`)."""
        preparation.scale_bodies(self, factor, scale_time_step)

    def set_friction(self, particle_deg: float | None = None, wall_deg: float | None = None) -> None:
        """Override the friction angles [deg], in [0, 90), of every disc (phi_m) and/or every wall
        (delta); the materials are left untouched (:func:`pydem_edu.preparation.set_friction`)."""
        preparation.set_friction(self, particle_deg, wall_deg)

    def __repr__(self) -> str:
        return (
            f"Simulation({len(self.bodies)} bodies, {len(self.discs)} discs, {len(self.bonds)} bonds, "
            f"{len(self.walls)} walls, dt={self.dt:.3g} s, t={self.time:.4g} s)"
        )

    def _analyse_timestep(self, bodies: BodyArrays | None = None, discs: DiscArrays | None = None) -> timestep.TimeStepReport:
        """The pre-flight analysis of this simulation, or of it with other ``bodies`` and ``discs``
        (a change checked before it is made: :func:`pydem_edu.preparation.scale_bodies`)."""
        return _analyse(self.bodies if bodies is None else bodies, self.discs if discs is None else discs,
                        self._wall_arrays, self.particle_model, self.wall_model, self.gravity, len(self.bonds) > 0)

    # ------------------------------------------------------------------ geometry
    def _disc_positions(self) -> np.ndarray:
        return self._positions.positions(self.bodies, self.discs)

    def _rebuild(self, positions: np.ndarray) -> None:
        """The neighbour search: new candidates for both contact stages (their history carried over)."""
        excluded = pair_keys(self.bonds.disc_a, self.bonds.disc_b, len(self.discs))
        candidates = self._neighbours.build(
            positions, self.discs.radius, self.discs.body, self._disc_fixed, excluded, self._wall_arrays
        )
        inverse_mass = self.bodies.inverse_mass
        self._pairs.set_candidates(candidates.disc_a, candidates.disc_b, self.discs, inverse_mass)
        self._wall_contacts.set_candidates(candidates.wall_disc, candidates.wall, self.discs, inverse_mass,
                                           self._wall_arrays)

    def largest_overlap_fraction(self, walls: bool = True) -> float:
        """The largest overlap now, as a fraction of the smaller radius of the pair (0 with no contact):
        between particles, and with the walls unless ``walls`` is False."""
        x, y = self._positions.coordinates(self.bodies, self.discs)
        stages = (self._pairs, self._wall_contacts) if walls else (self._pairs,)
        return timestep.largest_overlap_fraction(stages, x, y, self._wall_arrays)

    # ------------------------------------------------------------------ forces
    def _compute_forces(self, state: BodyArrays) -> tuple[np.ndarray, np.ndarray]:
        """The force stages at the current positions: contacts, bonds, gravity, damping."""
        x, y, arm_x, arm_y = self._positions.coordinates_and_arms(state, self.discs)
        if self._neighbours.needs_rebuild(x, y):
            self._rebuild(np.column_stack([x, y]))
        n = len(state)
        walls, dt, increment = self._wall_arrays, self.dt, self._increment_dt
        if self.kernel == "compiled":
            x, y = np.ascontiguousarray(x), np.ascontiguousarray(y)  # one compiled signature (C arrays)
            force = np.zeros((n, 2))
            moment = np.zeros(n)
            kernel = self.compiled_kernel()
            kernels.use_threads(self.threads)
            self._pairs.add_compiled_forces(x, y, arm_x, arm_y, state, walls, dt, increment, kernel.module,
                                            kernel.pair, self.energy, force, moment)
            self._wall_contacts.add_compiled_forces(x, y, arm_x, arm_y, state, walls, dt, increment, kernel.module,
                                                    kernel.wall, self.energy, force, moment)
            if len(self.bonds):
                (bodies, f_x, f_y, m), broke = self._bond_stage.forces(x, y, arm_x, arm_y, state, self.discs,
                                                                       increment, self.energy)
                force[:, 0] += np.bincount(bodies, weights=f_x, minlength=n)
                force[:, 1] += np.bincount(bodies, weights=f_y, minlength=n)
                moment += np.bincount(bodies, weights=m, minlength=n)
                if broke:
                    self._neighbours.invalidate()  # the freed pairs become ordinary contacts
        else:
            pieces = [stage.forces(x, y, arm_x, arm_y, state, walls, dt, increment, self.energy)
                      for stage in (self._pairs, self._wall_contacts)]
            if len(self.bonds):
                piece, broke = self._bond_stage.forces(x, y, arm_x, arm_y, state, self.discs, increment, self.energy)
                pieces.append(piece)
                if broke:
                    self._neighbours.invalidate()  # the freed pairs become ordinary contacts
            bodies = np.concatenate([p[0] for p in pieces])
            force = np.empty((n, 2))
            force[:, 0] = np.bincount(bodies, weights=np.concatenate([p[1] for p in pieces]), minlength=n)
            force[:, 1] = np.bincount(bodies, weights=np.concatenate([p[2] for p in pieces]), minlength=n)
            moment = np.bincount(bodies, weights=np.concatenate([p[3] for p in pieces]), minlength=n).astype(float)
        self._gravity.add_forces(force, state)
        if self.track_energy:
            self._potential = self._gravity.potential(state)
        damped_force, damped_moment = self.damping.apply(force, moment, state.velocity, state.angular_velocity)
        if self.track_energy:
            self._damping_force = damped_force - force
            self._damping_moment = damped_moment - moment
        self._increment_dt = self.dt
        return damped_force, damped_moment

    # ------------------------------------------------------------------ energy
    def _book_state_energy(self, velocity_before: np.ndarray, omega_before: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Kinetic, gravitational and strain energy of the last step; returns the velocities they used."""
        return self.energy.book_step(self.bodies, velocity_before, omega_before, self.integrator.velocities_at_half_step,
                                     self._potential, self._pairs.stored[0] + self._wall_contacts.stored[0],
                                     self._pairs.stored[1] + self._wall_contacts.stored[1])


def _analyse(bodies: BodyArrays, discs: DiscArrays, walls: WallArrays, particle_model: ContactModel,
             wall_model: ContactModel, gravity: np.ndarray, has_bonds: bool) -> timestep.TimeStepReport:
    """:func:`timestep.analyse` of assembled bodies, discs and walls under the two contact models."""
    return timestep.analyse(
        bodies.mass, bodies.inertia, bodies.reach, bodies.fixed, discs.body, discs.radius, discs.kn, discs.ks,
        walls.kn, walls.ks, particle_model.stiffness_factor(), wall_model.stiffness_factor(),
        float(np.hypot(*gravity)), has_bonds, particle_model.rest_stiffness_fraction(),
        wall_model.rest_stiffness_fraction(),
    )


def preflight_report(
    bodies: Sequence[Body],
    walls: Sequence[Wall] = (),
    particle_model: ContactModel | None = None,
    wall_model: ContactModel | None = None,
    gravity: Sequence[float] = (0.0, -9.81),
) -> timestep.TimeStepReport:
    """The pre-flight analysis ``Simulation(bodies, walls, particle_model, wall_model, gravity=gravity)``
    would make (stability limit, contact period and duration, self-weight overlap; no dt), computed the
    same way without building the simulation: nothing is searched for contacts or checked for overlaps.

    A scenario calls it on two particles of its shape before anything is packed, to refuse a
    ``dt_safety`` the simulation built after the packing would refuse
    (:func:`pydem_edu.timestep.require_dt_safety`: the steps per contact do not depend on the size).
    """
    arrays, discs, bonds, _ = assemble(list(bodies))
    particle_model = particle_model or ContactModel(LinearElastic(), Coulomb())
    wall_model = wall_model or particle_model
    wall_arrays = WallArrays.from_walls(list(walls), smallest_linked_arc=float(discs.radius.max()))
    return _analyse(arrays, discs, wall_arrays, particle_model, wall_model, require_vector("gravity", gravity),
                    len(bonds) > 0)
