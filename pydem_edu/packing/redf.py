r"""REDF: Radius Expansion with Decrease of Friction (Deluzarche et al. 2003; Chareyre & Villard 2005).

The paper fills its release box this way (section 2): particles are placed at random, small, in a
polygon of rigid frictional walls; their sizes are then increased step by step, and whenever the
pressure on the walls rises above a low limit the contact friction is lowered so that the grains
can slide past each other and rearrange, until the asked porosity is reached at a low isotropic
pressure.

Algorithm (every step is a run of the ordinary engine, no gravity):

1. ``count`` particles of the given :class:`~pydem_edu.bodies.shapes.ParticleShape`, each with
   its own size factor drawn uniformly in [1 - d, 1 + d] (d = ``dispersity``), scaled together so
   that the sum of their disc areas is (1 - n) A (n = ``porosity``, A = polygon area): the
   porosity is reached exactly when the expansion ends.  Without ``count``,
   count = round((1 - n) A / (a (1 + d^2/3))) with a the shape's area, (1 + d^2/3) the mean of
   the squared size factor.
2. Place them without overlap on random nodes of a square grid inside the polygon, at random
   orientations, shrunk by a common factor lambda_0 < 1.
3. Repeat: multiply every size by (1 + g) (``growth``, larger while the walls feel nothing),
   (times 5 while the walls feel nothing, times (1 - p/p_max) as the pressure nears its limit),
   relax ``relax_steps`` steps with Cundall local damping (chi = ``relax_damping``, to reach
   equilibrium quickly: packing is a quasi-static preparation, not a flow) at the particles' own
   time step (dt grows with them, as the stability limit does: ``Simulation.scale_bodies(...,
   scale_time_step=True)``; at the step of the first, shrunken particles a model 13 packing took
   2484 stages and 68 s, at their own 1516 stages and 42-48 s), and measure the
   boundary pressure p = sum of wall normal forces / perimeter [Pa, per unit thickness].  If p
   exceeds ``max_pressure`` the friction angle is halved (down to 0) and sizes are held until p
   falls; once frictionless, sizes wait up to ``max_wait_stages`` relaxations for the pressure
   to fall, then grow at 2 % of the rate (so that the process ends).
   Stop when lambda = 1 and p <= ``max_pressure``, or after ``final_relax_stages`` relaxations
   at full size (the asked porosity is then denser than the shape packs at that pressure: the
   pressure reached says so).

The result, :class:`Packing`, records the porosity reached, the pressure, the final friction and
the log of every stage; it makes bodies for a new simulation with :meth:`Packing.make_bodies`
and is saved to / loaded from ``.npz``.
"""

from __future__ import annotations

import hashlib
import json
import math
import time as wallclock
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib.path import Path as PolygonPath

from contact_laws.bond import Bond
from contact_laws.coulomb import Coulomb
from contact_laws.linear_elastic import LinearElastic
from contact_laws.model import ContactModel
from pydem_edu.bodies.base import Body
from pydem_edu.bodies.mass_properties import union_of_discs
from pydem_edu.bodies.shapes import ParticleShape
from pydem_edu.damping import CundallLocalDamping
from pydem_edu.errors import InputError, InputFileError, PreflightError
from pydem_edu.materials import Material
from pydem_edu.simulation import Simulation
from pydem_edu.validation import require_in_range, require_memory, require_positive
from pydem_edu.walls import Segment

