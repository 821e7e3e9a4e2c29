"""The simulation state as structure-of-arrays: bodies, the discs they are made of, and bonds.

Assembled once from the user's :class:`~pydem_edu.bodies.Body` objects; the time loop works on
these arrays only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from contact_laws.base import series_stiffness
from contact_laws.bond import Bond
from pydem_edu.bodies.base import Body


@dataclass
class BodyArrays:
    """One row per rigid body (a disc, a clump, or one disc of a cluster).

    position (n, 2) centre of mass [m]; velocity (n, 2) [m/s]; angle (n,) [rad];
    angular_velocity (n,) [rad/s]; mass (n,) [kg]; inertia (n,) [kg m^2] about the centre of
    mass; inverse_mass, inverse_inertia (0 for fixed bodies); fixed (n,) bool;
    group (n,) index of the user's Body the row came from (a cluster's discs share it);
    reach (n,) largest distance from the centre of mass to a disc's edge [m].
    """

    position: np.ndarray
    velocity: np.ndarray
    angle: np.ndarray
    angular_velocity: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    inverse_mass: np.ndarray
    inverse_inertia: np.ndarray
    fixed: np.ndarray
    group: np.ndarray
    reach: np.ndarray

    def __len__(self) -> int:
        return int(self.mass.shape[0])


@dataclass
class DiscArrays:
    """One row per disc.  body (n,) owning body row; offset (n, 2) centre in the body frame,
    relative to the body's centre of mass [m]; radius (n,) [m]; kn, ks (n,) [N/m] (the
    material's k_ni, k_si); tan_friction (n,) tan(phi_mi)."""

    body: np.ndarray
    offset: np.ndarray
    radius: np.ndarray
    kn: np.ndarray
    ks: np.ndarray
    tan_friction: np.ndarray

    def __len__(self) -> int:
        return int(self.radius.shape[0])


@dataclass
class BondArrays:
    """One row per intact bond between two discs (of a cluster).

    disc_a, disc_b (n,) disc rows; rest_overlap (n,) overlap at bonding [m]; kn, ks (n,) [N/m]
    in series; radius (n,) bond half-width r_b (the smaller disc) [m]; law (n,) index into the
    simulation's list of bond laws; shear_force, moment (n,) the bond's history; line_angle,
    angle_a, angle_b (n,) [rad] the angle of the line of centres (unwrapped) and of the two
    bodies at the last evaluation (the bond's displacements are measured from them)."""

    disc_a: np.ndarray
    disc_b: np.ndarray
    rest_overlap: np.ndarray
    kn: np.ndarray
    ks: np.ndarray
    radius: np.ndarray
    law: np.ndarray
    shear_force: np.ndarray
    moment: np.ndarray
    line_angle: np.ndarray
    angle_a: np.ndarray
    angle_b: np.ndarray

    def __len__(self) -> int:
        return int(self.disc_a.shape[0])

    def keep(self, mask: np.ndarray) -> None:
        """Drop the rows where ``mask`` is False (broken bonds)."""
        for name in self.__dataclass_fields__:
            setattr(self, name, getattr(self, name)[mask])


def _law_index(laws: list[Bond | None], law: Bond | None) -> int:
    """Row of ``law`` in ``laws`` (appended if new).  Equal laws (same class and parameters) share a
    row, so that a thousand clusters made with ``Bond()`` each cost one vectorized pass, not a thousand."""
    for k, known in enumerate(laws):
        if known is law or (known is not None and law is not None and type(known) is type(law)
                            and known.get_params() == law.get_params()):
            return k
    laws.append(law)
    return len(laws) - 1


