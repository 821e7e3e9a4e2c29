"""The section 3 avalanche as a value: ``AvalancheScenario`` (a Table 2 preset or a TOML file) and
the functions that turn it into a packed, settled simulation ready to release.

Procedure (paper section 3; docs/paper-notes.md, stiffness and section 3 geometry):

1. Fill the release region (Figure 2's trapezoidal box) with particles of type A, B or C by REDF
   (:func:`pydem_edu.packing.redf_pack`) at the asked porosity and dispersity.
2. Build the simulation: the bed (45 deg plane, arc, horizontal plane) and the box walls,
   particle contacts ``normal_law(CRd) + Coulomb`` with phi_m, bed contacts
   ``normal_law(CRs) + Coulomb`` with delta, gravity, no damping.
3. Settle under gravity inside the box (with Cundall damping ``settle_damping``, a preparation
   step only) until the mean particle speed is below ``settle_speed`` or ``max_settle_time``.
4. Delete the box walls (release), switch damping to ``damping_chi`` (0: none, the paper's
   choice) and run; the run ends at rest (:mod:`pydem_edu.runs.avalanche`).

The parameters of the flowing mass (:class:`AvalancheParameters`) are separate from the site:
:class:`AvalancheScenario` is the paper's Figure 2, and
:class:`~pydem_edu.scenarios.profile.ProfileScenario` the same procedure on a profile of your own;
``pack``, ``build`` and ``prepare`` below, and the driver, serve both.

Every field is a keyword of the dataclass, validated at construction; ``to_toml`` writes a file
a user can copy and edit, ``from_toml`` reads it back (unknown keys are refused with the valid
ones listed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import ClassVar

import numpy as np

from contact_laws.bond import Bond
from contact_laws.coulomb import Coulomb
from contact_laws.model import SLIP_LIMIT_FORCES, ContactModel
from pydem_edu import timestep
from pydem_edu.bodies.shapes import ParticleShape
from pydem_edu.damping import CundallLocalDamping, NoDamping
from pydem_edu.errors import InputError, PreflightError
from pydem_edu.materials import Material
from pydem_edu.measure.flow import SlopeWindow
from pydem_edu.packing.cache import cached_packing
from pydem_edu.packing.redf import Packing, fill_count, polygon_area, redf_pack, require_packing_porosity
from pydem_edu.scenarios.banton2009 import PAPER_PARTICLE_COUNTS, TABLE2, Section3Geometry, preset
from pydem_edu.scenarios.files import check_changes, refuse_name_with_preset, scenario_from_file, scenario_to_toml
from pydem_edu.scenarios.law_choice import check_law_parameters, make_normal_law, normal_law_class
from pydem_edu.scenarios.preparation import particles_time_step_report, settle
from pydem_edu.simulation import Simulation
from pydem_edu.validation import require_count, require_in_range, require_memory, require_positive
from pydem_edu.walls import Segment, Wall

#: the paper's particle types (section 3.2, Figure 3) at nominal size [m]
PARTICLE_TYPES = {
    "A": ParticleShape.disc(0.3),
    "B": ParticleShape.clump_pair(0.3, 0.36),
    "C": ParticleShape.cluster_pair(0.3, 0.225),
}

#: the quick version: particles 3 times the paper's size (9 times fewer) in the same geometry, and
#: a porosity of 24 %: a box only about six particles thick cannot be packed to 18 % at a low
#: pressure (the walls' loosening of the packing spans a large part of it)
QUICK = {"particle_scale": 3.0, "porosity": 0.24}

#: The fewest particles a release region may hold (as REDF will fill it: ``fill_count``).  The
#: deposit's measurements are statistics over the particles (the median particle the gap rules
#: walk from, sigma, the median speed of the rest rule): with fewer than 20 one grain moves them by
#: 5 % or more, and the region is under about four particles across, a handful of grains rather
#: than a granular mass.  The quick models hold 142-285 particles, the paper's 1382-2764.
MIN_RELEASE_PARTICLES = 20


@dataclass(frozen=True)
class AvalancheParameters:
    """Everything of a section 3 avalanche but where it runs: the particles, their contacts, the
    packing, the procedure, the stopping rule and the measurements.  Lengths m, angles deg, times s,
    speeds m/s, stiffness N/m, density kg/m^3.

    The site (the bed, the release mass, where the flow is measured) is a subclass's:
    :class:`AvalancheScenario` (the paper's Figure 2) and
    :class:`~pydem_edu.scenarios.profile.ProfileScenario` (a profile of your own).  A site provides
    ``release_region()`` (the corners of the region packed), ``bed_walls()`` (the ground, one surface), ``end_stop()``
    (a wall at the far end of the run-out), ``release_walls()`` (the walls that hold the mass until
    release), ``runout_origin`` (the release's upslope base corner, the origin of L and the top
    of F's drop), ``flow_window()`` (the 20 m window of Figure 6) and ``site_keys()`` (what the
    packing depends on beyond these parameters).

    Parameters (Table 2): ``particle_type`` "A" | "B" | "C"; ``phi_m`` interparticle and
    ``delta`` substratum friction angles; ``CRd``, ``CRs`` coefficients of rebound between
    particles and with the substratum (eq 9); ``normal_law`` any registered normal law
    (``pydem-edu laws``; :mod:`~pydem_edu.scenarios.law_choice`), whose rebound parameter CRd and
    CRs set (linear_dashpot reads CR as e^2, so that every law returns the same (V_f/V_i)^2), with
    ``law_parameters`` its other parameters (a table, the same for both contacts);
    ``slip_limit_force`` which normal force bounds the Coulomb slip (eq 6): "elastic" (default:
    PFC2D's own K_n U_n, with eqs 8-9 applied as corrective forces beside it, the paper's section 2
    reading) or "applied" (the corrected force itself); the two differ only where CR < 1
    (:class:`~contact_laws.model.ContactModel`, docs/section3.md).
    Materials (Table 1; docs/paper-notes.md, stiffness): ``density``, ``kn``, ``ks`` (particles), ``kn_bed``,
    ``ks_bed`` (substratum).  Packing: ``porosity`` (at most 0.3: looser is a cloud, not a packing,
    :data:`~pydem_edu.packing.redf.MAX_POROSITY`), ``dispersity``, ``particle_scale`` (every
    particle size times this; the quick version uses 3: nine times fewer, coarser particles in
    the same geometry), ``seed``.  Procedure:
    ``settle_damping``, ``settle_speed``, ``max_settle_time``; ``damping_chi`` Cundall damping
    after release (0 = none).  Stopping: at rest when, over ``rest_window`` s, the median speed of
    the deposit's particles stays below ``rest_speed`` and its centre of mass moves less than
    one mean disc diameter; ``max_duration`` s after release at most.  Measurements:
    ``flow_time`` t_s, ``window_width``, ``window_height_fraction`` (of H); ``sample_interval``
    (time series) and ``frame_interval`` (snapshots, VTK, animation) in s.
    Stiffness: 3e8 N/m for the particles and the bed (so 1.5e8 N/m per contact under eq 1), twice
    the default 1.5e8 N/m, chosen between two measured Table 2 ensembles, 3e8 and 6e8 N/m, which
    fit the paper about equally, for its longer time step (docs/section3.md, "The stiffness"; the
    paper's own value is unusable: docs/paper-notes.md, stiffness).  With CR = 1 the fastest
    grains reach 80-120 m/s (above free fall from the box, about 85 m/s, by collisions at the
    front); a grain hitting the bed or another grain at such a speed sinks into it by
    v_n sqrt(rho pi / K_n), whatever its size: about one radius at 1.5e8 N/m, where the quick
    models 6, 8, 8b and 9 ended with grains interpenetrating by more than 1.5 radii; at 3e8 N/m
    the largest overlaps of the paper-scale runs are 0.3-1.1 radii.  Set kn = ks = kn_bed =
    ks_bed = 6e8 for stiffer grains (overlaps 1/sqrt(2) as deep, sqrt(2) times the time steps).
    ``max_overlap_fraction``: the run stops with an error past this overlap / smaller radius, 1.5
    by default: the bed is one-sided (solid ground), so no disc passes through it; the largest
    overlap seen is recorded in metrics.json.
    ``dt_safety``: the time step as a fraction of the stability limit, 0.1 by default (the
    engine's).  0.25 keeps one impact's CR within 0.35 % but let clumps in the quick models 5, 8,
    8b and 9 interpenetrate (overlaps > 1.5 radii between particles): not safe in dense flows.
    A dt_safety that leaves fewer than 6 steps per contact, which the simulation would refuse after
    packing, is refused when the scenario is built: above 0.45 for A discs and C clusters, 0.50 for
    B clumps, 0.53 for C clumps (the steps do not depend on the particles' size; ``_check_time_step``).
    ``type_c_body``: how a C particle (0.3 m + 0.225 m discs, "jointed together by rigid contact
    laws") is built: "clump" (default: a rigid body, exactly rigid) or "cluster" (two bodies and an
    unbreakable elastic bond).  The bonded version stores the bond's vibration energy without
    any damping (CR = 1); its springs are conservative (pydem_edu/stages/bonds.py), so the energy
    stays bounded, but the bond's stiff vibration is a degree of freedom the rigid clump does not
    have, and runs with bonds take the Python step (the compiled loop has no bond stage).
    """

    kind: ClassVar[str] = "avalanche"
    quick_changes: ClassVar[dict[str, object]] = QUICK

    name: str = "avalanche"
    particle_type: str = "C"
    phi_m: float = 25.0
    delta: float = 25.0
    CRd: float = 1.0
    CRs: float = 1.0
    normal_law: str = "hysteretic_cr"
    law_parameters: dict[str, float] = field(default_factory=dict)
    slip_limit_force: str = "elastic"
    density: float = 3283.0
    kn: float = 3.0e8
    ks: float = 3.0e8
    kn_bed: float = 3.0e8
    ks_bed: float = 3.0e8
    porosity: float = 0.18
    dispersity: float = 0.3
    particle_scale: float = 1.0
    seed: int = 0
    settle_damping: float = 0.7
    settle_speed: float = 0.02
    max_settle_time: float = 6.0
    damping_chi: float = 0.0
    rest_speed: float = 0.1
    rest_window: float = 2.0
    max_duration: float = 150.0
    flow_time: float = 15.0
    window_width: float = 20.0
    window_height_fraction: float = 1.0 / 3.0
    sample_interval: float = 0.1
    frame_interval: float = 1.0
    max_overlap_fraction: float = 1.5
    type_c_body: str = "clump"
    dt_safety: float = 0.1

    def __post_init__(self) -> None:
        if self.particle_type not in PARTICLE_TYPES:
            raise InputError(f"particle_type = {self.particle_type!r}; allowed: {', '.join(PARTICLE_TYPES)}")
        require_in_range("dt_safety", self.dt_safety, 0.0, 1.0, low_inclusive=False)
        if self.type_c_body not in ("clump", "cluster"):
            raise InputError(f"type_c_body = {self.type_c_body!r}; allowed: 'clump', 'cluster'")
        normal_law_class(self.normal_law)
        object.__setattr__(self, "law_parameters", check_law_parameters(self.law_parameters))
        if self.slip_limit_force not in SLIP_LIMIT_FORCES:
            raise InputError(f"slip_limit_force = {self.slip_limit_force!r}; allowed: {', '.join(SLIP_LIMIT_FORCES)}")
        for name in ("phi_m", "delta"):
            require_in_range(name, getattr(self, name), 0.0, 90.0, high_inclusive=False, unit="deg")
        for name in ("CRd", "CRs"):
            require_in_range(name, getattr(self, name), 0.0, 1.0, low_inclusive=False)
        # at 1000 times the paper's sizes (300 m grains) no particle fits any slope of the paper's scale
        require_in_range("particle_scale", self.particle_scale, 0.0, 1000.0, low_inclusive=False)
        for name in ("density", "kn", "ks", "kn_bed", "ks_bed", "settle_speed", "max_settle_time",
                     "rest_speed", "rest_window", "max_duration", "flow_time", "window_width", "sample_interval",
                     "frame_interval"):
            require_positive(name, getattr(self, name))
        require_in_range("max_overlap_fraction", self.max_overlap_fraction, 0.0, 2.0, low_inclusive=False)
        require_packing_porosity(self.porosity)  # REDF's: (0, 0.3], looser is not a packing
        require_in_range("dispersity", self.dispersity, 0.0, 1.0, high_inclusive=False)
        require_in_range("settle_damping", self.settle_damping, 0.0, 1.0, high_inclusive=False)
        require_in_range("damping_chi", self.damping_chi, 0.0, 1.0, high_inclusive=False)
        require_in_range("window_height_fraction", self.window_height_fraction, 0.0, 1.0, low_inclusive=False,
                         high_inclusive=False)
        # NumPy's default_rng, which REDF draws from, takes no negative seed
        require_count("seed", self.seed, minimum=0)
        self._check_stiffness()
        self._check_time_step()

    def _check_stiffness(self) -> None:
        """Refuse, before any packing, a stiffness under which the largest grain would sink more
        than ``Simulation``'s ``max_self_weight_overlap`` (0.05 radii) into its support at rest."""
        base = PARTICLE_TYPES[self.particle_type]
        largest = self.particle_scale * (1.0 + self.dispersity)  # size factors in [1 - d, 1 + d]
        mass = self.density * math.pi * sum(r * r for _, _, r in base.discs) * largest * largest  # sum of disc areas
        radius = min(r for _, _, r in base.discs) * largest
        particle_model, wall_model = self.contact_models()
        rest = min(particle_model.normal.rest_stiffness_fraction(), wall_model.normal.rest_stiffness_fraction())
        # eq 1 as 1 / (1/k_i + 1/k_j) here: k_i k_j / (k_i + k_j) underflows to 0 for a tiny k and
        # overflows for a huge one, and this check must refuse the one and pass the other.  The
        # engine's contact_laws.base.series_stiffness stays as it is: its last bits feed every run.
        softest = min(1.0 / (1.0 / self.kn + 1.0 / self.kn), 1.0 / (1.0 / self.kn + 1.0 / self.kn_bed))
        overlap = mass * 9.81 / (rest * softest) if softest > 0.0 else math.inf
        limit = 0.05
        secant = f" on the secant of eq 9 (CR = {rest:g})" if rest < 1.0 else ""
        if overlap > limit * radius:
            needed = timestep.minimum_stiffness(mass, radius, 9.81, limit, rest)
            sink = (f"{overlap:.4g} m = {overlap / radius:.3g} radii" if math.isfinite(overlap)
                    else "without bound (more metres than a float holds)")
            raise PreflightError(
                f"kn = {self.kn:g} N/m, kn_bed = {self.kn_bed:g} N/m: too soft for rigid grains; the largest "
                f"particle ({mass:.4g} kg) would sink {sink} into its support under its own weight{secant} (allowed: "
                f"{limit:g} radii).  The smallest workable stiffness is kn = kn_bed = {needed:.3g} N/m; the printed "
                "Table 1 value 1.5e3 N/m is unusable (docs/paper-notes.md, stiffness)")

    def _check_time_step(self) -> None:
        """Refuse, before any packing, a ``dt_safety`` the simulation built after the packing would refuse
        (fewer than 6 steps per contact: dt_safety above 0.45 for type A discs and C clusters, 0.50 for
        B clumps, 0.53 for C clumps; :func:`~pydem_edu.timestep.require_dt_safety`)."""
        timestep.require_dt_safety(self.dt_safety, self._time_step_report(),
                                   f"type {self.particle_type} particles ({self._body_kind}s) with {self.normal_law}")

    def steps_per_contact(self) -> float:
        """The time steps per contact period (T / dt, what the pre-flight counts) of the simulation this
        scenario builds, known before packing: exact, they do not depend on the particles' sizes
        (:func:`~pydem_edu.scenarios.preparation.particles_time_step_report`).  27.2 at the default
        dt_safety for discs."""
        return self._time_step_report().steps_at_stability_limit / self.dt_safety

    @property
    def _body_kind(self) -> str:
        """"disc", "clump" or "cluster": how the particles are built (type C by ``type_c_body``)."""
        return "clump" if (self.particle_type == "C" and self.type_c_body == "clump") else PARTICLE_TYPES[self.particle_type].kind

    def _time_step_report(self) -> timestep.TimeStepReport:
        """The pre-flight analysis of two particles at the paper's size and the bed (the steps do not depend on the size)."""
        particle_model, wall_model = self.contact_models()
        shape = ParticleShape(self._body_kind, PARTICLE_TYPES[self.particle_type].discs)
        return particles_time_step_report(shape, self.rock, self.bed, particle_model, wall_model)

    def _check_release_size(self) -> None:
        """Refuse, before any packing, a release region that REDF would fill with fewer than
        MIN_RELEASE_PARTICLES particles, or with more than the machine's memory holds
        (:func:`~pydem_edu.validation.require_memory`).  A site calls it once its ``release_region()``
        is known, at the end of its ``__post_init__``."""
        base = PARTICLE_TYPES[self.particle_type]  # not self.shape: a tiny scale's discs have no area in a float
        particle_area = base.area * self.particle_scale * self.particle_scale
        count = fill_count(polygon_area(self.release_region()), particle_area, self.porosity, self.dispersity)
        setting = f"porosity = {self.porosity:g}, particle_scale = {self.particle_scale:g}"
        if count < MIN_RELEASE_PARTICLES:
            raise InputError(
                f"{setting}: the release region would hold about {count:.3g} particles of type {self.particle_type}; "
                f"a section 3 avalanche needs at least {MIN_RELEASE_PARTICLES} (fewer are a handful of grains, and "
                "the deposit's measurements those of single grains).  Lower the porosity or the particle_scale, or "
                "enlarge the release region")
        require_memory(f"particle_scale = {self.particle_scale:g} (porosity = {self.porosity:g})", count,
                       len(base.discs))

    # ------------------------------------------------------------------ common parts
    def replace(self, **changes: object) -> AvalancheParameters:
        """A changed copy, validated again (an unknown field is refused with the closest one named)."""
        check_changes(type(self), changes, type(self).__name__)
        return replace(self, **changes)  # type: ignore[arg-type]

    @property
    def shape(self) -> ParticleShape:
        base = PARTICLE_TYPES[self.particle_type]
        kind = "clump" if (self.particle_type == "C" and self.type_c_body == "clump") else base.kind
        return ParticleShape(kind, tuple((x * self.particle_scale, y * self.particle_scale, r * self.particle_scale)
                                              for x, y, r in base.discs))

    @property
    def rock(self) -> Material:
        return Material(density=self.density, kn=self.kn, ks=self.ks, friction_deg=self.phi_m)

    @property
    def bed(self) -> Material:
        return Material(kn=self.kn_bed, ks=self.ks_bed, friction_deg=self.delta)

    def contact_models(self) -> tuple[ContactModel, ContactModel]:
        """(particle model with CRd, wall model with CRs): normal_law + Coulomb (+ unbreakable bonds)."""
        def normal(cr: float, name: str):
            return make_normal_law(self.normal_law, cr, self.law_parameters, name)
        bond = Bond()  # R_t = R_s = infinity: a C particle never breaks (the paper's "rigid contact laws")
        slip = self.slip_limit_force
        return (ContactModel(normal(self.CRd, "CRd"), Coulomb(), bond=bond, slip_limit_force=slip),
                ContactModel(normal(self.CRs, "CRs"), Coulomb(), slip_limit_force=slip))

    def packing_inputs(self) -> dict[str, object]:
        """What the packing depends on (to reuse one packing across models): these parameters, the
        friction REDF starts from (``PACKING_FRICTION_DEG``, the same for every model) and the site's
        (``site_keys``); :mod:`pydem_edu.packing.cache` adds the code."""
        keys = ("particle_type", "type_c_body", "density", "kn", "ks", "kn_bed", "ks_bed", "porosity", "dispersity",
                "particle_scale", "seed")
        return {**{k: getattr(self, k) for k in keys}, "packing_friction_deg": PACKING_FRICTION_DEG,
                **self.site_keys()}

    def paper_results(self) -> dict[str, float] | None:
        """The paper's results for this scenario, where it has them (None here)."""
        return None

    def site_keys(self) -> dict[str, object]:
        raise NotImplementedError(f"{type(self).__name__} has no site (use AvalancheScenario or ProfileScenario)")

    def bed_floor(self) -> float:
        """The lowest height [m] of the bed (for plot limits)."""
        return float(min(wall.sample().min(axis=0)[1] for wall in self.bed_walls()))


@dataclass(frozen=True)
class AvalancheScenario(AvalancheParameters):
    """One section 3 avalanche on the paper's Figure 2 site: every parameter of
    :class:`AvalancheParameters`, and the geometry of :class:`Section3Geometry` (slope_deg, arc_radius,
    corner_height H, box_length Li, box_thickness Ti, box_angle_deg beta, flat_length; m and deg).
    The presets are Table 2's models."""

    name: str = "model3"
    slope_deg: float = 45.0
    arc_radius: float = 45.0
    corner_height: float = 364.6
    box_length: float = 86.7
    box_thickness: float = 17.3
    box_angle_deg: float = 30.0
    flat_length: float = 2000.0

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("arc_radius", "corner_height", "box_length", "box_thickness", "flat_length"):
            require_positive(name, getattr(self, name))
        require_in_range("slope_deg", self.slope_deg, 0.0, 90.0, low_inclusive=False, high_inclusive=False, unit="deg")
        require_in_range("box_angle_deg", self.box_angle_deg, 0.0, 90.0, low_inclusive=False, high_inclusive=False,
                         unit="deg")
        self._check_release_size()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_preset(cls, name: str, /, quick: bool = False, **changes: object) -> AvalancheScenario:
        """The Table 2 model ``name`` ("model1" ... "model15", "model8b"); ``quick``: the QUICK changes;
        ``changes``: fields (not ``name``: files.refuse_name_with_preset)."""
        row = preset(name)
        refuse_name_with_preset(name, changes)
        check_changes(cls, changes, name)
        values: dict[str, object] = {"name": row.name, "particle_type": row.particle_type, "phi_m": row.phi_m,
                                     "delta": row.delta, "CRd": row.CRd, "CRs": row.CRs}
        if quick:
            values.update(QUICK)
        values.update(changes)
        return cls(**values)  # type: ignore[arg-type]

    @classmethod
    def presets(cls) -> tuple[str, ...]:
        """The Table 2 models: "model1" ... "model15", "model8b"."""
        return tuple(TABLE2)

    @classmethod
    def from_toml(cls, path: str | Path) -> AvalancheScenario:
        """Read a scenario file (:mod:`pydem_edu.scenarios.files`); ``preset = "modelN"`` starts from a preset."""
        return scenario_from_file(cls, path)

    def to_toml(self) -> str:
        """The scenario as a TOML file (every key, with its unit in a comment)."""
        return scenario_to_toml(self, ["pydem-edu avalanche scenario (Banton et al. 2009, section 3); edit and run with",
                                       "  pydem-edu run THIS_FILE.toml --out DIR"], UNITS)

    # ------------------------------------------------------------------ the site
    @property
    def geometry(self) -> Section3Geometry:
        return Section3Geometry(self.slope_deg, self.arc_radius, self.corner_height, self.box_length,
                                self.box_thickness, self.box_angle_deg, flat_length=self.flat_length)

    def site_keys(self) -> dict[str, object]:
        return {k: getattr(self, k) for k in ("slope_deg", "arc_radius", "corner_height", "box_length",
                                              "box_thickness", "box_angle_deg")}

    def release_region(self) -> np.ndarray:
        """The trapezoidal box (4, 2) [m], counter-clockwise from the upslope base corner."""
        return self.geometry.box_polygon()

    def bed_walls(self) -> list[Wall]:
        """Slope -> arc -> flat, one-sided (the substratum)."""
        return self.geometry.profile(self.bed)

    def end_stop(self) -> Wall:
        """A vertical stop at the end of the flat, ten times the release height tall: discs that roll or
        bounce for ever (CR = 1) stay in the domain.  (With CR = 1 a grain can take energy from the
        others in collisions and then bounce on the flat without losing any; one, model 7 seed 2,
        bounced 445 m high, over a stop of the release height, 399 m, and stopped the run at
        x = 2280 m.)"""
        top = 10.0 * (self.corner_height + 2.0 * self.box_thickness)
        return Segment((self.flat_length, top), (self.flat_length, 0.0), self.bed, side="right")  # free: x < far

    def release_walls(self) -> list[Wall]:
        """The box's three walls above the slope (downslope side, top, upslope side)."""
        return self.geometry.box_walls(self.bed)

    @property
    def runout_origin(self) -> np.ndarray:
        """The box's upslope base corner (x, H) [m]."""
        return self.geometry.corner

    def flow_window(self) -> SlopeWindow:
        """The 20 m window on the slope at window_height_fraction of H, two box thicknesses deep."""
        return SlopeWindow.on_slope(self.slope_deg, self.geometry.corner, self.window_height_fraction
                                    * self.corner_height, self.window_width, depth=2.0 * self.box_thickness)

    def paper_results(self) -> dict[str, float] | None:
        """Table 2's results for this model, if it is one of the 16 with the paper's parameters
        (and N_c, the paper's particle count)."""
        row = TABLE2.get(self.name)
        if row is None or (row.particle_type, row.phi_m, row.delta, row.CRd, row.CRs) != (
                self.particle_type, self.phi_m, self.delta, self.CRd, self.CRs):
            return None
        return {**row.paper, "N_c": PAPER_PARTICLE_COUNTS[self.particle_type]}


UNITS = {"phi_m": "deg", "delta": "deg", "density": "kg/m^3", "kn": "N/m", "ks": "N/m", "kn_bed": "N/m",
          "ks_bed": "N/m", "slope_deg": "deg", "arc_radius": "m", "corner_height": "m (H)", "box_length": "m (Li)",
          "box_thickness": "m (Ti)", "box_angle_deg": "deg (beta)", "flat_length": "m", "settle_speed": "m/s",
          "max_settle_time": "s", "rest_speed": "m/s", "rest_window": "s", "max_duration": "s after release",
          "flow_time": "s (t_s)", "window_width": "m", "window_height_fraction": "of H", "sample_interval": "s",
          "frame_interval": "s", "max_overlap_fraction": "of the smaller radius",
          "CRd": "(V_f/V_i)^2 between particles", "CRs": "(V_f/V_i)^2 with the bed",
          "particle_type": "A discs, B clumps, C clusters",
          "type_c_body": "clump (rigid) or cluster (bonded)",
          "dt_safety": "of the stability limit", "normal_law": "a registered normal law (pydem-edu laws)",
          "law_parameters": "the normal law's other parameters",
          "slip_limit_force": "applied or elastic (the normal force of eq 6's slip test)",
          "particle_scale": "x the paper's sizes", "porosity": "sum of disc areas", "dispersity": "sizes in [1-d, 1+d]"}


# ---------------------------------------------------------------------- building the run
#: The friction angle [deg] REDF starts from, for the grains and the box walls alike, in every model:
#: the models of one particle type and seed share one packing (the paper: the way the box is filled
#: has little influence), so the packing must not depend on a model's phi_m or delta.  25 deg is
#: models 1-3's phi_m = delta.  (REDF lowers the friction as the pressure rises; docs/section3.md,
#: item 2.)  Settling after packing, and the run, use the model's own angles.
PACKING_FRICTION_DEG = 25.0


def pack(scenario: AvalancheParameters, cache_dir: str | Path | None = None, progress=None, log=None) -> Packing:
    """The REDF packing of the scenario's release polygon; reused from ``cache_dir`` when it holds one for
    the same key (the same packing to the last bit: a run is the same with or without the cache;
    ``log`` is told which).  The grains and walls start from ``PACKING_FRICTION_DEG``, whatever the
    model's phi_m and delta, so every model of one particle type and seed gets the same packing."""
    rock = replace(scenario.rock, friction_deg=PACKING_FRICTION_DEG)
    box = replace(scenario.bed, friction_deg=PACKING_FRICTION_DEG)
    return cached_packing(cache_dir, f"packing-{scenario.particle_type}", scenario.packing_inputs(),
                          lambda: redf_pack(scenario.release_region(), scenario.shape, rock,
                                            porosity=scenario.porosity, dispersity=scenario.dispersity,
                                            seed=scenario.seed, wall_material=box, progress=progress), log=log)


@dataclass
class PreparedAvalanche:
    """A simulation settled behind its release walls, and what the measurements need to know about it."""

    sim: Simulation
    scenario: AvalancheParameters
    packing: Packing
    box_walls: list[int]
    corner: np.ndarray
    settle_time: float
    settle_speed: float


def build(scenario: AvalancheParameters, packing: Packing) -> tuple[Simulation, list[int]]:
    """The simulation of the packed mass on its bed (release walls still in place), and the release
    walls' indices."""
    particle_model, wall_model = scenario.contact_models()
    bodies = packing.make_bodies(scenario.rock, bond=particle_model.bond)
    bed = [*scenario.bed_walls(), scenario.end_stop()]
    box = scenario.release_walls()
    # Verlet skin of one mean disc radius (the engine's default since 2026-12-15; it was 0.4): grains
    # at 50 m/s cross 0.2 radii in a few steps, and with 0.4 the neighbour list was rebuilt every
    # ~10 steps (quick model 3: 23 % less wall time with 1.0 than with 0.4; the results do not
    # depend on it)
    skin = 1.0 * float(np.mean(packing.scales)) * float(np.mean([r for _, _, r in packing.shape.discs]))
    sim = Simulation(bodies, bed + box, particle_model=particle_model, wall_model=wall_model,
                     damping=NoDamping(), gravity=(0.0, -9.81), initial_overlap_tolerance=0.05,
                     max_overlap_fraction=scenario.max_overlap_fraction, dt_safety=scenario.dt_safety, skin=skin)
    return sim, list(range(len(bed), len(bed) + len(box)))


def prepare(scenario: AvalancheParameters, packing: Packing, progress: bool = False) -> PreparedAvalanche:
    """Build and settle under gravity behind the release walls (step 3 of the module docstring)."""
    sim, box_walls = build(scenario, packing)
    settle_speed = settle(sim, damping_chi=scenario.settle_damping, speed=scenario.settle_speed,
                          max_time=scenario.max_settle_time, check_interval=0.05, earliest=0.5, progress=progress)
    sim.damping = CundallLocalDamping(scenario.damping_chi) if scenario.damping_chi > 0 else NoDamping()
    return PreparedAvalanche(sim, scenario, packing, box_walls, scenario.runout_origin, sim.time, settle_speed)
