"""The compiled narrow phase: disc-disc and disc-wall geometry, one contact at a time.

Compiled twins of :func:`~pydem_edu.contacts.narrow_phase.disc_pairs`,
:func:`~pydem_edu.contacts.narrow_phase.disc_walls` and
:meth:`~pydem_edu.walls.WallArrays.distance_and_gap` (``tests/test_compiled_kernel.py`` checks
them against the NumPy text).  They know no contact law, so they are compiled once for every
law; the laws enter in :mod:`pydem_edu.compiled.step_template`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: the wall kinds (``Wall.kind``) the compiled wall geometry has a branch for: Segment 0, Arc 1
WALL_KIND_CODES = (0, 1)


@njit(cache=True)
def _geometry_buffers(n, signed):
    """Room for n contacts: (rows, overlap, n_x, n_y, signed overlap of every candidate or empty)."""
    return np.empty(n, dtype=np.int64), np.empty(n), np.empty(n), np.empty(n), np.empty(n if signed else 0)


@njit(cache=True)
def disc_pairs(x, y, first, second, radius_sum, signed):
    """Compiled :func:`~pydem_edu.contacts.narrow_phase.disc_pairs`: (rows, overlap, n_x, n_y, signed overlap)."""
    n = first.shape[0]
    rows, overlap, normal_x, normal_y, signed_overlap = _geometry_buffers(n, signed)
    count = disc_pairs_range(x, y, first, second, radius_sum, signed, 0, n, rows, overlap, normal_x, normal_y,
                             signed_overlap)
    return rows[:count], overlap[:count], normal_x[:count], normal_y[:count], signed_overlap


@njit(cache=True)
def disc_pairs_range(x, y, first, second, radius_sum, signed, start, stop, rows, overlap, normal_x, normal_y,
                     signed_overlap):
    """:func:`disc_pairs` of the candidates ``start:stop``, in place: their contacts are written to
    ``rows``, ``overlap``, ``normal_x``, ``normal_y`` from index ``start`` on, and (``signed``) every
    candidate's signed overlap to ``signed_overlap[start:stop]``; returns the number of contacts.
    Each part of the pairs writes its own slice: parts can run on separate threads."""
    count = start
    for i in range(start, stop):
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
    return count - start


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
