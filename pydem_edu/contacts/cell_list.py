"""The compiled broad phase: a sorted cell list for the Verlet list, and the history carry-over.

The NumPy broad phase (:class:`~pydem_edu.contacts.neighbours.NeighbourList` with
``search="kdtree"``) finds the candidate pairs with SciPy's k-d tree and filters them with
whole-array expressions.  This module finds the same set, in the same order, in compiled loops:

1. **Cells.** The plane is cut into square cells of side ``c = 2 r_max + skin`` [m], so that two
   discs closer than ``skin`` (surface to surface) lie in the same cell or in adjacent ones.  The
   cells are not allocated as a grid (an avalanche spread over 1.5 km would need a million): each
   occupied cell is hashed into a table of about 2n buckets, and the discs are sorted by bucket
   with a counting sort (O(n), no comparison sort).
2. **Pairs.** For each disc i, the discs j > i of the nine cells around it (its own included) are
   tested; a disc of another cell that shares a bucket is skipped by its cell coordinates.  A pair
   is a candidate when its surface gap is below the skin,
   ``hypot(x_a - x_b, y_a - y_b) - R_a - R_b < skin``, its discs belong to different bodies, not
   both are fixed, and it is not a bond (``excluded`` keys).
3. **Order.** Each disc's partners are sorted (a few, by insertion), so the candidates come out
   sorted by their pair key ``a * n + b`` (a < b), the order of the NumPy path: both paths give
   the same arrays bit for bit.

:func:`carry_history` moves each surviving candidate's history values to its new row by a merge
of the two sorted key lists (one pass, no search), and :func:`moved_more_than` is the rebuild rule.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from pydem_edu.compiled.geometry import _at_joint, _local_distance


@njit(cache=True)
def _is_excluded(key, excluded):
    """True if ``key`` is in the ascending array ``excluded`` (binary search)."""
    low, high = 0, excluded.shape[0]
    while low < high:
        middle = (low + high) // 2
        if excluded[middle] < key:
            low = middle + 1
        else:
            high = middle
    return low < excluded.shape[0] and excluded[low] == key


@njit(cache=True, inline="always")
def _bucket(column, row, mask):
    """The hash-table bucket of cell (column, row): a spatial hash (two large odd primes)."""
    return ((column * 73856093) ^ (row * 19349663)) & mask


@njit(cache=True)
def candidate_pairs(x, y, radius, body, fixed, excluded, skin):
    """Candidate disc pairs (a, b), a < b, sorted by a * n + b, of surface gap below ``skin`` [m].

    ``x``, ``y``, ``radius`` [m] per disc; ``body`` the body row of each disc (pairs within one
    body are left out); ``fixed`` per disc (pairs of two fixed discs are left out); ``excluded``
    ascending pair keys a * n + b to leave out (the bonds).  Returns (a, b) as int64 arrays.
    """
    n = x.shape[0]
    if n < 2:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    table = _cell_table(x, y, radius, body, fixed, skin)
    return _pairs_of_discs(0, n, x, y, radius, body, fixed, excluded, skin, table)


@njit(cache=True, parallel=True)
def candidate_pairs_parallel(x, y, radius, body, fixed, excluded, skin):
    """:func:`candidate_pairs` on Numba's threads (``Simulation(threads > 1)``): the discs are cut into
    fixed pieces, each piece's pairs found as the serial search finds them, then joined in piece
    order: the same arrays, bit for bit."""
    n = x.shape[0]
    if n < 2:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    table = _cell_table(x, y, radius, body, fixed, skin)
    pieces = 16
    found = np.zeros(pieces + 1, dtype=np.int64)
    firsts = [np.zeros(0, dtype=np.int64) for _ in range(pieces)]
    seconds = [np.zeros(0, dtype=np.int64) for _ in range(pieces)]
    for piece in prange(pieces):
        start, stop = (piece * n) // pieces, ((piece + 1) * n) // pieces
        firsts[piece], seconds[piece] = _pairs_of_discs(start, stop, x, y, radius, body, fixed, excluded, skin, table)
        found[piece + 1] = firsts[piece].shape[0]
    for piece in range(pieces):
        found[piece + 1] += found[piece]
    first = np.empty(found[pieces], dtype=np.int64)
    second = np.empty(found[pieces], dtype=np.int64)
    for piece in prange(pieces):
        first[found[piece]:found[piece + 1]] = firsts[piece]
        second[found[piece]:found[piece + 1]] = seconds[piece]
    return first, second


@njit(cache=True)
def _cell_table(x, y, radius, body, fixed, skin):
    """The hashed cell list of the discs: (column, row, bucket start, members, and the members' x, y,
    radius, cell, body, fixed in member order, so that the search reads memory in sequence, the hash
    mask, the cell code stride)."""
    n = x.shape[0]
    cell = 2.0 * radius.max() + skin
    x_min, y_min = x.min(), y.min()
    size = 1
    while size < 2 * n:
        size *= 2
    mask = size - 1
    column = np.empty(n, dtype=np.int64)
    row = np.empty(n, dtype=np.int64)
    bucket = np.empty(n, dtype=np.int64)
    count = np.zeros(size + 1, dtype=np.int64)
    for i in range(n):
        column[i] = int((x[i] - x_min) / cell) + 1  # >= 1: the cells around stay >= 0
        row[i] = int((y[i] - y_min) / cell) + 1
        bucket[i] = _bucket(column[i], row[i], mask)
        count[bucket[i] + 1] += 1
    for b in range(size):  # counting sort of the discs by bucket: members[start[b]:start[b + 1]]
        count[b + 1] += count[b]
    start = count.copy()
    members = np.empty(n, dtype=np.int64)
    for i in range(n):
        members[count[bucket[i]]] = i
        count[bucket[i]] += 1
    stride = np.int64(1) << 31
    member_x = np.empty(n)
    member_y = np.empty(n)
    member_radius = np.empty(n)
    member_cell = np.empty(n, dtype=np.int64)
    member_body = np.empty(n, dtype=np.int64)
    member_fixed = np.empty(n, dtype=np.bool_)
    for m in range(n):
        j = members[m]
        member_x[m], member_y[m], member_radius[m] = x[j], y[j], radius[j]
        member_cell[m] = column[j] * stride + row[j]
        member_body[m], member_fixed[m] = body[j], fixed[j]
    return (column, row, start, members, member_x, member_y, member_radius, member_cell, member_body, member_fixed,
            mask, stride)


@njit(cache=True)
def _pairs_of_discs(first_disc, end_disc, x, y, radius, body, fixed, excluded, skin, table):
    """The candidate pairs (a, b), a < b, of the discs a in ``first_disc:end_disc``, sorted by key."""
    n = x.shape[0]
    (column, row, start, members, member_x, member_y, member_radius, member_cell, member_body, member_fixed, mask,
     stride) = table
    capacity = 8 * (end_disc - first_disc) + 8
    first = np.empty(capacity, dtype=np.int64)
    second = np.empty(capacity, dtype=np.int64)
    found = 0
    near = np.empty(64, dtype=np.int64)  # the partners of one disc, sorted before they are stored
    margin = 1.0 + 1.0e-9  # the squared-distance pre-test keeps every pair the exact test keeps
    for i in range(first_disc, end_disc):
        n_near = 0
        x_i, y_i, radius_i, body_i, fixed_i = x[i], y[i], radius[i], body[i], fixed[i]
        for dc in range(-1, 2):
            for dr in range(-1, 2):
                c, r = column[i] + dc, row[i] + dr
                target = c * stride + r
                b = _bucket(c, r, mask)
                for m in range(start[b], start[b + 1]):
                    if member_cell[m] != target:  # another cell hashed into this bucket
                        continue
                    j = members[m]
                    if j <= i:  # each pair once
                        continue
                    dx = x_i - member_x[m]
                    dy = y_i - member_y[m]
                    reach = (radius_i + member_radius[m] + skin) * margin
                    if dx * dx + dy * dy > reach * reach:
                        continue
                    if body_i == member_body[m] or (fixed_i and member_fixed[m]):
                        continue
                    gap = math.hypot(dx, dy) - radius_i - member_radius[m]
                    if not gap < skin:
                        continue
                    if excluded.shape[0] and _is_excluded(i * n + j, excluded):
                        continue
                    if n_near == near.shape[0]:
                        grown = np.empty(2 * n_near, dtype=np.int64)
                        grown[:n_near] = near
                        near = grown
                    near[n_near] = j
                    n_near += 1
        for k in range(1, n_near):  # insertion sort: a handful of partners
            value = near[k]
            position = k - 1
            while position >= 0 and near[position] > value:
                near[position + 1] = near[position]
                position -= 1
            near[position + 1] = value
        if found + n_near > capacity:
            capacity = 2 * (found + n_near)
            grown_first = np.empty(capacity, dtype=np.int64)
            grown_second = np.empty(capacity, dtype=np.int64)
            grown_first[:found] = first[:found]
            grown_second[:found] = second[:found]
            first, second = grown_first, grown_second
        for k in range(n_near):
            first[found] = i
            second[found] = near[k]
            found += 1
    return first[:found].copy(), second[:found].copy()


@njit(cache=True)
def carry_history(old_keys, old_values, new_keys):
    """History values (n_fields, len(new_keys)) for the new candidates: a survivor's old values, else 0.

    Both key arrays must be ascending (the engine keeps its candidates sorted by key).
    """
    n_fields = old_values.shape[0]
    values = np.zeros((n_fields, new_keys.shape[0]))
    i = 0
    for j in range(new_keys.shape[0]):
        while i < old_keys.shape[0] and old_keys[i] < new_keys[j]:
            i += 1
        if i < old_keys.shape[0] and old_keys[i] == new_keys[j]:
            for f in range(n_fields):
                values[f, j] = old_values[f, i]
    return values


@njit(cache=True)
def moved_more_than(x, y, reference, limit):
    """True if some disc moved more than ``limit`` [m] from its ``reference`` (n, 2) position."""
    limit2 = limit * limit
    for i in range(x.shape[0]):
        dx = x[i] - reference[i, 0]
        dy = y[i] - reference[i, 1]
        if dx * dx + dy * dy > limit2:
            return True
    return False


@njit(cache=True)
def pair_properties(first, second, disc_body, radius, kn, ks, tan_friction, inverse_mass):
    """The per-candidate numbers of disc pairs (first[k], second[k]), in one pass (eqs 1-3).

    Returns (body_first, body_second, radius_first, radius_sum, smaller_radius, K_n, K_s,
    tan(phi_m), effective mass): K = k_a k_b / (k_a + k_b) in series (eqs 1-2), phi_m the smaller
    friction angle (eq 3), m_eff = 1 / (1/m_a + 1/m_b) [kg]; the same arithmetic as the NumPy
    expressions of ``DiscPairContacts.set_candidates`` (:mod:`pydem_edu.stages.contacts`).
    """
    n = first.shape[0]
    body_first = np.empty(n, dtype=np.int64)
    body_second = np.empty(n, dtype=np.int64)
    radius_first = np.empty(n)
    radius_sum = np.empty(n)
    smaller_radius = np.empty(n)
    kn_pair = np.empty(n)
    ks_pair = np.empty(n)
    tan_pair = np.empty(n)
    effective_mass = np.empty(n)
    for k in range(n):
        a, b = first[k], second[k]
        body_first[k] = disc_body[a]
        body_second[k] = disc_body[b]
        radius_first[k] = radius[a]
        radius_sum[k] = radius[a] + radius[b]
        smaller_radius[k] = min(radius[a], radius[b])
        kn_pair[k] = kn[a] * kn[b] / (kn[a] + kn[b])
        ks_pair[k] = ks[a] * ks[b] / (ks[a] + ks[b])
        tan_pair[k] = min(tan_friction[a], tan_friction[b])
        effective_mass[k] = 1.0 / (inverse_mass[disc_body[a]] + inverse_mass[disc_body[b]])
    return (body_first, body_second, radius_first, radius_sum, smaller_radius, kn_pair, ks_pair, tan_pair,
            effective_mass)


@njit(cache=True)
def wall_candidates(x, y, radius, fixed, skin, kind, p0, p1, angle0, span, caps, side, neighbour, neighbour_end,
                    corner):
    """(disc rows, wall rows) of the mobile discs whose capped distance to a wall is below R + ``skin`` [m].

    Every (disc, wall) pair is tested, disc by disc and wall by wall (the NumPy broad phase's
    order), with the compiled twin of the wall distance
    (:func:`~pydem_edu.compiled.geometry.wall_distance`, every end capped): a disc deep under a
    one-sided bed stays a candidate, as in the NumPy path.
    """
    n, n_walls = x.shape[0], kind.shape[0]
    disc_rows = np.empty(n * n_walls, dtype=np.int64)
    wall_rows = np.empty(n * n_walls, dtype=np.int64)
    found = 0
    for i in range(n):
        if fixed[i]:
            continue
        for w in range(n_walls):
            # the wall's own numbers as scalars (no arrays cross the call); past an open end the capped
            # distance depends on the joined wall only for a disc sunk under the bed there (rare)
            result = _local_distance(x[i], y[i], kind[w], p0[w, 0], p0[w, 1], p1[w, 0], p1[w, 1], angle0[w], span[w],
                                     caps[w, 0], caps[w, 1], side[w], True)
            capped = result[3]
            if result[5]:
                capped = _at_joint(x[i], y[i], w, result, kind, p0, p1, angle0, span, caps, side, neighbour,
                                   neighbour_end, corner)[3]
            if capped - radius[i] < skin:
                disc_rows[found] = i
                wall_rows[found] = w
                found += 1
    return disc_rows[:found].copy(), wall_rows[:found].copy()
