r"""Stage 1 of a time step: the world position of every disc from its body's pose.

A disc d of body b sits at :math:`\mathbf{x}_d = \mathbf{x}_b + R(\theta_b)\,\mathbf{o}_d`, with
:math:`\mathbf{x}_b` [m] the body's centre of mass, :math:`\theta_b` [rad] its angle and
:math:`\mathbf{o}_d` [m] the disc's offset in the body's own axes.  The *arm*
:math:`R(\theta_b)\,\mathbf{o}_d` is what the contact stages need for the moment arms.  For a
scene of lone discs (every body one disc at its centre of mass) the positions are the bodies'
own and there is no arm.  The stage keeps no state between steps; its compiled twin is
``_disc_coordinates`` in :mod:`pydem_edu.compiled.step_template`.
"""

from __future__ import annotations

import numpy as np

from pydem_edu.state import BodyArrays, DiscArrays


class DiscPositions:
    """Disc centres [m] and arms [m] from the bodies' positions and angles.

    ``has_offsets``: some disc is off its body's centre of mass (a clump or a cluster's disc);
    ``direct``: every body is one disc at its centre, so the disc positions are the bodies'.
    """

    def __init__(self, bodies: BodyArrays, discs: DiscArrays) -> None:
        self.has_offsets = bool(np.any(discs.offset != 0.0))
        one_disc_per_body = len(discs) == len(bodies) and bool(np.all(discs.body == np.arange(len(bodies))))
        self.direct = one_disc_per_body and not self.has_offsets

    def coordinates_and_arms(self, bodies: BodyArrays, discs: DiscArrays):
        """(x, y, arm_x, arm_y): disc centres [m] and their arms from the body's centre (None if all zero)."""
        position = bodies.position
        if self.direct:
            return position[:, 0], position[:, 1], None, None
        body = discs.body
        x, y = position[body, 0], position[body, 1]
        arm_x, arm_y = self.arms(bodies, discs)
        if arm_x is not None:
            x, y = x + arm_x, y + arm_y
        return x, y, arm_x, arm_y

    def coordinates(self, bodies: BodyArrays, discs: DiscArrays) -> tuple[np.ndarray, np.ndarray]:
        """x and y [m] of every disc centre (1-D arrays)."""
        x, y, _, _ = self.coordinates_and_arms(bodies, discs)
        return x, y

    def positions(self, bodies: BodyArrays, discs: DiscArrays) -> np.ndarray:
        """(n_discs, 2) world positions of the disc centres [m]."""
        x, y = self.coordinates(bodies, discs)
        return np.column_stack([x, y])

    def arms(self, bodies: BodyArrays, discs: DiscArrays) -> tuple[np.ndarray, np.ndarray] | tuple[None, None]:
        """R(theta_b) o_d: disc centres relative to their body's centre of mass, in world axes [m];
        (None, None) if every offset is zero."""
        if not self.has_offsets:
            return None, None
        angle = bodies.angle[discs.body]
        c, s = np.cos(angle), np.sin(angle)
        off = discs.offset
        return c * off[:, 0] - s * off[:, 1], s * off[:, 0] + c * off[:, 1]
