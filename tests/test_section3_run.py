"""A tiny section 3 avalanche end to end through the CLI: every output is written and readable."""

from __future__ import annotations

import csv
import json
import math

import meshio
import numpy as np
import pytest

from tests.helpers import TINY_AVALANCHE as TINY


@pytest.fixture(scope="module")
def tiny_run(tiny_avalanche_run):
    return tiny_avalanche_run


def test_every_output_is_written(tiny_run) -> None:
    for name in ("metrics.json", "timeseries.csv", "profile.csv", "final_state.npz", "avalanche.png",
                 "timeseries.png", "vtk/frames.vtu.series"):
        assert (tiny_run / name).exists(), name
    assert (tiny_run / "animation.gif").exists() or (tiny_run / "animation.mp4").exists()
    assert not any(p.name.endswith(".tmp") for p in tiny_run.rglob("*"))


def test_metrics_are_complete_and_consistent(tiny_run) -> None:
    metrics = json.loads((tiny_run / "metrics.json").read_text())
    ours = metrics["ours"]
    for key in ("L", "F", "G", "sigma", "Lf", "Tf", "t_s", "N_d", "N_c"):
        assert ours[key] is not None and math.isfinite(ours[key]), key
    # at t_s = 1 s the front has not reached the window at H/3 yet: no particle there, no mean
    assert ours["N_d"] == 0 and ours["V_m"] is None and ours["zeta"] is None
    assert metrics["scenario"]["particle_type"] == "B" and metrics["scenario"]["particle_scale"] == 5.0
    assert metrics["paper"]["L"] == 1122.9  # same parameters as model 2 (coarser particles): compared with it
    assert metrics["stop_reason"].startswith("max_duration")  # 2 s is far too short to come to rest
    assert ours["F"] == pytest.approx(math.degrees(math.atan2(364.6, ours["L"])))
    assert abs(metrics["balance_residual_over_dissipated"]) < 0.05
    with (tiny_run / "timeseries.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    times = [float(r["time_s"]) for r in rows]
    assert times[0] == 0.0 and times[-1] == pytest.approx(2.0, abs=0.11)
    assert all(float(r["X_front_m"]) >= float(r["X_rear_m"]) for r in rows)
    # two seconds after release the mass has started down the slope
    assert float(rows[-1]["centre_x_m"]) > float(rows[0]["centre_x_m"])


def test_vtk_series_opens_with_meshio(tiny_run) -> None:
    index = json.loads((tiny_run / "vtk" / "frames.vtu.series").read_text())
    times = [f["time"] for f in index["files"]]
    assert times[:4] == pytest.approx([0.0, 0.5, 1.0, 1.5], abs=0.05)  # every frame_interval
    metrics = json.loads((tiny_run / "metrics.json").read_text())
    assert times[-1] == pytest.approx(metrics["simulated_time_after_release_s"])  # and the final state
    mesh = meshio.read(tiny_run / "vtk" / index["files"][-1]["name"])
    state = np.load(tiny_run / "final_state.npz")
    np.testing.assert_allclose(mesh.point_data["radius"], state["radii"])
    np.testing.assert_allclose(mesh.points[:, :2], state["centres"], atol=1e-3)


def test_ctrl_c_saves_a_checkpoint_and_resume_finishes_the_run(tmp_path, monkeypatch) -> None:
    import pydem_edu.runs.avalanche as runner
    from pydem_edu.scenarios.avalanche import AvalancheScenario

    scenario_file = tmp_path / "tiny.toml"
    scenario_file.write_text(TINY)
    scenario = AvalancheScenario.from_toml(scenario_file)
    original = runner._sample
    calls = {"n": 0}

    def interrupted(prepared, record):
        calls["n"] += 1
        if calls["n"] == 6:  # five samples after release: Ctrl-C
            raise KeyboardInterrupt
        return original(prepared, record)

    monkeypatch.setattr(runner, "_sample", interrupted)
    with pytest.raises(KeyboardInterrupt):
        runner.run_avalanche(scenario, tmp_path, progress=False, vtk=False, animation=False)
    assert (tmp_path / "checkpoint.pkl").exists() and not (tmp_path / "metrics.json").exists()
    metrics = runner.run_avalanche(scenario, tmp_path, progress=False, vtk=False, animation=False, resume=True)
    assert metrics["simulated_time_after_release_s"] == pytest.approx(2.0, abs=0.11)
    assert not (tmp_path / "checkpoint.pkl").exists()
    with (tmp_path / "timeseries.csv").open() as handle:
        times = [float(r["time_s"]) for r in csv.DictReader(handle)]
    assert np.all(np.diff(times) > 0)  # one continuous record across the interruption


def test_a_finished_run_reads_back_as_written(tiny_run) -> None:
    from pydem_edu.io.runs import load_avalanche_run

    run = load_avalanche_run(tiny_run)
    with (tiny_run / "timeseries.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(run.series["time_s"]) == len(rows)
    np.testing.assert_array_equal(run.series["X_front_m"], [float(r["X_front_m"]) for r in rows])
    state = np.load(tiny_run / "final_state.npz")
    np.testing.assert_array_equal(run.final["centres"], state["centres"])
    assert run.metrics == json.loads((tiny_run / "metrics.json").read_text())
    assert set(run.profile) == {"height_above_bed_m", "mean_downslope_velocity_mps", "particles"}


def test_an_unfinished_run_directory_is_named_with_what_is_missing(tiny_run, tmp_path) -> None:
    from pydem_edu.io.runs import load_avalanche_run

    (tmp_path / "metrics.json").write_text((tiny_run / "metrics.json").read_text())
    with pytest.raises(FileNotFoundError, match=r"timeseries\.csv, profile\.csv, final_state\.npz missing"):
        load_avalanche_run(tmp_path)


def test_a_ragged_csv_is_refused_with_its_line(tmp_path) -> None:
    from pydem_edu.io.runs import read_csv

    (tmp_path / "bad.csv").write_text("a,b\n1,2\n3\n")
    with pytest.raises(ValueError, match="line 3: 1 cells, the header has 2"):
        read_csv(tmp_path / "bad.csv")
    (tmp_path / "holes.csv").write_text("a,b\n1,\n")
    assert np.isnan(read_csv(tmp_path / "holes.csv")["b"][0])


def test_runs_compare_in_one_figure(tiny_run) -> None:
    import matplotlib.pyplot as plt

    from pydem_edu.io.runs import load_avalanche_run
    from pydem_edu.plot.section3 import compare_runs_figure

    run = load_avalanche_run(tiny_run)
    figure = compare_runs_figure({"tiny": run, "again": run}, title="two")
    deposit = figure.axes[0]
    assert len(deposit.get_lines()) == 2 * 3  # per run: the thickness and the X_rear, X_front markers
    assert deposit.get_xlim()[0] <= run.metrics["ours"]["X_rear"] and deposit.get_xlim()[1] >= run.metrics["ours"]["X_front"]
    plt.close(figure)
