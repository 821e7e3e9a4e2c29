"""A tiny section 3 avalanche end to end through the CLI: every output is written and readable."""

from __future__ import annotations

import csv
import dataclasses
import itertools
import json
import math
import os
import signal
from pathlib import Path

import numpy as np
import pytest

from pydem_edu.runs.driver import load_checkpoint
from pydem_edu.scenarios.avalanche import AvalancheScenario
from pydem_edu.topography import surface_height
from tests.helpers import TINY_AVALANCHE as TINY
from tests.vtk_checks import assert_frame_is_well_formed, assert_frame_matches_state, read_vtk_series


@pytest.fixture(scope="module")
def tiny_run(tiny_avalanche_run):
    return tiny_avalanche_run


def test_every_output_is_written(tiny_run) -> None:
    for name in ("metrics.json", "timeseries.csv", "profile.csv", "final_state.npz", "avalanche.png",
                 "timeseries.png", "vtk/frames.vtu.series", "vtk/walls.vtu", "vtk/contacts_final.vtu"):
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
    # F's drop H: from the corner down to the bed under the front (still on the 45 deg slope at 2 s)
    drop = 364.6 - surface_height(AvalancheScenario(**metrics["scenario"]).bed_walls(), ours["X_front"])
    assert 0.0 < drop < 364.6
    assert ours["F"] == pytest.approx(math.degrees(math.atan2(drop, ours["L"])))
    # the scheme's energy error: measured 3.8e-4 of the dissipated (the dense collapses of
    # test_conservation.py: up to 4.1e-4 at the automatic dt, second order); allowed 2e-3
    assert abs(metrics["balance_residual_over_dissipated"]) < 2e-3
    with (tiny_run / "timeseries.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    times = [float(r["time_s"]) for r in rows]
    assert times[0] == 0.0 and times[-1] == pytest.approx(2.0, abs=0.11)
    assert all(float(r["X_front_m"]) >= float(r["X_rear_m"]) for r in rows)
    # two seconds after release the mass has started down the slope
    assert float(rows[-1]["centre_x_m"]) > float(rows[0]["centre_x_m"])


def test_vtk_series_opens_with_meshio(tiny_run) -> None:
    """Every frame is well formed, and the last one is the run's final state, field by field.

    final_state.npz holds the simulation's float64 disc centres and radii and the float32
    velocities of the last frame (runs/avalanche.py, _write_outputs); the tolerances are derived in
    tests/vtk_checks.py: centres to float32 rounding (a relative 2^-24, about 6e-8: 2e-5 m at the
    few hundred metres of this slope), velocities, radii and particle indices exactly, speed =
    |velocity| to a few float64 roundings.
    """
    times, frames = read_vtk_series(tiny_run / "vtk")
    metrics = json.loads((tiny_run / "metrics.json").read_text())
    # frame k is taken at the sample nearest k frame_interval (runs/avalanche.py); the samples are
    # round(sample_interval / dt) steps apart, so it lies within half a sample period of it
    dt, scenario = metrics["dt_s"], metrics["scenario"]
    sample_period = max(1, round(scenario["sample_interval"] / dt)) * dt
    for k, t in enumerate(times[:-1]):
        assert abs(t - k * scenario["frame_interval"]) <= 0.5 * sample_period + 1e-9, (k, t)
    assert len(times) >= 4 and all(later > earlier for earlier, later in itertools.pairwise(times))
    state = np.load(tiny_run / "final_state.npz")
    assert times[-1] == pytest.approx(metrics["simulated_time_after_release_s"])  # and the final state
    assert times[-1] == float(state["time_after_release"])  # the same float, through JSON
    assert set(state.files) == {"centres", "radii", "velocities", "particle", "time_after_release"}
    for mesh in frames:
        assert_frame_is_well_formed(mesh, state["radii"], state["particle"])
    assert_frame_matches_state(frames[-1], state["centres"], state["radii"], state["velocities"], state["particle"])
    speed = frames[-1].point_data["speed"]
    assert speed.max() > 0.0 and np.ptp(state["centres"][:, 0]) > 0.0  # the mass is moving: not a check on zeros


#: run_avalanche's options for the interrupted runs: only what the comparison reads is written
QUIET_RUN = {"progress": False, "vtk": False, "animation": False, "figures": False}


def _tiny_scenario(folder: Path) -> AvalancheScenario:
    scenario_file = folder / "tiny.toml"
    scenario_file.write_text(TINY)
    return AvalancheScenario.from_toml(scenario_file)


@pytest.fixture
def terminal_sigint():
    """SIGINT handled as in a terminal (Python's KeyboardInterrupt) for the test's duration.

    A process started in the background by a non-interactive shell (``command &``, as a CI job
    may be) inherits SIGINT ignored, and Python then keeps it ignored: a Ctrl-C could not reach it.
    """
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def _press_ctrl_c() -> None:
    """A real Ctrl-C: SIGINT sent to this process, handled as one typed at the terminal."""
    os.kill(os.getpid(), signal.SIGINT)


def _timeseries_rows(folder: Path) -> list[dict[str, str]]:
    with (folder / "timeseries.csv").open() as handle:
        return list(csv.DictReader(handle))


def _metrics_without_wall_times(folder: Path) -> dict:
    metrics = json.loads((folder / "metrics.json").read_text())
    del metrics["wall_time_s"], metrics["packing"]["wall_time_s"]  # the only entries a rerun may change
    return metrics


def _interrupt_and_resume(scenario: AvalancheScenario, folder: Path, monkeypatch: pytest.MonkeyPatch) -> float:
    """Run ``scenario`` into ``folder`` until the Ctrl-C the test planted, then resume it to the end.

    Returns the time after release [s] at which the checkpoint was taken.
    """
    import pydem_edu.runs.avalanche as runner

    with pytest.raises(KeyboardInterrupt):
        runner.run_avalanche(scenario, folder, **QUIET_RUN)
    monkeypatch.undo()  # the resumed run goes on without the planted Ctrl-C
    checkpoint = folder / "checkpoint.npz"
    assert checkpoint.exists() and not (folder / "metrics.json").exists()
    checkpoint_time = load_checkpoint(checkpoint, extra_keys=runner.CHECKPOINT_EXTRA)["run"].time
    runner.run_avalanche(scenario, folder, resume=True, **QUIET_RUN)
    assert not checkpoint.exists()
    return checkpoint_time


def _assert_same_run(resumed: Path, uninterrupted: Path) -> None:
    """The same samples, bit for bit (the CSV and JSON hold every float's shortest round-trip repr).

    The checkpoint holds the whole simulation, and a run split into two calls of Simulation.run
    at one of its checks takes the same steps in the same order, so nothing is left to a tolerance.
    """
    resumed_rows, uninterrupted_rows = _timeseries_rows(resumed), _timeseries_rows(uninterrupted)
    assert [row["time_s"] for row in resumed_rows] == [row["time_s"] for row in uninterrupted_rows]
    for resumed_row, uninterrupted_row in zip(resumed_rows, uninterrupted_rows, strict=True):
        assert resumed_row == uninterrupted_row, f"the sample at t = {uninterrupted_row['time_s']} s"
    assert _metrics_without_wall_times(resumed) == _metrics_without_wall_times(uninterrupted)
    resumed_state, uninterrupted_state = np.load(resumed / "final_state.npz"), np.load(uninterrupted / "final_state.npz")
    for name in ("centres", "velocities", "time_after_release"):
        np.testing.assert_array_equal(resumed_state[name], uninterrupted_state[name], err_msg=name)


@pytest.mark.parametrize("ctrl_c", ["SIGINT", "KeyboardInterrupt"])
@pytest.mark.usefixtures("terminal_sigint")
def test_a_run_resumed_after_ctrl_c_between_samples_is_the_uninterrupted_run(tiny_run, tmp_path, monkeypatch,
                                                                               ctrl_c) -> None:
    """Ctrl-C as the sample at t = 0.5 s is about to be taken (after the steps to it): that sample is kept.

    ``SIGINT``: the signal itself, as from the terminal; ``KeyboardInterrupt``: the exception raised
    right there (as Python's default handler would, where no other handler is installed).
    """
    import pydem_edu.runs.avalanche as runner

    scenario = _tiny_scenario(tmp_path)
    take_sample = runner.AvalancheRow.__call__
    samples = {"started": 0}

    def sample_with_ctrl_c(row, run):
        samples["started"] += 1
        if samples["started"] == 6:  # the release sample, then t = 0.1, ..., 0.4: the sixth is t = 0.5
            if ctrl_c == "SIGINT":
                _press_ctrl_c()
            else:
                raise KeyboardInterrupt
        return take_sample(row, run)

    monkeypatch.setattr(runner.AvalancheRow, "__call__", sample_with_ctrl_c)
    checkpoint_time = _interrupt_and_resume(scenario, tmp_path, monkeypatch)
    assert checkpoint_time == pytest.approx(0.5, abs=0.01)
    _assert_same_run(tmp_path, tiny_run)


@pytest.mark.usefixtures("terminal_sigint")
def test_a_run_resumed_after_ctrl_c_inside_the_integration_is_the_uninterrupted_run(tiny_run, tmp_path,
                                                                                     monkeypatch) -> None:
    """SIGINT where Ctrl-C usually lands: as a call of the compiled steps returns, inside Simulation.run.

    That call has advanced the bodies in place; the clock, step count, contact history and energy
    ledger are updated after it returns.  The signal is sent after the first such call following
    the sample at t = 0.4 s: the checkpoint must be of a whole simulation, part way to t = 0.5 s.
    """
    import pydem_edu.runs.avalanche as runner
    import pydem_edu.stages.compiled_loop as compiled_loop

    scenario = _tiny_scenario(tmp_path)
    take_sample, compiled_call = runner.AvalancheRow.__call__, compiled_loop.leapfrog_steps
    counts = {"samples": 0, "compiled calls after t = 0.4 s": 0}

    def counted_sample(row, run):
        values = take_sample(row, run)
        counts["samples"] += 1
        return values

    def compiled_call_with_ctrl_c(*arguments):
        result = compiled_call(*arguments)
        if counts["samples"] == 5:  # the release sample, then t = 0.1, ..., 0.4
            counts["compiled calls after t = 0.4 s"] += 1
            if counts["compiled calls after t = 0.4 s"] == 1:
                _press_ctrl_c()
        return result

    monkeypatch.setattr(runner.AvalancheRow, "__call__", counted_sample)
    monkeypatch.setattr(compiled_loop, "leapfrog_steps", compiled_call_with_ctrl_c)
    checkpoint_time = _interrupt_and_resume(scenario, tmp_path, monkeypatch)
    _assert_same_run(tmp_path, tiny_run)
    assert 0.4 + 1e-3 < checkpoint_time < 0.5 - 1e-3  # it stopped within the interval, not at a sample


def test_a_checkpoint_of_another_scenario_is_refused_naming_both(tmp_path, monkeypatch) -> None:
    import pydem_edu.runs.avalanche as runner

    scenario = _tiny_scenario(tmp_path)
    take_sample = runner.AvalancheRow.__call__
    samples = {"started": 0}

    def sample_with_ctrl_c(row, run):
        samples["started"] += 1
        if samples["started"] == 2:  # the first sample after the release one
            raise KeyboardInterrupt
        return take_sample(row, run)

    monkeypatch.setattr(runner.AvalancheRow, "__call__", sample_with_ctrl_c)
    with pytest.raises(KeyboardInterrupt):
        runner.run_avalanche(scenario, tmp_path, **QUIET_RUN)
    other = dataclasses.replace(scenario, name="tiny-longer", max_duration=3.0)
    with pytest.raises(ValueError, match=r"checkpoint\.npz belongs to another scenario") as refusal:
        runner.run_avalanche(other, tmp_path, resume=True, **QUIET_RUN)
    message = str(refusal.value)
    assert "'model2'" in message and "'tiny-longer'" in message  # the checkpoint's scenario and this run's
    assert "max_duration = 2.0 there, 3.0 here" in message
    assert (tmp_path / "checkpoint.npz").exists()  # refused, not consumed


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