#: The loosest porosity (1 - sum of disc areas / polygon area) REDF is asked for.  REDF packs by
#: growing the particles until they press on each other; looser than this they reach full size
#: first, and the result is a cloud of particles, not a packing.  Measured in the quick release box
#: of the section 3 avalanche (model 3's, particles 3 x the paper's size, 94-307 of them, seed 0;
#: 2026-12-22), as the share of particles touching nothing when REDF ends (no contact in the first
#: step of the scenario's simulation), and the mean distance gravity then moves them while they
#: settle in the box (``scenarios.avalanche.prepare``), in mean disc diameters d:
#:
#: ======== ========================= ========================= =========================
#: porosity A discs                   C clumps                  B clumps
#: ======== ========================= ========================= =========================
#: 0.18     3 % touch nothing, 0.01 d (REDF cannot fit them)    66 %, 1.01 d
#: 0.24     36 %, 0.14 d              18 %, 0.29 d              89 %, 1.13 d
#: 0.30     75 %, 0.98 d              42 %, 0.36 d              87 %, 1.58 d
#: 0.35     83 %, 1.32 d              59 %, 1.44 d              80 %, 1.53 d
#: 0.40     89 %, 1.46 d              84 %, 1.70 d              89 %, 2.16 d
#: ======== ========================= ========================= =========================
#:
#: Above 0.3 most particles of every type touch nothing and the mass falls by more than a diameter
#: when gravity comes on, and is still moving when the 6 s of settling end: gravity, not REDF, makes
#: the packing (the paper: "because of the low considered porosity value, applying gravity does not
#: change the microstructure").  0.3 is the edge (the C clumps still settle as packed, the A discs
#: barely) and the loosest the project uses (its tests' small avalanches; 0.18 at the paper's scale,
#: 0.24 in the quick version, 0.2 and 0.25 in section 4).  A B clump counts its discs' overlap twice
#: in this convention (docs/paper-notes.md, porosity and particle counts): its union porosity is 0.1
#: higher, which is why it is loose already at 0.18.
MAX_POROSITY = 0.3


def require_packing_porosity(porosity: float) -> float:
    """``float(porosity)`` if it lies in (0, MAX_POROSITY], else InputError naming it, the range and why."""
    value = require_in_range("porosity", porosity, 0.0, 1.0, low_inclusive=False, high_inclusive=False)
    if value > MAX_POROSITY:
        raise InputError(
            f"porosity = {porosity!r} is outside the allowed range (0, {MAX_POROSITY:g}]: looser than "
            f"{MAX_POROSITY:g} REDF does not pack the particles, they reach full size before they press on each other "
            "(at 0.35, 59-83 % of them touch nothing) and fall by more than a diameter when gravity comes on "
            "(pydem_edu.packing.redf.MAX_POROSITY).  Ask for at most 0.3 (the paper packs at 0.18)")
    return value


def polygon_area(polygon: np.ndarray) -> float:
    """Area [m^2] of a simple polygon (vertices (k, 2), either orientation), shoelace formula."""
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def polygon_perimeter(polygon: np.ndarray) -> float:
    return float(np.sum(np.hypot(*(np.roll(polygon, -1, axis=0) - polygon).T)))


