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
from numba import njit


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
    cell = 2.0 * radius.max() + skin
    x_min, y_min = x.min(), y.min()
    size = 1
    while size < 2 * n:
        size *= 2
    mask = size - 1
    column = np.empty(n, dtype=np.int64)
    row = np.empty(n, dtype=np.int64)
    count = np.zeros(size + 1, dtype=np.int64)
    for i in range(n):
        column[i] = int((x[i] - x_min) / cell) + 1  # >= 1: the cells around stay >= 0
        row[i] = int((y[i] - y_min) / cell) + 1
        count[_bucket(column[i], row[i], mask) + 1] += 1
    for b in range(size):  # counting sort of the discs by bucket: members[start[b]:start[b + 1]]
        count[b + 1] += count[b]
    start = count.copy()
    members = np.empty(n, dtype=np.int64)
    for i in range(n):
        b = _bucket(column[i], row[i], mask)
        members[count[b]] = i
        count[b] += 1

    capacity = 8 * n
    first = np.empty(capacity, dtype=np.int64)
    second = np.empty(capacity, dtype=np.int64)
    found = 0
    near = np.empty(64, dtype=np.int64)  # the partners of one disc, sorted before they are stored
    for i in range(n):
        n_near = 0
        for dc in range(-1, 2):
            for dr in range(-1, 2):
                c, r = column[i] + dc, row[i] + dr
                b = _bucket(c, r, mask)
                for m in range(start[b], start[b + 1]):
                    j = members[m]
                    if j <= i or column[j] != c or row[j] != r:  # each pair once; another cell in the bucket
                        continue
                    if body[i] == body[j] or (fixed[i] and fixed[j]):
                        continue
                    gap = math.hypot(x[i] - x[j], y[i] - y[j]) - radius[i] - radius[j]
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
