"""Checkpoints are data: no file can run code when it is read, a damaged one is refused, and a run
stopped by SIGTERM (a batch scheduler's stop) resumes to the uninterrupted run, as after Ctrl-C."""

from __future__ import annotations

import json
import os
import pickle
import signal
import sys
from pathlib import Path

import numpy as np
import pytest

from pydem_edu import Disc, Material, Simulation
from pydem_edu.errors import InputFileError
from pydem_edu.io.object_graph import GRAPH_ENTRY, load_object_graph, save_object_graph
from pydem_edu.runs.driver import Checkpoint, SampledRun, TimeSeries, drive, load_checkpoint
from pydem_edu.walls import Segment
from tests.helpers import TINY_AVALANCHE


class _RunsCode:
    """What a crafted pickle does: reading it calls ``os.system`` (here: create a marker file)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def test_a_crafted_pickle_where_an_earlier_version_kept_its_checkpoint_is_never_read(tmp_path):
    marker = tmp_path / "the-file-ran-code"
    (tmp_path / "checkpoint.pkl").write_bytes(pickle.dumps(_RunsCode(marker)))
    with pytest.raises(InputFileError, match=r"checkpoint\.pkl .*pickle format.* not read"):
        load_checkpoint(tmp_path / "checkpoint.npz")
    assert not marker.exists()


def test_a_crafted_pickle_under_the_checkpoints_name_is_refused_without_running(tmp_path):
    marker = tmp_path / "the-file-ran-code"
    path = tmp_path / "checkpoint.npz"
    path.write_bytes(pickle.dumps(_RunsCode(marker)))
    with pytest.raises(InputFileError, match=r"not an \.npz archive"):
        load_checkpoint(path)
    assert not marker.exists()


def _crafted_graph(path: Path, graph: object) -> None:
    """An archive in the checkpoint format, with a valid checksum, holding ``graph`` (a forger's)."""
    from pydem_edu.io.object_graph import CHECKSUM_ENTRY, _checksum

    text = json.dumps(graph)
    np.savez(path, **{GRAPH_ENTRY: np.array(text), CHECKSUM_ENTRY: np.array(_checksum(text, []))})


@pytest.mark.parametrize("name", ["os:system", "subprocess:Popen", "builtins:eval", "pydem_edu.cli:main",
                                  "pydem_edu.errors:SimulationError", "pydem_edu.runs.driver:<locals>.x"])
def test_a_graph_naming_anything_but_a_pydem_edu_class_is_refused(tmp_path, name):
    """Functions, classes from other modules, and classes with a constructor of their own (an
    exception) are refused, with a valid checksum: the reader never calls what a file names."""
    path = tmp_path / "checkpoint.npz"
    _crafted_graph(path, {"$object": name, "id": 0, "dict": {}})
    with pytest.raises(InputFileError, match="this version can read"):
        load_object_graph(path, what="checkpoint")


def test_a_graph_cannot_name_a_module_outside_pydem_edu_for_import(tmp_path, monkeypatch):
    imported: list[str] = []
    import importlib

    real = importlib.import_module
    monkeypatch.setattr(importlib, "import_module", lambda name, *a: imported.append(name) or real(name, *a))
    path = tmp_path / "checkpoint.npz"
    _crafted_graph(path, {"$class": "antigravity:fly"})
    with pytest.raises(InputFileError):
        load_object_graph(path)
    assert imported == []


def _falling_disc() -> Simulation:
    ground = Material(kn=1e6, ks=1e6, friction_deg=30.0)
    disc = Disc(0.1, Material(density=1000.0, kn=1e6, ks=1e6, friction_deg=30.0), position=(0.0, 1.0))
    return Simulation([disc], [Segment((-5.0, 0.0), (5.0, 0.0), ground)], gravity=(0.0, -9.81))


class _Height:
    def __call__(self, run: SampledRun) -> dict[str, float]:
        return {"time_s": run.time, "y_m": float(run.sim.bodies.position[0, 1])}


def _saved_run(path: Path) -> SampledRun:
    run = SampledRun(_falling_disc(), sample_steps=50, max_duration=0.2)
    drive(run, [TimeSeries(_Height())], progress=False)
    Checkpoint(path, scenario=None).save(run, [], [])
    return run


def test_a_simulation_reads_back_whole_and_runs_on_as_the_original(tmp_path):
    path = tmp_path / "checkpoint.npz"
    original = _saved_run(path)
    read = load_object_graph(path)["run"]
    assert read.series == original.series and read.sim is not original.sim
    assert read.sim._pairs.clock.__self__ is read.sim  # a bound method of the graph points into the graph
    original.sim.run(steps=500)
    read.sim.run(steps=500)
    for name in ("position", "velocity", "angular_velocity"):
        np.testing.assert_array_equal(getattr(read.sim.bodies, name), getattr(original.sim.bodies, name))
    assert read.sim.energy == original.sim.energy and read.sim.time == original.sim.time


def test_every_single_bit_flip_is_refused_or_changes_nothing(tmp_path):
    """150 single-bit flips spread over a checkpoint: each is refused with InputFileError (the zip's
    CRC or the SHA-256 checksum), or falls in bytes that hold nothing (the zip's metadata) and reads
    back the same graph; none loads a changed run.  (With pickles, 139 of 150 flips loaded, one of
    them putting a disc 16 m out of place.)"""
    path = tmp_path / "checkpoint.npz"
    _saved_run(path)
    reference = load_object_graph(path)["run"]
    data = path.read_bytes()
    rng = np.random.default_rng(7)
    refused = 0
    for bit in rng.choice(8 * len(data), size=150, replace=False):
        damaged = bytearray(data)
        damaged[bit // 8] ^= 1 << (bit % 8)
        path.write_bytes(bytes(damaged))
        try:
            read = load_object_graph(path)["run"]
        except InputFileError:
            refused += 1
            continue
        assert read.series == reference.series
        np.testing.assert_array_equal(read.sim.bodies.position, reference.sim.bodies.position)
    assert refused >= 100  # most bytes are the graph and the arrays (about 130 of 150 here)


def test_a_graph_holding_code_cannot_be_saved_and_says_where(tmp_path):
    with pytest.raises(TypeError, match=r"root\['action'\]"):
        save_object_graph(tmp_path / "x.npz", {"action": lambda: None})
    assert list(tmp_path.iterdir()) == []  # nothing half written


# ---------------------------------------------------------------- SIGTERM, then --resume
@pytest.fixture
def default_sigterm():
    """SIGTERM with its default action for the test's duration (as in a process a scheduler starts)."""
    previous = signal.signal(signal.SIGTERM, signal.SIG_DFL)
    yield
    signal.signal(signal.SIGTERM, previous)


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
@pytest.mark.usefixtures("default_sigterm")
def test_sigterm_writes_the_checkpoint_and_the_resumed_run_is_the_uninterrupted_one(tmp_path, monkeypatch, capsys,
                                                                                     tiny_avalanche_run):
    """``pydem-edu run`` sent SIGTERM after release (a real signal to this process, at the sixth
    sample) exits 143 with its checkpoint and the command that resumes it, naming the scenario
    file (not a preset); ``--resume`` then writes the samples and metrics of the run never
    stopped, bit for bit."""
    import pydem_edu.runs.avalanche as runner
    from pydem_edu.cli import main

    scenario = tmp_path / "tiny.toml"
    scenario.write_text(TINY_AVALANCHE)
    take_sample = runner.AvalancheRow.__call__
    samples = {"taken": 0}

    def sample_then_sigterm(row, run):
        samples["taken"] += 1
        if samples["taken"] == 6:
            os.kill(os.getpid(), signal.SIGTERM)
        return take_sample(row, run)

    monkeypatch.setattr(runner.AvalancheRow, "__call__", sample_then_sigterm)
    out = tmp_path / "split"
    assert main(["run", str(scenario), "--out", str(out), "--no-vtk", "--no-animation"]) == 128 + signal.SIGTERM
    err = capsys.readouterr().err
    assert (out / "checkpoint.npz").exists() and not (out / "metrics.json").exists()
    assert "interrupted (SIGTERM)" in err and "Traceback" not in err
    assert f"resume with: pydem-edu run {scenario} --out {out} --resume" in err
    monkeypatch.undo()
    assert main(["run", str(scenario), "--out", str(out), "--resume", "--no-vtk", "--no-animation"]) == 0
    assert not (out / "checkpoint.npz").exists()
    assert (out / "timeseries.csv").read_text() == (tiny_avalanche_run / "timeseries.csv").read_text()
    metrics = [json.loads((folder / "metrics.json").read_text()) for folder in (out, tiny_avalanche_run)]
    for m in metrics:
        del m["wall_time_s"], m["packing"]["wall_time_s"]
    assert metrics[0] == metrics[1]
