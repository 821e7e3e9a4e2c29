"""Area, centroid and polar moment of a union of overlapping discs (unit thickness).

The union's boundary is made of circular arcs: the parts of each circle that lie inside no other
disc.  Green's theorem turns the area integrals into integrals along those arcs,

    A   = 1/2 \\oint (x dy - y dx)
    S_x = \\iint x dA = 1/2 \\oint x^2 dy,      S_y = \\iint y dA = -1/2 \\oint y^2 dx
    J_0 = \\iint (x^2 + y^2) dA = 1/3 \\oint (x^3 dy - y^3 dx)

each integrand a trigonometric polynomial of degree <= 4 along an arc, which 24-point
Gauss-Legendre quadrature integrates to round-off.  This runs once per body at set-up.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(24)


@dataclass(frozen=True)
class AreaProperties:
    """area [m^2], centroid (2,) [m], polar second moment about the centroid [m^4]."""

    area: float
    centroid: np.ndarray
    polar_moment: float


def _visible_arcs(centers: np.ndarray, radii: np.ndarray, i: int) -> list[tuple[float, float]]:
    """Angular intervals (t0, t1) of circle i that lie outside every other disc."""
    c_i, r_i = centers[i], radii[i]
    cuts = [0.0, 2.0 * np.pi]
    for j in range(len(radii)):
        if j == i:
            continue
        d_vec = centers[j] - c_i
        d = float(np.hypot(*d_vec))
        if d + r_i <= radii[j] and not (d == 0.0 and r_i == radii[j] and j > i):
            return []  # circle i is inside disc j (identical circles: keep the first)
        if d >= r_i + radii[j] or d <= abs(r_i - radii[j]):
            continue
        alpha = np.arctan2(d_vec[1], d_vec[0])
        beta = np.arccos(np.clip((r_i**2 + d**2 - radii[j] ** 2) / (2.0 * r_i * d), -1.0, 1.0))
        cuts.extend([(alpha - beta) % (2.0 * np.pi), (alpha + beta) % (2.0 * np.pi)])
    cuts = np.unique(cuts)
    arcs = []
    for t0, t1 in itertools.pairwise(cuts):
        mid = 0.5 * (t0 + t1)
        point = c_i + r_i * np.array([np.cos(mid), np.sin(mid)])
        others = [j for j in range(len(radii)) if j != i]
        if others:
            gaps = np.hypot(*(centers[others] - point).T) - radii[others]
            if np.any(gaps < -1e-12 * r_i):
                continue
        arcs.append((float(t0), float(t1)))
    return arcs


def union_of_discs(centers: np.ndarray, radii: np.ndarray) -> AreaProperties:
    """Exact area properties of the union of discs (centres (n, 2) [m], radii (n,) [m])."""
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    radii = np.asarray(radii, dtype=float).reshape(-1)
    area = first_x = first_y = polar = 0.0
    for i in range(len(radii)):
        for t0, t1 in _visible_arcs(centers, radii, i):
            half = 0.5 * (t1 - t0)
            t = t0 + half * (_NODES + 1.0)
            w = _WEIGHTS * half
            x = centers[i, 0] + radii[i] * np.cos(t)
            y = centers[i, 1] + radii[i] * np.sin(t)
            dx = -radii[i] * np.sin(t)
            dy = radii[i] * np.cos(t)
            area += 0.5 * np.sum(w * (x * dy - y * dx))
            first_x += 0.5 * np.sum(w * x * x * dy)
            first_y += -0.5 * np.sum(w * y * y * dx)
            polar += np.sum(w * (x**3 * dy - y**3 * dx)) / 3.0
    centroid = np.array([first_x, first_y]) / area
    return AreaProperties(area, centroid, polar - area * float(centroid @ centroid))


def sum_of_discs(centers: np.ndarray, radii: np.ndarray) -> AreaProperties:
    """PFC's clump convention: every disc counted whole, overlaps counted twice."""
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    radii = np.asarray(radii, dtype=float).reshape(-1)
    areas = np.pi * radii**2
    area = float(areas.sum())
    centroid = (areas[:, None] * centers).sum(axis=0) / area
    offsets = centers - centroid
    polar = float(np.sum(0.5 * areas * radii**2 + areas * np.sum(offsets**2, axis=1)))
    return AreaProperties(area, centroid, polar)
