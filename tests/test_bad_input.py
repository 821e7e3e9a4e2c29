"""Every bad input gets an error naming the parameter, the value and the allowed range: an InputError
(a ValueError; tests/test_error_types.py), or a PreflightError (one) for a set-up that cannot run."""

import math

import numpy as np
import pytest

from contact_laws import Bond, ContactModel, Coulomb, HystereticCR, LinearDashpot, LinearElastic, WaltonBraun
from pydem_edu import (
    Arc,
    Clump,
    Cluster,
    CundallLocalDamping,
    Disc,
    Material,
    PreflightError,
    Segment,
    Simulation,
    SimulationError,
)
from pydem_edu.errors import InputError
from tests.helpers import BED, ROCK


@pytest.mark.parametrize("kwargs, words", [
    ({"density": 0.0}, ["density", "0.0", "(0"]),
    ({"density": -5.0}, ["density", "-5.0"]),
    ({"density": 3000.0, "kn": 0.0}, ["kn", "0.0"]),
    ({"density": 3000.0, "ks": -1.0}, ["ks", "-1.0"]),
    ({"density": 3000.0, "friction_deg": 90.0}, ["friction_deg", "90.0", "[0, 90)"]),
    ({"density": 3000.0, "friction_deg": -1.0}, ["friction_deg", "-1.0"]),
    ({"density": float("nan")}, ["density", "nan"]),
])
def test_material_parameters(kwargs, words):
    with pytest.raises(InputError) as error:
        Material(**kwargs)
    for word in words:
        assert word in str(error.value)


@pytest.mark.parametrize("make, words", [
    (lambda: HystereticCR(CR=0.0), ["CR", "0.0", "(0, 1]"]),
    (lambda: HystereticCR(CR=1.2), ["CR", "1.2", "(0, 1]"]),
    (lambda: WaltonBraun(CR=-0.1), ["CR", "-0.1"]),
    (lambda: LinearDashpot(e=0.0), ["e", "0.0", "(0, 1]"]),
    (lambda: LinearDashpot(e=1.5), ["e", "1.5"]),
    (lambda: CundallLocalDamping(chi=1.0), ["chi", "1.0", "[0, 1)"]),
    (lambda: CundallLocalDamping(chi=-0.1), ["chi", "-0.1"]),
    (lambda: Coulomb(Rs=-1.0), ["Rs", "-1.0"]),
    (lambda: Bond(Rt=0.0), ["Rt", "0.0"]),
    (lambda: Disc(radius=0.0, material=ROCK), ["radius", "0.0", "(0"]),
    (lambda: Disc(radius=-0.3, material=ROCK), ["radius", "-0.3"]),
    (lambda: Clump([(0, 0, 0.3), (0.1, 0, -0.2)], ROCK), ["radius", "-0.2"]),
    (lambda: Disc(0.3, Material(kn=1e8)), ["density", "None"]),
    (lambda: Arc((0, 0), 1.0, 0.0, 400.0, BED), ["end_deg - start_deg", "400"]),
])
def test_law_body_and_damping_parameters(make, words):
    with pytest.raises(InputError) as error:
        make()
    for word in words:
        assert word in str(error.value)


def test_cluster_whose_discs_do_not_touch():
    with pytest.raises(InputError, match=r"Cluster discs \[1\] do not touch"):
        Cluster([(0.0, 0.0, 0.3), (0.6, 0.0, 0.2)], ROCK)


def test_bodies_that_start_overlapping():
    bodies = [Disc(0.3, ROCK, position=(0.0, 0.0)), Disc(0.3, ROCK, position=(0.5, 0.0))]
    with pytest.raises(InputError, match=r"body 0 and body 1 overlap by 0.1 m .*initial_overlap_tolerance"):
        Simulation(bodies)


def test_body_overlapping_a_wall():
    with pytest.raises(InputError, match=r"body 0 and wall 0 overlap"):
        Simulation([Disc(0.3, ROCK, position=(0.0, 0.2))], [Segment((-1, 0), (1, 0), BED)])


def test_dt_above_stability_limit_is_refused_with_the_limit():
    sim = Simulation([Disc(0.3, ROCK, position=(0.0, 1.0))])
    limit = sim.preflight_report.stability_limit
    with pytest.raises(PreflightError, match=rf"dt = .* above the stability limit dt_crit = {limit:.4g} s"):
        Simulation([Disc(0.3, ROCK, position=(0.0, 1.0))], dt=1.5 * limit)


def test_printed_table1_stiffness_is_refused_by_the_preflight_check():
    """docs/paper-notes.md, stiffness: k_n = 1.5e3 N/m would let a disc sink some 20 radii into the bed (40 into a disc)."""
    table1_particle = Material(density=3283.0, kn=1.5e3, ks=1.5e3, friction_deg=25.0)
    table1_bed = Material(kn=1.5e8, ks=1.5e3, friction_deg=25.0)
    with pytest.raises(PreflightError, match=r"stiffness too low .* radii into its support") as error:
        Simulation([Disc(0.3, table1_particle, position=(0.0, 0.31))], [Segment((-1, 0), (1, 0), table1_bed)])
    radii = float(str(error.value).split(" m = ")[1].split(" radii")[0])
    assert 15 < radii < 100


def test_non_finite_state_stops_the_run_naming_step_time_and_body():
    sim = Simulation([Disc(0.3, ROCK, position=(0.0, 1.0)), Disc(0.3, ROCK, position=(2.0, 1.0))])
    sim.run(steps=10)
    sim.bodies.velocity[1, 0] = np.nan
    with pytest.raises(SimulationError, match=r"body 1 has a non-finite .* \(at step 11, t = .* s, body 1\)") as error:
        sim.run(steps=5)
    assert error.value.step == 11 and error.value.body == 1


def test_excessive_overlap_stops_the_run():
    soft = Material(density=3283.0, kn=1e6, ks=1e6, friction_deg=25.0)
    sim = Simulation([Disc(0.3, soft, position=(0.0, 0.31), velocity=(0.0, -30.0))], [Segment((-1, 0), (1, 0), soft)],
                     max_overlap_fraction=0.2, max_self_weight_overlap=1.0)
    with pytest.raises(SimulationError, match=r"overlap of .* exceeds max_overlap_fraction = 0.2"):
        sim.run(duration=0.5)


@pytest.mark.parametrize("kwargs, words", [
    ({"particle_model": "hysteretic"}, ["particle_model", "ContactModel"]),
    ({"dt": -1.0}, ["dt", "-1.0"]),
    ({"dt_safety": 1.5}, ["dt_safety", "1.5"]),
    ({"gravity": (0.0,)}, ["gravity"]),
    ({"max_overlap_fraction": 0.0}, ["max_overlap_fraction"]),
])
def test_simulation_parameters(kwargs, words):
    with pytest.raises((InputError, TypeError)) as error:
        Simulation([Disc(0.3, ROCK, position=(0.0, 1.0))], **kwargs)
    for word in words:
        assert word in str(error.value)


def test_contact_model_parts_are_checked():
    with pytest.raises(TypeError, match="normal must be a NormalLaw"):
        ContactModel(Coulomb())
    with pytest.raises(TypeError, match="tangential must be a TangentialLaw"):
        ContactModel(LinearElastic(), HystereticCR(0.5))


def test_run_needs_a_stopping_rule():
    sim = Simulation([Disc(0.3, ROCK, position=(0.0, 1.0))])
    with pytest.raises(InputError, match="duration"):
        sim.run()
    assert math.isfinite(sim.dt)
