"""The abstract Body and the rigid parts the engine integrates."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from pydem_edu.materials import Material
from pydem_edu.validation import require_bool, require_vector


@dataclass
class RigidPart:
    """One rigid body as the engine sees it: discs fixed in a frame moving with the body.

    offsets : (k, 2) disc centres in the body frame, relative to the centre of mass [m].
    radii : (k,) disc radii [m].  mass [kg], inertia [kg m^2] about the centre of mass
    (per unit thickness).  position (2,) centre of mass [m], angle [rad], velocity (2,) [m/s],
    angular_velocity [rad/s].
    """

    offsets: np.ndarray
    radii: np.ndarray
    mass: float
    inertia: float
    position: np.ndarray
    angle: float
    velocity: np.ndarray
    angular_velocity: float
    material: Material
    fixed: bool = False
    bonds: list[tuple[int, int]] = field(default_factory=list)


def rotation(angle: float) -> np.ndarray:
    """2x2 rotation matrix of ``angle`` [rad] (counter-clockwise)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


class Body(ABC):
    """A body made of discs.  Subclasses: :class:`Disc`, :class:`Clump`, :class:`Cluster`.

    Every body has a material, a position [m], an angle [rad], a velocity [m/s] and an angular
    velocity [rad/s]; ``fixed=True`` makes it immovable (infinite mass), e.g. the rough bed of
    fixed particles under a repose-angle pile (True or False: a string such as ``"no"`` is refused,
    not read as a truth value).  A subclass implements :meth:`rigid_parts`:
    the list of rigid parts (one for a disc or a clump, one per disc for a cluster) and, for a
    cluster, the bonds between them.
    """

    def __init__(
        self,
        material: Material,
        position: tuple[float, float] | np.ndarray,
        angle: float = 0.0,
        velocity: tuple[float, float] | np.ndarray = (0.0, 0.0),
        angular_velocity: float = 0.0,
        fixed: bool = False,
    ) -> None:
        if not isinstance(material, Material):
            raise TypeError(f"material must be a pydem_edu.Material, got {material!r}")
        material.require_density(type(self).__name__)
        self.material = material
        self.position = require_vector("position", position)
        self.velocity = require_vector("velocity", velocity)
        self.angle = float(require_vector("angle", [angle], 1)[0])
        self.angular_velocity = float(require_vector("angular_velocity", [angular_velocity], 1)[0])
        self.fixed = require_bool("fixed", fixed)

    @abstractmethod
    def rigid_parts(self) -> list[RigidPart]:
        """The rigid parts of this body, in world coordinates."""

    def disc_centers(self) -> np.ndarray:
        """World positions (k, 2) of all the body's discs [m]."""
        parts = self.rigid_parts()
        return np.vstack([p.position + p.offsets @ rotation(p.angle).T for p in parts])
