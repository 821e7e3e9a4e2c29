"""The compiled twin of the contact stage: narrow phase, kinematics, laws, ledger and reduction in one loop.

The NumPy engine (:meth:`~pydem_edu.stages.contacts.ContactStage.forces` with :mod:`pydem_edu.contacts.narrow_phase`)
is the reference text: each step it makes some forty whole-array passes over the contacts, each
with its own temporary array and its own call overhead.  This module does the same arithmetic
in one loop over the contacts, compiled by Numba, with the laws' one-contact twins
(:meth:`~contact_laws.base.NormalLaw.scalar_twin`) inlined, and adds each contact's force and
moment to its bodies as it goes.  It is selected with ``Simulation(kernel="compiled")`` (or
``"auto"``, the default, when every law of the run has a twin); ``tests/test_compiled_kernel.py``
checks that both paths give the same trajectories and the same energy ledger.

History layout: the engine stacks a contact set's history fields into one (n_fields, n_candidates)
array in the order of ``ContactStage.history.fields``: the normal law's fields (up to two),
the tangential law's field (if any), the engine's ``overlap``, then, with the energy ledger, the
applied normal and shear forces and the stored normal and shear energies.
"""

from __future__ import annotations

import math
import os

import numba
import numpy as np
from numba import njit, prange

from contact_laws.base import own_scalar_twin
from contact_laws.coulomb import coulomb_contact
from contact_laws.frictionless import frictionless_contact
from contact_laws.hysteretic_cr import hysteretic_cr_contact
from contact_laws.linear_dashpot import linear_dashpot_contact
from contact_laws.linear_elastic import linear_elastic_contact
from contact_laws.walton_braun import walton_braun_contact

# Numba's own work queue for the parallel loop (unless the user chose a layer): the OpenMP layer
# kills a process forked after the parent loaded a parallel function, and the sweeps and Table 2
# fork their worker processes after the parent has packed or run a simulation
if "NUMBA_THREADING_LAYER" not in os.environ:
    numba.config.THREADING_LAYER = "workqueue"

#: the wall kinds (``Wall.kind``) the compiled wall geometry has a branch for: Segment 0, Arc 1
WALL_KIND_CODES = (0, 1)

# the laws the compiled loop knows, by code (a branch per law inside the loop; Numba compiles
# each twin once and inlines it)
NORMAL_TWINS = (linear_elastic_contact, hysteretic_cr_contact, walton_braun_contact, linear_dashpot_contact)
TANGENTIAL_TWINS = (frictionless_contact, coulomb_contact)

_linear_elastic = njit(cache=True, inline="always")(linear_elastic_contact)
_hysteretic_cr = njit(cache=True, inline="always")(hysteretic_cr_contact)
_walton_braun = njit(cache=True, inline="always")(walton_braun_contact)
_linear_dashpot = njit(cache=True, inline="always")(linear_dashpot_contact)
_frictionless = njit(cache=True, inline="always")(frictionless_contact)
_coulomb = njit(cache=True, inline="always")(coulomb_contact)


def law_codes(normal_law: object, tangential_law: object) -> tuple[int, tuple[float, float], int, float] | None:
    """(normal code, its two parameters, tangential code, its parameter), or None without twins
    (or with a twin the law's own class did not define: :func:`contact_laws.base.own_scalar_twin`)."""
    normal = own_scalar_twin(normal_law)
    tangential = own_scalar_twin(tangential_law)
    if normal is None or tangential is None:
        return None
    if normal[0] not in NORMAL_TWINS or tangential[0] not in TANGENTIAL_TWINS:
        return None  # a third-party twin: the loop has no branch for it
    if len(normal_law.history_fields) > 2 or len(tangential_law.history_fields) > 1:
        return None
    p0, p1 = (float(v) for v in normal[1])
    return NORMAL_TWINS.index(normal[0]), (p0, p1), TANGENTIAL_TWINS.index(tangential[0]), float(tangential[1][0])


