"""Section 3 parts: one-sided bed walls, the flow measurements, scenario files and presets, the CLI's bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pydem_edu import Arc, Disc, Segment, Simulation
from pydem_edu.measure.flow import ParticleView, SlopeWindow, coordination, flow_statistics, velocity_profile
from pydem_edu.scenarios.avalanche import AvalancheScenario
from pydem_edu.scenarios.banton2009 import PAPER_PARTICLE_COUNTS, TABLE2
from pydem_edu.walls import WallArrays
from tests.helpers import BED, ROCK


def test_one_sided_segment_keeps_a_sunk_disc_on_the_free_side() -> None:
    both = WallArrays.from_walls([Segment((0.0, 0.0), (10.0, 0.0), BED)])
    solid = WallArrays.from_walls([Segment((0.0, 0.0), (10.0, 0.0), BED, side="left")])
    below = np.array([[5.0, -0.2]])
    d, n = both.distance(below, np.array([0]))
    assert d[0] == pytest.approx(0.2) and n[0, 1] == pytest.approx(-1.0)  # a thin wall pushes it further down
    d, n = solid.distance(below, np.array([0]))
    assert d[0] == pytest.approx(-0.2) and n[0, 1] == pytest.approx(1.0)  # the bed pushes it back up
    # a disc hitting it so hard (150 m/s: v sqrt(m / K_n) = 0.53 m > r) that its centre passes the
    # surface is pushed back up and out, not through
    sim = Simulation([Disc(0.3, ROCK, position=(5.0, 0.31), velocity=(0.0, -150.0))],
                     [Segment((0.0, 0.0), (10.0, 0.0), BED, side="left")], gravity=(0.0, 0.0), max_overlap_fraction=2.0)
    lowest = []
    for _ in range(40):
        sim.run(duration=0.0005)
        lowest.append(sim.bodies.position[0, 1])
    assert min(lowest) < 0.0  # the centre went below the surface
    assert sim.bodies.position[0, 1] > 0.3 and sim.bodies.velocity[0, 1] == pytest.approx(150.0, rel=0.01)


def test_one_sided_arc_inside_free() -> None:
    arc = WallArrays.from_walls([Arc((0.0, 45.0), 45.0, 225.0, 270.0, BED, side="inside")])
    angle = math.radians(260.0)  # 0.1 m outside the circle: under the bed
    point = np.array([[45.1 * math.cos(angle), 45.0 + 45.1 * math.sin(angle)]])
    d, n = arc.distance(point, np.array([0]))
    assert d[0] == pytest.approx(-0.1, abs=1e-9)
    assert n[0] @ (np.array([0.0, 45.0]) - point[0]) > 0.0  # towards the centre: into the free side
    with pytest.raises(ValueError, match="side"):
        Arc((0.0, 0.0), 1.0, 0.0, 90.0, BED, side="left")


def test_flow_statistics_on_a_synthetic_flow() -> None:
    window = SlopeWindow.on_slope(45.0, np.array([0.0, 100.0]), height=50.0, width=20.0, depth=10.0)
    assert window.center[1] == pytest.approx(50.0)
    s = np.array([-5.0, 0.0, 5.0, 30.0])  # the last one outside the window
    h = np.array([1.0, 2.0, 3.0, 1.0])
    position = window.center + s[:, None] * window.downslope + h[:, None] * window.normal
    speed_along = np.array([10.0, 20.0, 30.0, 99.0])
    velocity = speed_along[:, None] * window.downslope
    view = ParticleView(position, velocity, np.ones(4), np.full(4, 0.3), np.array([0, 1, 2, 3]))
    # contacts between discs 0-1, 1-2, 2-3 and one with a wall (-1)
    stats = flow_statistics(view, window, np.array([0, 1, 2, 0]), np.array([1, 2, 3, -1]), time=15.0)
    assert stats.N_d == 3
    assert stats.V_m == pytest.approx(20.0)
    assert stats.zeta == pytest.approx((1 + 2 + 2) / 3)  # the 2-3 contact counts at 2 only; walls not at all
    profile = velocity_profile(view, window, bin_width=1.0)
    filled = profile["count"] > 0
    np.testing.assert_allclose(profile["velocity"][filled], [10.0, 20.0, 30.0])
    # bonded discs of one particle are not contacts of it
    assert coordination(np.array([True]), np.array([0, 0]), np.array([0]), np.array([1])) == 0.0


def test_presets_carry_table2_and_the_quick_version() -> None:
    for name, row in TABLE2.items():
        scenario = AvalancheScenario.from_preset(name)
        assert (scenario.particle_type, scenario.phi_m, scenario.delta, scenario.CRd, scenario.CRs) == (
            row.particle_type, row.phi_m, row.delta, row.CRd, row.CRs)
        assert scenario.paper_results() == {**row.paper, "N_c": PAPER_PARTICLE_COUNTS[row.particle_type]}
    quick = AvalancheScenario.from_preset("model3", quick=True)
    assert quick.particle_scale == 3.0
    assert quick.replace(phi_m=30.0).paper_results() is None  # not Table 2's model any more
    with pytest.raises(KeyError, match="model8b"):
        AvalancheScenario.from_preset("model8c")


def test_scenario_file_round_trip_and_bad_keys(tmp_path) -> None:
    scenario = AvalancheScenario.from_preset("model14")
    path = tmp_path / "mine.toml"
    path.write_text(scenario.to_toml())
    assert AvalancheScenario.from_toml(path) == scenario
    path.write_text('[scenario]\npreset = "model3"\nphi_mm = 30.0\n')
    with pytest.raises(KeyError, match="phi_m"):
        AvalancheScenario.from_toml(path)
    path.write_text('[scenario]\npreset = "model3"\nCRs = 1.5\n')
    with pytest.raises(ValueError, match="CRs"):
        AvalancheScenario.from_toml(path)
    path.write_text('[scenario]\nparticle_type = "D"\n')
    with pytest.raises(ValueError, match="particle_type"):
        AvalancheScenario.from_toml(path)
    path.write_text('[scenario]\nphi_m = "steep"\n')
    with pytest.raises(ValueError, match="phi_m"):
        AvalancheScenario.from_toml(path)


def test_cli_run_refuses_unknown_presets_and_existing_directories(tmp_path, capsys) -> None:
    from pydem_edu.cli import main

    assert main(["run", "model99", "--out", str(tmp_path / "a")]) == 2
    assert "Valid presets" in capsys.readouterr().err
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "metrics.json").write_text("{}")
    assert main(["run", "model3", "--out", str(tmp_path / "b")]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert main(["run", "model3", "--out", str(tmp_path / "c"), "--resume"]) == 2
    assert "checkpoint" in capsys.readouterr().err
    assert main(["scenario", "model15"]) == 0
    assert 'name = "model15"' in capsys.readouterr().out


def test_a_disc_falling_past_the_capped_end_of_a_one_sided_bed_is_free() -> None:
    bed = WallArrays.from_walls([Segment((0.0, 0.0), (10.0, 0.0), BED, end_caps=(False, True), side="left")])
    d, _ = bed.distance(np.array([[12.0, -50.0]]), np.array([0]))
    assert d[0] > 2.0  # the distance to the capped end, not a 50 m overlap
    d, _ = bed.distance(np.array([[-0.05, -0.1]]), np.array([0]))
    assert d[0] == pytest.approx(-0.1)  # just past the open end (a joint), under the surface: still the bed


def test_the_scenario_walls_leave_the_whole_run_out_free() -> None:
    from pydem_edu.bodies.shapes import ParticleShape
    from pydem_edu.packing.redf import Packing
    from pydem_edu.scenarios.avalanche import build

    scenario = AvalancheScenario.from_preset("model1")
    one = Packing(ParticleShape.disc(0.3), scenario.geometry.box_polygon(), np.array([1.0]),
                  scenario.geometry.box_polygon().mean(axis=0, keepdims=True), np.zeros(1), 0.18, 0.18, 0.0, [], 0.0)
    sim, box = build(scenario, one)
    walls = WallArrays.from_walls(sim.walls)
    # points just above the slope, the arc and the flat, up to the stop at its far end
    points = np.array([[-300.0, 290.0], [-20.0, 6.0], [0.0, 1.0], [500.0, 1.0], [1999.0, 1.0], [1999.0, 40.0]])
    for k in range(len(walls)):
        if k in box:
            continue
        distance, _ = walls.distance(points, np.full(len(points), k))
        assert np.all(distance > 0.0), (sim.walls[k], distance)


def test_contacts_stay_readable_after_walls_are_removed() -> None:
    """sim.contacts after a rebuild (remove_walls) points at the rebuilt candidate rows."""
    discs = [Disc(0.3, ROCK, position=(0.6 * k, 0.3)) for k in range(5)]
    sim = Simulation(discs, [Segment((-5.0, 0.0), (5.0, 0.0), BED), Segment((-0.3, 0.0), (-0.3, 2.0), BED)])
    sim.run(duration=0.05)
    before = sim.contacts
    pairs_before = int(np.sum(~before.is_wall))
    sim.remove_walls([1])
    after = sim.contacts
    assert int(np.sum(~after.is_wall)) == pairs_before  # the disc-disc contacts are still listed
    np.testing.assert_allclose(after.normal_force[~after.is_wall], before.normal_force[~before.is_wall])
