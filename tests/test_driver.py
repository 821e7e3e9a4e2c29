"""The common run driver (pydem_edu/runs/driver.py): samples scheduled by step, observers and stop
rules in order, and Ctrl-C + resume giving the uninterrupted run bit for bit for every kind (the
avalanche's own tests are in test_section3_run.py)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from pydem_edu import Disc, Material, Simulation
from pydem_edu.runs.driver import Frames, Once, SampledRun, TimeSeries, drive, load_checkpoint
from pydem_edu.scenarios.kinds import load_scenario
from pydem_edu.walls import Segment

QUIET = {"progress": False, "vtk": False, "animation": False, "figures": False}


def _falling_disc() -> Simulation:
    ground = Material(kn=1e6, ks=1e6, friction_deg=30.0)
    disc = Disc(0.1, Material(density=1000.0, kn=1e6, ks=1e6, friction_deg=30.0), position=(0.0, 1.0))
    return Simulation([disc], [Segment((-5.0, 0.0), (5.0, 0.0), ground)], gravity=(0.0, -9.81))


class _Height:
    def __call__(self, run: SampledRun) -> dict[str, float]:
        return {"time_s": run.time, "step": run.sim.step_count, "y_m": float(run.sim.bodies.position[0, 1])}


class _Log:
    """Records the time of each call (an observer, or an action for Once)."""

    def __init__(self) -> None:
        self.times: list[float] = []

    def __call__(self, run: SampledRun) -> None:
        self.times.append(run.time)


class _StopBelow:
    def __init__(self, height: float) -> None:
        self.height = height

    def __call__(self, run: SampledRun) -> str | None:
        return "landed" if run.series["y_m"][-1] < self.height else None


def test_samples_fall_on_their_steps_and_observers_and_rules_run_in_order():
    sim = _falling_disc()
    sim.run(steps=7)  # released later than t = 0: the schedule counts from the release
    run = SampledRun(sim, sample_steps=50, max_duration=10.0)
    release_step = sim.step_count
    log, once = _Log(), _Log()
    drive(run, [TimeSeries(_Height()), Once(0.2, once), Frames(0.1), log], [_StopBelow(0.5)], progress=False)
    steps = np.array(run.series["step"])
    np.testing.assert_array_equal(steps, release_step + 50 * np.arange(len(steps)))  # the first at release
    assert run.stop_reason == "landed" and run.series["y_m"][-1] < 0.5 <= run.series["y_m"][-2]
    assert log.times == run.series["time_s"]  # every observer at every sample
    assert len(once.times) == 1 and once.times[0] >= 0.2 > once.times[0] - 50 * sim.dt  # once, at the first after
    frame_times = np.array(run.frames["time"])
    assert frame_times[0] == 0.0 and np.all(np.abs(frame_times[1:-1] - 0.1 * np.arange(1, len(frame_times) - 1))
                                            <= 0.5 * 50 * sim.dt + 1e-12)
    assert frame_times[-1] == pytest.approx(run.time)  # Frames.finish: the end


def test_without_a_stop_rule_max_duration_ends_the_run_and_says_so():
    sim = _falling_disc()
    run = SampledRun(sim, sample_steps=100, max_duration=0.05)
    drive(run, [TimeSeries(_Height())], progress=False)
    assert run.stop_reason == "max_duration = 0.05 s reached before rest"
    assert run.time >= 0.05 and run.time - 100 * sim.dt < 0.05


def _interrupt_at_sample(monkeypatch, row_class, sample: int) -> None:
    """Ctrl-C (as KeyboardInterrupt) while the run's ``sample``-th row is taken (1: the release's)."""
    original = row_class.__call__
    count = {"rows": 0}

    def row_with_ctrl_c(self, run):
        count["rows"] += 1
        if count["rows"] == sample:
            raise KeyboardInterrupt
        return original(self, run)

    monkeypatch.setattr(row_class, "__call__", row_with_ctrl_c)


def _rows(folder: Path) -> list[dict]:
    with (folder / "timeseries.csv").open() as handle:
        return list(csv.DictReader(handle))


def _metrics(folder: Path) -> dict:
    metrics = json.loads((folder / "metrics.json").read_text())
    metrics.pop("wall_time_s")
    metrics.get("packing", {}).pop("wall_time_s", None)
    return metrics


def test_a_chute_interrupted_and_resumed_is_the_uninterrupted_run(tmp_path, monkeypatch):
    import pydem_edu.runs.chute as runner

    scenario = load_scenario("exp87", particle_scale=4.0, max_duration=0.3, frame_interval=0.1)
    whole, split = tmp_path / "whole", tmp_path / "split"
    whole.mkdir(), split.mkdir()
    runner.run_chute(scenario, whole, **QUIET)
    _interrupt_at_sample(monkeypatch, runner.ChuteRow, 9)
    with pytest.raises(KeyboardInterrupt):
        runner.run_chute(scenario, split, **QUIET)
    monkeypatch.undo()
    saved = load_checkpoint(split / "checkpoint.npz", extra_keys=runner.CHECKPOINT_EXTRA)
    assert len(saved["run"].series["time_s"]) == 8 and not (split / "metrics.json").exists()
    runner.run_chute(scenario, split, resume=True, **QUIET)
    assert not (split / "checkpoint.npz").exists()
    assert _rows(split) == _rows(whole)
    assert _metrics(split) == _metrics(whole)
    for name in ("centres", "velocities"):
        np.testing.assert_array_equal(np.load(split / "final_state.npz")[name], np.load(whole / "final_state.npz")[name])


def test_a_heap_interrupted_and_resumed_is_the_uninterrupted_heap(tmp_path, monkeypatch):
    import pydem_edu.runs.repose as runner

    scenario = load_scenario("heap-glass", count=60, max_duration=1.5)
    whole, split = tmp_path / "whole", tmp_path / "split"
    whole.mkdir(), split.mkdir()
    runner.run_heap(scenario, whole, **QUIET)
    _interrupt_at_sample(monkeypatch, runner.HeapRow, 15)  # of 32 samples
    with pytest.raises(KeyboardInterrupt):
        runner.run_heap(scenario, split, **QUIET)
    monkeypatch.undo()
    assert (split / "checkpoint.npz").exists() and not (split / "metrics.json").exists()
    other = scenario.replace(seed=scenario.seed + 1)
    with pytest.raises(ValueError, match="belongs to another scenario"):
        runner.run_heap(other, split, resume=True, **QUIET)
    runner.run_heap(scenario, split, resume=True, **QUIET)
    assert _rows(split) == _rows(whole)
    assert _metrics(split) == _metrics(whole)
    assert not (split / "checkpoint.npz").exists()


def test_every_built_in_kind_can_resume():
    from pydem_edu.scenarios.kinds import scenario_kinds

    assert all(kind.resumable for kind in scenario_kinds().values())


def test_a_checkpoint_of_another_layout_is_refused_by_name(tmp_path):
    """A checkpoint of another layout would load, then fail in the middle of the resumed run: it is
    refused when it is read, naming both layouts."""
    from pydem_edu.errors import InputFileError
    from pydem_edu.io.object_graph import save_object_graph
    from pydem_edu.runs.driver import CHECKPOINT_LAYOUT

    path = tmp_path / "checkpoint.npz"
    save_object_graph(path, {"run": None, "observers": [], "stop_rules": [], "scenario": None, "layout": 2})
    with pytest.raises(InputFileError, match=f"checkpoint layout 2, this version reads {CHECKPOINT_LAYOUT}") as error:
        load_checkpoint(path)
    assert str(path) in str(error.value) and "without --resume" in str(error.value)