@njit(cache=True)
def _normal(code, p0, p1, overlap, overlap_increment, normal_rate, kn, effective_mass, dt, h0, h1):
    if code == 0:
        return _linear_elastic(p0, p1, overlap, overlap_increment, normal_rate, kn, effective_mass, dt, h0, h1)
    if code == 1:
        return _hysteretic_cr(p0, p1, overlap, overlap_increment, normal_rate, kn, effective_mass, dt, h0, h1)
    if code == 2:
        return _walton_braun(p0, p1, overlap, overlap_increment, normal_rate, kn, effective_mass, dt, h0, h1)
    return _linear_dashpot(p0, p1, overlap, overlap_increment, normal_rate, kn, effective_mass, dt, h0, h1)


@njit(cache=True)
def _tangential(code, p0, shear_increment, ks, tan_friction, normal_force, h):
    if code == 0:
        return _frictionless(p0, shear_increment, ks, tan_friction, normal_force, h)
    return _coulomb(p0, shear_increment, ks, tan_friction, normal_force, h)


@njit(cache=True)
def _geometry_buffers(n, signed):
    """Room for n contacts: (rows, overlap, n_x, n_y, signed overlap of every candidate or empty)."""
    return np.empty(n, dtype=np.int64), np.empty(n), np.empty(n), np.empty(n), np.empty(n if signed else 0)


@njit(cache=True)
def disc_pairs(x, y, first, second, radius_sum, signed):
    """Compiled :func:`~pydem_edu.contacts.narrow_phase.disc_pairs`: (rows, overlap, n_x, n_y, signed overlap)."""
    n = first.shape[0]
    rows, overlap, normal_x, normal_y, signed_overlap = _geometry_buffers(n, signed)
    count = 0
    for i in range(n):
        dx = x[first[i]] - x[second[i]]
        dy = y[first[i]] - y[second[i]]
        d2 = dx * dx + dy * dy
        r = radius_sum[i]
        if signed:
            signed_overlap[i] = r - math.sqrt(d2)
        if d2 < r * r:
            distance = math.sqrt(d2)
            safe = distance if distance > 0.0 else 1.0
            rows[count] = i
            overlap[count] = r - distance
            normal_x[count] = dx / safe
            normal_y[count] = dy / safe
            count += 1
    return rows[:count], overlap[:count], normal_x[:count], normal_y[:count], signed_overlap


@njit(cache=True)
def _beyond_end(px, py, kind, p0x, p0y, p1x, p1y, angle0, span, end):
    """Compiled :meth:`~pydem_edu.walls.WallArrays._beyond_end` for one point and one wall end."""
    if kind == 0:
        dx = p1x - p0x
        dy = p1y - p0y
        s = ((px - p0x) * dx + (py - p0y) * dy) / (dx * dx + dy * dy)
        return s < 0.0 if end == 0 else s > 1.0
    relative = (math.atan2(py - p0y, px - p0x) - angle0) % (2.0 * np.pi)
    if relative <= span:
        return False
    nearer_start = relative - span > 0.5 * (2.0 * np.pi - span)
    return nearer_start if end == 0 else not nearer_start


@njit(cache=True)
def _signed_side(px, py, kind, p0x, p0y, p1x, p1y, side):
    """Compiled :meth:`~pydem_edu.walls.WallArrays._signed_side` for one point and one wall."""
    if kind == 0:
        dx = p1x - p0x
        dy = p1y - p0y
        return side * ((px - p0x) * -dy + (py - p0y) * dx) / math.hypot(dx, dy)
    return side * (p1x - math.hypot(px - p0x, py - p0y))


