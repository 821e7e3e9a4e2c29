"""A single circular disc (type A particles of the paper)."""

from __future__ import annotations

import numpy as np

from pydem_edu.bodies.base import Body, RigidPart
from pydem_edu.materials import Material
from pydem_edu.validation import require_positive


class Disc(Body):
    r"""A disc of radius R [m]: mass m = rho pi R^2, moment of inertia I = m R^2 / 2 (unit thickness).

    Parameters: radius, material (with density), position, angle, velocity, angular_velocity,
    fixed (see :class:`~pydem_edu.bodies.base.Body`).
    """

    def __init__(
        self,
        radius: float,
        material: Material,
        position: tuple[float, float] | np.ndarray = (0.0, 0.0),
        angle: float = 0.0,
        velocity: tuple[float, float] | np.ndarray = (0.0, 0.0),
        angular_velocity: float = 0.0,
        fixed: bool = False,
    ) -> None:
        self.radius = require_positive("radius", radius, "m")
        super().__init__(material, position, angle, velocity, angular_velocity, fixed)

    def rigid_parts(self) -> list[RigidPart]:
        mass = self.material.density * np.pi * self.radius**2
        return [
            RigidPart(
                offsets=np.zeros((1, 2)),
                radii=np.array([self.radius]),
                mass=mass,
                inertia=0.5 * mass * self.radius**2,
                position=self.position.copy(),
                angle=self.angle,
                velocity=self.velocity.copy(),
                angular_velocity=self.angular_velocity,
                material=self.material,
                fixed=self.fixed,
            )
        ]
