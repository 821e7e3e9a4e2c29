"""A clump: a rigid union of overlapping discs (type B particles of the paper)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pydem_edu.bodies.base import Body, RigidPart, rotation
from pydem_edu.bodies.mass_properties import sum_of_discs, union_of_discs
from pydem_edu.errors import InputError
from pydem_edu.materials import Material
from pydem_edu.validation import require_positive


def parse_discs(discs: Sequence[Sequence[float]], owner: str) -> tuple[np.ndarray, np.ndarray]:
    """Split ``[(dx, dy, r), ...]`` into offsets (k, 2) and radii (k,), with checks."""
    array = np.asarray(discs, dtype=float)
    if array.ndim != 2 or array.shape[1] != 3 or len(array) == 0:
        raise InputError(f"{owner} discs must be a non-empty list of (dx, dy, r) triples, got {discs!r}")
    if not np.all(np.isfinite(array)):
        raise InputError(f"{owner} discs must be finite numbers, got {discs!r}")
    for k, r in enumerate(array[:, 2]):
        require_positive(f"{owner} discs[{k}] radius", r, "m")
    return array[:, :2].copy(), array[:, 2].copy()


class Clump(Body):
    r"""A rigid body made of overlapping discs that never move relative to each other.

    Parameters
    ----------
    discs : [(dx, dy, r), ...] disc centres [m] in the clump's frame (relative to ``position``,
        before rotation by ``angle``) and radii [m].  The paper's B-type particle:
        ``[(-0.18, 0, 0.3), (0.18, 0, 0.3)]`` (d = 0.36 m, d/R = 1.2).
    material, position, angle, velocity, angular_velocity, fixed : see ``Body``.
        ``position`` places the clump frame's origin; the engine tracks the centre of mass,
        which is what ``sim.bodies.position`` reports.
    mass_properties : ``"union"`` (default) or ``"sum"``.
        ``"union"``: mass, centre of mass and moment of inertia of the union of the discs
        (overlaps counted once): the body of the drawn shape with density rho.
        ``"sum"``: PFC's convention, every disc counted whole (overlaps counted twice), which
        makes the clump heavier than its shape: m = rho sum(pi r_k^2),
        I = sum(m_k r_k^2 / 2 + m_k |c_k - G|^2).

    Contacts between discs of the same clump are never computed.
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
        mass_properties: str = "union",
    ) -> None:
        self.offsets, self.radii = parse_discs(discs, "Clump")
        if mass_properties not in ("union", "sum"):
            raise InputError(f"mass_properties = {mass_properties!r}; allowed: 'union', 'sum'")
        self.mass_properties = mass_properties
        super().__init__(material, position, angle, velocity, angular_velocity, fixed)

    def rigid_parts(self) -> list[RigidPart]:
        props = (union_of_discs if self.mass_properties == "union" else sum_of_discs)(self.offsets, self.radii)
        rho = self.material.density
        turn = rotation(self.angle)
        arm = turn @ props.centroid  # from the frame origin to the centre of mass
        center_of_mass = self.position + arm
        return [
            RigidPart(
                offsets=self.offsets - props.centroid,
                radii=self.radii.copy(),
                mass=rho * props.area,
                inertia=rho * props.polar_moment,
                position=center_of_mass,
                angle=self.angle,
                velocity=self.velocity + self.angular_velocity * np.array([-arm[1], arm[0]]),
                angular_velocity=self.angular_velocity,
                material=self.material,
                fixed=self.fixed,
            )
        ]