@njit(cache=True)
def _local_distance(px, py, kind, p0x, p0y, p1x, p1y, angle0, span, cap0, cap1, side, allow_sunk):
    """One point and one wall, from the wall's own numbers (scalars: no arrays cross the call).

    Returns (distance, n_x, n_y, capped distance, end, sunk).  ``end`` = -1: final.  Otherwise the
    answer depends on the wall joined at that end (:func:`_at_joint` settles it): ``sunk`` False:
    the point is past open end ``end``, the distance given is to the corner point (valid only if
    this wall owns that corner); ``sunk`` True: a one-sided segment's signed distance for a point
    sunk just past its open end (valid only if the point is on the neighbour's solid side too).
    """
    if kind == 0:  # segment from p0 to p1
        dx = p1x - p0x
        dy = p1y - p0y
        s = ((px - p0x) * dx + (py - p0y) * dy) / (dx * dx + dy * dy)
        t = min(max(s, 0.0), 1.0)
        ox = px - (p0x + t * dx)
        oy = py - (p0y + t * dy)
        capped = math.hypot(ox, oy)
        safe = capped if capped > 0.0 else 1.0
        if side != 0.0:  # one-sided: signed distance along the free side's normal
            length = math.hypot(dx, dy)
            free_x = side * -dy / length
            free_y = side * dx / length
            signed = (px - p0x) * free_x + (py - p0y) * free_y
            beyond = max(max(-s, s - 1.0), 0.0) * length
            if beyond == 0.0:
                return signed, free_x, free_y, signed, -1, False
            near_end = 1 if s > 1.0 else 0
            open_near = (not cap1) if near_end == 1 else (not cap0)
            if allow_sunk and signed < 0.0 and beyond <= -signed and open_near:
                return signed, free_x, free_y, signed, near_end, True
        end = -1
        if s < 0.0 and not cap0:
            end = 0
        elif s > 1.0 and not cap1:
            end = 1
        return capped, ox / safe, oy / safe, capped, end, False
    # arc: centre p0, radius p1x, from angle0 over span [rad]
    radius = p1x
    rx = px - p0x
    ry = py - p0y
    rho = math.hypot(rx, ry)
    relative = (math.atan2(ry, rx) - angle0) % (2.0 * np.pi)
    end = -1
    if relative <= span:
        if side != 0.0 and rho > 0.0:  # inside free (+1): distance R - rho, normal to the centre
            d = side * (radius - rho)
            return d, -side * rx / rho, -side * ry / rho, d, -1, False
        scale = radius / (rho if rho > 0.0 else 1.0)
        cx = p0x + rx * scale
        cy = p0y + ry * scale
    else:
        a1 = angle0 + span
        e0x = p0x + radius * math.cos(angle0)
        e0y = p0y + radius * math.sin(angle0)
        e1x = p0x + radius * math.cos(a1)
        e1y = p0y + radius * math.sin(a1)
        nearer0 = (px - e0x) ** 2 + (py - e0y) ** 2 <= (px - e1x) ** 2 + (py - e1y) ** 2
        cx = e0x if nearer0 else e1x
        cy = e0y if nearer0 else e1y
        if nearer0 and not cap0:
            end = 0
        elif not nearer0 and not cap1:
            end = 1
    ox = px - cx
    oy = py - cy
    capped = math.hypot(ox, oy)
    safe = capped if capped > 0.0 else 1.0
    return capped, ox / safe, oy / safe, capped, end, False


@njit(cache=True)
def _at_joint(px, py, w, result, kind, p0, p1, angle0, span, caps, side, neighbour, neighbour_end, corner):
    """Settle a :func:`_local_distance` result that depends on the wall joined to ``w`` (the rare rows)."""
    distance, n_x, n_y, capped, end, sunk = result
    if sunk:
        other = neighbour[w, end]
        if other < 0 or _signed_side(px, py, kind[other], p0[other, 0], p0[other, 1], p1[other, 0], p1[other, 1],
                                     side[other]) < 0.0:
            return distance, n_x, n_y, capped
        distance, n_x, n_y, capped, end, sunk = _local_distance(
            px, py, kind[w], p0[w, 0], p0[w, 1], p1[w, 0], p1[w, 1], angle0[w], span[w], caps[w, 0], caps[w, 1],
            side[w], False)
        if end < 0:
            return distance, n_x, n_y, capped
    # past open end `end`: the corner point, if this wall owns the joint's corner and the point is
    # beyond the neighbour's joined end too (the corner's wedge)
    other = neighbour[w, end]
    if other > w and corner[w, end]:
        e = neighbour_end[w, end]
        if _beyond_end(px, py, kind[other], p0[other, 0], p0[other, 1], p1[other, 0], p1[other, 1], angle0[other],
                       span[other], e):
            return capped, n_x, n_y, capped
    return np.inf, n_x, n_y, capped


