"""Material: the per-body (or per-wall) contact parameters of the paper's Table 1."""

from __future__ import annotations

import math
from dataclasses import dataclass

from pydem_edu.errors import InputError
from pydem_edu.validation import require_in_range, require_positive


@dataclass(frozen=True)
class Material:
    """Contact and mass parameters of a body or a wall (paper section 2, Table 1).

    Parameters
    ----------
    density : rho [kg/m^3] (2-D: mass per unit thickness, m = rho * area); bodies need it,
        walls do not (``None``).
    kn : normal stiffness k_ni (particle) or k_ns (substratum) [N/m], > 0.
    ks : shear stiffness k_si or k_ss [N/m], > 0.
    friction_deg : microscopic friction angle phi_mi (particle) or delta (substratum) [deg],
        in [0, 90).

    A contact combines two materials: stiffnesses in series (eqs 1-2), the smaller friction
    angle (eq 3); against a wall the wall's kn, ks and delta take the place of body j's.
    """

    density: float | None = None
    kn: float = 1.5e8
    ks: float = 1.5e8
    friction_deg: float = 25.0

    def __post_init__(self) -> None:
        if self.density is not None:
            object.__setattr__(self, "density", require_positive("density", self.density, "kg/m^3"))
        object.__setattr__(self, "kn", require_positive("kn", self.kn, "N/m"))
        object.__setattr__(self, "ks", require_positive("ks", self.ks, "N/m"))
        object.__setattr__(
            self,
            "friction_deg",
            require_in_range("friction_deg", self.friction_deg, 0.0, 90.0, high_inclusive=False, unit="deg"),
        )

    @property
    def tan_friction(self) -> float:
        """tan(phi_m), the Coulomb coefficient of eq 6."""
        return math.tan(math.radians(self.friction_deg))

    def require_density(self, owner: str) -> float:
        if self.density is None:
            raise InputError(f"{owner} needs a Material with a density [kg/m^3]; got density=None")
        return self.density
