"""Faults of the machine do not lose a run's results silently: an output folder that cannot be written
is refused before the run; a write refused at the end (a full disk) is one line naming what was
kept, with no half-written or temporary file; a checkpoint that cannot be written says so.

The full disk is the kernel's own refusal: the run goes in a child process whose file-size limit
(``RLIMIT_FSIZE``, with SIGXFSZ ignored) makes every write past the limit fail with EFBIG, as a
full disk fails with ENOSPC.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.helpers import TINY_AVALANCHE

resource = pytest.importorskip("resource")


def _run_with_file_size_limit(limit_bytes: int, *argv: str) -> subprocess.CompletedProcess:
    def limit() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails (EFBIG) instead of killing
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))

    return subprocess.run([sys.executable, "-m", "pydem_edu.cli", *argv], capture_output=True, text=True,
                          preexec_fn=limit, timeout=900)


def _one_error_line(stderr: str) -> str:
    assert "Traceback" not in stderr, stderr
    lines = [line for line in stderr.splitlines() if line.startswith("pydem-edu run: error: ")]
    assert len(lines) == 1, stderr
    return lines[0]


def _leftovers(folder: Path) -> list[str]:
    return [str(p) for p in folder.rglob("*") if ".tmp" in p.name or "write-check" in p.name]


@pytest.fixture
def tiny_toml(tmp_path) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(TINY_AVALANCHE)
    return path


def test_an_output_folder_that_cannot_be_written_is_refused_before_the_run(tmp_path, tiny_toml):
    out = tmp_path / "out"
    result = _run_with_file_size_limit(0, "run", str(tiny_toml), "--out", str(out))
    assert result.returncode == 2
    line = _one_error_line(result.stderr)
    assert str(out) in line and "cannot be written" in line and "File too large" in line
    assert "REDF" not in result.stderr  # refused before the packing
    assert _leftovers(out) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only (0555) folder")
def test_a_read_only_output_folder_is_refused_before_the_run(tmp_path, tiny_toml, capsys):
    from pydem_edu.cli import main

    out = tmp_path / "out"
    out.mkdir()
    out.chmod(0o555)
    try:
        assert main(["run", str(tiny_toml), "--out", str(out), "--overwrite"]) == 2
    finally:
        out.chmod(0o755)
    assert str(out) in capsys.readouterr().err


def test_a_read_only_file_system_is_refused_before_the_run(tmp_path, monkeypatch):
    """EROFS (a read-only mount, which root cannot write either), as the kernel reports it."""
    import pydem_edu.io.files as files
    from pydem_edu.errors import InputError

    def read_only(path, *args, **kwargs):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(path))

    monkeypatch.setattr(files, "open", read_only, raising=False)
    with pytest.raises(InputError, match="Read-only file system"):
        files.require_writable_directory(tmp_path)


def test_a_full_disk_at_the_views_keeps_the_results_and_says_so(tmp_path, tiny_toml):
    """With room for the records (about 40 kB) but not for the figures and the animation."""
    out = tmp_path / "out"
    result = _run_with_file_size_limit(60_000, "run", str(tiny_toml), "--out", str(out))
    assert result.returncode == 1, result.stderr
    line = _one_error_line(result.stderr)
    assert "results are complete" in line and "File too large" in line and "animation" in line
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["ours"]["L"] > 0
    with np.load(out / "final_state.npz") as final:
        assert final["centres"].shape[1] == 2
    assert _leftovers(out) == []


def test_a_full_disk_at_the_records_says_nothing_is_complete(tmp_path, tiny_toml):
    """Room for the write check, not for the time series: no metrics.json (it marks a finished run)."""
    out = tmp_path / "out"
    result = _run_with_file_size_limit(2_000, "run", str(tiny_toml), "--out", str(out))
    assert result.returncode == 1, result.stderr
    line = _one_error_line(result.stderr)
    assert "timeseries.csv could not be written" in line and "no metrics.json" in line
    assert not (out / "metrics.json").exists()
    assert _leftovers(out) == []


def test_a_checkpoint_that_cannot_be_written_says_so_and_leaves_nothing(tmp_path, monkeypatch, capsys):
    import pydem_edu.io.object_graph as object_graph
    import pydem_edu.runs.avalanche as runner
    from pydem_edu.scenarios.avalanche import AvalancheScenario

    scenario_file = tmp_path / "tiny.toml"
    scenario_file.write_text(TINY_AVALANCHE)
    scenario = AvalancheScenario.from_toml(scenario_file)
    take_sample = runner.AvalancheRow.__call__
    samples = {"taken": 0}

    def sample_then_ctrl_c(row, run):
        samples["taken"] += 1
        if samples["taken"] == 3:
            raise KeyboardInterrupt
        return take_sample(row, run)

    def disk_full(handle, **arrays):
        handle.write(b"PK\x03\x04 half an archive")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(runner.AvalancheRow, "__call__", sample_then_ctrl_c)
    monkeypatch.setattr(object_graph.np, "savez", disk_full)
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises(KeyboardInterrupt):
        runner.run_avalanche(scenario, out, progress=False, vtk=False, animation=False, figures=False)
    err = capsys.readouterr().err
    assert "the checkpoint could not be written" in err and "No space left on device" in err
    assert list(out.iterdir()) == []


def test_a_vtk_series_written_over_a_longer_one_keeps_only_its_own_frames(tmp_path):
    from pydem_edu.io.vtk import write_vtk_series

    def frames(count: int):
        return [0.1 * k for k in range(count)], [np.zeros((2, 2))] * count, [np.ones((2, 2))] * count

    write_vtk_series(tmp_path, *frames(5)[:2], np.ones(2), frames(5)[2], np.arange(2))
    write_vtk_series(tmp_path, *frames(2)[:2], np.ones(2), frames(2)[2], np.arange(2))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frame_0000.vtu", "frame_0001.vtu", "frames.vtu.series"]