def distance_to_boundary(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Distance [m] from each point (n, 2) to the nearest edge of the polygon."""
    start, end = polygon, np.roll(polygon, -1, axis=0)
    edge = end - start
    rel = points[:, None, :] - start[None, :, :]
    t = np.clip(np.sum(rel * edge[None], axis=2) / np.sum(edge * edge, axis=1)[None], 0.0, 1.0)
    closest = start[None] + t[..., None] * edge[None]
    return np.min(np.hypot(*(points[:, None, :] - closest).transpose(2, 0, 1)), axis=1)


@dataclass
class Packing:
    """A packed assembly: one shape, per-particle sizes, positions and angles, and how it was reached.

    scales (n,) size factor of each particle (1 = the shape as given); positions (n, 2) the
    centroid of each particle [m]; angles (n,) [rad]; porosity: 1 - sum of disc areas / polygon
    area (docs/paper-notes.md, porosity and particle counts); porosity_union: the same with each
    clump's overlap counted once; pressure: boundary pressure at the end [Pa]; wall_pressures: per
    polygon edge [Pa]; friction_deg: the friction angle REDF ended at; stages: one dict per stage
    (scale factor, friction, pressure, kinetic energy); steps: time steps used; wall_time [s].
    """

    shape: ParticleShape
    polygon: np.ndarray
    scales: np.ndarray
    positions: np.ndarray
    angles: np.ndarray
    porosity: float
    porosity_union: float
    pressure: float
    wall_pressures: list[float]
    friction_deg: float
    stages: list[dict] = field(default_factory=list)
    steps: int = 0
    wall_time: float = 0.0

    def __len__(self) -> int:
        return int(self.scales.shape[0])

    def make_bodies(self, material: Material, bond: Bond | None = None) -> list[Body]:
        """Bodies at the packed places, for a new simulation (clusters get ``bond``)."""
        return [self.shape.make(material, float(s), p, float(a), bond=bond)
                for s, p, a in zip(self.scales, self.positions, self.angles, strict=True)]

    def summary(self) -> dict:
        """The numbers a report needs (JSON-ready)."""
        return {"count": len(self), "kind": self.shape.kind, "porosity": self.porosity,
                "porosity_union": self.porosity_union, "pressure_Pa": self.pressure,
                "wall_pressures_Pa": self.wall_pressures, "final_friction_deg": self.friction_deg,
                "stages": len(self.stages), "steps": self.steps, "wall_time_s": self.wall_time}

    def save(self, path: str | Path) -> None:
        """Write the packing to ``path`` (``.npz``: its arrays, and its other fields as JSON; no pickle),
        atomically (:func:`~pydem_edu.io.files.atomic_output`: concurrent writers of one path are safe)."""
        from pydem_edu.io.files import atomic_output

        meta = {"kind": self.shape.kind, "discs": self.shape.discs, "porosity": self.porosity,
                "porosity_union": self.porosity_union, "pressure": self.pressure,
                "wall_pressures": self.wall_pressures, "friction_deg": self.friction_deg,
                "stages": self.stages, "steps": self.steps, "wall_time": self.wall_time,
                "checksum": self._checksum()}
        with atomic_output(Path(path)) as temporary:
            np.savez(temporary, polygon=self.polygon, scales=self.scales, positions=self.positions, angles=self.angles,
                     meta=np.array(json.dumps(meta)))

    def _checksum(self) -> str:
        """SHA-256 of the arrays and the shape (what a run made from the packing depends on)."""
        digest = hashlib.sha256(json.dumps([self.shape.kind, self.shape.discs]).encode())
        for array in (self.polygon, self.scales, self.positions, self.angles):
            array = np.ascontiguousarray(array, dtype=float)
            digest.update(f"{array.shape}".encode())
            digest.update(array.tobytes())
        return digest.hexdigest()

    @classmethod
    def load(cls, path: str | Path) -> Packing:
        """The packing :meth:`save` wrote to ``path``, the same to the last bit (its shape's discs are kept
        as saved: :meth:`ParticleShape.from_centred_discs`); InputFileError naming the file if it is
        not one, was cut short or is damaged (the checksum of its arrays)."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as data:
                meta = json.loads(str(data["meta"]))
                shape = ParticleShape.from_centred_discs(meta["kind"], tuple(tuple(d) for d in meta["discs"]))
                packing = cls(shape, data["polygon"], data["scales"], data["positions"], data["angles"],
                              meta["porosity"], meta["porosity_union"], meta["pressure"], meta["wall_pressures"],
                              meta["friction_deg"], meta["stages"], meta["steps"], meta["wall_time"])
        except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile) as error:
            raise InputFileError(f"{path} is not a readable packing file (damaged or cut short: {type(error).__name__}: "
                                 f"{error}); delete it to pack again") from None
        if meta.get("checksum") != packing._checksum():
            raise InputFileError(f"{path} is damaged: its arrays do not match their SHA-256 checksum; delete it to pack "
                                 "again")
        count = len(packing.scales)
        if packing.positions.shape != (count, 2) or packing.angles.shape != (count,) or packing.polygon.ndim != 2:
            raise InputFileError(f"{path} is not a packing file: its arrays do not agree ({count} scales, positions "
                                 f"{packing.positions.shape}, angles {packing.angles.shape}); delete it to pack again")
        return packing


def fill_count(region_area: float, particle_area: float, porosity: float, dispersity: float) -> float:
    """How many particles of area ``particle_area`` [m^2] (the sum of their discs' areas, at size
    factor 1) fill ``region_area`` [m^2] at ``porosity`` with sizes uniform in [1 - d, 1 + d]:
    (1 - n) A / (a (1 + d^2/3)), not rounded.  inf for particles too small for a float's area
    (a check can then refuse them before anything is packed)."""
    mean_square_size = 1.0 + dispersity**2 / 3.0
    if particle_area * mean_square_size == 0.0:
        return math.inf
    return (1.0 - porosity) * region_area / (particle_area * mean_square_size)


