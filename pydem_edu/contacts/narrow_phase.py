"""Narrow phase: which candidate pairs touch, by how much, and along which normal.

Works on the x and y coordinates as separate 1-D arrays (gathers from 1-D arrays are several
times faster than from (n, 2) arrays), and computes square roots and normals only for the
pairs in contact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pydem_edu.walls import WallArrays


@dataclass
class ContactGeometry:
    """The candidates in contact (one entry per contact).

    rows : candidate rows in contact; overlap U_n > 0 [m]; normal_x, normal_y : unit normal
    pointing from the second body (or the wall) to the first disc.
    signed_overlap : overlap of every candidate (< 0: the gap) if it was asked for, else None.
    wall : for disc-wall contacts, the wall row touched (one of the candidate surface's walls).
    """

    rows: np.ndarray
    overlap: np.ndarray
    normal_x: np.ndarray
    normal_y: np.ndarray
    signed_overlap: np.ndarray | None = None
    wall: np.ndarray | None = None


def disc_pairs(
    x: np.ndarray, y: np.ndarray, first: np.ndarray, second: np.ndarray, radius_sum: np.ndarray,
    signed_overlap: bool = False,
) -> ContactGeometry:
    """Overlap U = r_a + r_b - |x_a - x_b| of candidate disc pairs, for those with U > 0."""
    dx = x[first] - x[second]
    dy = y[first] - y[second]
    distance_squared = dx * dx + dy * dy
    rows = np.flatnonzero(distance_squared < radius_sum * radius_sum)
    distance = np.sqrt(distance_squared[rows])
    safe = np.where(distance > 0.0, distance, 1.0)
    geometry = ContactGeometry(rows, radius_sum[rows] - distance, dx[rows] / safe, dy[rows] / safe)
    if signed_overlap:
        geometry.signed_overlap = radius_sum - np.sqrt(distance_squared)
    return geometry


def disc_walls(
    x: np.ndarray, y: np.ndarray, row_disc: np.ndarray, row_wall: np.ndarray, run_start: np.ndarray,
    radius: np.ndarray, walls: WallArrays, signed_overlap: bool = False,
) -> ContactGeometry:
    """Overlap U = r - distance of candidate disc-surface pairs, for those with U > 0.

    The candidates are *runs* of (disc, wall) rows: rows ``run_start[k]`` up to the next run's
    start hold one disc and the walls of one surface near it (:class:`~pydem_edu.walls.WallArrays`);
    ``radius`` is the disc radius of each run.  A run's contact is its wall of largest overlap
    (past an open end the distance is infinite), reported in ``wall``.  The signed overlap of a
    run (if asked for) uses the distance with every end capped: the true gap once a disc has left
    the surface past an end.
    """
    n_runs = len(run_start)
    if n_runs == 0:
        empty = np.zeros(0)
        ints = np.zeros(0, dtype=np.int64)
        return ContactGeometry(ints, empty, empty, empty, empty if signed_overlap else None, wall=ints)
    points = np.column_stack([x[row_disc], y[row_disc]])
    distance, normal, capped = walls.distance_and_gap(points, row_wall)
    lengths = np.diff(np.append(run_start, len(row_disc)))
    run_radius = np.repeat(radius, lengths)
    overlap_rows = run_radius - distance  # -inf past an open end
    best = np.maximum.reduceat(overlap_rows, run_start)
    rows = np.flatnonzero(best > 0.0)
    # the first row of each run that reaches the run's largest overlap (every run reaches its own)
    hit = np.flatnonzero(overlap_rows == np.repeat(best, lengths))
    first_hit = hit[np.unique(np.repeat(np.arange(n_runs), lengths)[hit], return_index=True)[1]]
    chosen = first_hit[rows]
    geometry = ContactGeometry(rows, best[rows], normal[chosen, 0], normal[chosen, 1], wall=row_wall[chosen])
    if signed_overlap:
        geometry.signed_overlap = np.maximum.reduceat(run_radius - capped, run_start)
    return geometry
