"""Your own slope: topographic profiles (pydem_edu/topography.py) and the profile scenario kind
(pydem_edu/scenarios/profile.py), checked against the paper's Figure 2 site they must rebuild."""

from __future__ import annotations

import json
import math
import re
import shutil
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pydem_edu.errors import InputFileError
from pydem_edu.materials import Material
from pydem_edu.measure.deposit import deposit_metrics
from pydem_edu.scenarios.avalanche import AvalancheParameters, AvalancheScenario, build, pack
from pydem_edu.scenarios.kinds import load_scenario, scenario_kind
from pydem_edu.scenarios.profile import PROFILES_DIRECTORY, ProfileScenario
from pydem_edu.topography import TopographicProfile, read_profile_csv, surface_height
from pydem_edu.walls import Arc, Segment, WallArrays

GROUND = Material(kn=6e8, ks=6e8, friction_deg=25.0)
FIGURE2 = ProfileScenario.from_preset("profile-figure2")
MODEL3 = AvalancheScenario.from_preset("model3")


# ---------------------------------------------------------------------- the profile's geometry
def _arrays(walls):
    return WallArrays.from_walls(walls)


def test_a_fillet_is_tangent_to_both_pieces_at_r_from_their_lines():
    ground = TopographicProfile.from_rows([(0.0, 100.0), (100.0, 0.0, 30.0), (300.0, 20.0)])
    line_in, arc, line_out = ground.walls(GROUND)
    assert isinstance(arc, Arc) and arc.side == "inside"  # a concave corner: the air inside the circle
    for line in (line_in, line_out):  # the centre lies r from each line (infinite extension)
        direction = (line.end - line.start) / np.linalg.norm(line.end - line.start)
        offset = arc.center - line.start
        assert abs(offset[0] * direction[1] - offset[1] * direction[0]) == pytest.approx(30.0, rel=1e-12)
    # the arc's ends are the lines' ends at the fillet
    start = arc.center + 30.0 * np.array([math.cos(math.radians(arc.start_deg)), math.sin(math.radians(arc.start_deg))])
    end_angle = math.radians(arc.start_deg + arc.span_deg)
    end = arc.center + 30.0 * np.array([math.cos(end_angle), math.sin(end_angle)])
    np.testing.assert_allclose(start, line_in.end, atol=1e-10)
    np.testing.assert_allclose(end, line_out.start, atol=1e-10)
    assert _arrays([line_in, arc, line_out]).n_surfaces == 1  # smooth joints: one surface


def test_a_convex_edge_gets_an_outside_arc_and_stays_one_surface():
    ground = TopographicProfile.from_rows([(0.0, 100.0), (100.0, 90.0, 20.0), (200.0, 0.0)])
    walls = ground.walls(GROUND)
    assert [type(w).__name__ for w in walls] == ["Segment", "Arc", "Segment"]
    assert walls[1].side == "outside"
    assert _arrays(walls).n_surfaces == 1


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(5.0, 80.0), st.integers(-60, 60), st.booleans()), min_size=2, max_size=7),
       st.floats(0.05, 0.9))