def expected_count(shape: ParticleShape, polygon: np.ndarray, porosity: float, dispersity: float) -> int:
    """Particles of ``shape`` filling ``polygon`` at ``porosity`` with sizes uniform in [1 - d, 1 + d]."""
    return round(fill_count(polygon_area(polygon), shape.area, porosity, dispersity))


def _grid_sites(polygon: np.ndarray, count: int) -> tuple[np.ndarray, float]:
    """At least ``count`` square-grid nodes inside the polygon, each >= half a spacing from its edges."""
    area = polygon_area(polygon)
    spacing = math.sqrt(area / count)
    lower, upper = polygon.min(axis=0), polygon.max(axis=0)
    inside = PolygonPath(polygon)
    for _ in range(200):
        xs = np.arange(lower[0] + 0.5 * spacing, upper[0], spacing)
        ys = np.arange(lower[1] + 0.5 * spacing, upper[1], spacing)
        grid = np.array(np.meshgrid(xs, ys)).reshape(2, -1).T
        grid = grid[inside.contains_points(grid)]
        grid = grid[distance_to_boundary(grid, polygon) >= 0.5 * spacing]
        if len(grid) >= count:
            return grid, spacing
        spacing *= 0.97
    raise InputError(f"could not place {count} particles in the polygon (area {area:.4g} m^2)")


def _boundary_pressures(sim: Simulation, edge_lengths: np.ndarray) -> tuple[float, list[float]]:
    contacts = sim.contacts
    wall = contacts.is_wall
    per_wall = np.bincount(contacts.wall[wall], weights=np.abs(contacts.normal_force[wall]),
                           minlength=len(edge_lengths))
    return float(per_wall.sum() / edge_lengths.sum()), [float(p) for p in per_wall / edge_lengths]


