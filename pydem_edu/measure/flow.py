"""Flow measurements of the paper's section 3 (Table 2's t_s, zeta, N_d, V_m; the profiles of Figs 4, 6, 8).

At a time t_s (about 15 s after release) the paper looks at the particles inside "a 20 m wide box
located at 1/3 of the fall height" on the slope.  Definitions (choices marked *):

* The window: a rectangle on the slope, ``width`` [m] long along the slope*, centred on the point
  of the slope surface at height ``height`` (H/3), reaching ``depth`` [m] above the bed*.
  A particle is in it when its centre of mass is.
* N_d: the number of particles (a clump or a cluster is one particle) in the window.
* V_m: their mean speed [m/s] (magnitude of the centre-of-mass velocity).
* zeta: the coordination number, the mean number of contacts per particle*: every contact
  between discs of two different particles is counted at both of them; contacts with the bed
  are not counted* (the paper: "average number of contacts by particle").
* The velocity profile: the mean down-slope velocity [m/s] against the distance of the particle
  centres from the bed, in bins of ``bin_width`` [m].

All functions are pure: they take arrays (``particle_view`` extracts them from a simulation).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np

from pydem_edu.errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    from pydem_edu.simulation import Simulation


@dataclass(frozen=True)
class ParticleView:
    """One row per particle (the user's Body: a cluster's bonded discs together).

    position, velocity (n, 2) of the centre of mass [m, m/s]; mass (n,) [kg]; radius (n,) the
    outer reach from the centre of mass [m]; disc_particle (n_discs,) the particle of each disc.
    """

    position: np.ndarray
    velocity: np.ndarray
    mass: np.ndarray
    radius: np.ndarray
    disc_particle: np.ndarray

    def __len__(self) -> int:
        return int(self.mass.shape[0])

    def touching(self, disc_a: np.ndarray, disc_b: np.ndarray) -> np.ndarray:
        """Per particle: True if one of its discs is in a contact (``disc_a``, ``disc_b`` of the
        simulation's contacts; disc_b < 0 is a wall).  The others are airborne, e.g. a grain in
        mid-bounce."""
        touching = np.zeros(len(self), dtype=bool)
        touching[self.disc_particle[disc_a]] = True
        touching[self.disc_particle[disc_b[disc_b >= 0]]] = True
        return touching


def rms_speed(sim: Simulation) -> float:
    """Mass-weighted root-mean-square speed [m/s] of the mobile bodies: sqrt(2 E_k / M)."""
    mass = float(np.sum(sim.bodies.mass[~sim.bodies.fixed]))
    return math.sqrt(2.0 * sim.kinetic_energy() / mass)


def particle_view(sim: Simulation) -> ParticleView:
    """Centres of mass, velocities, masses and reaches of the user's particles in ``sim``."""
    bodies = sim.bodies
    group = bodies.group
    n = int(group.max()) + 1 if len(group) else 0
    mass = np.bincount(group, weights=bodies.mass, minlength=n)
    position = np.column_stack([np.bincount(group, weights=bodies.mass * bodies.position[:, k], minlength=n)
                                for k in range(2)]) / mass[:, None]
    velocity = np.column_stack([np.bincount(group, weights=bodies.mass * bodies.velocity[:, k], minlength=n)
                                for k in range(2)]) / mass[:, None]
    disc_particle = group[sim.discs.body]
    disc_reach = np.hypot(*(sim.disc_positions - position[disc_particle]).T) + sim.discs.radius
    radius = np.zeros(n)
    np.maximum.at(radius, disc_particle, disc_reach)
    return ParticleView(position, velocity, mass, radius, disc_particle)


@dataclass(frozen=True)
class SlopeWindow:
    """A rectangle on a planar bed: ``center`` (2,) on the bed surface [m], ``downslope`` (2,) unit
    vector along the bed, ``width`` along it [m], ``depth`` above it [m] (the normal points up)."""

    center: np.ndarray
    downslope: np.ndarray
    width: float = 20.0
    depth: float = 40.0

    @classmethod
    def on_slope(cls, slope_deg: float, point_on_slope: np.ndarray, height: float, width: float = 20.0,
                 depth: float = 40.0) -> SlopeWindow:
        """The window centred where a plane at ``slope_deg`` through ``point_on_slope`` is at ``height`` [m]."""
        a = math.radians(slope_deg)
        down = np.array([math.cos(a), -math.sin(a)])
        along = (float(point_on_slope[1]) - height) / math.sin(a)
        return cls(np.asarray(point_on_slope, dtype=float) + along * down, down, width, depth)

    @property
    def normal(self) -> np.ndarray:
        return np.array([-self.downslope[1], self.downslope[0]]) * (1.0 if self.downslope[0] >= 0 else -1.0)

    def coordinates(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(along-slope from the centre, height above the bed) [m] of points (n, 2)."""
        rel = np.asarray(points, dtype=float) - self.center
        return rel @ self.downslope, rel @ self.normal

    def contains(self, points: np.ndarray) -> np.ndarray:
        s, h = self.coordinates(points)
        return (np.abs(s) <= 0.5 * self.width) & (h >= 0.0) & (h <= self.depth)

    def corners(self) -> np.ndarray:
        """The rectangle's four corners (4, 2) [m], for drawing."""
        half = 0.5 * self.width * self.downslope
        up = self.depth * self.normal
        c = self.center
        return np.array([c - half, c + half, c + half + up, c - half + up])


@dataclass
class FlowStatistics:
    """Table 2's flow columns at one instant: N_d, V_m [m/s], zeta, and the time t_s [s]."""

    t_s: float
    N_d: int
    V_m: float
    zeta: float

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def coordination(inside: np.ndarray, disc_particle: np.ndarray, disc_a: np.ndarray, disc_b: np.ndarray) -> float:
    """Mean number of interparticle contacts per particle among the particles where ``inside`` is True.

    ``disc_a``, ``disc_b`` are the disc rows of the contacts (walls: -1, not counted); contacts
    between discs of the same particle (a cluster's bonded pair) are not counted.
    """
    if not np.any(inside):
        return math.nan
    pair = disc_b >= 0
    a, b = disc_particle[disc_a[pair]], disc_particle[disc_b[pair]]
    between = a != b
    a, b = a[between], b[between]
    ends = int(np.sum(inside[a])) + int(np.sum(inside[b]))
    return ends / int(np.sum(inside))


def flow_statistics(view: ParticleView, window: SlopeWindow, disc_a: np.ndarray, disc_b: np.ndarray,
                    time: float) -> FlowStatistics:
    """N_d, V_m and zeta of the particles in ``window`` (contacts given by their disc rows)."""
    inside = window.contains(view.position)
    count = int(np.sum(inside))
    speed = np.hypot(*view.velocity[inside].T)
    return FlowStatistics(
        t_s=float(time), N_d=count, V_m=float(speed.mean()) if count else math.nan,
        zeta=coordination(inside, view.disc_particle, disc_a, disc_b),
    )


def velocity_profile(view: ParticleView, window: SlopeWindow, bin_width: float = 1.0) -> dict[str, np.ndarray]:
    """Mean down-slope velocity [m/s] against height above the bed [m] in the window.

    Returns ``height`` (bin centres), ``velocity`` (NaN in empty bins) and ``count`` per bin.
    """
    if bin_width <= 0:
        raise InputError(f"bin_width = {bin_width!r} m must be > 0")
    inside = window.contains(view.position)
    _, h = window.coordinates(view.position[inside])
    along = view.velocity[inside] @ window.downslope
    edges = np.arange(0.0, window.depth + bin_width, bin_width)
    count, _ = np.histogram(h, edges)
    total, _ = np.histogram(h, edges, weights=along)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    return {"height": 0.5 * (edges[:-1] + edges[1:]), "velocity": mean, "count": count}
