"""Deposit measurements of the paper's section 3.1 (Table 2), as pure functions of positions.

Definitions (paper section 3.1 and Table 2 footnote; docs/paper-notes.md, measurements; choices
marked *):

* X_front: the particles sorted by x are walked forward from the median particle*; the first gap
  wider than 40 mean particle diameters ends the deposit, X_front is the last particle before it.
* X_rear: likewise walked backward with a gap of 7.5 mean diameters.
* Lf = X_front - X_rear, the deposit length.
* L = X_front - x of the upslope corner of the initial mass; F = atan(H / L), the Fahrboeschung,
  H the drop from that corner to the bed under X_front (on Figure 2's site: the corner's height
  above the horizontal plane).
* G = atan((y_Gi - y_Gf) / (x_Gf - x_Gi)), the travel angle of the centre of mass; G_f is the
  centre of the deposit's particles (X_rear <= x <= X_front; "the final deposit").
* sigma: root-mean-square distance of the deposit's particles from their centre* (2-D,
  unweighted; Table 2's footnote: "the particle distribution in the deposit").
* Tf: the largest distance from the bed of a particle's outer edge*, over the deposit
  (X_rear <= x <= X_front), i.e. the thickness measured normal to the bed; the runner counts
  only particles touching something* (a grain in mid-bounce is not deposit).

"Particles" are whatever the caller passes: disc centres, or the centres of mass of clumps and
clusters (``particle_centres``).  Lengths in m, angles in degrees.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from pydem_edu.errors import InputError
from pydem_edu.topography import surface_height
from pydem_edu.walls import Wall, WallArrays


def gap_rule_extent(x: np.ndarray, gap: float) -> tuple[float, float]:
    """(first, last) x reached walking from the median point until a gap wider than ``gap``."""
    xs = np.sort(np.asarray(x, dtype=float))
    if xs.size == 0:
        raise InputError("gap_rule_extent needs at least one particle")
    if gap <= 0:
        raise InputError(f"gap = {gap!r} m must be > 0")
    start = xs.size // 2
    wide = np.flatnonzero(np.diff(xs) > gap)  # gap k lies between xs[k] and xs[k + 1]
    ahead = wide[wide >= start]
    behind = wide[wide < start]
    last = xs[ahead[0]] if ahead.size else xs[-1]
    first = xs[behind[-1] + 1] if behind.size else xs[0]
    return float(first), float(last)


def front_position(x: np.ndarray, mean_diameter: float, gap_diameters: float = 40.0) -> float:
    """X_front [m]: the paper's 40-diameter gap rule, walking forward."""
    return gap_rule_extent(x, gap_diameters * mean_diameter)[1]


def rear_position(x: np.ndarray, mean_diameter: float, gap_diameters: float = 7.5) -> float:
    """X_rear [m]: the paper's 7.5-diameter gap rule, walking backward."""
    return gap_rule_extent(x, gap_diameters * mean_diameter)[0]


def travel_angle(initial_centre: np.ndarray, final_centre: np.ndarray) -> float:
    """G [deg]: slope of the line from G_i to G_f."""
    dx = float(final_centre[0] - initial_centre[0])
    dy = float(initial_centre[1] - final_centre[1])
    return math.degrees(math.atan2(dy, dx))


def spread(points: np.ndarray) -> float:
    """sigma [m]: root-mean-square distance of the points from their centroid."""
    p = np.asarray(points, dtype=float)
    return float(np.sqrt(np.mean(np.sum((p - p.mean(axis=0)) ** 2, axis=1))))


def thickness(points: np.ndarray, radii: np.ndarray, bed: list[Wall]) -> float:
    """Tf [m]: the largest distance from the bed to a particle's outer edge."""
    walls = WallArrays.from_walls(bed)
    p = np.asarray(points, dtype=float)
    n, w = len(p), len(walls)
    distance, _ = walls.distance(np.repeat(p, w, axis=0), np.tile(np.arange(w), n), open_ends=False)
    to_bed = distance.reshape(n, w).min(axis=1)
    return float(np.max(to_bed + np.asarray(radii, dtype=float)))


@dataclass
class DepositMetrics:
    """The deposit columns of Table 2 (m and deg)."""

    X_front: float
    X_rear: float
    L: float
    F: float
    G: float
    sigma: float
    Lf: float
    Tf: float

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def solid_thickness_profile(centres: np.ndarray, radii: np.ndarray, bin_width: float = 10.0) -> tuple[np.ndarray, np.ndarray]:
    """The deposit's solid thickness along x: in each ``bin_width`` [m] wide column, the discs' area
    (sum of pi r^2, m^2 per m of thickness) divided by the width [m].

    A thickness of solid, not of the heap (divide by the packing fraction, about 0.8, for that);
    unlike the highest disc, it is not thrown by the few particles still bouncing.  Returns (x of the
    column centres [m], thickness [m]); columns without a disc are left out.
    """
    column = np.floor(centres[:, 0] / bin_width).astype(int)
    columns, inverse = np.unique(column, return_inverse=True)
    area = np.zeros(len(columns))
    np.add.at(area, inverse, np.pi * radii**2)
    return (columns + 0.5) * bin_width, area / bin_width


def deposit_metrics(
    centres: np.ndarray,
    radii: np.ndarray,
    mean_diameter: float,
    initial_centre: np.ndarray,
    corner: np.ndarray,
    bed: list[Wall],
    masses: np.ndarray | None = None,
    thickness_mask: np.ndarray | None = None,
) -> DepositMetrics:
    """All deposit measurements of Table 2 for particles at ``centres`` with outer radii ``radii``.

    ``initial_centre`` is G_i, ``corner`` the upslope corner of the initial mass (x, H).  G_f is
    the centre of mass when ``masses`` are given (then pass G_i weighted the same way), else
    the mean of the centres.  ``thickness_mask`` (bool per particle) limits Tf to those particles
    (e.g. the ones touching something, not a grain in mid-bounce).
    """
    centres = np.asarray(centres, dtype=float)
    x_rear, x_front = (rear_position(centres[:, 0], mean_diameter), front_position(centres[:, 0], mean_diameter))
    in_deposit = (centres[:, 0] >= x_rear) & (centres[:, 0] <= x_front)
    weights = None if masses is None else np.asarray(masses, dtype=float)[in_deposit]
    final_centre = np.average(centres[in_deposit], axis=0, weights=weights)
    sigma = spread(centres[in_deposit])
    if thickness_mask is not None and np.any(in_deposit & np.asarray(thickness_mask, dtype=bool)):
        in_deposit &= np.asarray(thickness_mask, dtype=bool)
    runout = x_front - float(corner[0])
    return DepositMetrics(
        X_front=x_front,
        X_rear=x_rear,
        L=runout,
        F=math.degrees(math.atan2(float(corner[1]) - surface_height(bed, x_front), runout)),
        G=travel_angle(initial_centre, final_centre),
        sigma=sigma,
        Lf=x_front - x_rear,
        Tf=thickness(centres[in_deposit], np.asarray(radii)[in_deposit], bed),
    )