def redf_pack(
    polygon: np.ndarray,
    shape: ParticleShape,
    material: Material,
    *,
    porosity: float = 0.18,
    dispersity: float = 0.3,
    count: int | None = None,
    seed: int = 0,
    wall_material: Material | None = None,
    max_pressure: float | None = None,
    growth: float = 0.01,
    relax_steps: int = 100,
    relax_damping: float = 0.7,
    max_stages: int = 5000,
    final_relax_stages: int = 30,
    max_wait_stages: int = 20,
    progress: Callable[[str], None] | None = None,
    max_overlap: float = 0.05,
) -> Packing:
    """Fill ``polygon`` (vertices (k, 2) [m], counter-clockwise or not) with ``shape`` particles by REDF.

    Parameters
    ----------
    material : the particles' material (density, k_n, k_s, starting friction angle phi_m).
    porosity : target porosity n in (0, MAX_POROSITY = 0.3], sum-of-disc-areas convention, default 0.18
        (looser is a cloud, not a packing: MAX_POROSITY).
    dispersity : d in [0, 1): size factors uniform in [1 - d, 1 + d], default 0.3 (the paper's 30 %).
    count : number of particles; default from the porosity (module docstring).  A count whose run
        would need more memory than the machine has available is refused before anything is
        allocated (:func:`~pydem_edu.validation.require_memory`).
    seed : random seed of the sizes, places and orientations.
    wall_material : the box walls' material, default ``material``.
    max_pressure : boundary pressure limit [Pa]; default 1e-4 x K_n (K_n = k_n/2, two particles in
        series), i.e. mean overlaps of order 1e-4 of a diameter.
    growth : size increase per stage, default 0.01 (five times larger while no wall is loaded).
    relax_steps : steps of relaxation after each stage, default 100.
    relax_damping : Cundall's chi during packing, in [0, 1), default 0.7.
    max_stages, final_relax_stages, max_wait_stages : limits on the number of stages
        (PreflightError past the first: the particles do not fit).
    progress : called with a one-line status after each stage (e.g. ``print``).
    max_overlap : the largest overlap between two particles the finished packing may keep, as a
        fraction of the smaller radius, default 0.05 (a Simulation's ``initial_overlap_tolerance``);
        past it the particles do not fit and PreflightError says so.
    """
    polygon = np.asarray(polygon, dtype=float)
    if polygon.ndim != 2 or polygon.shape[1] != 2 or len(polygon) < 3:
        raise InputError(f"polygon must be (k >= 3, 2) vertices, got shape {polygon.shape}")
    porosity = require_packing_porosity(porosity)
    dispersity = require_in_range("dispersity", dispersity, 0.0, 1.0, high_inclusive=False)
    growth = require_in_range("growth", growth, 0.0, 0.5, low_inclusive=False)
    relax_damping = require_in_range("relax_damping", relax_damping, 0.0, 1.0, high_inclusive=False)
    relax_steps = int(require_positive("relax_steps", relax_steps))
    # the count, and the memory it takes, before anything is drawn or allocated (require_memory)
    if count is None:
        expected = fill_count(polygon_area(polygon), shape.area, porosity, dispersity)
        require_memory(f"porosity = {porosity:g} in a polygon of {polygon_area(polygon):.4g} m^2 (no count given)",
                       expected, len(shape.discs))
        count = round(expected)
    else:
        require_memory(f"count = {count}", require_positive("count", count), len(shape.discs))
    count = int(require_positive("count", count))
    wall_material = wall_material or material
    if max_pressure is None:
        max_pressure = 1e-4 * 0.5 * material.kn
    max_pressure = require_positive("max_pressure", max_pressure, "Pa")
    started = wallclock.perf_counter()

    rng = np.random.default_rng(seed)
    area = polygon_area(polygon)
    scales = rng.uniform(1.0 - dispersity, 1.0 + dispersity, count)
    scales *= math.sqrt((1.0 - porosity) * area / (shape.area * float(np.sum(scales**2))))
    sites, spacing = _grid_sites(polygon, count)
    positions = sites[rng.choice(len(sites), size=count, replace=False)]
    angles = rng.uniform(0.0, 2.0 * math.pi, count) if shape.kind != "disc" else np.zeros(count)
    factor = min(1.0, 0.45 * spacing / (float(scales.max()) * shape.reach))

    bodies = [shape.make(material, float(s * factor), p, float(a), bond=Bond())
              for s, p, a in zip(scales, positions, angles, strict=True)]
    edges = np.roll(polygon, -1, axis=0) - polygon
    edge_lengths = np.hypot(*edges.T)
    walls = [Segment(polygon[k], polygon[(k + 1) % len(polygon)], wall_material) for k in range(len(polygon))]
    model = ContactModel(LinearElastic(), Coulomb(), bond=Bond())
    sim = Simulation(bodies, walls, particle_model=model, wall_model=model, damping=CundallLocalDamping(relax_damping),
                     gravity=(0.0, 0.0), track_energy=False)
    friction = min(material.friction_deg, wall_material.friction_deg)
    sim.set_friction(particle_deg=material.friction_deg, wall_deg=wall_material.friction_deg)

    stages: list[dict] = []
    final_stages = 0
    waited = 0
    for _ in range(max_stages):
        pressure, _ = _boundary_pressures(sim, edge_lengths)
        if pressure > max_pressure and friction > 0.0:
            friction = 0.0 if friction < 0.5 else 0.5 * friction
            sim.set_friction(particle_deg=friction, wall_deg=friction)
        elif factor < 1.0 and (pressure <= max_pressure or waited >= max_wait_stages):
            # fast while the walls feel nothing; slower as the pressure nears its limit; past the
            # limit (frictionless, after waiting max_wait_stages), at 2 % of ``growth``, so that it ends
            if pressure < 0.01 * max_pressure:
                rate = 5.0 * growth
            else:
                rate = max(0.02, 1.0 - pressure / max_pressure) * growth
            new_factor = min(1.0, factor * (1.0 + rate))
            sim.scale_bodies(new_factor / factor, scale_time_step=True)
            factor = new_factor
            waited = 0
        else:
            waited += 1  # relax at constant size until the pressure falls
        sim.run(steps=relax_steps)
        pressure, _ = _boundary_pressures(sim, edge_lengths)
        stages.append({"scale_factor": factor, "friction_deg": friction, "pressure_Pa": pressure,
                       "kinetic_energy_J": sim.kinetic_energy()})
        if progress is not None:
            progress(f"REDF stage {len(stages)}: size x{factor:.4f}, friction {friction:.3g} deg, "
                     f"p = {pressure:.4g} Pa (limit {max_pressure:.3g})")
        if factor >= 1.0:
            final_stages += 1
            # at full size: done when the pressure is low and no two particles overlap more than
            # max_overlap (a jam the walls do not feel: two clumps locked together), or after
            # ``final_relax_stages`` more relaxations (the asked porosity is then denser than the
            # shape packs at that pressure)
            settled = pressure <= max_pressure and sim.largest_overlap_fraction(walls=False) <= max_overlap
            if settled or final_stages >= final_relax_stages:
                break
    else:
        raise PreflightError(f"REDF did not reach full size in max_stages = {max_stages} stages (size x{factor:.4f}, "
                             f"pressure {pressure:.4g} Pa, limit {max_pressure:.4g} Pa): {count} particles of this "
                             f"shape do not fit into the polygon at porosity {porosity:g}; pack fewer (count, or a "
                             "higher porosity) or a larger region")

    pressure, wall_pressures = _boundary_pressures(sim, edge_lengths)
    overlap = sim.largest_overlap_fraction(walls=False)
    if overlap > max_overlap:  # the particles do not fit: a simulation of them would refuse to start
        raise PreflightError(
            f"REDF could not fit {count} particles of this shape into the polygon (area {area:.4g} m^2) at full "
            f"size: after {len(stages)} stages the largest overlap between two particles is {overlap:.3g} of the "
            f"smaller radius (allowed: max_overlap = {max_overlap:g}, a simulation's initial_overlap_tolerance) "
            f"and the boundary pressure {pressure:.4g} Pa (limit {max_pressure:.3g} Pa); pack fewer particles "
            "(count, or a higher porosity) or a larger region")
    final_positions, final_angles = _particle_poses(sim, shape, count)
    union_area = union_of_discs(np.asarray(shape.discs)[:, :2], np.asarray(shape.discs)[:, 2]).area
    solid = float(np.sum(scales**2))
    return Packing(
        shape=shape, polygon=polygon, scales=scales, positions=final_positions, angles=final_angles,
        porosity=1.0 - shape.area * solid / area, porosity_union=1.0 - union_area * solid / area,
        pressure=pressure, wall_pressures=wall_pressures, friction_deg=friction, stages=stages,
        steps=sim.step_count, wall_time=wallclock.perf_counter() - started,
    )