def assemble(bodies: list[Body]) -> tuple[BodyArrays, DiscArrays, BondArrays, list[Bond | None]]:
    """Build the arrays from user bodies.  Bond laws: one entry per distinct law (None: the model's)."""
    rows: dict[str, list] = {k: [] for k in ("position", "velocity", "angle", "angular_velocity", "mass",
                                               "inertia", "fixed", "group", "reach")}
    discs: dict[str, list] = {k: [] for k in ("body", "offset", "radius", "kn", "ks", "tan_friction")}
    bond_rows: list[tuple[int, int, int]] = []
    bond_laws: list[Bond | None] = []
    n_discs = 0
    for group, body in enumerate(bodies):
        parts = body.rigid_parts()
        first_disc_of_part = []
        for part in parts:
            row = len(rows["mass"])
            first_disc_of_part.append(n_discs)
            rows["position"].append(part.position)
            rows["velocity"].append(part.velocity)
            rows["angle"].append(part.angle)
            rows["angular_velocity"].append(part.angular_velocity)
            rows["mass"].append(part.mass)
            rows["inertia"].append(part.inertia)
            rows["fixed"].append(part.fixed)
            rows["group"].append(group)
            rows["reach"].append(float(np.max(np.hypot(*part.offsets.T) + part.radii)))
            k = len(part.radii)
            discs["body"].extend([row] * k)
            discs["offset"].extend(part.offsets)
            discs["radius"].extend(part.radii)
            discs["kn"].extend([part.material.kn] * k)
            discs["ks"].extend([part.material.ks] * k)
            discs["tan_friction"].extend([part.material.tan_friction] * k)
            n_discs += k
        law = getattr(body, "bond", None)
        for p, part in enumerate(parts):
            for i, j in part.bonds:
                assert i == p
                bond_rows.append((first_disc_of_part[i], first_disc_of_part[j], _law_index(bond_laws, law)))

    mass = np.array(rows["mass"], dtype=float)
    inertia = np.array(rows["inertia"], dtype=float)
    fixed = np.array(rows["fixed"], dtype=bool)
    body_arrays = BodyArrays(
        position=np.array(rows["position"], dtype=float).reshape(-1, 2),
        velocity=np.where(fixed[:, None], 0.0, np.array(rows["velocity"], dtype=float).reshape(-1, 2)),
        angle=np.array(rows["angle"], dtype=float),
        angular_velocity=np.where(fixed, 0.0, np.array(rows["angular_velocity"], dtype=float)),
        mass=mass,
        inertia=inertia,
        inverse_mass=np.where(fixed, 0.0, 1.0 / mass),
        inverse_inertia=np.where(fixed, 0.0, 1.0 / inertia),
        fixed=fixed,
        group=np.array(rows["group"], dtype=np.int64),
        reach=np.array(rows["reach"], dtype=float),
    )
    disc_arrays = DiscArrays(
        body=np.array(discs["body"], dtype=np.int64),
        offset=np.array(discs["offset"], dtype=float).reshape(-1, 2),
        radius=np.array(discs["radius"], dtype=float),
        kn=np.array(discs["kn"], dtype=float),
        ks=np.array(discs["ks"], dtype=float),
        tan_friction=np.array(discs["tan_friction"], dtype=float),
    )
    a = np.array([r[0] for r in bond_rows], dtype=np.int64)
    b = np.array([r[1] for r in bond_rows], dtype=np.int64)
    bonds = BondArrays(
        disc_a=a,
        disc_b=b,
        rest_overlap=np.zeros(len(a)),  # set by the simulation from the initial geometry
        kn=series_stiffness(disc_arrays.kn[a], disc_arrays.kn[b]) if len(a) else np.zeros(0),
        ks=series_stiffness(disc_arrays.ks[a], disc_arrays.ks[b]) if len(a) else np.zeros(0),
        radius=np.minimum(disc_arrays.radius[a], disc_arrays.radius[b]) if len(a) else np.zeros(0),
        law=np.array([r[2] for r in bond_rows], dtype=np.int64),
        shear_force=np.zeros(len(a)),
        moment=np.zeros(len(a)),
        line_angle=np.zeros(len(a)),  # these three are set by the simulation from the initial geometry
        angle_a=np.zeros(len(a)),
        angle_b=np.zeros(len(a)),
    )
    return body_arrays, disc_arrays, bonds, bond_laws
