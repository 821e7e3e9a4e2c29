r"""The external field of a time step: gravity.

Every mobile body gets :math:`\mathbf{F} \mathrel{+}= m\,\mathbf{g}` [N] (fixed bodies none);
its gravitational energy for the ledger is :math:`E_g = -\sum_{\text{mobile}} m\,\mathbf{g}\cdot\mathbf{x}`
[J per metre of thickness], zero at the origin.  The stage keeps the vector
:math:`\mathbf{g}` [m/s²] and, per body, g masked by mobility (zero rows for fixed bodies).
"""

from __future__ import annotations

import numpy as np

from pydem_edu.state import BodyArrays


class Gravity:
    """Gravity ``g`` = (g_x, g_y) [m/s²] on the mobile bodies of ``bodies``."""

    def __init__(self, g: np.ndarray, bodies: BodyArrays) -> None:
        self.g = g
        self.on_mobile = g[None, :] * (~bodies.fixed)[:, None]  # (n_bodies, 2) [m/s^2]

    def add_forces(self, force: np.ndarray, state: BodyArrays) -> None:
        """force (n_bodies, 2) [N] += m g on every mobile body (in place)."""
        force += state.mass[:, None] * self.on_mobile

    def potential(self, state: BodyArrays) -> float:
        """Gravitational energy -sum m g.x of the mobile bodies [J]."""
        mobile = ~state.fixed
        return -float(np.sum(state.mass[mobile] * (state.position[mobile] @ self.g)))
