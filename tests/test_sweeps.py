"""Parameter sweeps: validation before anything runs, local and Dask execution, resuming, failures."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from pydem_edu.cli import main
from pydem_edu.sweeps import load_sweep, run_sweep, sweep_report

#: a section 3 avalanche small enough for a test: particles 5 times the paper's size, 1 s of flow
TINY = """[scenario]
preset = "model2"
particle_scale = 5.0
porosity = 0.3
max_settle_time = 0.5
max_duration = {duration}
flow_time = 0.5
sample_interval = 0.1
frame_interval = 0.5
"""

SWEEP = """[sweep]
base = "tiny.toml"
[zip]
phi_m = [20.0, 25.0]
delta = [20.0, 25.0]
[grid]
seed = [0, 1]
"""


def _write(folder: Path, sweep: str = SWEEP, duration: float = 1.0) -> Path:
    (folder / "tiny.toml").write_text(TINY.format(duration=duration))
    path = folder / "sweep.toml"
    path.write_text(sweep)
    return path


def _index(directory: Path) -> list[dict]:
    with sqlite3.connect(directory / "index.sqlite") as connection:
        connection.row_factory = sqlite3.Row
        return [dict(r) for r in connection.execute("SELECT * FROM runs ORDER BY position")]


def _check_index_matches_outputs(directory: Path, expected: int) -> list[dict]:
    rows = _index(directory)
    assert len(rows) == expected and all(r["status"] == "done" for r in rows)
    for row in rows:
        metrics = json.loads((directory / row["directory"] / "metrics.json").read_text())
        recorded = json.loads(row["metrics"])
        assert recorded["L"] == pytest.approx(metrics["ours"]["L"]) and recorded["G"] == pytest.approx(metrics["ours"]["G"])
        params = json.loads(row["params"])
        assert metrics["scenario"]["phi_m"] == params["phi_m"] and metrics["scenario"]["seed"] == params["seed"]
    return rows


@pytest.mark.parametrize(("body", "message"), [
    ('[sweep]\nbase = "tiny.toml"\n[grid]\nphi = [20.0]\n', r"unknown parameter 'phi'. Did you mean 'phi_m'"),
    ('[sweep]\nbase = "tiny.toml"\n[grid]\nphi_m = []\n', r"phi_m has an empty list"),
    ('[sweep]\nbase = "tiny.toml"\n[grid]\nseed = [0.5]\n', r"seed = 0.5 must be an integer"),
    ('[sweep]\nbase = "tiny.toml"\n[grid]\nparticle_type = [1]\n', r"particle_type = 1 must be a string"),
    ('[sweep]\nbase = "tiny.toml"\n[zip]\nphi_m = [20.0, 25.0]\ndelta = [20.0]\n', r"one length"),
    ('[sweep]\nbase = "tiny.toml"\n', r"the sweep has no run"),
    ('[sweep]\nbase = "tiny.toml"\n[grids]\nphi_m = [20.0]\n', r"unknown table"),
    ('[sweep]\nbase = "tiny.toml"\n[grid]\nphi_m = [20.0, 95.0]\n', r"run #2 .*phi_m = 95.0 deg is outside"),
    ('[sweep]\nbase = "tiny.toml"\n[[runs]]\nCRs = 0.5\n[[runs]]\nCRs = 0.5\n', r"repeats an earlier run"),
    ('[sweep]\nbase = "exp87"\n[grid]\nphi_m = [20.0]\nparticle_type = ["A"]\n', r"unknown parameter 'particle_type'"),
    ('[sweep]\nbase = "model3"\n[grid]\nbase = ["model1", "exp87"]\n', r"run #2 has base = 'exp87', a chute"),
    ('[sweep]\nbase = ["model1", "model2"]\n[grid]\nseed = [0]\n', r"base = .* must be a string"),
    ('[sweep]\nbase = "model3"\n[grid]\nbase = ["model1", "model01"]\n', r"unknown preset 'model01'"),
])
def test_a_bad_sweep_file_is_refused_before_anything_runs(tmp_path, body, message):
    path = _write(tmp_path, body)
    with pytest.raises((ValueError, KeyError), match=message):
        load_sweep(path)
    assert main(["sweep", str(path), "--workers", "1"]) == 2
    assert not (tmp_path / "sweep").exists()


def test_runs_are_grid_times_zip_in_file_order(tmp_path):
    spec = load_sweep(_write(tmp_path))
    assert spec.swept == ("phi_m", "delta", "seed")
    assert [tuple(r.values()) for r in spec.runs] == [(20.0, 20.0, 0), (20.0, 20.0, 1), (25.0, 25.0, 0),
                                                      (25.0, 25.0, 1)]
    assert spec.scenario(spec.runs[3]).phi_m == 25.0 and spec.scenario(spec.runs[3]).particle_scale == 5.0


def test_the_base_itself_can_be_swept_seed_by_seed(tmp_path):
    path = tmp_path / "ensemble.toml"
    path.write_text('[sweep]\nbase = "model3"\nquick = true\n[grid]\nseed = [0, 1]\n'
                    'base = ["model1", "model14"]\n[[runs]]\nCRs = 0.5\n')
    spec = load_sweep(path)
    assert spec.runs == ({"seed": 0, "base": "model1"}, {"seed": 0, "base": "model14"},
                         {"seed": 1, "base": "model1"}, {"seed": 1, "base": "model14"}, {"CRs": 0.5})
    scenarios = [spec.scenario(run) for run in spec.runs]
    assert [(s.name, s.seed, s.CRs) for s in scenarios] == [("model1", 0, 1.0), ("model14", 0, 0.2),
                                                             ("model1", 1, 1.0), ("model14", 1, 0.2),
                                                             ("model3", 0, 0.5)]
    assert all(s.particle_scale == 3.0 for s in scenarios)  # quick applies to every base
    assert len({spec.key(run) for run in spec.runs}) == 5


def test_the_shipped_table2_ensemble_is_every_model_five_times():
    spec = load_sweep(Path(__file__).parents[1] / "docs" / "results" / "table2_ensemble.toml")
    from pydem_edu.scenarios.banton2009 import TABLE2

    names = [spec.scenario(run).name for run in spec.runs]
    assert sorted(set(names)) == sorted(TABLE2) and all(names.count(n) == 5 for n in TABLE2)
    assert [spec.scenario(run).seed for run in spec.runs[:16]] == [0] * 16  # whole seeds first


def test_local_sweep_writes_each_run_and_an_index_that_matches(tmp_path):
    path = _write(tmp_path)
    assert run_sweep(path, workers=2, progress=False) == {"pending": 0, "running": 0, "done": 4, "failed": 0}
    rows = _check_index_matches_outputs(tmp_path / "sweep", 4)
    stamps = {r["key"]: (tmp_path / "sweep" / r["directory"] / "metrics.json").stat().st_mtime_ns for r in rows}
    # started again: nothing is missing, nothing runs, nothing is overwritten
    run_sweep(path, workers=2, progress=False)
    again = _index(tmp_path / "sweep")
    assert [r["attempts"] for r in again] == [1, 1, 1, 1]
    assert {r["key"]: (tmp_path / "sweep" / r["directory"] / "metrics.json").stat().st_mtime_ns for r in again} == stamps
    files = sweep_report(tmp_path / "sweep")
    header = (tmp_path / "sweep" / "report.csv").read_text().splitlines()[0].split(",")
    assert header[:6] == ["position", "key", "status", "phi_m", "delta", "seed"] and "L" in header
    assert all(p.exists() for p in files)


def test_a_failing_run_is_recorded_and_the_others_go_on(tmp_path):
    sweep = '[sweep]\nbase = "tiny.toml"\n[[runs]]\nCRs = 0.5\n[[runs]]\nmax_overlap_fraction = 1e-9\n'
    path = _write(tmp_path, sweep)
    assert main(["sweep", str(path), "--workers", "2"]) == 1  # exit status 1: a run failed
    rows = _index(tmp_path / "sweep")
    assert [r["status"] for r in rows] == ["done", "failed"]
    assert "SimulationError" in rows[1]["error"] and "max_overlap_fraction" in rows[1]["error"]
    sweep_report(tmp_path / "sweep")
    assert "## Failed runs" in (tmp_path / "sweep" / "report.md").read_text()
    # failed runs are kept as failed unless asked to run again
    run_sweep(path, workers=1, progress=False)
    assert _index(tmp_path / "sweep")[1]["attempts"] == 1
    run_sweep(path, workers=1, progress=False, retry_failed=True)
    assert _index(tmp_path / "sweep")[1]["attempts"] == 2


def test_a_killed_sweep_started_again_runs_only_what_is_missing(tmp_path):
    path = _write(tmp_path)
    process = subprocess.Popen([sys.executable, "-m", "pydem_edu.cli", "sweep", str(path), "--workers", "1"],
                               cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               start_new_session=True)
    index = tmp_path / "sweep" / "index.sqlite"
    deadline = time.time() + 120
    done = []
    while time.time() < deadline:
        if index.exists():
            try:
                done = [r for r in _index(tmp_path / "sweep") if r["status"] == "done"]
            except sqlite3.OperationalError:
                done = []
            if done:
                break
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGKILL)  # the coordinator and its worker, mid-sweep
    process.wait()
    assert 1 <= len(done) < 4
    before = {r["key"]: (tmp_path / "sweep" / r["directory"] / "metrics.json").stat().st_mtime_ns for r in done}
    assert run_sweep(path, workers=2, progress=False)["done"] == 4
    rows = _check_index_matches_outputs(tmp_path / "sweep", 4)
    for row in rows:
        if row["key"] in before:  # finished before the kill: not run again, not overwritten
            assert row["attempts"] == 1
            assert (tmp_path / "sweep" / row["directory"] / "metrics.json").stat().st_mtime_ns == before[row["key"]]


def test_sweep_on_a_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    path = _write(tmp_path)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                                  processes=True) as cluster:
        counts = run_sweep(path, scheduler=cluster.scheduler_address, progress=False)
    assert counts["done"] == 4
    _check_index_matches_outputs(tmp_path / "sweep", 4)


def test_a_dask_worker_killed_during_a_run_gets_it_retried_or_recorded(tmp_path):
    distributed = pytest.importorskip("distributed")
    path = _write(tmp_path, duration=3.0)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                                  processes=True) as cluster, distributed.Client(cluster) as client:
        result: dict = {}
        thread = threading.Thread(target=lambda: result.update(
            run_sweep(path, scheduler=cluster.scheduler_address, progress=False)))
        thread.start()
        killed = None
        deadline = time.time() + 60
        while killed is None and time.time() < deadline:
            busy = [w for w, tasks in client.processing().items() if tasks]
            if busy:
                time.sleep(1.0)  # inside the run
                pids = client.run(os.getpid, workers=[busy[0]])
                os.kill(pids[busy[0]], signal.SIGKILL)
                killed = busy[0]
            time.sleep(0.05)
        thread.join(timeout=300)
    assert killed is not None and not thread.is_alive()
    rows = _index(tmp_path / "sweep")
    assert len(rows) == 4 and result["done"] + result["failed"] == 4  # none silently dropped
    for row in rows:
        assert row["status"] in ("done", "failed")
        if row["status"] == "failed":
            assert row["error"]
        else:
            assert (tmp_path / "sweep" / row["directory"] / "metrics.json").exists()
