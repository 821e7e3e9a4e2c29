"""Section 4: the repose-angle measurement, the chute geometry, the presets, and quick runs through the CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pydem_edu.cli import main
from pydem_edu.measure.repose import repose_angle, surface_profile
from pydem_edu.runs.chute import deposit_shape, first_time_at_or_after
from pydem_edu.runs.section4 import _markdown, _rows, orderings
from pydem_edu.scenarios.chute import EXPERIMENTS, LAB_MATERIALS, ChuteScenario
from pydem_edu.scenarios.repose import ReposeScenario
from pydem_edu.walls import Arc, Segment
from tests.vtk_checks import FLOAT32_ROUNDING, FLOAT64_ROUNDING, assert_frame_is_well_formed, read_vtk_series


def _lattice_pile(left_deg: float, right_deg: float, radius: float = 0.001, height: float = 0.05):
    """Discs on a square lattice filling a triangle with the given base angles, apex at x = 0."""
    xs = np.arange(-0.2, 0.2, 2.0 * radius)
    ys = np.arange(radius, height, 2.0 * radius)
    x, y = np.meshgrid(xs, ys)
    x, y = x.ravel(), y.ravel()
    top = y + radius
    inside = np.where(x < 0.0, top <= height + x * math.tan(math.radians(left_deg)),
                      top <= height - x * math.tan(math.radians(right_deg)))
    return np.column_stack([x[inside], y[inside]]), np.full(int(inside.sum()), radius)


def _staircase_angle_error_bound(step: float, flank: dict, angle_deg: float) -> float:
    """The largest error [deg] of a flank angle fitted to a lattice staircase of ``step`` [m].

    On a lattice pile each surface point lies below the true flank by e in [0, step) (the highest
    lattice top under the line), at ``flank["points"]`` equally spaced x over ``flank["x_range"]``.
    The least-squares slope is the true slope s plus sum((x - mean x) e) / sum((x - mean x)^2);
    as sum(x - mean x) = 0, e may be replaced by e - step/2, which lies within step/2, so

        |error of s| <= (step / 2) sum|x - mean x| / sum((x - mean x)^2)   (about 1.5 step / L
        over a fitted length L),

    and atan, whose derivative 1 / (1 + t^2) is largest nearest t = 0, moves the angle by at most
    |error of s| / (1 + (|s| - |error of s|)^2).  A worst case over every pattern of drops: the real
    staircase's error is smaller (on these piles: a tenth of the bound or less).
    """
    x = np.linspace(*flank["x_range"], flank["points"])
    spread = x - x.mean()
    slope_error = 0.5 * step * np.sum(np.abs(spread)) / np.sum(spread**2)
    slope = math.tan(math.radians(angle_deg))
    return math.degrees(slope_error / (1.0 + max(abs(slope) - slope_error, 0.0) ** 2))


def _assert_flank_is_the_staircase(flank: dict, angle_deg: float, step: float) -> float:
    """The fitted flank angle equals ``angle_deg`` within the staircase bound; returns the bound [deg]."""
    # one surface point per lattice column, none missing: the bound's equally spaced x
    assert (flank["x_range"][1] - flank["x_range"][0]) / (flank["points"] - 1) == pytest.approx(step, rel=1e-9)
    bound = _staircase_angle_error_bound(step, flank, angle_deg)
    assert abs(flank["angle_deg"] - angle_deg) <= bound, (flank["angle_deg"], angle_deg, bound)
    return bound


@pytest.mark.parametrize("radius", [1e-3, 0.25e-3])  # a heap 25 and 100 discs high
@pytest.mark.parametrize(("left", "right"), [(30.0, 30.0), (25.0, 35.0), (20.0, 40.0)])
def test_repose_angle_of_a_synthetic_pile(left, right, radius):
    """A lattice pile of known flank angles, 50 mm high, in columns of one disc diameter d = 2r:
    each flank within the staircase bound (about 1.5 d / L rad over the fitted length L: 1.6-2.6 deg
    for 2 mm discs, 0.4-0.6 deg for 0.5 mm ones), the heap's angle their mean within the mean of
    the bounds, its height within one step below the apex."""
    step = 2.0 * radius
    centres, radii = _lattice_pile(left, right, radius=radius)
    fit = repose_angle(centres, radii, base=0.0, bin_width=step)
    left_bound = _assert_flank_is_the_staircase(fit["left"], left, step)
    right_bound = _assert_flank_is_the_staircase(fit["right"], right, step)
    assert abs(fit["angle_deg"] - 0.5 * (left + right)) <= 0.5 * (left_bound + right_bound)
    # the apex column holds discs up to the highest lattice top at or under 50 mm: 50 mm, or one
    # step lower when the column at x = 0 sits a rounding error to the right of the apex
    assert 0.05 - step - 1e-12 <= fit["height_m"] <= 0.05 + 1e-12


def test_repose_angle_ignores_a_particle_bounced_off_the_toe():
    centres, radii = _lattice_pile(30.0, 30.0)
    centres = np.vstack([centres, [0.19, 0.001]])  # a lone grain far beyond the right toe
    radii = np.append(radii, 0.001)
    fit = repose_angle(centres, radii, base=0.0, bin_width=2e-3)
    _assert_flank_is_the_staircase(fit["right"], 30.0, 2e-3)  # the same points as without the grain


def test_repose_measurement_bad_input():
    centres, radii = _lattice_pile(30.0, 30.0)
    with pytest.raises(ValueError, match="bin_width"):
        surface_profile(centres, radii, bin_width=0.0)
    with pytest.raises(ValueError, match="fit_range"):
        repose_angle(centres, radii, base=0.0, bin_width=2e-3, fit_range=(0.9, 0.1))
    with pytest.raises(ValueError, match="not above the base"):
        repose_angle(centres, radii, base=1.0, bin_width=2e-3)


@pytest.mark.parametrize("name", list(EXPERIMENTS))
def test_chute_profile_is_continuous_and_tangent(name):
    scenario = ChuteScenario.from_preset(name)
    incline, arc, flat, stop = scenario.profile()
    assert isinstance(incline, Segment) and isinstance(arc, Arc) and isinstance(flat, Segment)
    a0, a1 = np.radians(arc.start_deg), np.radians(arc.start_deg + arc.span_deg)
    arc_start = arc.center + arc.radius * np.array([np.cos(a0), np.sin(a0)])
    arc_end = arc.center + arc.radius * np.array([np.cos(a1), np.sin(a1)])
    np.testing.assert_allclose(incline.end, arc_start, atol=1e-12)  # continuity
    np.testing.assert_allclose(arc_end, flat.start, atol=1e-12)
    np.testing.assert_allclose(flat.start, (0.0, 0.0), atol=1e-12)  # x = 0: the foot of the curved part
    direction = (incline.end - incline.start) / np.linalg.norm(incline.end - incline.start)
    radial = (arc_start - arc.center) / arc.radius
    assert abs(direction @ radial) < 1e-12  # tangency: the incline is perpendicular to the radius there
    assert math.degrees(math.atan2(-direction[1], direction[0])) == pytest.approx(scenario.slope_deg)
    assert arc.radius == scenario.arc_radius and flat.end[0] == pytest.approx(scenario.flat_length)
    assert stop.start[0] == pytest.approx(scenario.flat_length)


@pytest.mark.parametrize("name", list(EXPERIMENTS))
def test_mass_triangle_sits_on_the_incline_behind_a_perpendicular_gate(name):
    scenario = ChuteScenario.from_preset(name)
    corner, foot, top = scenario.mass_triangle()
    incline = scenario.profile()[0]
    down = (incline.end - incline.start) / np.linalg.norm(incline.end - incline.start)
    for point in (corner, foot):  # both on the incline's line
        offset = point - incline.start
        assert abs(offset[0] * down[1] - offset[1] * down[0]) < 1e-12
    assert (top - foot) @ down == pytest.approx(0.0, abs=1e-12)  # the gate is perpendicular to the bed
    assert top[1] == pytest.approx(corner[1], abs=1e-12)  # the top is level
    np.testing.assert_allclose(np.linalg.norm(incline.end - foot), scenario.gate_distance)
    (ux, uy), (vx, vy) = foot - corner, top - corner
    area = 0.5 * abs(ux * vy - uy * vx)
    expected = scenario.count * scenario.shape.area * (1 + scenario.dispersity**2 / 3) / (1 - scenario.porosity)
    assert area == pytest.approx(expected, rel=1e-12)


def test_presets_carry_tables_3_to_5():
    s87, s97, s117 = (ChuteScenario.from_preset(n) for n in ("exp87", "exp97", "exp117"))
    assert (s87.material, s87.particle_count, s87.slope_deg, s87.delta, s87.phi_m) == ("vestolen", 1839, 50.0, 19.0, 28.5)
    assert (s97.material, s97.particle_count, s97.slope_deg, s97.delta, s97.phi_m) == ("vestolen", 2740, 50.0, 28.5, 28.5)
    assert (s117.material, s117.particle_count, s117.slope_deg, s117.delta, s117.phi_m) == ("glass", 4042, 60.0, 26.0, 26.0)
    assert s87.CRs == pytest.approx(0.61**2) and s97.CRs == pytest.approx(0.54**2) and s117.CRs == pytest.approx(0.48**2)
    clump = LAB_MATERIALS["vestolen"].shape
    (x0, _, r0), (x1, _, r1) = clump.discs
    assert (x1 - x0) / r0 == pytest.approx(1.2) and r0 == r1  # d/R = 1.2
    assert ChuteScenario.from_preset("exp87", quick=True).count == round(1839 / 4)


def test_chute_and_repose_bad_input():
    with pytest.raises(ValueError, match=r"material = 'vestolin'.*did you mean 'vestolen'"):
        ChuteScenario(material="vestolin")
    with pytest.raises(KeyError, match=r"exp88.*Did you mean"):
        ChuteScenario.from_preset("exp88")
    with pytest.raises(ValueError, match=r"arc_radius = -0.1"):
        ChuteScenario(arc_radius=-0.1)
    with pytest.raises(ValueError, match=r"CRs = 1.5 is outside the allowed range \(0, 1\]"):
        ChuteScenario.from_preset("exp97", CRs=1.5)
    with pytest.raises(KeyError, match="unknown chute scenario key"):
        ChuteScenario.from_preset("exp97", slope=40.0)
    with pytest.raises(ValueError, match="count = 5"):
        ReposeScenario(count=5)
    with pytest.raises(ValueError, match="pour_damping"):
        ReposeScenario(pour_damping=1.0)
    with pytest.raises(ValueError, match="base_disc_factor"):
        ReposeScenario(base_disc_factor=0.0)
    with pytest.raises(ValueError, match="phi_m = 95"):
        ReposeScenario(phi_m=95.0)


def test_rest_time_and_deposit_shape_helpers():
    times = np.arange(10) * 0.1
    assert first_time_at_or_after(times, [0, 0, 1, 0, 1, 1, 1, 1, 1, 1]) == pytest.approx(0.4)
    assert first_time_at_or_after(times, [1] * 10) == 0.0
    assert first_time_at_or_after(times, [1] * 9 + [0]) is None
    x = np.concatenate([np.linspace(0.0, 1.0, 100), np.full(100, 0.95)])  # mass piled at the front
    shape = deposit_shape(x, np.ones_like(x), 0.1)
    assert shape["asymmetry"] < -0.5 and shape["peak_x_m"] == pytest.approx(0.95, abs=0.06)


def _fake_results():
    def chute(runout, length, skew, airborne, paper):
        ours = {"runout_m": runout, "deposit_length_m": length, "t_flat_s": 0.5, "t_rest_s": 1.4,
                "asymmetry": skew, "flowing_airborne_fraction": airborne}
        return {"metrics": {"ours": ours, "paper": paper, "bodies": 100, "dt_s": 1e-5,
                            "simulated_time_after_release_s": 1.5, "at_rest": True}, "wall_s": 10.0}

    def repose(material, angles):
        return {"study": {"phi_m": 28.5, "angles_deg": angles, "mean_deg": float(np.mean(angles)),
                          "std_deg": float(np.std(angles)), "runs": [{"scenario": {"count": 200}, "dt_s": 1e-5,
                                                                      "at_rest": True}]}, "wall_s": 5.0}

    return {"exp87": chute(1.2, 0.8, -0.4, 0.2, {"t_flat_s": 0.6, "t_rest_s": 1.44}),
            "exp97": chute(0.9, 0.5, -0.8, 0.3, {}), "exp117": chute(1.5, 1.0, 0.1, 0.1, {}),
            "repose_vestolen": repose("vestolen", [30.0, 31.0]), "repose_glass": repose("glass", [25.0, 26.0])}


def test_section4_table_rows_and_orderings():
    results = _fake_results()
    rows = _rows(results)
    cases = [(r["case"], r["quantity"]) for r in rows]
    assert cases[:2] == [("repose_vestolen", "angle_deg"), ("repose_glass", "angle_deg")]
    assert ("exp87", "t_rest_s") in cases and ("exp117", "runout_m") in cases and len(rows) == 2 + 3 * 4
    exp87 = {r["quantity"]: r for r in rows if r["case"] == "exp87"}
    assert exp87["t_flat_s"]["paper"] == 0.6 and exp87["runout_m"]["paper"] is None
    assert all(holds for _, holds, _ in orderings(results))
    results["exp97"]["metrics"]["ours"]["runout_m"] = 2.0
    verdicts = dict((s, h) for s, h, _ in orderings(results))
    assert not verdicts["117 runs out furthest"] and not verdicts["97 runs out shorter than 87"]
    text = _markdown(results, rows, quick=True, workers=1, total=60.0, seeds=(0, 1))
    assert "| exp87 | t_rest_s | 1.44 | 1.4 |" in text and "quick" in text


@pytest.mark.parametrize("name", list(EXPERIMENTS))
def test_quick_chute_runs_through_the_cli(tmp_path, name, capsys):
    out = tmp_path / name
    assert main(["run", name, "--quick", "--out", str(out), "--no-animation"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["at_rest"], metrics["stop_reason"]
    ours = metrics["ours"]
    assert 0.0 < ours["runout_m"] < metrics["scenario"]["flat_length"]
    assert ours["t_flat_s"] is not None and 0.1 < ours["t_flat_s"] < ours["t_rest_s"]
    for file in ("timeseries.csv", "final_state.npz", "chute.png", "edges.png", "vtk/frames.vtu.series"):
        assert (out / file).exists(), file
    assert "runout_m" in capsys.readouterr().out


def test_chute_vtk_holds_the_final_state_and_the_simulations_disc_velocities(tmp_path, monkeypatch):
    """A chute run's VTK read back: every frame well formed (tests/vtk_checks.py), and the last one
    is the run's end: the centres, radii and particle indices of final_state.npz, and the disc
    velocities v + omega x (disc - body centre) recomputed here from the simulation's own body state.

    The smallest chute that still flows: exp87 with particles 4 times the size (115 clumps instead of
    1839) and 0.3 s after release (about a second of wall time): mid-flow, so the velocities and spins
    are not zero.  The run's Simulation is caught as it is handed to the output writer.
    """
    import pydem_edu.runs.chute as chute

    caught = {}
    write_outputs = chute._write_outputs

    def keep_simulation(sim, *args, **kwargs):
        caught["sim"] = sim
        write_outputs(sim, *args, **kwargs)

    monkeypatch.setattr(chute, "_write_outputs", keep_simulation)
    scenario = ChuteScenario.from_preset("exp87", particle_scale=4.0, max_duration=0.3, frame_interval=0.1)
    chute.run_chute(scenario, tmp_path, progress=False, animation=False, figures=False)
    sim = caught["sim"]
    times, frames = read_vtk_series(tmp_path / "vtk")
    state = np.load(tmp_path / "final_state.npz")
    assert len(times) >= 3 and times[0] == 0.0
    assert times[-1] == float(state["time_after_release"])  # the last frame is the end, the same float through JSON
    for mesh in frames:
        assert_frame_is_well_formed(mesh, state["radii"], state["particle"])
    last = frames[-1]
    # centres: the frames keep float32, the final state float64: one float32 rounding (2^-24 relative)
    np.testing.assert_allclose(last.points[:, :2], state["centres"], rtol=FLOAT32_ROUNDING, atol=0.0)
    np.testing.assert_array_equal(state["centres"], sim.disc_positions)
    # the particle field: scenario.count vestolen clumps, each of the shape's two discs
    assert np.array_equal(np.bincount(state["particle"]), np.full(scenario.count, len(scenario.shape.discs)))

    body = sim.discs.body
    translation = sim.bodies.velocity[body]
    arm = sim.disc_positions - sim.bodies.position[body]
    rotation = sim.bodies.angular_velocity[body][:, None] * np.column_stack([-arm[:, 1], arm[:, 0]])
    expected = translation + rotation
    # the run's _frame evaluates this formula in float64 and keeps it in float32: within 2^-24 of
    # its size; plus a few float64 roundings of the terms' size, should it order the operations
    # otherwise than here (identical order: identical numbers)
    float64_sum = 4.0 * FLOAT64_ROUNDING * (np.abs(translation) + np.abs(rotation))
    bound = FLOAT32_ROUNDING * (np.abs(expected) + float64_sum) + float64_sum
    written = last.point_data["velocity"][:, :2]
    assert np.all(np.abs(written - expected) <= bound), np.max(np.abs(written - expected) / bound)
    assert np.any(np.abs(rotation) > 10.0 * bound)  # the spin matters: body velocities alone would fail
    assert np.median(last.point_data["speed"]) > 0.0
    np.testing.assert_array_equal(state["velocities"], written)  # the final state keeps the last frame's


#: The quick glass hopper heap (200 discs, pour_procedure "hopper", no pour damping, base discs of
#: the particles' radius) over 20 packings, seeds 0-19, measured on this code (Leapfrog's start-up
#: half kick included): 9.22, 9.69, 7.98, 9.90, 10.04, 11.70, 10.19, 10.01, 8.90, 8.80, 9.14, 10.14,
#: 9.91, 11.00, 8.72, 9.80, 11.10, 9.81, 9.42, 9.41 deg; mean 9.74 deg, standard deviation 0.87 deg.
#: All far below phi_m = 26 deg: round discs fail by rolling, which friction does not resist
#: (docs/section4.md).
QUICK_GLASS_HEAPS = {"mean_deg": 9.74, "std_deg": 0.87, "packings": 20}
#: The quick glass heap at the scenario's defaults (400 discs, the wedge behind a gate, chi = 0.33)
#: over 20 packings, seeds 0-19, measured on this code: 33.89, 30.75, 25.83, 32.32, 28.60, 31.10,
#: 32.67, 26.35, 36.09, 35.47, 25.88, 27.52, 29.73, 31.99, 29.46, 33.43, 27.28, 27.77, 29.50,
#: 27.92 deg; mean 30.18 deg, standard deviation 3.12 deg (a wedge spreads more than the hopper
#: heap, in part because its angle is one flank's where the heap's is the mean of two).
QUICK_GLASS_WEDGES = {"mean_deg": 30.18, "std_deg": 3.12, "packings": 20}
#: Student's t for a two-sided 99.9 % interval with 19 degrees of freedom (scipy.stats.t.ppf(0.9995, 19))
T_999_19_DOF = 3.883


def quick_heap_interval(measured: dict, heaps: int = 1) -> tuple[float, float]:
    """The 99.9 % prediction interval [deg] of the mean of ``heaps`` more quick heaps of other
    packings: mean +- t sd sqrt(1 / heaps + 1 / n), from the ``measured`` spread over n packings.

    A change to the integration (the time step, the start-up) or to the packing makes a seed's heap
    a new draw from the spread over packings (the flow is chaotic), so this is where the heaps of
    the test may land without anything being wrong.  Should a legitimate change move them out,
    measure the spread again (20 seeds, ``repose_study``) and update the measured dict.
    """
    n = measured["packings"]
    half_width = T_999_19_DOF * measured["std_deg"] * math.sqrt(1.0 / heaps + 1.0 / n)
    return measured["mean_deg"] - half_width, measured["mean_deg"] + half_width


def test_a_quick_hopper_heap_runs_through_the_cli(tmp_path, capsys):
    """One quick glass heap poured from the hopper (the first calibration attempts' procedure) through
    the CLI: at rest, both flanks fitted, and its angle within the spread of the heaps of other
    packings (6.3-13.2 deg).  The heaps of a changed procedure lie outside it (seed 0, measured with
    this code): 29.4 deg with pour damping 0.3, 5.0 and 15.9 deg on base discs of 0.3 and 2 particle
    radii."""
    out = tmp_path / "repose"
    assert main(["repose", "--material", "glass", "--count", "200", "--seeds", "1", "--pour-procedure", "hopper",
                 "--pour-damping", "0", "--out", str(out)]) == 0
    study = json.loads((out / "repose.json").read_text())
    (run,) = study["runs"]
    assert run["scenario"]["pour_procedure"] == "hopper" and run["scenario"]["pour_damping"] == 0.0
    assert run["scenario"]["count"] == 200
    assert run["at_rest"] and run["left_deg"] is not None and run["right_deg"] is not None
    low, high = quick_heap_interval(QUICK_GLASS_HEAPS)
    assert low <= study["mean_deg"] <= high, (study["mean_deg"], low, high)
    assert (out / "repose.png").exists()
    assert "repose angle" in capsys.readouterr().out


def test_the_default_quick_heap_is_the_calibrated_wedge(tmp_path, capsys):
    """The CLI's heap without options is the scenario's calibrated one: the wedge behind a gate with
    chi = 0.33, measured on its free flank only (the angle is the right flank's).  The mean of three
    quick glass wedges lies within the spread of the means of three others (22.7-37.7 deg).  A heap
    without pour damping lies below it (seeds 0-2, measured with this code: 15.9 deg); chi = 0.7
    (36.1) and base discs of 0.3 radii (23.1) do not leave it: the wedges' spread hides them."""
    out = tmp_path / "wedge"
    assert main(["repose", "--material", "glass", "--quick", "--seeds", "3", "--out", str(out)]) == 0
    study = json.loads((out / "repose.json").read_text())
    for run in study["runs"]:
        assert run["scenario"]["pour_procedure"] == "wedge" and run["scenario"]["pour_damping"] == 0.33
        assert run["at_rest"] and run["right_deg"] is not None and run["angle_deg"] == run["right_deg"]
        assert run["left_in_hopper"] == 0
    low, high = quick_heap_interval(QUICK_GLASS_WEDGES, heaps=3)
    assert low <= study["mean_deg"] <= high, (study["mean_deg"], low, high)
    assert (out / "repose.png").exists()
    assert "repose angle" in capsys.readouterr().out


def test_calibration_bisects_phi_m_towards_the_target(monkeypatch):
    import pydem_edu.runs.repose as repose

    calls = []

    def fake_study(scenario, seeds, log=None):  # a monotonic angle(phi_m) with a known inverse
        calls.append(scenario.friction_deg)
        angle = 10.0 + 0.8 * scenario.friction_deg
        return {"mean_deg": angle, "std_deg": 0.0}, []

    monkeypatch.setattr(repose, "repose_study", fake_study)
    result = repose.calibrate_friction(ReposeScenario(material="glass"), target_deg=31.2, tolerance_deg=0.1)
    assert result["phi_m"] == pytest.approx(26.5, abs=0.13) and abs(result["angle_deg"] - 31.2) <= 0.1
    assert calls[:4] == [5.0, 45.0, 25.0, 35.0] and len(result["history"]) == len(calls)  # the bracket, then bisection
    assert result["converged"] and result["reachable"]
    import matplotlib.pyplot as plt

    from pydem_edu.plot.section4 import calibration_figure

    figure = calibration_figure(result, {"phi_m": 26.0, "angle_deg": 28.0})
    (points,) = [c for c in figure.axes[0].containers]  # the error bars: one point per evaluation
    np.testing.assert_allclose(points.lines[0].get_xdata(), calls)
    assert f"{result['phi_m']:.2f}" in " ".join(t.get_text() for t in figure.axes[0].get_legend().get_texts())
    plt.close(figure)
    with pytest.raises(ValueError, match="low"):
        repose.calibrate_friction(ReposeScenario(), 30.0, low=50.0, high=40.0)
    with pytest.raises(ValueError, match="target_deg = 95"):
        repose.calibrate_friction(ReposeScenario(), 95.0)


def test_a_target_outside_the_bracket_is_reported_not_bisected_towards(monkeypatch):
    """Heaps whose angle levels off below the target (as ours do for vestolen): stop after the bracket."""
    import pydem_edu.runs.repose as repose

    calls = []

    def saturating(scenario, seeds, log=None):
        calls.append(scenario.friction_deg)
        return {"mean_deg": min(10.0 + scenario.friction_deg, 28.0), "std_deg": 0.2}, []

    monkeypatch.setattr(repose, "repose_study", saturating)
    result = repose.calibrate_friction(ReposeScenario(material="vestolen"), target_deg=33.5)
    assert calls == [5.0, 45.0] and not result["reachable"] and not result["converged"]
    assert result["phi_m"] == 45.0 and "both below the target 33.5" in result["message"]
    calls.clear()
    result = repose.calibrate_friction(ReposeScenario(material="vestolen"), target_deg=12.0)
    assert calls == [5.0, 45.0] and not result["reachable"] and "both above" in result["message"]
    monkeypatch.setattr(repose, "repose_study", lambda scenario, seeds, log=None: ({"mean_deg": 50.0 - scenario.friction_deg,
                                                                                   "std_deg": 0.1}, []))
    result = repose.calibrate_friction(ReposeScenario(material="vestolen"), target_deg=30.0)
    assert not result["reachable"] and "falls" in result["message"] and len(result["history"]) == 2


def test_the_calibration_command_writes_its_result_and_figure(monkeypatch, tmp_path, capsys):
    import pydem_edu.runs.repose as repose

    monkeypatch.setattr(repose, "repose_study",
                        lambda scenario, seeds, log=None: ({"mean_deg": 5.0 + scenario.friction_deg, "std_deg": 0.3}, []))
    assert main(["repose", "--material", "vestolen", "--calibrate", "60", "--out", str(tmp_path / "no")]) == 1
    assert "not reachable" in capsys.readouterr().out
    assert not json.loads((tmp_path / "no" / "calibration.json").read_text())["reachable"]
    out = tmp_path / "calibration"
    assert main(["repose", "--material", "vestolen", "--calibrate", "33.5", "--out", str(out)]) == 0
    result = json.loads((out / "calibration.json").read_text())
    assert abs(result["angle_deg"] - 33.5) <= 0.5 and result["phi_m"] == pytest.approx(28.5, abs=0.5)
    assert (out / "calibration.png").stat().st_size > 0
    assert "phi_m = 28" in capsys.readouterr().out


def test_the_pour_damping_and_the_base_discs_are_parameters_of_the_heap(monkeypatch):
    """The damping during the pour is Cundall's chi = pour_damping (none at chi = 0); the base discs
    scale with base_disc_factor while the skin and the fit's bins keep the material's disc size."""
    import pydem_edu.runs.repose as repose
    from pydem_edu.damping import CundallLocalDamping, NoDamping

    seen = []

    class ReleasedError(Exception):
        pass

    def record(sim, indices):  # the outlet opens: the pour's damping is in place; stop there
        seen.append(sim.damping)
        raise ReleasedError

    from pydem_edu.simulation import Simulation

    monkeypatch.setattr(Simulation, "remove_walls", record)
    for chi in (0.0, 0.3):
        with pytest.raises(ReleasedError):
            repose.run_repose(ReposeScenario(material="glass", count=60, pour_damping=chi, max_settle_time=0.02))
    assert isinstance(seen[0], NoDamping) and isinstance(seen[1], CundallLocalDamping) and seen[1].chi == 0.3
    fine = ReposeScenario(material="glass", base_disc_factor=0.5)
    assert fine.base_radius == pytest.approx(0.5 * ReposeScenario(material="glass").base_radius)
    assert fine.disc_radius == ReposeScenario(material="glass").disc_radius
    assert len(fine.base()) > 1.9 * len(ReposeScenario(material="glass").base())


def test_a_wedge_against_a_wall_is_measured_on_its_free_flank():
    """A lattice pile cut by a wall on the left (a wedge): with flanks=("right",) the angle is the
    free flank's, within its staircase bound; the stub left of the crest does not enter it."""
    centres, radii = _lattice_pile(30.0, 25.0)
    wedge = centres[:, 0] > -0.004  # the wall at x = -4 mm: two columns left of the apex remain
    fit = repose_angle(centres[wedge], radii[wedge], base=0.0, bin_width=2e-3, flanks=("right",))
    _assert_flank_is_the_staircase(fit["right"], 25.0, 2e-3)
    assert fit["angle_deg"] == fit["right"]["angle_deg"]
    both = repose_angle(centres, radii, base=0.0, bin_width=2e-3)
    assert both["angle_deg"] == pytest.approx(0.5 * (both["left"]["angle_deg"] + both["right"]["angle_deg"]))
    with pytest.raises(ValueError, match="flanks"):
        repose_angle(centres, radii, base=0.0, bin_width=2e-3, flanks=("top",))
    with pytest.raises(ValueError, match="flanks"):
        repose_angle(centres, radii, base=0.0, bin_width=2e-3, flanks=())


@pytest.mark.parametrize("material", ["glass", "vestolen"])
def test_the_wedge_procedure_builds_a_gated_box_on_the_base(material):
    """pour_procedure = "wedge": a box of the particles' area, wedge_aspect times as wide as high,
    its gate at x = 0 (the wall removed at release), its back wall the left end wall; the base from
    inside the back wall to base_extent box heights past the gate; no ceiling on the pile."""
    wedge = ReposeScenario(material=material, pour_procedure="wedge", wedge_aspect=3.0)
    box = wedge.wedge_box()
    width, height = box[1, 0] - box[0, 0], box[2, 1] - box[1, 1]
    assert width * height == pytest.approx(wedge.area, rel=1e-12)
    assert width == pytest.approx(3.0 * height, rel=1e-12)
    assert box[1, 0] == 0.0 and box[0, 1] == wedge.base_radius
    np.testing.assert_array_equal(wedge.container(), box)
    (gate,) = wedge.outlet_lid()
    assert isinstance(gate, Segment) and gate.material.friction_deg == 0.0
    np.testing.assert_array_equal(np.array([gate.start, gate.end]), box[1:3])
    assert wedge.hopper_walls() == []
    back, far = wedge.end_walls()
    assert back.start[0] == box[0, 0] and back.material.friction_deg == wedge.friction_deg
    base_x = np.array([b.position[0] for b in wedge.base()])
    r = wedge.base_radius
    assert base_x.min() - r >= box[0, 0] and base_x.min() - r - 2.0 * r < box[0, 0]
    assert base_x.max() >= wedge.base_extent * height and far.start[0] == pytest.approx(base_x.max() + 2.0 * r)
    assert np.allclose(np.diff(base_x), 2.0 * r)
    assert math.isinf(wedge.heap_ceiling)
    hopper = ReposeScenario(material=material, pour_procedure="hopper")
    assert hopper.heap_ceiling == hopper.base_radius + hopper.outlet_height
    np.testing.assert_array_equal(hopper.container(), hopper.hopper())


def test_the_hopper_heap_is_built_as_before_the_wedge_was_added():
    """The hopper procedure's walls and base (its old defaults, 400 particles): end walls one base disc beyond the last disc at
    +- (ceil(base_extent H / r) + 1) 2 r, the base discs at 2 r k for |k| <= ceil(base_extent H / r)."""
    heap = ReposeScenario(material="vestolen", pour_procedure="hopper", count=400, pour_damping=0.0)
    r = heap.base_radius
    n = math.ceil(heap.base_extent * heap.outlet_height / r)
    half = (n + 1) * 2.0 * r
    left, right = heap.end_walls()
    assert (left.start[0], right.start[0]) == (-half, half)
    assert [b.position[0] for b in heap.base()] == [2.0 * r * k for k in range(-n, n + 1)]
    assert len(heap.hopper_walls()) == 2 and heap.outlet_lid()[0].start[1] == heap.base_radius + heap.outlet_height


def test_the_pour_procedure_is_checked():
    with pytest.raises(ValueError, match="pour_procedure = 'rain'; valid: wedge, hopper"):
        ReposeScenario(pour_procedure="rain")
    with pytest.raises(ValueError, match="wedge_aspect"):
        ReposeScenario(pour_procedure="wedge", wedge_aspect=0.1)
