"""Many leapfrog time steps in one compiled call: the engine's fast path, stage for stage.

The Simulation's time step in Python (``Simulation.step``) calls, in order, the stages of
docs/concepts.md: disc positions from the bodies, the Verlet-list check, the narrow phase and
the contact laws of each contact set (:mod:`pydem_edu.contacts.compiled`), gravity, damping,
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
from numba import njit

from pydem_edu.contacts.cell_list import moved_more_than
from pydem_edu.contacts.compiled import contact_forces, contact_forces_parallel, disc_pairs, disc_walls

#: why :func:`leapfrog_steps` returned (module docstring)
DONE, REBUILD, OVERLAP_PAIRS, OVERLAP_WALLS, NOT_FINITE = 0, 1, 2, 3, 4


@njit(cache=True)
def _disc_coordinates(position, angle, disc_body, offset, direct, has_offsets, x, y, arm_x, arm_y, cosine, sine):
    """Disc centres (x, y) [m] and, for bodies of several discs, their arms (in place).

    cos and sin of each body's angle are taken once per body (into ``cosine``, ``sine``), not once
    per disc: for the two-disc clumps of section 3 that halves this stage (42 -> 23 us for 1769
    clumps, measured).
    """
    if direct:
        for i in range(disc_body.shape[0]):
            x[i] = position[i, 0]
            y[i] = position[i, 1]
        return
    if has_offsets:
        for b in range(angle.shape[0]):
            cosine[b] = math.cos(angle[b])
            sine[b] = math.sin(angle[b])
    for i in range(disc_body.shape[0]):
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


@njit(cache=True)
def leapfrog_steps(max_steps, dt, increment_dt,
                   position, velocity, angle, omega, mass, inverse_mass, inverse_inertia, gravity_on_mobile, mobile,
                   gravity, disc_body, offset, direct, has_offsets, reference, half_skin, chi,
                   track_energy, max_overlap_fraction,
                   pairs, pair_history, pair_previous, pair_law, wall_set, wall_history, wall_previous, wall_law,
                   wall_geometry, ledger, stored, parallel):
    """Up to ``max_steps`` leapfrog steps of ``dt`` [s]; the body arrays are advanced in place.

    ``pairs`` = (first, second, body_first, body_second, radius_first, radius_sum, smaller_radius,
    kn, ks, tan_friction, effective_mass) of the disc pairs; ``wall_set`` the same of the wall
    contacts followed by (row_disc, row_wall, run_start); ``*_law`` = (normal code, its two
    parameters, tangential code, its parameter, slip from the elastic force, number of normal
    and tangential history fields); ``wall_geometry`` the WallArrays fields the narrow phase
    reads.  ``ledger`` = [dissipated normal, dissipated friction, dissipated damping] [J] and
    ``stored`` = [pairs normal, pairs shear, walls normal, walls shear] [J] are updated in place.
    ``parallel``: the particle pairs' contact loop on Numba's threads (the same result bit for bit).
    ``*_previous``: candidate rows (ascending) of each set's contacts at the last evaluation (their
    history rows are cleared when they open; :func:`~pydem_edu.contacts.compiled.contact_forces`).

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
    (w_first, w_second, w_body_first, w_body_second, w_radius_first, w_radius_sum, w_smaller, w_kn, w_ks, w_tan,
     w_mass, row_disc, row_wall, run_start) = wall_set
    kind, p0, p1, angle0, span, caps, side, neighbour, neighbour_end, corner = wall_geometry
    pair_last = (np.empty(0, dtype=np.int64), np.empty(0), np.empty(0), np.empty(0), np.empty(0), np.empty(0),
                 np.empty(0), np.empty(0))
    wall_last = (np.empty(0, dtype=np.int64), np.empty(0), np.empty(0), np.empty(0), np.empty(0), np.empty(0),
                 np.empty(0), np.empty(0), np.empty(0, dtype=np.int64))
    potential = 0.0
    status = DONE
    done = 0
    while done < max_steps:
        # 1. disc positions; 2. the Verlet list still valid?
        _disc_coordinates(position, angle, disc_body, offset, direct, has_offsets, x, y, arm_x, arm_y, cosine, sine)
        if moved_more_than(x, y, reference, half_skin):
            status = REBUILD
            break
        # 3. contacts: narrow phase, laws, reduction onto the bodies (particle pairs, then walls)
        force[:] = 0.0
        moment[:] = 0.0
        rows, overlap, n_x, n_y, signed = disc_pairs(x, y, p_first, p_second, p_radius_sum, track_energy)
        if parallel:
            (new, f_n, f_s, point_x, point_y, work_n, work_s, stored_n, stored_s, worst) = contact_forces_parallel(
                False, rows, overlap, n_x, n_y, signed, p_first, p_second, p_body_first, p_body_second,
                p_radius_first, p_radius_sum, p_smaller, p_kn, p_ks, p_tan, p_mass, x, y, arm_x, arm_y, velocity,
                omega, pair_history, pair_previous, pair_law[6], pair_law[7], track_energy, pair_law[0], pair_law[1],
                pair_law[2],
                pair_law[3], pair_law[4], pair_law[5], dt, increment_dt, max_overlap_fraction, force, moment)
        else:
            (new, f_n, f_s, point_x, point_y, work_n, work_s, stored_n, stored_s, worst) = contact_forces(
                False, rows, overlap, n_x, n_y, signed, p_first, p_second, p_body_first, p_body_second,
                p_radius_first, p_radius_sum, p_smaller, p_kn, p_ks, p_tan, p_mass, x, y, arm_x, arm_y, velocity,
                omega, pair_history, pair_previous, pair_law[6], pair_law[7], track_energy, pair_law[0], pair_law[1],
                pair_law[2],
                pair_law[3], pair_law[4], pair_law[5], dt, increment_dt, max_overlap_fraction, force, moment)
        pair_last = (rows, overlap, n_x, n_y, f_n, f_s, point_x, point_y)
        if worst >= 0:
            status = OVERLAP_PAIRS
            break
        pair_history = new
        pair_previous = rows
        if track_energy:
            ledger[0] += work_n - (stored_n - stored[0])
            ledger[1] += work_s - (stored_s - stored[1])
            stored[0] = stored_n
            stored[1] = stored_s
        rows, overlap, n_x, n_y, touched, signed = disc_walls(
            x, y, row_disc, row_wall, run_start, w_radius_sum, kind, p0, p1, angle0, span, caps, side, neighbour,
            neighbour_end, corner, track_energy)
        (new, f_n, f_s, point_x, point_y, work_n, work_s, stored_n, stored_s, worst) = contact_forces(
            True, rows, overlap, n_x, n_y, signed, w_first, w_second, w_body_first, w_body_second, w_radius_first,
            w_radius_sum, w_smaller, w_kn, w_ks, w_tan, w_mass, x, y, arm_x, arm_y, velocity, omega,
            wall_history, wall_previous, wall_law[6], wall_law[7], track_energy, wall_law[0], wall_law[1],
            wall_law[2],
            wall_law[3], wall_law[4], wall_law[5], dt, increment_dt, max_overlap_fraction, force, moment)
        wall_last = (rows, overlap, n_x, n_y, f_n, f_s, point_x, point_y, touched)
        if worst >= 0:
            status = OVERLAP_WALLS
            break
        wall_history = new
        wall_previous = rows
        if track_energy:
            ledger[0] += work_n - (stored_n - stored[2])
            ledger[1] += work_s - (stored_s - stored[3])
            stored[2] = stored_n
            stored[3] = stored_s
        # 4. gravity (and the potential energy at these positions)
        for b in range(n_bodies):
            force[b, 0] += mass[b] * gravity_on_mobile[b, 0]
            force[b, 1] += mass[b] * gravity_on_mobile[b, 1]
        if track_energy:
            potential = 0.0
            for b in range(n_bodies):
                if mobile[b]:
                    potential += mass[b] * (position[b, 0] * gravity[0] + position[b, 1] * gravity[1])
            potential = -potential
        # 5. damping (eq 7) and 6. the leapfrog update
        velocity_before[:] = velocity
        omega_before[:] = omega
        damping_work = 0.0
        for b in range(n_bodies):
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
                damping_work += ((d_x - f_x) * 0.5 * (velocity_before[b, 0] + velocity[b, 0])
                                 + (d_y - f_y) * 0.5 * (velocity_before[b, 1] + velocity[b, 1])
                                 + (d_m - m) * 0.5 * (omega_before[b] + omega[b]))
        increment_dt = dt
        done += 1
        if track_energy:
            ledger[2] -= dt * damping_work
        # 7. checks
        total = 0.0
        for b in range(n_bodies):
            total += position[b, 0] + position[b, 1] + velocity[b, 0] + velocity[b, 1] + omega[b]
        if not math.isfinite(total):
            status = NOT_FINITE
            break
    return (done, status, pair_history, wall_history, pair_last, wall_last, potential, velocity_before,
            omega_before)
