"""Particle shapes: a recipe (discs in the particle's own frame + the kind of body) that makes bodies.

A packing generator needs a particle type it can size, place and turn many times; a
``ParticleShape`` is that recipe.  The paper's three types (section 3.2, Figure 3):

* A: ``ParticleShape.disc(0.3)`` -- a disc, R = 0.3 m;
* B: ``ParticleShape.clump_pair(0.3, 0.36)`` -- a rigid clump of two R = 0.3 m discs 0.36 m apart;
* C: ``ParticleShape.cluster_pair(0.3, 0.225)`` -- a bonded cluster of a 0.3 m and a 0.225 m disc
  in contact.

Disc coordinates are relative to the sum-of-disc-areas centroid, so ``make(position=p)`` puts that
point at ``p``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from contact_laws.bond import Bond
from pydem_edu.bodies.base import Body
from pydem_edu.bodies.clump import Clump
from pydem_edu.bodies.cluster import Cluster
from pydem_edu.bodies.disc import Disc
from pydem_edu.errors import InputError
from pydem_edu.materials import Material
from pydem_edu.validation import require_positive

KINDS = ("disc", "clump", "cluster")


@dataclass(frozen=True)
class ParticleShape:
    """A particle type: ``kind`` ("disc", "clump" or "cluster") and its discs ``(dx, dy, r)`` [m].

    ``area`` is the sum of the disc areas [m^2] (overlaps of a clump counted twice: the
    convention behind the paper's particle counts, docs/paper-notes.md, porosity and particle
    counts); ``reach`` the largest distance from the centroid to a disc's edge [m].
    """

    kind: str
    discs: tuple[tuple[float, float, float], ...]

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InputError(f"kind = {self.kind!r}; allowed: {', '.join(KINDS)}")
        if self.kind == "disc" and len(self.discs) != 1:
            raise InputError(f"a 'disc' shape has exactly one disc, got {len(self.discs)}")
        for k, (_, _, r) in enumerate(self.discs):
            require_positive(f"discs[{k}] radius", r, "m")
        array = np.asarray(self.discs, dtype=float)
        area = np.pi * array[:, 2] ** 2
        centroid = (area[:, None] * array[:, :2]).sum(axis=0) / area.sum()
        centred = tuple((float(x - centroid[0]), float(y - centroid[1]), float(r)) for x, y, r in array)
        object.__setattr__(self, "discs", centred)

    @classmethod
    def from_centred_discs(cls, kind: str, discs: tuple[tuple[float, float, float], ...]) -> ParticleShape:
        """The shape whose discs are exactly ``discs``, which already lie about their centroid (the
        ``discs`` of a shape, saved and read back).

        The constructor centres the discs it is given by subtracting their centroid; for discs
        already centred that centroid is not exactly zero but of rounding size (1e-17 m), and
        subtracting it changes the offsets' last bits: a shape rebuilt from its own discs would not
        be the same shape, and a packing read back from a file would not be the run that made it.
        Here the discs are checked (kind, radii, centred to within 1e-9 of the shape's size) and kept
        bit for bit."""
        shape = cls(kind, discs)
        exact = tuple((float(x), float(y), float(r)) for x, y, r in discs)
        size = max(abs(x) + r for x, _, r in exact)
        if max(math.hypot(a[0] - b[0], a[1] - b[1]) for a, b in zip(exact, shape.discs, strict=True)) > 1e-9 * size:
            raise InputError(f"discs {exact} do not lie about their centroid (from_centred_discs keeps them as given): "
                             "build the shape with ParticleShape(kind, discs), which centres them")
        object.__setattr__(shape, "discs", exact)
        return shape

    @classmethod
    def disc(cls, radius: float) -> ParticleShape:
        """Type A: one disc of ``radius`` [m]."""
        return cls("disc", ((0.0, 0.0, float(radius)),))

    @classmethod
    def clump_pair(cls, radius: float, spacing: float) -> ParticleShape:
        """Type B: two discs of ``radius`` [m] whose centres are ``spacing`` [m] apart, rigidly joined."""
        require_positive("spacing", spacing, "m")
        return cls("clump", ((-0.5 * spacing, 0.0, float(radius)), (0.5 * spacing, 0.0, float(radius))))

    @classmethod
    def cluster_pair(cls, radius_1: float, radius_2: float) -> ParticleShape:
        """Type C: discs of ``radius_1`` and ``radius_2`` [m] in contact, bonded."""
        return cls("cluster", ((0.0, 0.0, float(radius_1)), (float(radius_1) + float(radius_2), 0.0, float(radius_2))))

    @property
    def area(self) -> float:
        return float(sum(math.pi * r * r for _, _, r in self.discs))

    @property
    def reach(self) -> float:
        return float(max(math.hypot(x, y) + r for x, y, r in self.discs))

    @property
    def shape_factor(self) -> float:
        """Sf: length / width of the smallest rectangle around the particle (paper section 3.2)."""
        array = np.asarray(self.discs)
        best = math.inf
        for angle in np.linspace(0.0, math.pi, 721):  # the rectangle's orientation, 0.25 deg apart
            c, s = math.cos(angle), math.sin(angle)
            u = array[:, 0] * c + array[:, 1] * s
            v = -array[:, 0] * s + array[:, 1] * c
            length = float(np.max(u + array[:, 2]) - np.min(u - array[:, 2]))
            width = float(np.max(v + array[:, 2]) - np.min(v - array[:, 2]))
            if length * width < best:
                best, ratio = length * width, max(length, width) / min(length, width)
        return ratio

    def make(self, material: Material, scale: float = 1.0, position: tuple[float, float] | np.ndarray = (0.0, 0.0),
             angle: float = 0.0, bond: Bond | None = None, fixed: bool = False) -> Body:
        """A body of this shape, every length multiplied by ``scale``, centred at ``position``, turned by ``angle`` [rad]."""
        scale = require_positive("scale", scale)
        discs = [(x * scale, y * scale, r * scale) for x, y, r in self.discs]
        if self.kind == "disc":
            return Disc(radius=discs[0][2], material=material, position=position, fixed=fixed)
        if self.kind == "clump":
            return Clump(discs=discs, material=material, position=position, angle=angle, fixed=fixed)
        return Cluster(discs=discs, material=material, position=position, angle=angle, bond=bond, fixed=fixed)
