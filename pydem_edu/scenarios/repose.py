"""The angle-of-repose test of section 4.2 as a value: ``ReposeScenario``.

"Numerical simulations were performed to reproduce the angle of repose of a pile of the granular
material sited on a horizontal plane covered with fixed particles (bed friction angle equivalent
to the macroscopic internal friction angle)."  The paper does not say how the pile was made; the
laboratory angles it matches were measured on "a wedge-type pile".  Two procedures
(``pour_procedure``, docs/section4.md).  The default, ``"wedge"``, the wedge left behind a gate:

1. A rectangular box ``wedge_aspect`` times as wide as it is high, on a row of fixed discs of the
   material's disc radius (the rough base), between a back wall (x = -width, the material's
   phi_m) and a gate (x = 0), holds the ``count`` particles at ``porosity``, filled by REDF; the
   base runs on ``base_extent`` box heights past the gate.
2. Settle in the closed box with Cundall damping (a preparation step), remove the gate, and let
   the particles run out onto the base until their rms speed is below ``rest_speed``, with
   Cundall's local damping ``pour_damping`` (chi of eq 7) while they move.  The paper does not say
   what damping PFC2D used (its default for quasi-static problems is 0.7); the angle depends on it
   strongly.  The default, chi = 0.33 with 800 particles, is the calibration of docs/section4.md:
   fitted on glass (phi_m = 26 deg -> 28 deg), it predicts vestolen (phi_m = 28.5 deg -> 33.5 deg).
3. Measure the angle of the wedge that stays against the back wall: the flank that falls from
   its crest towards the gate (the grains that ran out lie low on the base, below the fit's range;
   :func:`pydem_edu.measure.repose.repose_angle`).

``"hopper"``, a heap poured from a hopper (the procedure of the first calibration attempts; with
it no single chi gives both materials their angles, docs/section4.md):

1. A hopper (two frictionless walls ``hopper_half_angle`` from the vertical, an outlet
   ``outlet_diameters`` mean particle sizes wide, closed by a lid) holds the ``count`` particles,
   filled by REDF.  Its outlet is ``outlet_height`` above the fixed-disc base:
   ``outlet_height_factor`` (0.7) times the height of a heap at 35 deg, so that the heap grows up
   to the outlet and the last grains arrive gently.
2. Settle in the closed hopper as above, open the outlet, and let the particles pour out into a
   heap (damping ``pour_damping`` as above).  (A column collapse, tried first, leaves a pile
   10-20 deg flatter than its repose angle: the grains arrive with the momentum of the collapse.)
3. Measure the repose angle of both flanks of the heap (the particles below the outlet).

Contacts: HystereticCR(CRd) + Coulomb with phi_m between all particles, the fixed ones included
(eq 3: the base has the material's own phi_m), the material of :mod:`pydem_edu.scenarios.chute`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import ClassVar

import numpy as np

from contact_laws.coulomb import Coulomb
from contact_laws.model import ContactModel
from pydem_edu import timestep
from pydem_edu.bodies.base import Body
from pydem_edu.bodies.shapes import ParticleShape
from pydem_edu.damping import NoDamping
from pydem_edu.errors import InputError, UnknownNameError
from pydem_edu.materials import Material
from pydem_edu.packing.redf import redf_pack, require_packing_porosity
from pydem_edu.scenarios.chute import LAB_MATERIALS, require_lab_material
from pydem_edu.scenarios.files import check_changes, refuse_name_with_preset, scenario_from_file, scenario_to_toml
from pydem_edu.scenarios.law_choice import check_law_parameters, make_normal_law, normal_law_class
from pydem_edu.scenarios.preparation import particles_time_step_report
from pydem_edu.simulation import Simulation
from pydem_edu.validation import require_count, require_in_range, require_memory, require_positive
from pydem_edu.walls import Segment, Wall

#: the quick version: half the particles.  Not fewer: a wedge of 200 grains is too small for the
#: calibration to hold (at chi = 0.33 it stood vestolen at 22.9 deg below glass at 31.0 deg, means
#: of three packings; docs/section4.md)
QUICK = {"count": 400}

#: how the pile is made: the wedge left behind a gate, or poured from a hopper (module docstring)
POUR_PROCEDURES = ("wedge", "hopper")

#: the paper's calibration (section 4.2): phi_m -> repose angle
PAPER_REPOSE = {"vestolen": {"phi_m": 28.5, "angle_deg": 33.5}, "glass": {"phi_m": 26.0, "angle_deg": 28.0}}


@dataclass(frozen=True)
class ReposeScenario:
    """One repose-angle pile.  Lengths m, angles deg, times s, speeds m/s, stiffness N/m.

    ``material`` ("vestolen" or "glass"), ``phi_m`` (default: the material's Table 5 value),
    ``CRd`` (default: the material's particle-particle rebound, as in the chute), ``count``
    particles, ``normal_law`` (any registered normal law, CRd its rebound; ``law_parameters`` its
    other parameters), the hopper (``outlet_diameters``, ``hopper_half_angle`` [deg from the vertical]),
    ``porosity`` and ``dispersity`` of the REDF packing, ``seed``, stiffness ``kn`` = ``ks``;
    ``base_extent`` (half-length of the fixed base in heap heights), ``base_disc_factor`` (the
    fixed discs' radius over the material's disc radius: 1 by default; smaller makes a smoother
    base); ``settle_damping``, ``settle_speed``; ``pour_damping`` (Cundall's chi while the heap
    forms, in [0, 1); 0.33 by default, the calibrated value), ``rest_speed``, ``max_duration``;
    ``pour_procedure`` ("wedge", the default, or "hopper": the module docstring) and, for the
    wedge, ``wedge_aspect`` (the box's width over its height, in [0.5, 10]; the hopper's keys
    ``outlet_diameters``, ``hopper_half_angle`` and ``outlet_height_factor`` are then unused).
    The defaults (800 particles, chi = 0.33, the wedge) are the calibrated heap of
    docs/section4.md; the first attempts' hopper heap is ``pour_procedure="hopper", count=400,
    pour_damping=0.0``.
    """

    kind: ClassVar[str] = "heap"
    quick_changes: ClassVar[dict[str, object]] = QUICK

    name: str = ""  # "" : "heap-" + material
    material: str = "vestolen"
    phi_m: float | None = None
    CRd: float | None = None
    count: int = 800
    outlet_diameters: float = 5.0
    hopper_half_angle: float = 30.0
    outlet_height_factor: float = 0.7
    porosity: float = 0.25
    dispersity: float = 0.2
    seed: int = 0
    kn: float = 1.0e6
    ks: float = 1.0e6
    normal_law: str = "hysteretic_cr"
    law_parameters: dict[str, float] = field(default_factory=dict)
    base_extent: float = 4.0
    base_disc_factor: float = 1.0
    settle_damping: float = 0.7
    pour_damping: float = 0.33
    settle_speed: float = 0.002
    max_settle_time: float = 0.5
    rest_speed: float = 0.002
    max_duration: float = 4.0
    dt_safety: float = 0.1
    pour_procedure: str = "wedge"
    wedge_aspect: float = 2.0

    def __post_init__(self) -> None:
        require_lab_material(self.material)
        if not self.name:
            object.__setattr__(self, "name", f"heap-{self.material}")
        if self.phi_m is not None:
            require_in_range("phi_m", self.phi_m, 0.0, 90.0, high_inclusive=False, unit="deg")
        if self.CRd is not None:
            require_in_range("CRd", self.CRd, 0.0, 1.0, low_inclusive=False)
        normal_law_class(self.normal_law)
        object.__setattr__(self, "law_parameters", check_law_parameters(self.law_parameters))
        if not isinstance(self.count, int) or isinstance(self.count, bool) or self.count < 20:
            raise InputError(f"count = {self.count!r} must be an integer >= 20")
        require_in_range("hopper_half_angle", self.hopper_half_angle, 0.0, 80.0, unit="deg")
        for name in ("outlet_diameters", "outlet_height_factor", "kn", "ks", "base_extent", "base_disc_factor",
                     "settle_speed", "max_settle_time", "rest_speed", "max_duration"):
            require_positive(name, getattr(self, name))
        require_packing_porosity(self.porosity)  # REDF's: (0, 0.3], looser is not a packing
        require_in_range("dispersity", self.dispersity, 0.0, 1.0, high_inclusive=False)
        require_in_range("settle_damping", self.settle_damping, 0.0, 1.0, high_inclusive=False)
        require_in_range("pour_damping", self.pour_damping, 0.0, 1.0, high_inclusive=False)
        require_in_range("dt_safety", self.dt_safety, 0.0, 1.0, low_inclusive=False)
        # NumPy's default_rng, which REDF draws from, takes no negative seed
        require_count("seed", self.seed, minimum=0)
        if self.pour_procedure not in POUR_PROCEDURES:
            raise InputError(f"pour_procedure = {self.pour_procedure!r}; valid: {', '.join(POUR_PROCEDURES)}")
        require_in_range("wedge_aspect", self.wedge_aspect, 0.5, 10.0)
        # a dt_safety the simulation built after the packing would refuse (fewer than 6 steps per
        # contact: above 0.45 for the glass discs, 0.50 for the vestolen clumps), refused before packing
        timestep.require_dt_safety(self.dt_safety, self._time_step_report(),
                                   f"{self.material} particles ({self.shape.kind}s)")
        require_memory(f"count = {self.count}", self.count, len(self.shape.discs))  # before anything is packed

    @classmethod
    def presets(cls) -> tuple[str, ...]:
        """One heap per lab material: "heap-vestolen", "heap-glass"."""
        return tuple(f"heap-{material}" for material in LAB_MATERIALS)

    @classmethod
    def from_preset(cls, name: str, /, quick: bool = False, **changes: object) -> ReposeScenario:
        """The heap of ``name`` ("heap-vestolen", "heap-glass"): the material's Table 5 values;
        ``changes``: fields (not ``name``: files.refuse_name_with_preset)."""
        if name not in cls.presets():
            raise UnknownNameError(f"unknown heap {name!r}; valid: {', '.join(cls.presets())}")
        refuse_name_with_preset(name, changes)
        check_changes(cls, changes, name)
        values = {"name": name, "material": name.removeprefix("heap-"), **(QUICK if quick else {}), **changes}
        return cls(**values)  # type: ignore[arg-type]

    @classmethod
    def from_toml(cls, path: str | Path) -> ReposeScenario:
        """Read a scenario file with ``kind = "heap"`` (:mod:`pydem_edu.scenarios.files`)."""
        return scenario_from_file(cls, path)

    def to_toml(self) -> str:
        """The scenario as a TOML file (every key, with its unit in a comment; phi_m and CRd, when
        derived from the material, as comments)."""
        return scenario_to_toml(self, ["pydem-edu heap scenario (Banton et al. 2009, section 4.2): the angle of repose",
                                       "  pydem-edu repose --material MATERIAL ... runs it"], _UNITS)

    def replace(self, **changes: object) -> ReposeScenario:
        """A changed copy, validated again (an unknown field is refused with the closest one named)."""
        check_changes(type(self), changes, type(self).__name__)
        return replace(self, **changes)  # type: ignore[arg-type]

    def as_dict(self) -> dict:
        return asdict(self) | {"phi_m": self.friction_deg, "CRd": self.rebound}

    def steps_per_contact(self) -> float:
        """The time steps per contact period (T / dt, what the pre-flight counts) of the simulation this
        scenario builds, known before packing: exact, they do not depend on the particles' sizes
        (:func:`~pydem_edu.scenarios.preparation.particles_time_step_report`)."""
        return self._time_step_report().steps_at_stability_limit / self.dt_safety

    def _time_step_report(self) -> timestep.TimeStepReport:
        """The pre-flight analysis of two particles and a wall (the hopper's, the lid's and the end walls'
        stiffness is the particles'; the base's fixed discs are particles)."""
        walls = Material(kn=self.kn, ks=self.ks, friction_deg=0.0)
        return particles_time_step_report(self.shape, self.particle, walls, self.contact_model(), self.contact_model())

    @property
    def friction_deg(self) -> float:
        return LAB_MATERIALS[self.material].phi_m if self.phi_m is None else float(self.phi_m)

    @property
    def rebound(self) -> float:
        return LAB_MATERIALS[self.material].pair_rebound if self.CRd is None else float(self.CRd)

    @property
    def shape(self) -> ParticleShape:
        return LAB_MATERIALS[self.material].shape

    @property
    def particle(self) -> Material:
        return Material(density=LAB_MATERIALS[self.material].density, kn=self.kn, ks=self.ks,
                        friction_deg=self.friction_deg)

    @property
    def disc_radius(self) -> float:
        """Radius [m] of the material's discs."""
        return float(self.shape.discs[0][2])

    @property
    def base_radius(self) -> float:
        """Radius [m] of the fixed base discs: ``base_disc_factor`` x the material's disc radius."""
        return self.base_disc_factor * self.disc_radius

    def contact_model(self) -> ContactModel:
        """``normal_law`` (HystereticCR by default) with CRd + Coulomb, for every contact."""
        return ContactModel(make_normal_law(self.normal_law, self.rebound, self.law_parameters, "CRd"), Coulomb())

    @property
    def particle_length(self) -> float:
        """The particle's largest extent [m] (a disc's diameter, a clump's length)."""
        return 2.0 * self.shape.reach

    @property
    def area(self) -> float:
        """Area [m^2] the particles fill at ``porosity``."""
        return self.count * self.shape.area * (1.0 + self.dispersity**2 / 3.0) / (1.0 - self.porosity)

    @property
    def outlet_height(self) -> float:
        """Height [m] of the outlet above the base's top: ``outlet_height_factor`` x H, H = sqrt(A tan 35 deg)."""
        return self.outlet_height_factor * math.sqrt(self.area * math.tan(math.radians(35.0)))

    def hopper(self) -> np.ndarray:
        """The hopper's trapezoid (4, 2) [m], outlet at the bottom, centred on x = 0."""
        outlet = self.outlet_diameters * self.particle_length
        spread = math.tan(math.radians(self.hopper_half_angle))
        # area = h (outlet + h spread) -> the height h of the fill
        height = (-outlet + math.sqrt(outlet**2 + 4.0 * spread * self.area)) / (2.0 * spread) if spread > 0 \
            else self.area / outlet
        bottom = self.base_radius + self.outlet_height
        top_half = 0.5 * outlet + height * spread
        return np.array([[-0.5 * outlet, bottom], [0.5 * outlet, bottom], [top_half, bottom + height],
                         [-top_half, bottom + height]])

    @property
    def is_wedge(self) -> bool:
        return self.pour_procedure == "wedge"

    @property
    def heap_ceiling(self) -> float:
        """Height [m] below which a particle at rest belongs to the pile (the hopper's outlet; none for the wedge)."""
        return math.inf if self.is_wedge else self.base_radius + self.outlet_height

    def wedge_box(self) -> np.ndarray:
        """The wedge's box (4, 2) [m]: ``wedge_aspect`` x H wide, H high, A = ``area``; the gate at x = 0."""
        height = math.sqrt(self.area / self.wedge_aspect)
        width = self.wedge_aspect * height
        bottom = self.base_radius
        return np.array([[-width, bottom], [0.0, bottom], [0.0, bottom + height], [-width, bottom + height]])

    def container(self) -> np.ndarray:
        """The polygon REDF fills: the hopper, or the wedge's box."""
        return self.wedge_box() if self.is_wedge else self.hopper()

    def _base_span(self) -> tuple[int, int]:
        """First and last index k of the base discs (centres at x = 2 r k)."""
        r = self.base_radius
        if self.is_wedge:
            box = self.wedge_box()
            height = box[2, 1] - box[1, 1]
            # from the first disc whose left edge is inside the back wall
            return math.ceil((box[0, 0] + r) / (2.0 * r)), math.ceil(self.base_extent * height / r)
        n = math.ceil(self.base_extent * self.outlet_height / r)
        return -n, n

    def base(self) -> list[Body]:
        """The rough base: touching fixed discs centred on y = 0, over +- base_extent heap heights
        (hopper) or from the back wall to base_extent box heights past the gate (wedge)."""
        r = self.base_radius
        first, last = self._base_span()
        material = self.particle
        return [ParticleShape.disc(r).make(material, position=(2.0 * r * k, 0.0), fixed=True)
                for k in range(first, last + 1)]

    def outlet_lid(self) -> list[Wall]:
        """The wall removed at release: the lid closing the hopper's outlet, or the wedge's gate."""
        smooth = Material(kn=self.kn, ks=self.ks, friction_deg=0.0)
        if self.is_wedge:
            box = self.wedge_box()
            return [Segment(box[1], box[2], smooth)]
        c = self.hopper()
        return [Segment(c[0], c[1], smooth)]

    def hopper_walls(self) -> list[Wall]:
        """The walls that stay: the hopper's two frictionless inclined walls (none for the wedge:
        its back wall is an end wall)."""
        if self.is_wedge:
            return []
        c = self.hopper()
        wall = Material(kn=self.kn, ks=self.ks, friction_deg=0.0)
        return [Segment(c[0], c[3], wall), Segment(c[1], c[2], wall)]

    def end_walls(self) -> list[Wall]:
        """Vertical walls at both ends of the base, with the material's phi_m (nothing leaves the
        domain); the wedge's left one is its back wall."""
        r = self.base_radius
        first, last = self._base_span()
        wall = Material(kn=self.kn, ks=self.ks, friction_deg=self.friction_deg)
        if self.is_wedge:
            box = self.wedge_box()
            top = float(box[2, 1])
            left = float(box[0, 0])
        else:
            top = float(self.hopper()[2, 1])
            left = 2.0 * r * (first - 1)
        right = 2.0 * r * (last + 1)
        return [Segment((left, 0.0), (left, top), wall), Segment((right, 0.0), (right, top), wall)]


_UNITS = {"name": "heap-MATERIAL by default", "material": "vestolen or glass",
          "phi_m": "deg (default: the material's Table 5 value)",
          "CRd": "(V_f/V_i)^2 between particles (default: the material's)", "count": "particles",
          "normal_law": "a registered normal law (pydem-edu laws)", "law_parameters": "the normal law's other parameters",
          "outlet_diameters": "particle lengths", "hopper_half_angle": "deg from the vertical",
          "outlet_height_factor": "of the heap's expected height", "porosity": "sum of disc areas",
          "dispersity": "sizes in [1-d, 1+d]", "kn": "N/m", "ks": "N/m", "base_extent": "heap heights",
          "base_disc_factor": "x the particles' disc radius", "settle_damping": "Cundall chi while settling",
          "pour_damping": "Cundall chi while the heap forms", "settle_speed": "m/s", "max_settle_time": "s",
          "rest_speed": "m/s", "max_duration": "s", "dt_safety": "of the stability limit",
          "pour_procedure": "hopper or wedge", "wedge_aspect": "the wedge box's width / height"}


# ---------------------------------------------------------------------- building the run
def build_pile(scenario: ReposeScenario) -> tuple[Simulation, list[int]]:
    """The packed hopper (or wedge box) above the fixed base; returns (simulation, index of the
    wall removed at release: the outlet lid or the gate)."""
    wall_material = scenario.outlet_lid()[0].material
    packing = redf_pack(scenario.container(), scenario.shape, scenario.particle, porosity=scenario.porosity,
                        dispersity=scenario.dispersity, count=scenario.count, seed=scenario.seed,
                        wall_material=wall_material)
    bodies = packing.make_bodies(scenario.particle) + scenario.base()
    model = scenario.contact_model()
    lid = scenario.outlet_lid()
    sim = Simulation(bodies, lid + scenario.hopper_walls() + scenario.end_walls(), particle_model=model,
                     wall_model=model, damping=NoDamping(), gravity=(0.0, -9.81), initial_overlap_tolerance=0.05,
                     dt_safety=scenario.dt_safety, skin=scenario.disc_radius)
    return sim, list(range(len(lid)))