def test_every_profile_is_joined_end_to_end_with_one_surface_per_sharp_valley(pieces, fillet_share):
    """Random profiles (steps in x, slopes in whole degrees, fillets or not): every inner joint links
    two walls; the surfaces are split only at the sharp concave corners, where a grain would touch
    two.  (Whole degrees: a turn of 1e-7 rad is a smooth joint to WallArrays' tangent tolerance.)"""
    x, y = [0.0], [0.0]
    for dx, slope, _ in pieces:
        x.append(x[-1] + dx)
        y.append(y[-1] + dx * math.tan(math.radians(slope)))
    points = np.column_stack([x, y])
    direction = np.diff(points, axis=0)
    length = np.hypot(*direction.T)
    heading = np.arctan2(direction[:, 1], direction[:, 0])
    turn = np.diff(heading)
    rows, sharp_valleys = [tuple(points[0])], 0
    for k in range(1, len(points) - 1):
        filleted = pieces[k - 1][2] and abs(turn[k - 1]) > 1e-3
        if filleted:  # a radius whose reach takes fillet_share of the shorter half-piece
            reach = fillet_share * 0.5 * min(length[k - 1], length[k])
            rows.append((*points[k], reach / math.tan(0.5 * abs(turn[k - 1]))))
        else:
            rows.append(tuple(points[k]))
            sharp_valleys += turn[k - 1] > 1e-9
    rows.append(tuple(points[-1]))
    walls = TopographicProfile.from_rows(rows).walls(GROUND)
    arrays = _arrays(walls)
    assert np.all(arrays.neighbour[1:, 0] >= 0) and np.all(arrays.neighbour[:-1, 1] >= 0)
    assert arrays.neighbour[0, 0] == -1 and arrays.neighbour[-1, 1] == -1
    assert arrays.n_surfaces == 1 + sharp_valleys


def test_heights_are_exact_on_straight_pieces_and_the_window_finds_its_height():
    ground = TopographicProfile.from_rows([(0.0, 300.0), (300.0, 0.0, 40.0), (1000.0, 0.0)])
    assert ground.height_at(50.0) == pytest.approx(250.0, abs=1e-12)
    assert ground.height_at(900.0) == 0.0
    point, direction = ground.descend_to(0.0, 100.0)
    np.testing.assert_allclose(point, [200.0, 100.0], atol=1e-9)
    np.testing.assert_allclose(direction, [math.sqrt(0.5), -math.sqrt(0.5)], atol=1e-12)
    walls = ground.walls(GROUND)
    assert surface_height(walls, 900.0) == 0.0
    assert surface_height(walls, 50.0) == pytest.approx(250.0, abs=1e-12)


@pytest.mark.parametrize("rows, message", [
    ([(0.0, 1.0)], "at least two points"),
    ([(0.0, 1.0), (0.0, 0.0)], "x must increase strictly"),
    ([(0.0, 1.0), (5.0, 0.0), (3.0, 0.0)], "point 2 (3, 0) m does not lie to the right of point 1"),
    ([(0.0, 1.0, 5.0), (5.0, 0.0)], "is an end of the profile"),
    ([(0.0, 10.0), (10.0, 0.0, -1.0), (20.0, 0.0)], "allowed: >= 0"),
    ([(0.0, 0.0), (10.0, 0.0, 5.0), (20.0, 0.0)], "no corner"),
    ([(0.0, float("nan")), (10.0, 0.0)], "not finite"),
    ([(0.0, 10.0), (10.0, "a"), (20.0, 0.0)], "must be [x, y] or [x, y, fillet_radius]"),
])
def test_bad_profiles_are_refused_naming_the_point(rows, message):
    with pytest.raises(ValueError, match=None) as error:
        TopographicProfile.from_rows(rows)
    assert message in str(error.value)


def test_a_fillet_too_large_names_the_largest_radius_that_fits():
    rows = [(0.0, 100.0), (100.0, 0.0, 500.0), (130.0, 0.0)]
    with pytest.raises(ValueError, match="the largest radius that fits at point 1 is") as error:
        TopographicProfile.from_rows(rows)
    fits = float(str(error.value).split("fits at point 1 is ")[1].split(" m")[0])
    TopographicProfile.from_rows([(0.0, 100.0), (100.0, 0.0, 0.999 * fits), (130.0, 0.0)])  # fits
    with pytest.raises(ValueError, match="does not fit"):
        TopographicProfile.from_rows([(0.0, 100.0), (100.0, 0.0, 1.01 * fits), (130.0, 0.0)])


