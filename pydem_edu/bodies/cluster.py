"""A cluster: discs joined by breakable bonds (type C particles of the paper)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from contact_laws.bond import Bond
from pydem_edu.bodies.base import Body, RigidPart, rotation
from pydem_edu.bodies.clump import parse_discs
from pydem_edu.errors import InputError
from pydem_edu.materials import Material
from pydem_edu.validation import require_in_range

#: the largest gap still counted as touching, as a fraction of the cluster's smallest disc radius:
#: 5 %, the overlap a simulation accepts at its start (``initial_overlap_tolerance``).  Discs further
#: apart do not touch; a bond across the gap would be a rod joining them, not a glued contact.
MAX_TOUCH_FRACTION = 0.05


class Cluster(Body):
    r"""Discs bonded where they touch; each disc is its own rigid body (PFC's "cluster").

    Parameters
    ----------
    discs : [(dx, dy, r), ...] as for :class:`Clump`.  Every pair of discs closer than
        r_i + r_j + ``touch_tolerance`` is bonded; the bonds must connect all the discs, else an
        InputError (a ValueError).  The paper's C-type particle: ``[(0, 0, 0.3), (0.525, 0, 0.225)]``
        (R_2/R_1 = 0.75, in contact).
    bond : the bond law (:class:`contact_laws.Bond`: tensile strength R_t, shear strength R_s,
        bending spring); ``None`` uses the particle contact model's bond.
    touch_tolerance : gap [m] still counted as touching, from 0 to ``MAX_TOUCH_FRACTION`` (5 %) of
        the smallest disc radius (default 1e-6 of it: round-off in the given centres).
    material, position, angle, velocity, angular_velocity, fixed : see ``Body``.  The discs are
    given the rigid-body velocity v + omega x (c_k - G) of the cluster's centre of mass G.
    """

    def __init__(
        self,
        discs: Sequence[Sequence[float]],
        material: Material,
        position: tuple[float, float] | np.ndarray = (0.0, 0.0),
        angle: float = 0.0,
        velocity: tuple[float, float] | np.ndarray = (0.0, 0.0),
        angular_velocity: float = 0.0,
        fixed: bool = False,
        bond: Bond | None = None,
        touch_tolerance: float | None = None,
    ) -> None:
        self.offsets, self.radii = parse_discs(discs, "Cluster")
        if bond is not None and not isinstance(bond, Bond):
            raise TypeError(f"bond must be a contact_laws.Bond, got {bond!r}")
        self.bond = bond
        super().__init__(material, position, angle, velocity, angular_velocity, fixed)
        smallest = float(self.radii.min())
        if touch_tolerance is None:
            tolerance = 1e-6 * smallest
        else:
            limit = MAX_TOUCH_FRACTION * smallest
            try:
                tolerance = require_in_range("touch_tolerance", touch_tolerance, 0.0, limit, unit="m")
            except InputError as error:
                raise InputError(f"{error}: at most {100 * MAX_TOUCH_FRACTION:g} % of the smallest disc radius, "
                                 f"{smallest:g} m (discs further apart do not touch)") from None
        self.bond_pairs = self._bond_pairs(tolerance)

    def _bond_pairs(self, tolerance: float) -> list[tuple[int, int]]:
        n = len(self.radii)
        pairs = []
        for i in range(n):
            for j in range(i + 1, n):
                gap = np.hypot(*(self.offsets[j] - self.offsets[i])) - self.radii[i] - self.radii[j]
                if gap <= tolerance:
                    pairs.append((i, j))
        # the bond graph must connect every disc
        reached, frontier = {0}, [0]
        while frontier:
            k = frontier.pop()
            for i, j in pairs:
                for a, b in ((i, j), (j, i)):
                    if a == k and b not in reached:
                        reached.add(b)
                        frontier.append(b)
        if len(reached) != n:
            loose = sorted(set(range(n)) - reached)
            raise InputError(
                f"Cluster discs {loose} do not touch the rest: every disc must be within "
                f"touch_tolerance = {tolerance:g} m of another (gap = distance - r_i - r_j <= tolerance)"
            )
        return pairs

    def rigid_parts(self) -> list[RigidPart]:
        rho = self.material.density
        turn = rotation(self.angle)
        centers = self.position + self.offsets @ turn.T
        masses = rho * np.pi * self.radii**2
        center_of_mass = (masses[:, None] * centers).sum(axis=0) / masses.sum()
        parts = []
        for k, (center, radius, mass) in enumerate(zip(centers, self.radii, masses, strict=True)):
            arm = center - center_of_mass
            parts.append(
                RigidPart(
                    offsets=np.zeros((1, 2)),
                    radii=np.array([radius]),
                    mass=float(mass),
                    inertia=0.5 * float(mass) * radius**2,
                    position=center,
                    angle=self.angle,
                    velocity=self.velocity + self.angular_velocity * np.array([-arm[1], arm[0]]),
                    angular_velocity=self.angular_velocity,
                    material=self.material,
                    fixed=self.fixed,
                    bonds=[(i, j) for i, j in self.bond_pairs if i == k],
                )
            )
        return parts
