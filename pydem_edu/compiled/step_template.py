"""The compiled engine's time loop, written once for every contact law: the text of each kernel.

This file is a template.  It is plain Python that Numba compiles, written against four law
functions it does not define, ``pair_normal_law``, ``pair_tangential_law`` (the particle
model's laws) and ``wall_normal_law``, ``wall_tangential_law`` (the wall model's).  For each
combination of laws a simulation uses, :mod:`pydem_edu.compiled.kernel_cache` writes a module
made of a few generated lines that define those four (each a call of the law's one-contact
function, :meth:`~contact_laws.base.NormalLaw.scalar_twin`, inlined) followed by the text of this
file below the line ``# --- kernel body ---``, and imports it.  A law written in a user's own file
is compiled into the same loop as the built-ins, in the way HOOMD-blue's pair evaluators are
template arguments of one loop and OpenMM compiles a custom force into its kernels.  Above the
marker are the stand-ins that let a reader (and the linter) read this file as a module; they are
not part of any kernel.

What the body holds, stage for stage (docs/concepts.md):

* :func:`contact_forces`: the narrow phase's contacts of one set through the laws, the energy
  ledger and the reduction onto the bodies in one loop, the compiled twin of
  ``ContactStage.forces``;
* :func:`disc_coordinates`, :func:`pair_forces`, :func:`update_bodies`: the stages of a step
  (positions and the Verlet-list check; the particle pairs in their fixed parts; gravity, damping
  and the leapfrog update);
* :func:`leapfrog_steps`: many time steps in one call.

**Serial and parallel kernels are one text.**  Every stage loops over fixed pieces of its range
(:mod:`pydem_edu.compiled.chunks`: the bounds depend on the range, not on the thread count) and
takes its sums piece by piece, then over the pieces in order.  The generated module sets
``PARALLEL``: in a parallel kernel (``Simulation(threads > 1)``) the stages are compiled with
``parallel=True`` and the pieces run on Numba's threads; in a serial one they run one after the
other.  The same additions in the same order, so the thread count changes no bit of a run
(``tests/test_compiled_kernel.py``).  The wall contacts, a few hundred, stay one serial loop.

The Simulation's time step in Python (``Simulation.step``) calls, in order, the stages of
docs/concepts.md: disc positions from the bodies, the Verlet-list check, the narrow phase and
the contact laws of each contact set (:func:`contact_forces`), gravity, damping,
the integrator, the checks and the energy ledger.  Each stage is a handful of NumPy calls, and
at a few thousand discs the calls themselves (not the arithmetic) cost as much as the compiled
contact loop.  :func:`leapfrog_steps` runs the same stages, with the same arithmetic, for up to
``max_steps`` steps without returning to Python, and stops early, *before* the step that needs
Python:

* ``REBUILD``: a disc has moved more than skin/2 since the Verlet list was built (Python
  rebuilds the candidates, then calls again);
* ``OVERLAP_PAIRS`` / ``OVERLAP_WALLS``: a contact's overlap passed ``max_overlap_fraction`` of
  the smaller radius (Python raises the SimulationError with the contact's numbers);
* ``NOT_FINITE``: a position or velocity is no longer finite after a step (Python raises).

It covers the common configuration: the compiled contact kernel, the :class:`Leapfrog`
integrator (eq: v^{n+1/2} = v^{n-1/2} + F^n/m dt, x^{n+1} = x^n + v^{n+1/2} dt, the same for
(omega, theta)), no damping or Cundall's local damping (eq 7, F_k - chi |F_k| sign(V_k)), no
bonds.  Other configurations take the Python step.  Trajectories agree with the Python step to
rounding (``tests/test_compiled_steps.py``): the only differences are the order of the sums in
the energy ledger (NumPy sums pairwise) and ``math.cos``/``math.sin`` for the arms of clumps.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from pydem_edu.compiled.chunks import CHUNKS, PAIR_PARTS, chunk_range, ordered_sum
from pydem_edu.compiled.geometry import disc_pairs_range, disc_walls


# Stand-ins for the four law functions a kernel module defines (kernel_cache.law_function_source):
# each reads the law's history fields of candidate ``row`` from ``history``, calls the law's
# one-contact function, writes the new history values back and returns (force [N], stored energy [J]).
def pair_normal_law(parameters, history, row, overlap, overlap_increment, normal_rate, kn, effective_mass, dt):
    raise NotImplementedError("a stand-in: the kernel module defines it")


def pair_tangential_law(parameters, history, row, first_field, shear_increment, ks, tan_friction, normal_force):
    raise NotImplementedError("a stand-in: the kernel module defines it")


wall_normal_law = pair_normal_law
wall_tangential_law = pair_tangential_law
#: whether the kernel runs the particle pairs' contact loop on Numba's threads (generated too)
PARALLEL = False

# --- kernel body ---


@njit(cache=True)
def contact_forces(is_wall, rows, overlap, normal_x, normal_y, signed_overlap,
                   first, second, body_first, body_second, radius_first, radius_sum, smaller_radius,
                   kn, ks, tan_friction, effective_mass,
                   x, y, arm_x, arm_y, velocity, omega,
                   history, previous_rows, normal_fields, tangential_fields, track_energy,
                   normal_parameters, tangential_parameters, slip_from_elastic,
                   dt, increment_dt, max_overlap_fraction, force, moment, first_row, end_row):
    """Forces of one contact set, added to ``force`` (n_bodies, 2) and ``moment`` (n_bodies,) in place.

    Same arithmetic as ``ContactStage.forces`` (see there for the equations).  Returns
    (history, F_n, F_s, contact point x, contact point y, normal work, shear work, stored
    normal energy, stored shear energy, index of the worst overlap past max_overlap_fraction or -1).

    The history is updated in place, row by row: each contact's row gets its new values, and the
    rows of the contacts of the last evaluation that have opened (``previous_rows``, ascending)
    are set to zero (:func:`_clear_opened`), which is what the NumPy path's fresh array holds
    there.  No (fields x candidates) array is made and zeroed every step.  The contacts are those of
    the candidate rows ``first_row:end_row`` (all of them, or one part of the pairs: :func:`pair_forces`).
    """
    n_contacts = rows.shape[0]
    new_history = history
    i_overlap = normal_fields + tangential_fields
    has_arms = arm_x.shape[0] > 0
    normal_force = np.empty(n_contacts)
    shear_force = np.empty(n_contacts)
    point_x = np.empty(n_contacts)
    point_y = np.empty(n_contacts)
    work_normal = 0.0
    work_shear = 0.0
    stored_normal_sum = 0.0
    stored_shear_sum = 0.0
    worst = -1
    worst_ratio = max_overlap_fraction
    for k in range(n_contacts):
        row = rows[k]
        u = overlap[k]
        n_x = normal_x[k]
        n_y = normal_y[k]
        disc_a = first[row]
        a = body_first[row]
        reach_a = radius_first[row] - 0.5 * u
        # arms (centre of mass -> contact point) and relative velocity at the contact point
        a_x = -n_x * reach_a
        a_y = -n_y * reach_a
        if has_arms:
            a_x += arm_x[disc_a]
            a_y += arm_y[disc_a]
        v_x = velocity[a, 0] - omega[a] * a_y
        v_y = velocity[a, 1] + omega[a] * a_x
        b = -1
        b_x = 0.0
        b_y = 0.0
        if not is_wall:
            b = body_second[row]
            reach_b = radius_sum[row] - radius_first[row] - 0.5 * u
            b_x = n_x * reach_b
            b_y = n_y * reach_b
            if has_arms:
                b_x += arm_x[second[row]]
                b_y += arm_y[second[row]]
            v_x -= velocity[b, 0] - omega[b] * b_y
            v_y -= velocity[b, 1] + omega[b] * b_x
        # the batch of eqs 4-9 for this contact
        old_overlap = history[i_overlap, row]
        overlap_increment = u - max(old_overlap, 0.0)
        normal_rate = -(v_x * n_x + v_y * n_y)
        shear_increment = (n_x * v_y - n_y * v_x) * increment_dt
        # the laws of this set (each reads and updates its own history fields of the row in place)
        if is_wall:
            f_n, stored_n = wall_normal_law(normal_parameters, history, row, u, overlap_increment, normal_rate,
                                            kn[row], effective_mass[row], dt)
        else:
            f_n, stored_n = pair_normal_law(normal_parameters, history, row, u, overlap_increment, normal_rate,
                                            kn[row], effective_mass[row], dt)
        # the slip test's normal force (ContactModel.slip_limit_force): applied, or the elastic K_n U_n
        f_slip = kn[row] * max(u, 0.0) if slip_from_elastic else f_n
        if is_wall:
            f_s, stored_s = wall_tangential_law(tangential_parameters, history, row, normal_fields, shear_increment,
                                                ks[row], tan_friction[row], f_slip)
        else:
            f_s, stored_s = pair_tangential_law(tangential_parameters, history, row, normal_fields, shear_increment,
                                                ks[row], tan_friction[row], f_slip)
        ratio = u / smaller_radius[row]
        if ratio > worst_ratio:
            worst_ratio = ratio
            worst = k
        if track_energy:  # the work on the normal spring from the last evaluation to this one
            work_normal += 0.5 * (history[i_overlap + 1, row] + f_n) * (signed_overlap[row] - old_overlap)
            work_shear -= 0.5 * (history[i_overlap + 2, row] + f_s) * shear_increment
        new_history[i_overlap, row] = u
        if track_energy:
            new_history[i_overlap + 1, row] = f_n
            new_history[i_overlap + 2, row] = f_s
            new_history[i_overlap + 3, row] = stored_n
            new_history[i_overlap + 4, row] = stored_s
            stored_normal_sum += stored_n
            stored_shear_sum += stored_s
        normal_force[k] = f_n
        shear_force[k] = f_s
        point_x[k] = x[disc_a] - n_x * reach_a
        point_y[k] = y[disc_a] - n_y * reach_a
        # reduce onto the bodies (Newton's third law for the second body)
        f_x = f_n * n_x - f_s * n_y
        f_y = f_n * n_y + f_s * n_x
        force[a, 0] += f_x
        force[a, 1] += f_y
        moment[a] += a_x * f_y - a_y * f_x
        if b >= 0:
            force[b, 0] -= f_x
            force[b, 1] -= f_y
            moment[b] += b_y * f_x - b_x * f_y
    work_normal += _clear_opened(history, rows, previous_rows, signed_overlap, i_overlap, track_energy, first_row,
                                 end_row)
    return (new_history, normal_force, shear_force, point_x, point_y, work_normal, work_shear,
            stored_normal_sum, stored_shear_sum, worst)


@njit(cache=True)
def _clear_opened(history, rows, previous_rows, signed_overlap, i_overlap, track_energy, first_row, end_row):
    """Zero the history rows of the contacts that have opened since the last evaluation (in
    ``previous_rows``, not in ``rows``; both ascending) and return the ledger's normal work on them
    (their last force over the displacement to the gap); with the ledger, every candidate's overlap
    field (of rows ``first_row:end_row``) becomes its signed overlap (the gap, < 0, of a non-contact)."""
    n_fields = history.shape[0]
    work_normal = 0.0
    k = 0
    for j in range(previous_rows.shape[0]):
        row = previous_rows[j]
        while k < rows.shape[0] and rows[k] < row:
            k += 1
        if k < rows.shape[0] and rows[k] == row:
            continue  # still in contact: its row holds the new values
        if track_energy:
            work_normal += 0.5 * history[i_overlap + 1, row] * (signed_overlap[row] - history[i_overlap, row])
        for f in range(n_fields):
            history[f, row] = 0.0
    if track_energy:
        for i in range(first_row, end_row):
            history[i_overlap, i] = signed_overlap[i]
    return work_normal


#: why :func:`leapfrog_steps` returned (module docstring)
DONE, REBUILD, OVERLAP_PAIRS, OVERLAP_WALLS, NOT_FINITE = 0, 1, 2, 3, 4


@njit(cache=True, parallel=PARALLEL)
def disc_coordinates(position, angle, disc_body, offset, direct, has_offsets, x, y, arm_x, arm_y, cosine, sine,
                     reference, half_skin):
    """Disc centres (x, y) [m] and, for bodies of several discs, their arms (in place); returns True if
    a disc has moved more than ``half_skin`` [m] from its ``reference`` (n, 2) position since the
    Verlet list was built (:func:`~pydem_edu.contacts.cell_list.moved_more_than`).

    cos and sin of each body's angle are taken once per body (into ``cosine``, ``sine``), not once
    per disc: for the two-disc clumps of section 3 that halves this stage (42 -> 23 us for 1769
    clumps, measured).  Both loops run over fixed chunks (:data:`CHUNKS`), on the threads in a
    parallel kernel.
    """
    n_bodies = angle.shape[0]
    n_discs = disc_body.shape[0]
    if has_offsets and not direct:
        for chunk in prange(CHUNKS):
            start, stop = chunk_range(chunk, CHUNKS, n_bodies)
            for b in range(start, stop):
                cosine[b] = math.cos(angle[b])
                sine[b] = math.sin(angle[b])
    moved = np.zeros(CHUNKS, dtype=np.bool_)
    limit2 = half_skin * half_skin
    for chunk in prange(CHUNKS):
        start, stop = chunk_range(chunk, CHUNKS, n_discs)
        far = False
        for i in range(start, stop):
            if direct:
                x[i] = position[i, 0]
                y[i] = position[i, 1]
            else:
                body = disc_body[i]
                x[i] = position[body, 0]
                y[i] = position[body, 1]
                if has_offsets:
                    c = cosine[body]
                    s = sine[body]
                    arm_x[i] = c * offset[i, 0] - s * offset[i, 1]
                    arm_y[i] = s * offset[i, 0] + c * offset[i, 1]
                    x[i] = x[i] + arm_x[i]
                    y[i] = y[i] + arm_y[i]
            dx = x[i] - reference[i, 0]
            dy = y[i] - reference[i, 1]
            if dx * dx + dy * dy > limit2:
                far = True
        moved[chunk] = far
    return moved.any()


@njit(cache=True, parallel=PARALLEL)
def pair_forces(x, y, first, second, body_first, body_second, radius_first, radius_sum, smaller_radius,
                kn, ks, tan_friction, effective_mass, arm_x, arm_y, velocity, omega, history, previous_rows,
                normal_fields, tangential_fields, track_energy, normal_parameters, tangential_parameters,
                slip_from_elastic, dt, increment_dt, max_overlap_fraction, force, moment):
    """The particle pairs: the narrow phase, the laws, and their sums onto the bodies, added to
    ``force`` (n_bodies, 2) [N] and ``moment`` (n_bodies,) [N m] in place.

    The candidate pairs (sorted by pair key a * n + b) are cut into :data:`PAIR_PARTS` parts by their
    first disc a, whose range is cut into equal pieces: which part a contact falls in depends on its
    discs only, not on the candidate list (the skin, the time of the last rebuild).  Each part is the
    serial text on its rows: the narrow phase
    (:func:`~pydem_edu.compiled.geometry.disc_pairs_range`) then :func:`contact_forces`, summing onto
    a force array of its own; the parts' arrays are then added body by body, in part order.  In a
    parallel kernel the parts run on Numba's threads, in a serial one one after the other: the same
    additions in the same order, so the thread count changes no bit (``tests/test_compiled_kernel.py``).
    The ledger's sums are taken part by part and added in part order too.

    Returns (rows, U, n_x, n_y, F_n, F_s, contact point x, y: the contacts, ascending rows; normal
    work, shear work, stored normal, stored shear [J]; the index in those contacts of the worst overlap
    past ``max_overlap_fraction``, or -1).
    """
    n = first.shape[0]
    n_bodies = force.shape[0]
    rows = np.empty(n, dtype=np.int64)
    overlap = np.empty(n)
    normal_x = np.empty(n)
    normal_y = np.empty(n)
    normal_force = np.empty(n)
    shear_force = np.empty(n)
    point_x = np.empty(n)
    point_y = np.empty(n)
    signed = np.empty(n if track_energy else 0)
    counts = np.zeros(PAIR_PARTS, dtype=np.int64)
    sums = np.zeros((PAIR_PARTS, 4))
    worst_in_part = np.full(PAIR_PARTS, -1, dtype=np.int64)
    part_force = np.empty((PAIR_PARTS, n_bodies, 2))
    part_moment = np.empty((PAIR_PARTS, n_bodies))
    bounds = np.empty(PAIR_PARTS + 1, dtype=np.int64)  # part p: the candidates whose first disc is in its range
    for part in range(PAIR_PARTS + 1):
        bounds[part] = np.searchsorted(first, chunk_range(part, PAIR_PARTS, x.shape[0])[0])
    for part in prange(PAIR_PARTS):
        start, stop = bounds[part], bounds[part + 1]
        count = disc_pairs_range(x, y, first, second, radius_sum, track_energy, start, stop, rows, overlap,
                                 normal_x, normal_y, signed)
        counts[part] = count
        part_force[part] = 0.0
        part_moment[part] = 0.0
        end = start + count
        previous = previous_rows[np.searchsorted(previous_rows, start):np.searchsorted(previous_rows, stop)]
        (_, f_n, f_s, p_x, p_y, work_n, work_s, stored_n, stored_s, worst) = contact_forces(
            False, rows[start:end], overlap[start:end], normal_x[start:end], normal_y[start:end], signed, first,
            second, body_first, body_second, radius_first, radius_sum, smaller_radius, kn, ks, tan_friction,
            effective_mass, x, y, arm_x, arm_y, velocity, omega, history, previous, normal_fields,
            tangential_fields, track_energy, normal_parameters, tangential_parameters, slip_from_elastic, dt,
            increment_dt, max_overlap_fraction, part_force[part], part_moment[part], start, stop)
        normal_force[start:end] = f_n
        shear_force[start:end] = f_s
        point_x[start:end] = p_x
        point_y[start:end] = p_y
        sums[part, 0] = work_n
        sums[part, 1] = work_s
        sums[part, 2] = stored_n
        sums[part, 3] = stored_s
        worst_in_part[part] = worst
    for chunk in prange(CHUNKS):  # the parts' sums, body by body, in part order
        first_body, last_body = chunk_range(chunk, CHUNKS, n_bodies)
        for b in range(first_body, last_body):
            f_x = part_force[0, b, 0]
            f_y = part_force[0, b, 1]
            m = part_moment[0, b]
            for part in range(1, PAIR_PARTS):
                f_x += part_force[part, b, 0]
                f_y += part_force[part, b, 1]
                m += part_moment[part, b]
            force[b, 0] += f_x
            force[b, 1] += f_y
            moment[b] += m
    # the parts' contacts as one list (ascending rows), the ledger's sums and the worst overlap
    total = 0
    worst = -1
    largest = max_overlap_fraction
    ledger = np.zeros(4)
    for part in range(PAIR_PARTS):
        start = bounds[part]
        k = worst_in_part[part]
        if k >= 0:  # the first of the largest, as one pass over all the contacts finds it
            ratio = overlap[start + k] / smaller_radius[rows[start + k]]
            if ratio > largest:
                largest = ratio
                worst = total + k
        for j in range(counts[part]):
            rows[total + j] = rows[start + j]
            overlap[total + j] = overlap[start + j]
            normal_x[total + j] = normal_x[start + j]
            normal_y[total + j] = normal_y[start + j]
            normal_force[total + j] = normal_force[start + j]
            shear_force[total + j] = shear_force[start + j]
            point_x[total + j] = point_x[start + j]
            point_y[total + j] = point_y[start + j]
        total += counts[part]
        for q in range(4):
            ledger[q] += sums[part, q]
    return (rows[:total], overlap[:total], normal_x[:total], normal_y[:total], normal_force[:total],
            shear_force[:total], point_x[:total], point_y[:total], ledger[0], ledger[1], ledger[2], ledger[3], worst)


@njit(cache=True)
def _wall_contacts_step(x, y, arm_x, arm_y, velocity, omega, wall_set, wall_history, wall_previous, wall_law,
                        wall_geometry, track_energy, dt, increment_dt, max_overlap_fraction, force, moment, ledger,
                        stored):
    """The wall contacts of one step (narrow phase, laws, the sums onto the bodies, the ledger), added to
    ``force`` and ``moment`` in contact order; the history is updated in place.  Returns (the contacts
    in force: rows, U, n_x, n_y, F_n, F_s, point x, point y, the wall touched; the index of the worst
    overlap past ``max_overlap_fraction`` or -1, in which case the ledger is left as it was)."""
    (w_first, w_second, w_body_first, w_body_second, w_radius_first, w_radius_sum, w_smaller, w_kn, w_ks, w_tan,
     w_mass, row_disc, row_wall, run_start) = wall_set
    kind, p0, p1, angle0, span, caps, side, neighbour, neighbour_end, corner = wall_geometry
    rows, overlap, n_x, n_y, touched, signed = disc_walls(
        x, y, row_disc, row_wall, run_start, w_radius_sum, kind, p0, p1, angle0, span, caps, side, neighbour,
        neighbour_end, corner, track_energy)
    (_, f_n, f_s, point_x, point_y, work_n, work_s, stored_n, stored_s, worst) = contact_forces(
        True, rows, overlap, n_x, n_y, signed, w_first, w_second, w_body_first, w_body_second, w_radius_first,
        w_radius_sum, w_smaller, w_kn, w_ks, w_tan, w_mass, x, y, arm_x, arm_y, velocity, omega,
        wall_history, wall_previous, wall_law[3], wall_law[4], track_energy, wall_law[0], wall_law[1],
        wall_law[2], dt, increment_dt, max_overlap_fraction, force, moment, 0, wall_history.shape[1])
    if worst < 0 and track_energy:
        ledger[0] += work_n - (stored_n - stored[2])
        ledger[1] += work_s - (stored_s - stored[3])
        stored[2] = stored_n
        stored[3] = stored_s
    return (rows, overlap, n_x, n_y, f_n, f_s, point_x, point_y, touched), worst


@njit(cache=True, parallel=PARALLEL)
def update_bodies(dt, position, velocity, angle, omega, mass, inverse_mass, inverse_inertia, gravity_on_mobile,
                  mobile, gravity, chi, track_energy, force, moment, velocity_before, omega_before):
    """Gravity, Cundall's local damping (eq 7: F - chi |F| sign(V)) and the leapfrog update
    (v += F/m dt, x += v dt; the same for omega, theta), body by body, in place, over fixed chunks.

    Returns (potential energy [J] at the positions before the update, the damping's power
    sum (F_damped - F) . V_mid [W], the sum of positions and velocities: not finite if one is not),
    each summed chunk by chunk, then over the chunks in order."""
    n_bodies = mass.shape[0]
    potential = np.zeros(CHUNKS)
    damping_power = np.zeros(CHUNKS)
    check = np.zeros(CHUNKS)
    for chunk in prange(CHUNKS):
        first_body, stop = chunk_range(chunk, CHUNKS, n_bodies)
        chunk_potential = 0.0
        chunk_power = 0.0
        chunk_check = 0.0
        for b in range(first_body, stop):
            force[b, 0] += mass[b] * gravity_on_mobile[b, 0]
            force[b, 1] += mass[b] * gravity_on_mobile[b, 1]
            if track_energy and mobile[b]:
                chunk_potential += mass[b] * (position[b, 0] * gravity[0] + position[b, 1] * gravity[1])
            velocity_before[b, 0] = velocity[b, 0]
            velocity_before[b, 1] = velocity[b, 1]
            omega_before[b] = omega[b]
            f_x, f_y, m = force[b, 0], force[b, 1], moment[b]
            if chi > 0.0:
                d_x = f_x - chi * abs(f_x) * np.sign(velocity[b, 0])
                d_y = f_y - chi * abs(f_y) * np.sign(velocity[b, 1])
                d_m = m - chi * abs(m) * np.sign(omega[b])
            else:
                d_x, d_y, d_m = f_x, f_y, m
            velocity[b, 0] += d_x * (inverse_mass[b] * dt)
            velocity[b, 1] += d_y * (inverse_mass[b] * dt)
            omega[b] += d_m * inverse_inertia[b] * dt
            position[b, 0] += velocity[b, 0] * dt
            position[b, 1] += velocity[b, 1] * dt
            angle[b] += omega[b] * dt
            if track_energy and chi > 0.0:
                chunk_power += ((d_x - f_x) * 0.5 * (velocity_before[b, 0] + velocity[b, 0])
                                + (d_y - f_y) * 0.5 * (velocity_before[b, 1] + velocity[b, 1])
                                + (d_m - m) * 0.5 * (omega_before[b] + omega[b]))
            chunk_check += position[b, 0] + position[b, 1] + velocity[b, 0] + velocity[b, 1] + omega[b]
        potential[chunk] = chunk_potential
        damping_power[chunk] = chunk_power
        check[chunk] = chunk_check
    return -ordered_sum(potential), ordered_sum(damping_power), ordered_sum(check)


@njit(cache=True)
def leapfrog_steps(max_steps, dt, increment_dt,
                   position, velocity, angle, omega, mass, inverse_mass, inverse_inertia, gravity_on_mobile, mobile,
                   gravity, disc_body, offset, direct, has_offsets, reference, half_skin, chi,
                   track_energy, max_overlap_fraction,
                   pairs, pair_history, pair_previous, pair_law, wall_set, wall_history, wall_previous, wall_law,
                   wall_geometry, ledger, stored):
    """Up to ``max_steps`` leapfrog steps of ``dt`` [s]; the body arrays are advanced in place.

    ``pairs`` = (first, second, body_first, body_second, radius_first, radius_sum, smaller_radius,
    kn, ks, tan_friction, effective_mass) of the disc pairs; ``wall_set`` the same of the wall
    contacts followed by (row_disc, row_wall, run_start); ``*_law`` = (normal parameters,
    tangential parameters, slip from the elastic force, number of normal and tangential history
    fields); ``wall_geometry`` the WallArrays fields the narrow phase reads.  ``ledger`` =
    [dissipated normal, dissipated friction, dissipated damping] [J] and ``stored`` = [pairs
    normal, pairs shear, walls normal, walls shear] [J] are updated in place.
    ``*_previous``: candidate rows (ascending) of each set's contacts at the last evaluation (their
    history rows are cleared when they open; :func:`contact_forces`).

    The stages (module docstring): :func:`disc_coordinates`, :func:`pair_forces`, the wall contacts
    (one serial loop: a few hundred contacts), :func:`update_bodies`.  In a parallel kernel the
    first, second and last run on Numba's threads; the arithmetic, and its order, is the same.

    Returns (steps done, status, pair history, wall history, the last evaluation's pair contacts
    (rows, U, n_x, n_y, F_n, F_s, point x, point y), its wall contacts (the same and the wall
    touched), the potential energy [J] at that evaluation, the velocities before the last step).
    """
    n_bodies = mass.shape[0]
    n_discs = disc_body.shape[0]
    x = np.empty(n_discs)
    y = np.empty(n_discs)
    arm_x = np.empty(n_discs if has_offsets else 0)
    arm_y = np.empty(n_discs if has_offsets else 0)
    force = np.empty((n_bodies, 2))
    moment = np.empty(n_bodies)
    cosine = np.empty(n_bodies)
    sine = np.empty(n_bodies)
    velocity_before = velocity.copy()
    omega_before = omega.copy()
    (p_first, p_second, p_body_first, p_body_second, p_radius_first, p_radius_sum, p_smaller, p_kn, p_ks, p_tan,
     p_mass) = pairs
    pair_last = (np.empty(0, dtype=np.int64), np.empty(0), np.empty(0), np.empty(0), np.empty(0), np.empty(0),
                 np.empty(0), np.empty(0))
    wall_last = (np.empty(0, dtype=np.int64), np.empty(0), np.empty(0), np.empty(0), np.empty(0), np.empty(0),
                 np.empty(0), np.empty(0), np.empty(0, dtype=np.int64))
    potential = 0.0
    status = DONE
    done = 0
    while done < max_steps:
        # 1. disc positions; 2. the Verlet list still valid?
        if disc_coordinates(position, angle, disc_body, offset, direct, has_offsets, x, y, arm_x, arm_y, cosine,
                            sine, reference, half_skin):
            status = REBUILD
            break
        # 3. contacts: narrow phase, laws, sums onto the bodies (particle pairs, then walls)
        force[:] = 0.0
        moment[:] = 0.0
        (rows, overlap, n_x, n_y, f_n, f_s, point_x, point_y, work_n, work_s, stored_n, stored_s,
         worst) = pair_forces(x, y, p_first, p_second, p_body_first, p_body_second, p_radius_first, p_radius_sum,
                              p_smaller, p_kn, p_ks, p_tan, p_mass, arm_x, arm_y, velocity, omega, pair_history,
                              pair_previous, pair_law[3], pair_law[4], track_energy, pair_law[0], pair_law[1],
                              pair_law[2], dt, increment_dt, max_overlap_fraction, force, moment)
        pair_last = (rows, overlap, n_x, n_y, f_n, f_s, point_x, point_y)
        if worst >= 0:
            status = OVERLAP_PAIRS
            break
        pair_previous = rows
        if track_energy:
            ledger[0] += work_n - (stored_n - stored[0])
            ledger[1] += work_s - (stored_s - stored[1])
            stored[0] = stored_n
            stored[1] = stored_s
        wall_last, worst = _wall_contacts_step(x, y, arm_x, arm_y, velocity, omega, wall_set, wall_history,
                                               wall_previous, wall_law, wall_geometry, track_energy, dt, increment_dt,
                                               max_overlap_fraction, force, moment, ledger, stored)
        if worst >= 0:
            status = OVERLAP_WALLS
            break
        wall_previous = wall_last[0]
        # 4. gravity (and the potential energy at these positions), 5. damping (eq 7), 6. the leapfrog update
        potential, damping_power, check = update_bodies(
            dt, position, velocity, angle, omega, mass, inverse_mass, inverse_inertia, gravity_on_mobile, mobile,
            gravity, chi, track_energy, force, moment, velocity_before, omega_before)
        increment_dt = dt
        done += 1
        if track_energy:
            ledger[2] -= dt * damping_power
        # 7. checks
        if not math.isfinite(check):
            status = NOT_FINITE
            break
    return (done, status, pair_history, wall_history, pair_last, wall_last, potential, velocity_before,
            omega_before)