@njit(cache=True)
def wall_distance(px, py, w, kind, p0, p1, angle0, span, caps, side, neighbour, neighbour_end, corner):
    """Compiled :meth:`~pydem_edu.walls.WallArrays.distance_and_gap` for one point and wall ``w``:
    (distance with open ends, n_x, n_y, distance with every end capped)."""
    result = _local_distance(px, py, kind[w], p0[w, 0], p0[w, 1], p1[w, 0], p1[w, 1], angle0[w], span[w], caps[w, 0],
                             caps[w, 1], side[w], True)
    if result[4] < 0:
        return result[0], result[1], result[2], result[3]
    return _at_joint(px, py, w, result, kind, p0, p1, angle0, span, caps, side, neighbour, neighbour_end, corner)


@njit(cache=True)
def disc_walls(x, y, row_disc, row_wall, run_start, radius, kind, p0, p1, angle0, span, caps, side, neighbour,
               neighbour_end, corner, signed):
    """Compiled :func:`~pydem_edu.contacts.narrow_phase.disc_walls`:
    (runs in contact, overlap, n_x, n_y, wall touched, signed overlap of every run)."""
    n_runs = run_start.shape[0]
    n_rows = row_disc.shape[0]
    rows, overlap, normal_x, normal_y, signed_overlap = _geometry_buffers(n_runs, signed)
    touched = np.empty(n_runs, dtype=np.int64)
    count = 0
    for k in range(n_runs):
        stop = run_start[k + 1] if k + 1 < n_runs else n_rows
        disc = row_disc[run_start[k]]
        px = x[disc]
        py = y[disc]
        best = -np.inf
        best_gap = -np.inf
        best_x = 0.0
        best_y = 0.0
        best_wall = -1
        for i in range(run_start[k], stop):
            w = row_wall[i]
            result = _local_distance(px, py, kind[w], p0[w, 0], p0[w, 1], p1[w, 0], p1[w, 1], angle0[w], span[w],
                                     caps[w, 0], caps[w, 1], side[w], True)
            if result[4] < 0:
                distance, n_x, n_y, capped = result[0], result[1], result[2], result[3]
            else:
                distance, n_x, n_y, capped = _at_joint(px, py, w, result, kind, p0, p1, angle0, span, caps, side,
                                                       neighbour, neighbour_end, corner)
            u = radius[k] - distance
            if u > best:
                best = u
                best_x = n_x
                best_y = n_y
                best_wall = w
            best_gap = max(best_gap, radius[k] - capped)
        if signed:
            signed_overlap[k] = best_gap
        if best > 0.0:
            rows[count] = k
            overlap[count] = best
            normal_x[count] = best_x
            normal_y[count] = best_y
            touched[count] = best_wall
            count += 1
    return rows[:count], overlap[:count], normal_x[:count], normal_y[:count], touched[:count], signed_overlap


