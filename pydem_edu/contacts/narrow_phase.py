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
    """

    rows: np.ndarray
    overlap: np.ndarray
    normal_x: np.ndarray
    normal_y: np.ndarray
    signed_overlap: np.ndarray | None = None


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
    x: np.ndarray, y: np.ndarray, disc: np.ndarray, wall: np.ndarray, radius: np.ndarray, walls: WallArrays,
    signed_overlap: bool = False,
) -> ContactGeometry:
    """Overlap U = r - distance to the wall of candidate disc-wall pairs, for those with U > 0.

    Past an open wall end the distance is infinite; the signed overlap is then reported as 0.
    """
    if len(disc) == 0:
        empty = np.zeros(0)
        return ContactGeometry(np.zeros(0, dtype=np.int64), empty, empty, empty, empty if signed_overlap else None)
    points = np.column_stack([x[disc], y[disc]])
    distance, normal = walls.distance(points, wall)
    overlap_all = radius - distance
    rows = np.flatnonzero(overlap_all > 0.0)
    geometry = ContactGeometry(rows, overlap_all[rows], normal[rows, 0], normal[rows, 1])
    if signed_overlap:
        geometry.signed_overlap = np.where(np.isfinite(overlap_all), overlap_all, 0.0)
    return geometry
