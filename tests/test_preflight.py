"""The pre-flight check: a stiffness too low for rigid grains, or a time step with too few steps per
contact for the contact law to be what it says, is refused before anything runs."""

import math
import warnings

import numpy as np
import pytest

from contact_laws import ContactModel, Coulomb, HystereticCR, LinearElastic, WaltonBraun
from pydem_edu import Disc, Material, Segment, Simulation
from pydem_edu.errors import AccuracyWarning, InputError, PreflightError
from pydem_edu.measure.impacts import normal_impact
from pydem_edu.packing.redf import Packing
from pydem_edu.scenarios.avalanche import AvalancheScenario, build
from pydem_edu.scenarios.chute import ChuteScenario, build_chute
from pydem_edu.timestep import contact_duration, minimum_stiffness

R = 0.3
MASS = 3283.0 * math.pi * R * R


def _disc_on_floor(kn: float, model: ContactModel) -> Simulation:
    rock = Material(density=3283.0, kn=kn, ks=kn, friction_deg=25.0)
    return Simulation([Disc(R, rock, position=(0.0, R))], [Segment((-2.0, 0.0), (2.0, 0.0), rock)], model)


def test_self_weight_overlap_counts_the_secant_of_eq_9():
    """With eqs 8-9 a grain at rest can sit on the secant CR K U: it sinks m g / (CR K), five times
    m g / K at CR = 0.2.  A stiffness giving m g / K = 0.02 R passes with a linear spring and is
    refused with CR = 0.2 (0.1 R > 0.05 R)."""
    kn = 2.0 * MASS * 9.81 / (0.02 * R)  # K = kn / 2 in series
    linear = _disc_on_floor(kn, ContactModel(LinearElastic(), Coulomb()))
    assert linear.preflight_report.self_weight_overlap_ratio == pytest.approx(0.02, rel=1e-9)
    with pytest.raises(PreflightError, match=r"0\.1 radii into its support"):
        _disc_on_floor(kn, ContactModel(HystereticCR(CR=0.2), Coulomb()))


def test_minimum_stiffness_is_the_limit_of_the_check():
    kn = minimum_stiffness(MASS, R, 9.81, 0.05, rest_fraction=0.2)
    _disc_on_floor(kn * 1.001, ContactModel(HystereticCR(CR=0.2), Coulomb()))
    with pytest.raises(PreflightError):
        _disc_on_floor(kn * 0.999, ContactModel(HystereticCR(CR=0.2), Coulomb()))


def test_table1_stiffness_in_a_scenario_is_refused_before_packing():
    """Table 1's printed 1.5e3 N/m: the scenario refuses it at construction (it packed for 600 steps
    and died inside REDF), naming the value and the smallest workable stiffness."""
    with pytest.raises(PreflightError, match=r"kn = 1500 N/m.*smallest workable stiffness is kn = kn_bed = ") as error:
        AvalancheScenario.from_preset("model3", kn=1500.0)
    needed = float(str(error.value).split("kn = kn_bed = ")[1].split(" N/m")[0])
    AvalancheScenario.from_preset("model3", kn=needed * 1.01, kn_bed=needed * 1.01)  # accepted
    with pytest.raises(PreflightError):
        AvalancheScenario.from_preset("model3", kn=needed * 0.99, kn_bed=needed * 0.99)


# ---------------------------------------------------------------- accuracy: steps per contact duration

def _readme_drop(law, **options) -> Simulation:
    """The README's first example: a disc of 0.3 m (3283 kg/m^3) dropped 1 m onto a bed, both 1.5e8 N/m."""
    rock = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=25.0)
    model = ContactModel(law, Coulomb())
    return Simulation([Disc(R, rock, position=(0.0, 1.3))], [Segment((-5.0, 0.0), (5.0, 0.0), rock)], model,
                      **options)


