"""The pre-flight check: a stiffness too low for rigid grains is refused before anything runs."""

import math

import pytest

from contact_laws import ContactModel, Coulomb, HystereticCR, LinearElastic
from pydem_edu import Disc, Material, Segment, Simulation
from pydem_edu.errors import PreflightError
from pydem_edu.scenarios.avalanche import AvalancheScenario
from pydem_edu.timestep import minimum_stiffness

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