@njit(cache=True)
def contact_forces(is_wall, rows, overlap, normal_x, normal_y, signed_overlap,
                   first, second, body_first, body_second, radius_first, radius_sum, smaller_radius,
                   kn, ks, tan_friction, effective_mass,
                   x, y, arm_x, arm_y, velocity, omega,
                   history, previous_rows, normal_fields, tangential_fields, track_energy,
                   normal_code, normal_p0, normal_p1, tangential_code, tangential_p0, slip_from_elastic,
                   dt, increment_dt, max_overlap_fraction, force, moment):
    """Forces of one contact set, added to ``force`` (n_bodies, 2) and ``moment`` (n_bodies,) in place.

    Same arithmetic as ``ContactStage.forces`` (see there for the equations).  Returns
    (history, F_n, F_s, contact point x, contact point y, normal work, shear work, stored
    normal energy, stored shear energy, index of the worst overlap past max_overlap_fraction or -1).

    The history is updated in place, row by row: each contact's row gets its new values, and the
    rows of the contacts of the last evaluation that have opened (``previous_rows``, ascending)
    are set to zero (:func:`_clear_opened`), which is what the NumPy path's fresh array holds
    there.  No (fields x candidates) array is made and zeroed every step.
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
        h_normal = history[0, row] if normal_fields else 0.0
        h_normal_2 = history[1, row] if normal_fields > 1 else 0.0
        h_tangential = history[normal_fields, row] if tangential_fields else 0.0
        f_n, h_normal, h_normal_2, stored_n = _normal(normal_code, normal_p0, normal_p1, u, overlap_increment,
                                                      normal_rate, kn[row], effective_mass[row], dt, h_normal,
                                                      h_normal_2)
        # the slip test's normal force (ContactModel.slip_limit_force): applied, or the elastic K_n U_n
        f_slip = kn[row] * max(u, 0.0) if slip_from_elastic else f_n
        f_s, h_tangential, stored_s = _tangential(tangential_code, tangential_p0, shear_increment, ks[row],
                                                  tan_friction[row], f_slip, h_tangential)
        ratio = u / smaller_radius[row]
        if ratio > worst_ratio:
            worst_ratio = ratio
            worst = k
        if track_energy:  # the work on the normal spring from the last evaluation to this one
            work_normal += 0.5 * (history[i_overlap + 1, row] + f_n) * (signed_overlap[row] - old_overlap)
            work_shear -= 0.5 * (history[i_overlap + 2, row] + f_s) * shear_increment
        if normal_fields:
            new_history[0, row] = h_normal
        if normal_fields > 1:
            new_history[1, row] = h_normal_2
        if tangential_fields:
            new_history[normal_fields, row] = h_tangential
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
    work_normal += _clear_opened(history, rows, previous_rows, signed_overlap, i_overlap, track_energy)
    return (new_history, normal_force, shear_force, point_x, point_y, work_normal, work_shear,
            stored_normal_sum, stored_shear_sum, worst)


@njit(cache=True)
def _clear_opened(history, rows, previous_rows, signed_overlap, i_overlap, track_energy):
    """Zero the history rows of the contacts that have opened since the last evaluation (in
    ``previous_rows``, not in ``rows``; both ascending) and return the ledger's normal work on them
    (their last force over the displacement to the gap); with the ledger, every candidate's overlap
    field becomes its signed overlap (the gap, < 0, of a non-contact)."""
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
        for i in range(history.shape[1]):
            history[i_overlap, i] = signed_overlap[i]
    return work_normal


@njit(cache=True, parallel=True)
def contact_forces_parallel(is_wall, rows, overlap, normal_x, normal_y, signed_overlap,
                    first, second, body_first, body_second, radius_first, radius_sum, smaller_radius,
                    kn, ks, tan_friction, effective_mass,
                    x, y, arm_x, arm_y, velocity, omega,
                    history, previous_rows, normal_fields, tangential_fields, track_energy,
                    normal_code, normal_p0, normal_p1, tangential_code, tangential_p0, slip_from_elastic,
                    dt, increment_dt, max_overlap_fraction, force, moment):
    """:func:`contact_forces` on Numba's threads (``Simulation(threads=N)``), the same result bit for bit.

    The same per-contact arithmetic in two passes: (1) each contact on its own (the laws, its
    history row, its force and moments), a ``prange`` loop (contacts write distinct history rows:
    no race); (2) the sums onto the bodies and the ledger in contact order, the order of
    :func:`contact_forces`'s one pass, so the thread count changes nothing
    (``tests/test_compiled_steps.py``).  Kept as a twin rather than one text: on one thread the
    two-pass form costs 18 % more than the one pass (measured, N = 3600), and Numba cannot inline
    a shared per-contact function into a ``prange`` body.
    """
    n_contacts = rows.shape[0]
    new_history = history  # updated in place, row by row (contact_forces)
    i_overlap = normal_fields + tangential_fields
    has_arms = arm_x.shape[0] > 0
    normal_force = np.empty(n_contacts)
    shear_force = np.empty(n_contacts)
    point_x = np.empty(n_contacts)
    point_y = np.empty(n_contacts)
    force_x = np.empty(n_contacts)
    force_y = np.empty(n_contacts)
    moment_a = np.empty(n_contacts)
    moment_b = np.empty(n_contacts)
    ratio = np.empty(n_contacts)
    n_ledger = n_contacts if track_energy else 0
    shear_work = np.empty(n_ledger)
    normal_work = np.empty(n_ledger)
    stored_normal = np.empty(n_ledger)
    stored_shear = np.empty(n_ledger)
    for k in prange(n_contacts):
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
        h_normal = history[0, row] if normal_fields else 0.0
        h_normal_2 = history[1, row] if normal_fields > 1 else 0.0
        h_tangential = history[normal_fields, row] if tangential_fields else 0.0
        f_n, h_normal, h_normal_2, stored_n = _normal(normal_code, normal_p0, normal_p1, u, overlap_increment,
                                                      normal_rate, kn[row], effective_mass[row], dt, h_normal,
                                                      h_normal_2)
        # the slip test's normal force (ContactModel.slip_limit_force): applied, or the elastic K_n U_n
        f_slip = kn[row] * max(u, 0.0) if slip_from_elastic else f_n
        f_s, h_tangential, stored_s = _tangential(tangential_code, tangential_p0, shear_increment, ks[row],
                                                  tan_friction[row], f_slip, h_tangential)
        ratio[k] = u / smaller_radius[row]
        if track_energy:  # read before the row is overwritten
            normal_work[k] = 0.5 * (history[i_overlap + 1, row] + f_n) * (signed_overlap[row] - old_overlap)
            shear_work[k] = 0.5 * (history[i_overlap + 2, row] + f_s) * shear_increment
        if normal_fields:
            new_history[0, row] = h_normal
        if normal_fields > 1:
            new_history[1, row] = h_normal_2
        if tangential_fields:
            new_history[normal_fields, row] = h_tangential
        new_history[i_overlap, row] = u
        if track_energy:
            new_history[i_overlap + 1, row] = f_n
            new_history[i_overlap + 2, row] = f_s
            new_history[i_overlap + 3, row] = stored_n
            new_history[i_overlap + 4, row] = stored_s
            stored_normal[k] = stored_n
            stored_shear[k] = stored_s
        normal_force[k] = f_n
        shear_force[k] = f_s
        point_x[k] = x[disc_a] - n_x * reach_a
        point_y[k] = y[disc_a] - n_y * reach_a
        f_x = f_n * n_x - f_s * n_y
        f_y = f_n * n_y + f_s * n_x
        force_x[k] = f_x
        force_y[k] = f_y
        moment_a[k] = a_x * f_y - a_y * f_x
        moment_b[k] = b_y * f_x - b_x * f_y
    # reduce onto the bodies in contact order (Newton's third law for the second body), and the ledger
    work_normal = 0.0
    work_shear = 0.0
    stored_normal_sum = 0.0
    stored_shear_sum = 0.0
    worst = -1
    worst_ratio = max_overlap_fraction
    for k in range(n_contacts):
        if ratio[k] > worst_ratio:
            worst_ratio = ratio[k]
            worst = k
        row = rows[k]
        a = body_first[row]
        force[a, 0] += force_x[k]
        force[a, 1] += force_y[k]
        moment[a] += moment_a[k]
        if not is_wall:
            b = body_second[row]
            force[b, 0] -= force_x[k]
            force[b, 1] -= force_y[k]
            moment[b] += moment_b[k]
        if track_energy:
            work_normal += normal_work[k]
            work_shear -= shear_work[k]
            stored_normal_sum += stored_normal[k]
            stored_shear_sum += stored_shear[k]
    work_normal += _clear_opened(history, rows, previous_rows, signed_overlap, i_overlap, track_energy)
    return (new_history, normal_force, shear_force, point_x, point_y, work_normal, work_shear,
            stored_normal_sum, stored_shear_sum, worst)
