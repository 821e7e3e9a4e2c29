"""Bodies: discs (type A), clumps (type B, rigid) and clusters (type C, bonded)."""

from pydem_edu.bodies.base import Body, RigidPart
from pydem_edu.bodies.clump import Clump
from pydem_edu.bodies.cluster import Cluster
from pydem_edu.bodies.disc import Disc

__all__ = ["Body", "Clump", "Cluster", "Disc", "RigidPart"]
