"""Damping of the equations of motion (for comparison with the paper's restitution laws)."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from pydem_edu.validation import require_in_range


class Damping(ABC):
    """Turns the resultant force and moment on each body into the damped ones.

    ``apply(force, moment, velocity, angular_velocity)`` returns the (force, moment) the
    integrator uses; the engine books the work of the difference as damping dissipation.
    """

    @abstractmethod
    def apply(
        self, force: np.ndarray, moment: np.ndarray, velocity: np.ndarray, angular_velocity: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Damped (force (n, 2) [N], moment (n,) [N m])."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


class NoDamping(Damping):
    """No damping: the bodies lose energy only through their contacts (the paper's choice)."""

    def apply(
        self, force: np.ndarray, moment: np.ndarray, velocity: np.ndarray, angular_velocity: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        return force, moment


class CundallLocalDamping(Damping):
    r"""Cundall's local non-viscous damping (paper eq 7), per component of force and moment.

    .. math::  F_k - \chi\,|F_k|\,\mathrm{sign}(V_k) = m\,\gamma_k

    for k = x, y, and likewise M - chi |M| sign(omega) = I d(omega)/dt.  It acts on the
    resultant force including gravity, so even in free flight a body is slowed: a falling disc
    accelerates at g (1 - chi).  In a single elastic impact without gravity it gives
    (V_f/V_i)^2 = (1 - chi) / (1 + chi) (docs/paper-notes.md, cundall damping).

    Parameters
    ----------
    chi : damping coefficient, in [0, 1) (PFC's default 0.7 for quasi-static problems;
        Crosta et al. used 0.03 for Hutter's chute).
    """

    def __init__(self, chi: float) -> None:
        self.chi = require_in_range("chi", chi, 0.0, 1.0, high_inclusive=False)

    def __repr__(self) -> str:
        return f"CundallLocalDamping(chi={self.chi!r})"

    def apply(
        self, force: np.ndarray, moment: np.ndarray, velocity: np.ndarray, angular_velocity: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        damped_force = force - self.chi * np.abs(force) * np.sign(velocity)
        damped_moment = moment - self.chi * np.abs(moment) * np.sign(angular_velocity)
        return damped_force, damped_moment
