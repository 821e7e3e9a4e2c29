"""Which normal force bounds the Coulomb slip (eq 6): the applied one, or PFC2D's elastic K_n U_n.

The two readings of the paper's section 2 (``ContactModel(slip_limit_force=...)``): they differ
only where the normal law applies something other than K_n U_n, as eqs 8-9 do on unloading.
"""

import math

import numpy as np
import pytest

from contact_laws import ContactModel, Coulomb, HystereticCR, LinearElastic
from contact_laws.base import ContactBatch
from pydem_edu import Disc, Material, Segment, Simulation

from .helpers import BED, mixed_bodies


def _unloading_batch(kn: float, tan_phi: float) -> tuple[ContactBatch, dict]:
    """One contact unloading (dU < 0) from a loading force K_n U_max, pushed hard sideways."""
    overlap = 1e-3
    batch = ContactBatch(np.array([overlap]), np.array([-1e-5]), np.array([-0.1]), np.array([1.0]),
                         np.array([kn]), np.array([kn]), np.array([tan_phi]), np.array([100.0]), 1e-5)
    history = {"normal.force": np.array([kn * (overlap + 1e-5)]), "normal.normal_rate": np.array([-0.1]),
               "tangential.shear_force": np.zeros(1)}
    return batch, history


@pytest.mark.parametrize("reading, factor", [("applied", 0.2), ("elastic", 1.0)])
def test_slip_limit_follows_the_chosen_normal_force(reading, factor):
    """Unloading at CR = 0.2 the law applies 0.2 K_n U; the shear force is capped at that times
    tan(phi) ("applied") or at K_n U tan(phi) ("elastic"), while the normal force is the same."""
    kn, tan_phi = 1e8, math.tan(math.radians(30.0))
    model = ContactModel(HystereticCR(CR=0.2), Coulomb(), slip_limit_force=reading)
    batch, history = _unloading_batch(kn, tan_phi)
    normal, shear, _ = model.forces(batch, history)
    assert normal[0] == pytest.approx(0.2 * kn * 1e-3, rel=1e-12)
    assert abs(shear[0]) == pytest.approx(factor * kn * 1e-3 * tan_phi, rel=1e-12)


def test_the_readings_coincide_for_a_linear_spring():
    kn, tan_phi = 1e8, 0.5
    batch, history = _unloading_batch(kn, tan_phi)
    history = {"tangential.shear_force": np.zeros(1)}
    results = [ContactModel(LinearElastic(), Coulomb(), slip_limit_force=r).forces(batch, history)[1]
               for r in ("applied", "elastic")]
    np.testing.assert_array_equal(*results)


def _oblique_impact(reading: str, kernel: str) -> tuple[float, float]:
    """A disc hits the floor at 2 m/s down and 2 m/s along it, no gravity: ((Vn_f/Vn_i)^2, Vt_f/Vt_i)."""
    rock = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=20.0)
    model = ContactModel(HystereticCR(CR=0.2), Coulomb(), slip_limit_force=reading)
    disc = Disc(0.3, rock, position=(0.0, 0.3 + 1e-4), velocity=(2.0, -2.0))
    sim = Simulation([disc], [Segment((-5.0, 0.0), (5.0, 0.0), BED)], model, gravity=(0.0, 0.0), kernel=kernel)
    sim.run(duration=0.05)
    assert len(sim.contacts) == 0, "the disc has left the floor"
    v = sim.bodies.velocity[0]
    return (v[1] / 2.0) ** 2, v[0] / 2.0


@pytest.mark.parametrize("kernel", ["numpy", "compiled"])
def test_single_impact_rebound_is_the_same_in_both_readings(kernel):
    """The normal rebound (eq 10: (Vn_f/Vn_i)^2 = CR) does not depend on the slip limit; the
    tangential exchange (sliding, spin-up, the shear spring's recoil) does."""
    applied, elastic = _oblique_impact("applied", kernel), _oblique_impact("elastic", kernel)
    assert applied[0] == pytest.approx(0.2, rel=0.03)
    assert elastic[0] == pytest.approx(0.2, rel=0.03)
    assert abs(elastic[1] - applied[1]) > 0.01


def test_both_kernels_agree_with_the_elastic_reading():
    rng_scenes = []
    for kernel in ("numpy", "compiled"):
        rng = np.random.default_rng(3)
        walls = [Segment((-2.0, -0.6), (9.0, -0.6), BED, side="left")]
        model = ContactModel(HystereticCR(CR=0.3), Coulomb(), slip_limit_force="elastic")
        sim = Simulation(mixed_bodies(rng, n_side=5, spacing=1.1, speed=0.5), walls, model, gravity=(0.0, -40.0),
                         kernel=kernel)
        sim.run(steps=600)
        rng_scenes.append(sim)
    numpy_sim, compiled_sim = rng_scenes
    assert compiled_sim.kernel == "compiled"
    assert len(numpy_sim.contacts) >= 3 and np.any(numpy_sim.contacts.is_wall)
    np.testing.assert_array_equal(compiled_sim.bodies.position, numpy_sim.bodies.position)


def test_an_unknown_reading_is_refused():
    with pytest.raises(ValueError, match=r"slip_limit_force = 'secant'; allowed: 'applied', 'elastic'"):
        ContactModel(HystereticCR(CR=0.5), Coulomb(), slip_limit_force="secant")


def test_a_scenario_file_chooses_the_reading(tmp_path):
    """One word in a scenario file: both contact models of the avalanche take it; a typo is named."""
    from pydem_edu.scenarios.avalanche import AvalancheScenario

    path = tmp_path / "elastic.toml"
    path.write_text('[scenario]\npreset = "model14"\nslip_limit_force = "applied"\n')
    particle, wall = AvalancheScenario.from_toml(path).contact_models()
    assert particle.slip_limit_force == wall.slip_limit_force == "applied"
    # the paper's scenarios default to PFC2D's reading (docs/paper-notes.md, rebound law)
    assert AvalancheScenario.from_preset("model14").contact_models()[1].slip_limit_force == "elastic"
    path.write_text('[scenario]\npreset = "model14"\nslip_limit_force = "elastik"\n')
    with pytest.raises(ValueError, match=r"elastic\.toml: slip_limit_force = 'elastik'; allowed: applied, elastic"):
        AvalancheScenario.from_toml(path)


def test_a_chute_chooses_the_reading_too():
    from pydem_edu.scenarios.chute import ChuteScenario

    assert {m.slip_limit_force for m in ChuteScenario.from_preset("exp87").contact_models()} == {"applied"}
    elastic = ChuteScenario.from_preset("exp97", slip_limit_force="elastic")
    assert {m.slip_limit_force for m in elastic.contact_models()} == {"elastic"}
    with pytest.raises(ValueError, match=r"slip_limit_force = 'plastic'; allowed: applied, elastic"):
        ChuteScenario(slip_limit_force="plastic")