def test_profile_csv_with_header_comments_and_a_bad_line(tmp_path):
    good = tmp_path / "slope.csv"
    good.write_text("x_m,y_m,fillet_radius_m\n# surveyed 2026\n0,10\n5,0,2\n\n20,0\n")
    assert read_profile_csv(good) == ((0.0, 10.0), (5.0, 0.0, 2.0), (20.0, 0.0))
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y\n0,10\n5,zero\n")
    with pytest.raises(InputFileError, match=r"bad\.csv, line 3"):
        read_profile_csv(bad)
    with pytest.raises(InputFileError, match="at least two rows"):
        (tmp_path / "one.csv").write_text("0,1\n")
        read_profile_csv(tmp_path / "one.csv")


# ---------------------------------------------------------------------- Figure 2 from points
def test_the_figure2_example_rebuilds_model3s_site():
    ours, theirs = _arrays([*FIGURE2.bed_walls(), FIGURE2.end_stop()]), _arrays([*MODEL3.bed_walls(), MODEL3.end_stop()])
    for name in ("kind", "caps", "side", "neighbour", "neighbour_end", "corner", "surface"):
        np.testing.assert_array_equal(getattr(ours, name), getattr(theirs, name), err_msg=name)
    np.testing.assert_allclose(ours.p0[:-1], theirs.p0[:-1], rtol=0, atol=1e-13)  # the stop's top differs (its height)
    np.testing.assert_allclose(ours.p1, theirs.p1, rtol=0, atol=1e-13)
    np.testing.assert_allclose(ours.angle0, theirs.angle0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ours.span, theirs.span, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(FIGURE2.release_region(), MODEL3.release_region())
    for a, b in zip(FIGURE2.release_walls(), MODEL3.release_walls(), strict=True):
        np.testing.assert_array_equal(a.start, b.start)
        np.testing.assert_array_equal(a.end, b.end)
    np.testing.assert_array_equal(FIGURE2.runout_origin, MODEL3.runout_origin)
    ours_window, theirs_window = FIGURE2.flow_window(), MODEL3.flow_window()
    np.testing.assert_allclose(ours_window.center, theirs_window.center, atol=1e-9)
    np.testing.assert_allclose(ours_window.downslope, theirs_window.downslope, atol=1e-12)
    assert (ours_window.width, ours_window.depth) == (theirs_window.width, theirs_window.depth)
    # every parameter but the site is model 3's
    shared = [f.name for f in fields(AvalancheParameters) if f.name != "name"]
    assert {f: getattr(FIGURE2, f) for f in shared} == {f: getattr(MODEL3, f) for f in shared}


def test_the_figure2_example_packs_and_moves_as_model3():
    """Same seed, same packing bit for bit; the runs then agree to 1e-9 m over the first 500 steps.
    (The walls differ by rounding, 4e-15 m, and a dense packing multiplies a difference about ten
    times every hundred steps, as two kernels' runs do: measured 1.7e-13 m after 100 steps of
    settling, 2.4e-9 m after 1000, 0.15 m after 5000.)"""
    quick_figure2, quick_model3 = FIGURE2.replace(**FIGURE2.quick_changes), MODEL3.replace(**MODEL3.quick_changes)
    packings = [pack(s) for s in (quick_figure2, quick_model3)]
    np.testing.assert_array_equal(packings[0].positions, packings[1].positions)
    sims = [build(s, p)[0] for s, p in zip((quick_figure2, quick_model3), packings, strict=True)]
    for sim in sims:
        sim.run(steps=500)
    assert sims[0].dt == sims[1].dt
    np.testing.assert_allclose(sims[0].bodies.position, sims[1].bodies.position, rtol=0, atol=1e-9)
    assert np.abs(sims[0].bodies.position - packings[0].positions).max() > 1e-6  # they did move


# ---------------------------------------------------------------------- the scenario and its files
@pytest.mark.parametrize("name", ProfileScenario.presets())
def test_profile_files_round_trip(name, tmp_path):
    scenario = load_scenario(name)
    path = tmp_path / "copy.toml"
    path.write_text(scenario.to_toml())
    assert load_scenario(str(path)) == scenario
    assert scenario_kind("profile").scenario_class is ProfileScenario


def test_a_profile_file_is_read_relative_to_the_scenario_file(tmp_path):
    shutil.copy(PROFILES_DIRECTORY / "valley.csv", tmp_path / "ground.csv")
    text = (PROFILES_DIRECTORY / "valley.toml").read_text().replace('"valley.csv"', '"ground.csv"')
    (tmp_path / "mine.toml").write_text(text)
    assert load_scenario(str(tmp_path / "mine.toml")) == load_scenario("profile-valley")
    (tmp_path / "both.toml").write_text(text.replace("[scenario]", "[scenario]\nprofile = [[0.0, 1.0], [1.0, 0.0]]"))
    with pytest.raises(ValueError, match="either inline"):
        load_scenario(str(tmp_path / "both.toml"))


def _valley(**changes):
    return load_scenario("profile-valley", quick=True, **changes)


def test_a_release_box_follows_the_ground_and_is_held_by_three_walls():
    scenario = _valley(release_polygon=(), release_box=(300.0, 400.0, 560.0))
    polygon = scenario.release_region()
    walls = scenario.release_walls()
    assert len(walls) == 3  # the right side, the top, the left side
    bottom = polygon[:-2]
    np.testing.assert_allclose(bottom[:, 1], scenario.ground.height_at(bottom[:, 0]), atol=1e-3)
    np.testing.assert_array_equal(scenario.runout_origin, polygon[0])  # the left end of the bottom
    packing = pack(scenario)
    assert len(packing) > 10
    _sim, box = build(scenario, packing)
    assert len(box) == 3


@pytest.mark.parametrize("changes, message", [
    ({"release_box": (300.0, 400.0, 560.0)}, "exactly one of release_polygon"),
    ({"release_polygon": ()}, "exactly one of release_polygon"),
    ({"release_polygon": ((60.0, 660.0), (137.9, 620.0), (137.9, 636.5))}, "lies below the ground"),
    ({"release_polygon": ((60.0, 680.0), (137.9, 650.0), (137.9, 690.5))}, "no edge lies on the ground"),
    ({"release_polygon": ((-10.0, 705.0), (137.9, 620.4), (137.9, 690.5))}, "outside the profile's span"),
    ({"release_box": (300.0, 400.0, 500.0), "release_polygon": ()}, "top_y must lie above the ground"),
    ({"profile": ()}, "profile is empty"),
    ({"window_depth": 0.0}, "window_depth"),
])
def test_bad_sites_are_refused_naming_what_is_wrong(changes, message):
    with pytest.raises(ValueError) as error:
        _valley(**changes)
    assert message in str(error.value)


def test_fahrboeschung_uses_the_drop_to_the_ground_under_the_front():
    """F = atan(H / L), H from the corner down to the ground below X_front (100 m up on a raised plain)."""
    ground = TopographicProfile.from_rows([(0.0, 500.0), (400.0, 100.0), (2000.0, 100.0)]).walls(GROUND)
    centres = np.column_stack([np.linspace(500.0, 600.0, 50), np.full(50, 100.5)])
    metrics = deposit_metrics(centres, np.full(50, 0.5), 1.0, np.array([100.0, 420.0]), np.array([100.0, 400.0]),
                              ground)
    assert metrics.L == pytest.approx(500.0)
    assert metrics.F == pytest.approx(math.degrees(math.atan2(300.0, 500.0)))


def _run_small_profile(folder: Path, name: str, plain_end: float, max_duration: float) -> tuple[Path, Path, dict]:
    """A small slope of type A grains (60 m high, a 20 m fillet, a plain to x = ``plain_end``) run through
    the CLI: (scenario file, output folder, metrics.json)."""
    from pydem_edu import cli

    scenario = folder / f"{name}.toml"
    scenario.write_text(
        f'[scenario]\nkind = "profile"\nname = "{name}"\nparticle_type = "A"\nparticle_scale = 4.0\nporosity = 0.24\n'
        f"profile = [[0.0, 60.0], [60.0, 0.0, 20.0], [{plain_end!r}, 0.0]]\n"
        f"release_box = [5.0, 40.0, 58.0]\nmax_duration = {max_duration!r}\nflow_time = 3.0\nframe_interval = 2.0\n")
    out = folder / "out"
    out.mkdir()
    assert cli.main(["run", str(scenario), "--out", str(out), "--no-animation", "--no-vtk"]) in (0, None)
    return scenario, out, json.loads((out / "metrics.json").read_text())


def test_a_profile_runs_through_the_cli_with_table2s_outputs(tmp_path, monkeypatch, capsys):
    """A small slope of one's own, end to end: the same files and metrics as a Table 2 run; the console
    ends with the wall time the user waited (since the command started), not only the run's."""
    from pydem_edu import cli

    monkeypatch.setattr(cli, "COMMAND_STARTED", cli.time.monotonic() - 1000.0)  # as if started 1000 s ago
    scenario, out, metrics = _run_small_profile(tmp_path, "small", 400.0, 20.0)
    printed = capsys.readouterr().out
    assert "s of wall time to prepare and run it)" in printed
    waited = re.search(r"outputs in .*/ \((\d+) s in all since the command started", printed)
    assert waited is not None and int(waited.group(1)) >= 1000, printed[-400:]
    assert metrics["scenario"]["profile"] == [[0.0, 60.0], [60.0, 0.0, 20.0], [400.0, 0.0]]
    assert metrics["paper"] is None
    ours = metrics["ours"]
    origin = load_scenario(str(scenario)).runout_origin
    np.testing.assert_allclose(origin, [5.0, 55.0], atol=1e-12)  # the left end of the box's bottom
    assert 0.0 < ours["L"] < 400.0 and ours["N_c"] > 10
    assert ours["X_front"] > 80.0  # on the plain, whose height is 0
    assert metrics["particles_at_end_stop"] == 0 and metrics["runout_limited_by_end_stop"] is False
    assert metrics["units"] == {"L": "m", "F": "deg", "G": "deg", "sigma": "m", "Lf": "m", "Tf": "m", "t_s": "s",
                                "zeta": "1", "N_d": "particles", "V_m": "m/s", "N_c": "particles", "X_front": "m",
                                "X_rear": "m"}
    assert ours["F"] == pytest.approx(math.degrees(math.atan2(55.0, ours["L"])), rel=1e-12)
    for name in ("timeseries.csv", "profile.csv", "final_state.npz", "avalanche.png", "timeseries.png"):
        assert (out / name).exists(), name
    header = (out / "timeseries.csv").read_text().splitlines()[0]
    assert "window_particles" in header


def test_a_deposit_against_the_end_of_the_domain_is_flagged(tmp_path, capsys):
    """The same slope with its plain cut to 30 m: the grains pile against the end stop, which L then
    measures; metrics.json, the console and the snapshots' title say so."""
    _, _, metrics = _run_small_profile(tmp_path, "short", 90.0, 12.0)
    assert metrics["runout_limited_by_end_stop"] is True and metrics["particles_at_end_stop"] >= 1
    printed = capsys.readouterr()
    assert "rest against the end stop, the domain's edge: L is limited by the domain" in printed.out
    assert "warning:" in printed.err


def test_segments_only_profiles_use_segments():
    walls = TopographicProfile.from_rows([(0.0, 10.0), (10.0, 0.0), (20.0, 0.0)]).walls(GROUND)
    assert all(isinstance(w, Segment) and w.side == "left" for w in walls)
    assert walls[0].end_caps == (True, False) and walls[1].end_caps == (False, True)
