"""REDF packing: the asked porosity on a small polygon, at a low pressure, every particle inside."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from matplotlib.path import Path as PolygonPath

from pydem_edu import Segment, Simulation
from pydem_edu.bodies.shapes import ParticleShape
from pydem_edu.packing import Packing, expected_count, polygon_area, redf_pack
from tests.helpers import BED, ROCK

RECTANGLE = np.array([[0.0, 0.0], [8.0, 0.0], [8.0, 5.0], [0.0, 5.0]])


@pytest.fixture(scope="module")
def disc_packing() -> Packing:
    # 25 %: a box 13 diameters wide cannot be packed much denser at a low pressure (its walls
    # loosen the packing near them); at 20 % this one ends jammed at about 1e5 Pa
    return redf_pack(RECTANGLE, ParticleShape.disc(0.3), ROCK, porosity=0.25, seed=3, relax_steps=60)


def test_redf_reaches_the_asked_porosity_at_low_pressure(disc_packing: Packing) -> None:
    packing = disc_packing
    assert len(packing) == expected_count(ParticleShape.disc(0.3), RECTANGLE, 0.25, 0.3)
    radii = 0.3 * packing.scales
    solid = float(np.sum(np.pi * radii**2))
    assert abs((1.0 - solid / polygon_area(RECTANGLE)) - 0.25) < 0.01  # within 1 % porosity
    assert packing.porosity == pytest.approx(1.0 - solid / polygon_area(RECTANGLE))
    # sizes follow the 30 % dispersity
    assert radii.max() / radii.min() <= 1.3 / 0.7 + 1e-9 and radii.max() / radii.min() > 1.5
    # the pressure reached is the low limit REDF aims at, and every disc lies inside the box
    assert packing.pressure <= 1e-4 * 0.5 * ROCK.kn
    assert np.all(PolygonPath(RECTANGLE).contains_points(packing.positions))
    # a simulation accepts the packing (initial overlaps below 1 % of the radius are checked)
    walls = [Segment(RECTANGLE[k], RECTANGLE[(k + 1) % 4], BED) for k in range(4)]
    sim = Simulation(packing.make_bodies(ROCK), walls, gravity=(0.0, 0.0))
    sim.step()
    contacts = sim.contacts
    assert len(contacts) > 0  # grains touch, at a low pressure
    assert np.max(contacts.overlap / sim.discs.radius[contacts.disc_a]) < 0.01


def test_redf_packs_clusters_and_round_trips_through_a_file(tmp_path) -> None:
    triangle = np.array([[0.0, 0.0], [7.0, 0.0], [3.5, 5.0]])
    shape = ParticleShape.cluster_pair(0.3, 0.225)
    packing = redf_pack(triangle, shape, ROCK, porosity=0.3, seed=1, relax_steps=60)
    assert len(packing) == expected_count(shape, triangle, 0.3, 0.3)
    bodies = packing.make_bodies(ROCK)
    centres = np.vstack([b.disc_centers() for b in bodies])
    assert np.all(PolygonPath(triangle).contains_points(centres))
    path = tmp_path / "packing.npz"
    packing.save(path)
    again = Packing.load(path)
    np.testing.assert_allclose(again.positions, packing.positions)
    np.testing.assert_allclose(again.angles, packing.angles)
    assert again.summary()["pressure_Pa"] == packing.pressure
    # the cluster orientation recovered by the fit puts every disc back where the packing left it
    np.testing.assert_allclose(np.vstack([b.disc_centers() for b in again.make_bodies(ROCK)]), centres, atol=1e-3)


def test_paper_particle_counts_follow_from_the_porosity() -> None:
    from pydem_edu.scenarios.avalanche import PARTICLE_TYPES
    from pydem_edu.scenarios.banton2009 import PAPER_PARTICLE_COUNTS, Section3Geometry

    box = Section3Geometry().box_polygon()
    for kind, shape in PARTICLE_TYPES.items():
        count = expected_count(shape, box, 0.18, 0.3)
        assert abs(count / PAPER_PARTICLE_COUNTS[kind] - 1.0) < 0.05, (kind, count)


def test_shape_factors_of_the_paper() -> None:
    from pydem_edu.scenarios.avalanche import PARTICLE_TYPES

    assert PARTICLE_TYPES["A"].shape_factor == pytest.approx(1.0)
    assert PARTICLE_TYPES["B"].shape_factor == pytest.approx(1.6, abs=0.01)  # (0.36 + 0.6) / 0.6
    assert PARTICLE_TYPES["C"].shape_factor == pytest.approx(1.75, abs=0.02)  # paper: 1.75


@pytest.mark.parametrize("kwargs, message", [
    ({"porosity": 1.2}, "porosity"), ({"dispersity": 1.0}, "dispersity"), ({"growth": 0.0}, "growth"),
    ({"count": 0}, "count"), ({"relax_damping": 1.0}, "relax_damping"),
])
def test_redf_bad_input(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        redf_pack(RECTANGLE, ParticleShape.disc(0.3), ROCK, **kwargs)


def test_scale_bodies_and_set_friction() -> None:
    from pydem_edu import Disc

    sim = Simulation([Disc(0.3, ROCK, position=(0.0, 1.0))], gravity=(0.0, 0.0))
    mass, inertia = sim.bodies.mass[0], sim.bodies.inertia[0]
    sim.scale_bodies(2.0)
    assert sim.discs.radius[0] == pytest.approx(0.6)
    assert sim.bodies.mass[0] == pytest.approx(4.0 * mass)
    assert sim.bodies.inertia[0] == pytest.approx(16.0 * inertia)
    sim.set_friction(particle_deg=10.0)
    assert sim.discs.tan_friction[0] == pytest.approx(np.tan(np.radians(10.0)))
    with pytest.raises(ValueError, match="particle_deg"):
        sim.set_friction(particle_deg=95.0)
    with pytest.raises(ValueError, match="factor"):
        sim.scale_bodies(-1.0)


def test_scale_bodies_can_scale_the_time_step_with_the_stability_limit() -> None:
    """REDF grows the particles at their own time step: with ``scale_time_step`` dt keeps its fraction
    of the stability limit (dt_crit grows as sqrt(m/k), i.e. by the factor); without it dt is kept."""
    from pydem_edu import Disc

    discs = [Disc(0.3, ROCK, position=(0.0, 1.0)), Disc(0.2, ROCK, position=(1.0, 1.0))]
    kept, scaled = (Simulation(discs, gravity=(0.0, 0.0)) for _ in range(2))
    dt, limit = kept.dt, kept.preflight_report.stability_limit
    kept.scale_bodies(2.0)
    scaled.scale_bodies(2.0, scale_time_step=True)
    assert kept.dt == dt
    assert scaled.preflight_report.stability_limit == pytest.approx(2.0 * limit, rel=1e-12)
    assert scaled.dt == pytest.approx(2.0 * dt, rel=1e-12)
    assert scaled.dt / scaled.preflight_report.stability_limit == pytest.approx(dt / limit, rel=1e-12)
    scaled.scale_bodies(0.25, scale_time_step=True)
    assert scaled.dt == pytest.approx(0.5 * dt, rel=1e-12)


def test_a_packing_that_cannot_fit_its_particles_says_so() -> None:
    """Particles that do not fit are a PreflightError naming the count and what to change, not a
    RuntimeError nor a packing a simulation would refuse: discs at 2 % porosity (a disc packing
    holds at least 9.3 %) never reach full size; and a packing whose overlaps stay above
    max_overlap (here 1e-6 of a radius, below what any packing under pressure keeps) is refused."""
    from pydem_edu.errors import PreflightError

    square = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])
    with pytest.raises(PreflightError, match=r"did not reach full size .* do not fit"):
        redf_pack(square, ParticleShape.disc(0.3), ROCK, porosity=0.02, dispersity=0.0, seed=1, max_stages=300)
    with pytest.raises(PreflightError, match=r"REDF could not fit \d+ particles") as error:
        redf_pack(square, ParticleShape.disc(0.3), ROCK, porosity=0.18, seed=1, final_relax_stages=3,
                  max_overlap=1e-6)
    assert "largest overlap between two particles" in str(error.value)


def test_a_jam_the_walls_do_not_feel_is_relaxed_before_the_packing_ends() -> None:
    """Two vestolen clumps locked together in the hopper (seed 2, outlet height 1.0): the pressure
    on the walls was below its limit while they overlapped by 0.070 of a radius, and the packing
    ended there, for the heap's simulation to refuse.  It now relaxes until no pair overlaps more
    than max_overlap (measured after: 0.036)."""
    from pydem_edu.scenarios.kinds import load_scenario
    from pydem_edu.scenarios.repose import build_pile

    sim, _ = build_pile(load_scenario("heap-vestolen", pour_procedure="hopper", count=400, outlet_height_factor=1.0,
                                      seed=2))
    assert sim.largest_overlap_fraction(walls=False) <= 0.05


def test_the_packing_cache_reuses_a_packing_only_for_the_same_inputs_and_code(tmp_path, monkeypatch) -> None:
    """A cached packing is read back for the same inputs made by the same code; other inputs, or a
    packing left by other code (another fingerprint), are packed again (pydem_edu/packing/cache.py)."""
    import pydem_edu.packing.cache as cache

    made = []

    def make():
        made.append(1)
        return redf_pack(RECTANGLE, ParticleShape.disc(0.3), ROCK, porosity=0.25, seed=len(made), relax_steps=60)

    first = cache.cached_packing(tmp_path, "box", {"seed": 1}, make)
    again = cache.cached_packing(tmp_path, "box", {"seed": 1}, make)
    assert len(made) == 1 and np.array_equal(again.positions, first.positions)
    cache.cached_packing(tmp_path, "box", {"seed": 2}, make)
    assert len(made) == 2
    monkeypatch.setattr(cache, "code_fingerprint", lambda: "other-code")
    cache.cached_packing(tmp_path, "box", {"seed": 1}, make)
    assert len(made) == 3 and len(list(tmp_path.glob("box-*.npz"))) == 3
    cache.cached_packing(None, "box", {"seed": 1}, make)  # no cache: made every time
    assert len(made) == 4


def test_the_code_fingerprint_follows_every_byte_and_name_of_the_sources(tmp_path) -> None:
    from pydem_edu.packing.cache import code_fingerprint, source_fingerprint

    (tmp_path / "pkg" / "sub").mkdir(parents=True)
    (tmp_path / "pkg" / "a.py").write_text("x = 1\n")
    (tmp_path / "pkg" / "sub" / "b.py").write_text("y = 2\n")
    roots = {"pkg": tmp_path / "pkg"}
    before = source_fingerprint(roots)
    assert source_fingerprint(roots) == before
    (tmp_path / "pkg" / "sub" / "b.py").write_text("y = 3\n")
    edited = source_fingerprint(roots)
    assert edited != before
    (tmp_path / "pkg" / "sub" / "b.py").rename(tmp_path / "pkg" / "sub" / "c.py")
    assert source_fingerprint(roots) not in (before, edited)
    renamed = source_fingerprint(roots)
    (tmp_path / "pkg" / "notes.txt").write_text("not code")
    assert source_fingerprint(roots) == renamed  # only the .py files count
    assert len(code_fingerprint()) == 12 and code_fingerprint() == code_fingerprint()


def test_every_model_of_a_type_and_seed_gets_the_same_packing(monkeypatch) -> None:
    """REDF starts from the grains' and walls' friction, so a packing made with a model's own phi_m and
    delta would differ from model to model, and the one a shared cache keeps would depend on which
    model packed first (in a sweep, on the order the workers start).  ``pack`` therefore starts every
    model from PACKING_FRICTION_DEG, and the cache key holds only what is common to the models."""
    import pydem_edu.scenarios.avalanche as avalanche

    # the premise: the starting friction changes a packing
    packings = [redf_pack(RECTANGLE, ParticleShape.disc(0.3), dataclasses.replace(ROCK, friction_deg=friction),
                          porosity=0.25, seed=3, relax_steps=60) for friction in (25.0, 35.0)]
    assert not np.array_equal(packings[0].positions, packings[1].positions)

    seen = []

    def record(polygon, shape, material, *, wall_material, **kwargs):
        seen.append((material, wall_material, kwargs["seed"]))
        return packings[0]

    monkeypatch.setattr(avalanche, "redf_pack", record)
    names = ("model3", "model9", "model10", "model12", "model15")  # phi_m / delta 25/25, 35/35, 30/25, 35/30, 25/25
    scenarios = [avalanche.AvalancheScenario.from_preset(name, seed=4) for name in names]
    for scenario in scenarios:
        avalanche.pack(scenario)  # no cache: each packs
    assert len({s.packing_inputs()["seed"] for s in scenarios}) == 1
    assert all(s.packing_inputs() == scenarios[0].packing_inputs() for s in scenarios)
    assert all(m == seen[0][0] and w == seen[0][1] and seed == 4 for m, w, seed in seen)
    assert seen[0][0].friction_deg == seen[0][1].friction_deg == avalanche.PACKING_FRICTION_DEG
    assert seen[0][0].kn == scenarios[0].kn and seen[0][1].kn == scenarios[0].kn_bed
