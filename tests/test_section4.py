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


@pytest.mark.parametrize(("left", "right"), [(30.0, 30.0), (25.0, 35.0), (20.0, 40.0)])
def test_repose_angle_of_a_synthetic_pile(left, right):
    centres, radii = _lattice_pile(left, right)
    fit = repose_angle(centres, radii, base=0.0, bin_width=2e-3)
    # a staircase of 2 mm steps on a 50 mm pile: the fitted slope is within about 1.5 deg
    assert fit["left"]["angle_deg"] == pytest.approx(left, abs=1.5)
    assert fit["right"]["angle_deg"] == pytest.approx(right, abs=1.5)
    assert fit["angle_deg"] == pytest.approx(0.5 * (left + right), abs=1.5)
    assert fit["height_m"] == pytest.approx(0.05, abs=3e-3)


def test_repose_angle_ignores_a_particle_bounced_off_the_toe():
    centres, radii = _lattice_pile(30.0, 30.0)
    centres = np.vstack([centres, [0.19, 0.001]])  # a lone grain far beyond the right toe
    radii = np.append(radii, 0.001)
    assert repose_angle(centres, radii, base=0.0, bin_width=2e-3)["right"]["angle_deg"] == pytest.approx(30.0, abs=1.5)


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


def test_quick_repose_runs_through_the_cli(tmp_path, capsys):
    out = tmp_path / "repose"
    assert main(["repose", "--material", "glass", "--quick", "--seeds", "1", "--out", str(out)]) == 0
    study = json.loads((out / "repose.json").read_text())
    assert 5.0 < study["mean_deg"] < 45.0 and study["runs"][0]["at_rest"]
    assert (out / "repose.png").exists()
    assert "repose angle" in capsys.readouterr().out


def test_calibration_bisects_phi_m_towards_the_target(monkeypatch):
    import pydem_edu.runs.repose as repose

    calls = []

    def fake_study(scenario, seeds, log=None):  # a monotonic angle(phi_m) with a known inverse
        calls.append(scenario.friction_deg)
        angle = 10.0 + 0.8 * scenario.friction_deg
        return {"mean_deg": angle, "std_deg": 0.0}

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
        return {"mean_deg": min(10.0 + scenario.friction_deg, 28.0), "std_deg": 0.2}

    monkeypatch.setattr(repose, "repose_study", saturating)
    result = repose.calibrate_friction(ReposeScenario(material="vestolen"), target_deg=33.5)
    assert calls == [5.0, 45.0] and not result["reachable"] and not result["converged"]
    assert result["phi_m"] == 45.0 and "both below the target 33.5" in result["message"]
    calls.clear()
    result = repose.calibrate_friction(ReposeScenario(material="vestolen"), target_deg=12.0)
    assert calls == [5.0, 45.0] and not result["reachable"] and "both above" in result["message"]
    monkeypatch.setattr(repose, "repose_study", lambda scenario, seeds, log=None: {"mean_deg": 50.0 - scenario.friction_deg,
                                                                                  "std_deg": 0.1})
    result = repose.calibrate_friction(ReposeScenario(material="vestolen"), target_deg=30.0)
    assert not result["reachable"] and "falls" in result["message"] and len(result["history"]) == 2


def test_the_calibration_command_writes_its_result_and_figure(monkeypatch, tmp_path, capsys):
    import pydem_edu.runs.repose as repose

    monkeypatch.setattr(repose, "repose_study",
                        lambda scenario, seeds, log=None: {"mean_deg": 5.0 + scenario.friction_deg, "std_deg": 0.3})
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
    """The damping during the pour is Cundall's chi = pour_damping (none by default); the base discs
    scale with base_disc_factor while the skin and the fit's bins keep the material's disc size."""
    import pydem_edu.runs.repose as repose
    from pydem_edu.damping import CundallLocalDamping, NoDamping

    seen = []

    class ReleasedError(Exception):
        pass

    def record(sim, indices):  # the outlet opens: the pour's damping is in place; stop there
        seen.append(sim.damping)
        raise ReleasedError

    monkeypatch.setattr(repose.Simulation, "remove_walls", record)
    for chi in (0.0, 0.3):
        with pytest.raises(ReleasedError):
            repose.run_repose(ReposeScenario(material="glass", count=60, pour_damping=chi, max_settle_time=0.02))
    assert isinstance(seen[0], NoDamping) and isinstance(seen[1], CundallLocalDamping) and seen[1].chi == 0.3
    fine = ReposeScenario(material="glass", base_disc_factor=0.5)
    assert fine.base_radius == pytest.approx(0.5 * ReposeScenario(material="glass").base_radius)
    assert fine.disc_radius == ReposeScenario(material="glass").disc_radius
    assert len(fine.base()) > 1.9 * len(ReposeScenario(material="glass").base())
