"""The section 4 laboratory chute (Savage & Hutter 1991, Hutter et al. 1995) as a value: ``ChuteScenario``.

The paper's Tables 3-5 give the materials, the friction angles and the restitution with the bed;
the chute's dimensions are not given anywhere we could find (docs/paper-notes.md, section 4
chute and calibration).  Every dimension is a parameter; the defaults and their derivation are in
docs/section4.md.

Procedure (paper section 4.2):

1. A triangle of granular material on the incline, held by a gate perpendicular to the bed and
   levelled horizontally at the top (the "triangular initial profile" of Figure 9, T0), filled by
   REDF with the experiment's number of 2-D particles (Table 5): vestolen as clumps of two discs
   with d/R = 1.2, glass beads as discs.
2. Settle in the triangle (gate and lid in place) with Cundall damping, a preparation step only.
3. Remove the gate and the lid (release) and run without any damping until at rest
   (:mod:`pydem_edu.runs.chute`).

``pack_chute`` and ``build_chute`` (end of the module) do steps 1 and 2's set-up; the settling is
:func:`pydem_edu.scenarios.preparation.settle`.

Contacts: ``HystereticCR`` (eqs 8-9) + ``Coulomb`` (eqs 5-6); with the bed CRs = Re^2 of Table 4,
bed friction delta of Table 5; between particles phi_m of Table 5 and CRd (not in the paper: a
choice, see below).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import ClassVar

import numpy as np

from contact_laws.coulomb import Coulomb
from contact_laws.model import SLIP_LIMIT_FORCES, ContactModel
from pydem_edu import timestep
from pydem_edu.bodies.shapes import ParticleShape
from pydem_edu.damping import NoDamping
from pydem_edu.errors import InputError, UnknownNameError
from pydem_edu.materials import Material
from pydem_edu.packing.cache import cached_packing
from pydem_edu.packing.redf import Packing, redf_pack, require_packing_porosity
from pydem_edu.scenarios.files import check_changes, refuse_name_with_preset, scenario_from_file, scenario_to_toml
from pydem_edu.scenarios.law_choice import check_law_parameters, make_normal_law, normal_law_class
from pydem_edu.scenarios.preparation import particles_time_step_report
from pydem_edu.simulation import Simulation
from pydem_edu.validation import require_count, require_in_range, require_memory, require_positive
from pydem_edu.walls import Segment, Wall, slope_arc_flat


@dataclass(frozen=True)
class LabMaterial:
    """A laboratory material of Table 4, in 2-D: its shape at nominal size, density, and Re with each lining."""

    name: str
    shape: ParticleShape
    density: float  # particle density [kg/m^3]
    restitution: dict[str, float]  # Re with the bed lining (Table 4): CR = Re^2
    pair_rebound: float  # CRd between two particles (a choice, docs/section4.md)
    phi_m: float  # Table 5 [deg]


#: vestolen: lens 4 mm x 2.5 mm -> a clump of two discs R = 1.25 mm, centres d = 1.2 R apart (length
#: 3.2 R = 4 mm, width 2 R = 2.5 mm, the lens's aspect ratio 1.6); glass: discs of 3 mm diameter
LAB_MATERIALS = {
    "vestolen": LabMaterial("vestolen", ParticleShape.clump_pair(1.25e-3, 1.2 * 1.25e-3), 950.0,
                            {"drawing_paper": 0.61, "sandpaper": 0.54}, pair_rebound=0.61**2, phi_m=28.5),
    "glass": LabMaterial("glass", ParticleShape.disc(1.5e-3), 2860.0,
                         {"drawing_paper": 0.48, "sandpaper": 0.67}, pair_rebound=0.85, phi_m=26.0),
}


@dataclass(frozen=True)
class Experiment:
    """One chute experiment of Tables 3 and 5 and what the text says of it."""

    name: str
    material: str
    particle_count: int
    slope_deg: float
    lining: str
    delta: float  # bed friction angle used by the paper (Table 5) [deg]
    paper: dict[str, float]  # numbers the text gives (t_flat_s, t_rest_s)


EXPERIMENTS = {
    "exp87": Experiment("exp87", "vestolen", 1839, 50.0, "drawing_paper", 19.0, {"t_flat_s": 0.6, "t_rest_s": 1.44}),
    "exp97": Experiment("exp97", "vestolen", 2740, 50.0, "sandpaper", 28.5, {}),
    "exp117": Experiment("exp117", "glass", 4042, 60.0, "drawing_paper", 26.0, {}),
}

def require_lab_material(material: str) -> str:
    """Return ``material`` or raise InputError listing the materials of Table 4 (with a close match)."""
    if material not in LAB_MATERIALS:
        close = difflib.get_close_matches(material, LAB_MATERIALS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise InputError(f"material = {material!r}{hint}; allowed: {', '.join(LAB_MATERIALS)}")
    return material


#: the quick version: particles twice the size (four times fewer) in the same chute
QUICK = {"particle_scale": 2.0}


@dataclass(frozen=True)
class ChuteScenario:
    """One chute experiment.  Lengths m, angles deg, times s, speeds m/s, stiffness N/m, density kg/m^3.

    Material and contacts: ``material`` ("vestolen" or "glass"), ``particle_count`` (2-D particles,
    Table 5; divided by ``particle_scale``^2), ``phi_m``, ``delta``, ``CRd``, ``CRs`` (eq 9),
    ``slip_limit_force`` (which normal force bounds the Coulomb slip of eq 6: "applied", this
    scenario's default, or "elastic", PFC2D's K_n U_n as in the section 3 scenarios; re-run with
    it the chutes moved away from the paper, docs/section4.md;
    :class:`~contact_laws.model.ContactModel`), ``kn``, ``ks`` (particles),
    ``kn_bed``, ``ks_bed`` (lining), ``porosity`` (sum of disc areas)
    and ``dispersity`` of the REDF packing, ``seed``.
    Chute: ``slope_deg`` incline, ``arc_radius`` of the curved part, ``gate_distance`` along the
    incline from the gate's foot to the start of the curved part, ``flat_length`` of the run-out
    (with a stop at its end).  The mass: a triangle behind the gate, levelled horizontally, of the
    area that ``particle_count`` particles fill at ``porosity``.
    Procedure: ``settle_damping``, ``settle_speed``, ``max_settle_time``; at rest when, over
    ``rest_window``, the median particle speed stays below ``rest_speed`` and the deposit's centre
    moves less than one mean diameter; ``max_duration`` after release at most.  ``sample_interval``
    and ``frame_interval`` for the time series and the snapshots.
    """

    kind: ClassVar[str] = "chute"
    quick_changes: ClassVar[dict[str, object]] = QUICK

    name: str = "exp87"
    material: str = "vestolen"
    particle_count: int = 1839
    phi_m: float = 28.5
    delta: float = 19.0
    CRd: float = 0.61**2
    CRs: float = 0.61**2
    slip_limit_force: str = "applied"
    normal_law: str = "hysteretic_cr"
    law_parameters: dict[str, float] = field(default_factory=dict)
    kn: float = 1.0e6
    ks: float = 1.0e6
    kn_bed: float = 1.0e6
    ks_bed: float = 1.0e6
    porosity: float = 0.2
    dispersity: float = 0.2
    particle_scale: float = 1.0
    seed: int = 0
    slope_deg: float = 50.0
    arc_radius: float = 0.25
    gate_distance: float = 0.75
    flat_length: float = 3.0
    settle_damping: float = 0.7
    settle_speed: float = 0.002
    max_settle_time: float = 1.0
    rest_speed: float = 0.005
    rest_window: float = 0.1
    max_duration: float = 5.0
    sample_interval: float = 0.01
    frame_interval: float = 0.02
    max_overlap_fraction: float = 1.0
    dt_safety: float = 0.1

    def __post_init__(self) -> None:
        require_lab_material(self.material)
        for name in ("phi_m", "delta"):
            require_in_range(name, getattr(self, name), 0.0, 90.0, high_inclusive=False, unit="deg")
        for name in ("CRd", "CRs"):
            require_in_range(name, getattr(self, name), 0.0, 1.0, low_inclusive=False)
        normal_law_class(self.normal_law)
        object.__setattr__(self, "law_parameters", check_law_parameters(self.law_parameters))
        if self.slip_limit_force not in SLIP_LIMIT_FORCES:
            raise InputError(f"slip_limit_force = {self.slip_limit_force!r}; allowed: {', '.join(SLIP_LIMIT_FORCES)}")
        require_in_range("slope_deg", self.slope_deg, 0.0, 90.0, low_inclusive=False, high_inclusive=False, unit="deg")
        # at 1000 times the experiment's sizes (4 m grains in a chute of metres) the run means nothing
        require_in_range("particle_scale", self.particle_scale, 0.0, 1000.0, low_inclusive=False)
        for name in ("kn", "ks", "kn_bed", "ks_bed", "arc_radius", "gate_distance", "flat_length",
                     "settle_speed", "max_settle_time", "rest_speed", "rest_window", "max_duration",
                     "sample_interval", "frame_interval"):
            require_positive(name, getattr(self, name))
        if not isinstance(self.particle_count, int) or isinstance(self.particle_count, bool) or self.particle_count < 10:
            raise InputError(f"particle_count = {self.particle_count!r} must be an integer >= 10")
        require_packing_porosity(self.porosity)  # REDF's: (0, 0.3], looser is not a packing
        require_in_range("dispersity", self.dispersity, 0.0, 1.0, high_inclusive=False)
        require_in_range("settle_damping", self.settle_damping, 0.0, 1.0, high_inclusive=False)
        require_in_range("max_overlap_fraction", self.max_overlap_fraction, 0.0, 2.0, low_inclusive=False)
        require_in_range("dt_safety", self.dt_safety, 0.0, 1.0, low_inclusive=False)
        # NumPy's default_rng, which REDF draws from, takes no negative seed
        require_count("seed", self.seed, minimum=0)
        # a dt_safety the simulation built after the packing would refuse (fewer than 6 steps per
        # contact: above 0.45 for the glass discs, 0.50 for the vestolen clumps), refused before packing
        timestep.require_dt_safety(self.dt_safety, self._time_step_report(),
                                   f"{self.material} particles ({LAB_MATERIALS[self.material].shape.kind}s)")
        # the particles simulated (``count``) before anything is packed: refused past the machine's memory
        scale_squared = self.particle_scale**2
        simulated = self.particle_count / scale_squared if scale_squared > 0.0 else math.inf
        require_memory(f"particle_count = {self.particle_count}, particle_scale = {self.particle_scale:g}", simulated,
                       len(LAB_MATERIALS[self.material].shape.discs))

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_preset(cls, name: str, /, quick: bool = False, **changes: object) -> ChuteScenario:
        """Experiment ``name`` ("exp87", "exp97", "exp117") with Tables 3-5's parameters; ``changes``:
        fields (not ``name``: files.refuse_name_with_preset)."""
        if name not in EXPERIMENTS:
            close = difflib.get_close_matches(str(name), EXPERIMENTS, n=1)
            hint = f" Did you mean {close[0]!r}?" if close else ""
            raise UnknownNameError(f"unknown chute experiment {name!r}.{hint} Valid: {', '.join(EXPERIMENTS)}")
        experiment = EXPERIMENTS[name]
        material = LAB_MATERIALS[experiment.material]
        cr_bed = material.restitution[experiment.lining] ** 2
        values: dict[str, object] = {
            "name": name, "material": experiment.material, "particle_count": experiment.particle_count,
            "phi_m": material.phi_m, "delta": experiment.delta, "CRd": material.pair_rebound, "CRs": cr_bed,
            "slope_deg": experiment.slope_deg}
        if quick:
            values.update(QUICK)
        refuse_name_with_preset(name, changes)
        check_changes(cls, changes, name, "chute scenario key")
        values.update(changes)
        return cls(**values)  # type: ignore[arg-type]

    @classmethod
    def presets(cls) -> tuple[str, ...]:
        """The experiments of Tables 3-5: "exp87", "exp97", "exp117"."""
        return tuple(EXPERIMENTS)

    @classmethod
    def from_toml(cls, path: str | Path) -> ChuteScenario:
        """Read a scenario file with ``kind = "chute"`` (:mod:`pydem_edu.scenarios.files`)."""
        return scenario_from_file(cls, path)

    def to_toml(self) -> str:
        """The scenario as a TOML file (every key, with its unit in a comment)."""
        return scenario_to_toml(self, ["pydem-edu chute scenario (Banton et al. 2009, section 4); edit and run with",
                                       "  pydem-edu run THIS_FILE.toml --out DIR"], _UNITS)

    def replace(self, **changes: object) -> ChuteScenario:
        """A changed copy, validated again (an unknown field is refused with the closest one named)."""
        check_changes(type(self), changes, type(self).__name__)
        return replace(self, **changes)  # type: ignore[arg-type]

    def as_dict(self) -> dict:
        return asdict(self)

    # ------------------------------------------------------------------ derived parts
    def steps_per_contact(self) -> float:
        """The time steps per contact period (T / dt, what the pre-flight counts) of the simulation this
        scenario builds, known before packing: exact, they do not depend on the particles' sizes
        (:func:`~pydem_edu.scenarios.preparation.particles_time_step_report`)."""
        return self._time_step_report().steps_at_stability_limit / self.dt_safety

    def _time_step_report(self) -> timestep.TimeStepReport:
        """The pre-flight analysis of two particles at the experiment's size and the lining."""
        particle_model, bed_model = self.contact_models()
        return particles_time_step_report(LAB_MATERIALS[self.material].shape, self.particle, self.lining,
                                          particle_model, bed_model)

    @property
    def shape(self) -> ParticleShape:
        base = LAB_MATERIALS[self.material].shape
        s = self.particle_scale
        return ParticleShape(base.kind, tuple((x * s, y * s, r * s) for x, y, r in base.discs))

    @property
    def count(self) -> int:
        """Particles simulated: ``particle_count`` / ``particle_scale``^2."""
        return max(10, round(self.particle_count / self.particle_scale**2))

    @property
    def mean_diameter(self) -> float:
        """Diameter [m] of a disc of the particles' mean size (the gap rules' unit)."""
        return 2.0 * float(np.mean([r for _, _, r in self.shape.discs]))

    @property
    def particle(self) -> Material:
        return Material(density=LAB_MATERIALS[self.material].density, kn=self.kn, ks=self.ks, friction_deg=self.phi_m)

    @property
    def lining(self) -> Material:
        return Material(kn=self.kn_bed, ks=self.ks_bed, friction_deg=self.delta)

    def contact_models(self) -> tuple[ContactModel, ContactModel]:
        """(particle model with CRd, bed model with CRs): ``normal_law`` (HystereticCR by default) + Coulomb."""
        slip = self.slip_limit_force
        return (ContactModel(make_normal_law(self.normal_law, self.CRd, self.law_parameters, "CRd"), Coulomb(),
                             slip_limit_force=slip),
                ContactModel(make_normal_law(self.normal_law, self.CRs, self.law_parameters, "CRs"), Coulomb(),
                             slip_limit_force=slip))

    def _frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Start of the curved part (tangent point), unit vector down the incline, unit normal out of it."""
        a = math.radians(self.slope_deg)
        tangent = np.array([-self.arc_radius * math.sin(a), self.arc_radius * (1.0 - math.cos(a))])
        return tangent, np.array([math.cos(a), -math.sin(a)]), np.array([math.sin(a), math.cos(a)])

    def mass_triangle(self) -> np.ndarray:
        """The initial mass (3, 2) [m]: upslope corner on the bed, the gate's foot, the gate's top.

        Its area holds ``count`` particles at ``porosity``: A = N a (1 + d^2/3) / (1 - n) with a the
        particle's area (sum of its discs); the gate's height is L tan(alpha) so that the top is level.
        """
        tangent, down, normal = self._frame()
        area = self.count * self.shape.area * (1.0 + self.dispersity**2 / 3.0) / (1.0 - self.porosity)
        alpha = math.radians(self.slope_deg)
        length = math.sqrt(2.0 * area / math.tan(alpha))  # along the bed
        foot = tangent - self.gate_distance * down
        corner = foot - length * down
        top = foot + length * math.tan(alpha) * normal
        return np.array([corner, foot, top])

    def profile(self) -> list[Wall]:
        """Incline -> arc -> horizontal run-out (one-sided, the lining's material), and the far-end stop."""
        corner = self.mass_triangle()[0]
        walls = slope_arc_flat(self.slope_deg, float(corner[1]) + 0.05, self.arc_radius, self.flat_length, self.lining)
        walls.append(Segment((self.flat_length, 0.5), (self.flat_length, 0.0), self.lining, side="right"))
        return walls

    def gate_walls(self) -> list[Wall]:
        """The gate (perpendicular to the bed) and the level lid that hold the mass until release."""
        corner, foot, top = self.mass_triangle()
        return [Segment(foot, top, self.lining), Segment(top, corner, self.lining)]

    def paper_results(self) -> dict[str, float]:
        experiment = EXPERIMENTS.get(self.name)
        return dict(experiment.paper) if experiment else {}


_UNITS = {"material": "vestolen or glass", "particle_count": "2-D particles (Table 5), / particle_scale^2",
          "phi_m": "deg", "delta": "deg", "CRd": "(V_f/V_i)^2 between particles", "CRs": "(V_f/V_i)^2 with the lining",
          "normal_law": "a registered normal law (pydem-edu laws)", "law_parameters": "the normal law's other parameters",
          "slip_limit_force": "applied or elastic (the normal force of eq 6's slip test)", "kn": "N/m", "ks": "N/m",
          "kn_bed": "N/m", "ks_bed": "N/m", "porosity": "sum of disc areas", "dispersity": "sizes in [1-d, 1+d]",
          "particle_scale": "x the experiment's sizes", "slope_deg": "deg", "arc_radius": "m", "gate_distance": "m",
          "flat_length": "m", "settle_damping": "Cundall chi while settling", "settle_speed": "m/s",
          "max_settle_time": "s", "rest_speed": "m/s", "rest_window": "s", "max_duration": "s after release",
          "sample_interval": "s", "frame_interval": "s", "max_overlap_fraction": "of the smaller radius",
          "dt_safety": "of the stability limit"}


# ---------------------------------------------------------------------- building the run
def pack_chute(scenario: ChuteScenario, cache_dir: str | Path | None = None) -> Packing:
    """REDF packing of the scenario's triangle, reused from ``cache_dir`` when it holds one made by this
    code from the same inputs (:mod:`pydem_edu.packing.cache`)."""
    keys = ("material", "particle_count", "kn", "ks", "porosity", "dispersity", "particle_scale", "seed", "slope_deg",
            "arc_radius", "gate_distance")
    return cached_packing(cache_dir, f"chute-{scenario.material}", {k: getattr(scenario, k) for k in keys},
                          lambda: redf_pack(scenario.mass_triangle(), scenario.shape, scenario.particle,
                                            porosity=scenario.porosity, dispersity=scenario.dispersity,
                                            count=scenario.count, seed=scenario.seed, wall_material=scenario.lining))


def build_chute(scenario: ChuteScenario, packing: Packing) -> tuple[Simulation, list[int]]:
    """The packed mass on the chute with the gate and lid in place; returns (simulation, gate wall indices)."""
    particle_model, bed_model = scenario.contact_models()
    profile = scenario.profile()
    gate = scenario.gate_walls()
    sim = Simulation(packing.make_bodies(scenario.particle), profile + gate, particle_model=particle_model,
                     wall_model=bed_model, damping=NoDamping(), gravity=(0.0, -9.81), initial_overlap_tolerance=0.05,
                     max_overlap_fraction=scenario.max_overlap_fraction, dt_safety=scenario.dt_safety,
                     skin=0.5 * scenario.mean_diameter)  # one radius: at 3 m/s a grain moves 0.04 R per step
    return sim, list(range(len(profile), len(profile) + len(gate)))