def _particle_poses(sim: Simulation, shape: ParticleShape, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Centroid (sum of disc areas) and orientation of every particle of a packing simulation."""
    discs = sim.discs
    group = sim.bodies.group[discs.body]
    weight = discs.radius**2
    centres = sim.disc_positions
    total = np.bincount(group, weights=weight, minlength=count)
    centroid = np.column_stack([np.bincount(group, weights=weight * centres[:, 0], minlength=count),
                                np.bincount(group, weights=weight * centres[:, 1], minlength=count)]) / total[:, None]
    if shape.kind == "disc":
        return centroid, np.zeros(count)
    if shape.kind == "clump":
        return centroid, sim.bodies.angle.copy()
    # a cluster: the rotation that best maps the shape's disc offsets onto the discs' places (2-D Kabsch)
    per = len(shape.discs)
    template = np.tile(np.asarray(shape.discs)[:, :2], (count, 1))  # discs of a cluster are consecutive rows
    world = centres - centroid[group]
    cross = np.bincount(group, weights=template[:, 0] * world[:, 1] - template[:, 1] * world[:, 0], minlength=count)
    dot = np.bincount(group, weights=template[:, 0] * world[:, 0] + template[:, 1] * world[:, 1], minlength=count)
    assert len(discs) == per * count
    return centroid, np.arctan2(cross, dot)