def test_too_few_steps_per_contact_are_refused_naming_the_figures_and_the_fix():
    """dt_safety = 0.5 leaves 5.44 steps per contact (pi sqrt(3) / (2 x 0.5)): one elastic impact there
    creates up to 10 % of its energy (docs/concepts.md, time step; the disc climbed to 1.58 m).  The
    refusal names dt, dt_safety, the steps, the allowed minimum and the dt_safety that gives it."""
    with pytest.raises(PreflightError) as error:
        _readme_drop(LinearElastic(), dt_safety=0.5)
    message = str(error.value)
    for part in ("dt = 0.002031 s", "dt_safety = 0.5", "5.44 steps per contact", "min_steps_per_contact = 6",
                 "dt_safety <= 0.453"):
        assert part in message, (part, message)


def test_the_default_time_step_passes_silently_and_a_coarse_one_warns():
    """The default dt_safety = 0.1 gives 27.2 steps per contact (one impact within 0.28 %): no warning.
    dt_safety = 0.35 gives 7.8, allowed but below the 10 at which one impact's (V_f/V_i)^2 is within
    2.4 %: an AccuracyWarning naming the steps."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", AccuracyWarning)
        sim = _readme_drop(HystereticCR(CR=0.2))
    assert sim.preflight_report.steps_per_contact == pytest.approx(math.pi * math.sqrt(3.0) / (2.0 * 0.1), rel=1e-9)
    with pytest.warns(AccuracyWarning, match=r"7\.77 steps per contact .* fewer than 10"):
        _readme_drop(HystereticCR(CR=0.2), dt_safety=0.35)


def test_walton_braun_counts_its_stiffer_unloading_branch():
    """Walton-Braun unloads along K_n/CR, so its contact period is sqrt(CR) times the linear one: a dt
    of 0.4 dt_crit of a linear spring (6.8 steps, a warning) is 3.04 steps of Walton-Braun at CR = 0.2,
    refused.  The automatic dt shrinks with it (the stability limit has the same factor) and keeps
    27.2 steps."""
    with pytest.warns(AccuracyWarning, match=r"6\.8 steps per contact"):
        linear = _readme_drop(LinearElastic(), dt_safety=0.4, min_steps_per_contact=0.0)
    with pytest.raises(PreflightError, match=r"3\.04 steps per contact"):
        _readme_drop(WaltonBraun(CR=0.2), dt=linear.dt)
    assert _readme_drop(WaltonBraun(CR=0.2)).preflight_report.steps_per_contact == pytest.approx(27.2, abs=0.05)


def test_min_steps_per_contact_is_the_limit_and_zero_turns_the_refusal_off():
    """A study of the scheme itself (tutorial 3's impacts up to dt_crit) sets min_steps_per_contact = 0;
    it is still warned.  A negative or NaN limit is refused by name."""
    with pytest.warns(AccuracyWarning, match=r"2\.75 steps per contact"):
        sim = _readme_drop(LinearElastic(), dt_safety=0.99, min_steps_per_contact=0.0)
    assert sim.preflight_report.steps_per_contact == pytest.approx(2.75, abs=0.005)
    with pytest.warns(AccuracyWarning):
        _readme_drop(LinearElastic(), dt_safety=0.45)  # 6.05 steps: just allowed
    with pytest.raises(PreflightError, match=r"min_steps_per_contact = 6\.1"):
        _readme_drop(LinearElastic(), dt_safety=0.45, min_steps_per_contact=6.1)
    for bad in (-1.0, math.nan):
        with pytest.raises(InputError, match=rf"min_steps_per_contact = {bad}"):
            _readme_drop(LinearElastic(), min_steps_per_contact=bad)


@pytest.mark.parametrize("law", [LinearElastic(), HystereticCR(CR=0.25), WaltonBraun(CR=0.25)],
                         ids=["linear", "eqs_8_9", "walton_braun"])
def test_contact_duration_is_the_measured_one(law):
    """t_c = (pi/2) sqrt(m/K_n) (1 + 1/sqrt(f_u)): a quarter period loading along K_n and one
    unloading along f_u K_n, f_u = 1 (linear), CR (eq 9's secant: 1.5 x longer at CR = 0.25) or 1/CR
    (Walton-Braun: 0.75 x).  The engine's impact at 2 m/s, 54 steps per linear contact, lasts that
    within 1 % (the start and end are interpolated inside their steps).  ``normal_impact`` times the
    overlap, which outlasts Walton-Braun's force: the disc leaves the latched overlap (1 - CR) U_max
    in free flight at sqrt(CR) V_i, (1 - CR) / (sqrt(CR) omega) more."""
    measured = normal_impact(law, dt_safety=0.05)
    expected = contact_duration(measured.effective_mass, measured.contact_stiffness, law.stiffness_factor(),
                                law.rest_stiffness_fraction())
    if isinstance(law, WaltonBraun):
        omega = math.sqrt(measured.contact_stiffness / measured.effective_mass)
        expected += (1.0 - law.CR) / (math.sqrt(law.CR) * omega)
    assert measured.duration == pytest.approx(expected, rel=0.01)


# ---------------------------------------------------------------- a scenario's steps per contact, before packing

def _spread_out(shape, scenario, count: int = 12) -> Packing:
    """A stand-in for a REDF packing: ``count`` particles of ``shape`` at sizes drawn like REDF's
    (uniform in [1 - d, 1 + d]), on a grid far above the site, so that nothing touches: what the
    pre-flight sees of a packing is the particles' masses and inertias, not their places."""
    rng = np.random.default_rng(7)
    scales = rng.uniform(1.0 - scenario.dispersity, 1.0 + scenario.dispersity, count)
    spacing = 4.0 * shape.reach * (1.0 + scenario.dispersity)
    positions = np.array([(spacing * (k % 4), 1e4 + spacing * (k // 4)) for k in range(count)])
    square = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])
    return Packing(shape, square, scales, positions, rng.uniform(0.0, math.pi, count), 0.2, 0.2, 0.0, [0.0] * 4, 0.0)


@pytest.mark.parametrize("changes", [
    {"particle_type": "A"},
    {"particle_type": "B", "normal_law": "walton_braun", "CRd": 1.0, "CRs": 0.5, "kn": 2e8, "ks": 4e8, "kn_bed": 1e9},
    {"particle_type": "C"}, {"particle_type": "C", "type_c_body": "cluster", "normal_law": "linear_dashpot"},
    {"particle_type": "B", "particle_scale": 3.0, "kn": 6e8, "ks": 2e8, "kn_bed": 1e9, "ks_bed": 4e8, "dt_safety": 0.3},
], ids=["A", "B_walton_braun", "C_clump", "C_cluster_dashpot", "B_quick_stiffnesses"])
def test_an_avalanche_knows_its_steps_per_contact_before_packing(changes):
    """The scenario refuses a dt_safety at construction from two particles at the paper's size
    (AvalancheParameters.steps_per_contact): the count must be the Simulation's own after packing,
    at other sizes and any stiffnesses, or the scenario refuses what would run, or lets through what
    the Simulation then refuses.  The steps depend on the stiffnesses only through their ratios, where
    two springs set the period and the limit: with Walton-Braun at CRs = 0.5 < CRd the bed's stiffer
    unloading sets both, its tangential spring (ks = 2 kn) the limit, so kn_bed counts."""
    scenario = AvalancheScenario.from_preset("model3", **changes)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AccuracyWarning)  # dt_safety 0.3 is warned: not what is tested here
        sim, _ = build(scenario, _spread_out(scenario.shape, scenario))
    assert scenario.steps_per_contact() == pytest.approx(sim.preflight_report.steps_per_contact, rel=1e-12)


@pytest.mark.parametrize("preset", ChuteScenario.presets())
def test_a_chute_knows_its_steps_per_contact_before_packing(preset):
    scenario = ChuteScenario.from_preset(preset, kn=3e6, kn_bed=2e6, particle_scale=2.0)
    sim, _ = build_chute(scenario, _spread_out(scenario.shape, scenario))
    assert scenario.steps_per_contact() == pytest.approx(sim.preflight_report.steps_per_contact, rel=1e-12)
