"""Sweep failure paths: a kill between a run's metrics.json and its index record, worker deaths.

Each test provokes its failure deterministically (a patched function that exits, a worker that
kills itself the first time and leaves a marker file) instead of killing at a random moment:

* a coordinator killed after a run wrote ``metrics.json`` but before the index recorded it: the
  next invocation takes the finished run as it is (not run again) and records it;
* a local worker process that dies breaks the process pool: the runs it lost are submitted again,
  also when it dies while the runs are still being submitted (the lost run that had not started
  goes to a new pool), and a run that kills its worker every time is recorded as failed without
  taking the other runs with it;
* a Dask worker that dies during a run: the run is retried and recorded as done.

The local tests replace ``run_avalanche`` by a stand-in of a few milliseconds, patched in this
process and inherited by the forked pool workers, so they need the ``fork`` start method.
"""

from __future__ import annotations

import json
import logging
import multiprocessing
import os
import signal
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor, wait
from pathlib import Path

import pytest

import pydem_edu.runs.avalanche
from pydem_edu.sweeps import run_sweep, runner
from pydem_edu.sweeps.runner import summarize
from tests.test_sweeps import TINY, _index

#: three runs of the tiny avalanche of test_sweeps, told apart by their packing seed
THREE_SEEDS = '[sweep]\nbase = "tiny.toml"\n[grid]\nseed = [0, 1, 2]\n'

needs_fork = pytest.mark.skipif(multiprocessing.get_start_method() != "fork",
                                reason="the stand-in run is patched in this process and inherited by forked workers")


def _write_sweep(folder: Path, sweep: str) -> Path:
    """``folder/sweep.toml`` of the tiny avalanche (1 s of flow); the sweep directory is ``folder/sweep``."""
    (folder / "tiny.toml").write_text(TINY.format(duration=1.0))
    path = folder / "sweep.toml"
    path.write_text(sweep)
    return path


def _calls(log: Path) -> Counter:
    """How many times the stand-in run started, by seed (one line per start in ``log``)."""
    return Counter(int(line) for line in log.read_text().split()) if log.exists() else Counter()


def _stand_in_run(log: Path, dies: int, marker: Path | None, submitted: Path | None = None) -> Callable[..., dict]:
    """A stand-in for ``run_avalanche``: notes its start in ``log``, writes a small metrics.json.

    The run of seed ``dies`` ends its worker process with ``os._exit`` instead: only the first
    time when ``marker`` is given (the file then records that it happened), every time otherwise.
    With ``submitted``, it dies only once that file exists (see :func:`_signal_when_submitted`),
    as a real run of minutes would: after the coordinator has submitted it and waits for it.
    """

    def run_avalanche(scenario, out: Path, **options) -> dict:
        with open(log, "a") as file:  # appends are atomic: several workers may note their start
            file.write(f"{scenario.seed}\n")
        if scenario.seed == dies and (marker is None or not marker.exists()):
            if submitted is not None:
                _wait_for(submitted)
                submitted.unlink()
            if marker is not None:
                marker.write_text("died once")
            os._exit(70)  # the worker process disappears mid-run, as in a crash in compiled code
        metrics = {"ours": {"L": 100.0 + scenario.seed}, "at_rest": True, "stop_reason": "at rest",
                   "simulated_time_after_release_s": 1.0, "wall_time_s": {"total": 0.01}}
        (Path(out) / "metrics.json").write_text(json.dumps(metrics))
        return metrics

    return run_avalanche


def _wait_for(path: Path, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not path.exists():
        if time.monotonic() > deadline:
            raise TimeoutError(f"{path} never appeared")
        time.sleep(0.01)


def _signal_when_submitted(monkeypatch: pytest.MonkeyPatch, submitted: Path) -> None:
    """Create ``submitted`` whenever the local runner has submitted its runs and waits for one of them to end."""
    waiting_for_results = runner.local_wait

    def wait(futures, *args, **kwargs):
        submitted.touch()
        return waiting_for_results(futures, *args, **kwargs)

    monkeypatch.setattr(runner, "local_wait", wait)


def _assert_all_done_with_their_own_metrics(directory: Path, seeds: list[int]) -> None:
    rows = _index(directory)
    assert [r["status"] for r in rows] == ["done"] * len(seeds)
    for row, seed in zip(rows, seeds, strict=True):
        assert json.loads(row["params"]) == {"seed": seed}
        assert json.loads(row["metrics"])["L"] == 100.0 + seed
        assert json.loads((directory / row["directory"] / "metrics.json").read_text())["ours"]["L"] == 100.0 + seed


# --- (a) killed between metrics.json and the index -------------------------------------------

#: run_sweep in a child process whose coordinator dies (os._exit, no cleanup) when it is about to
#: record its second finished run in the index: that run's metrics.json is already written by then
_KILLED_BEFORE_RECORDING_THE_SECOND_RUN = """
import os, sys
from pydem_edu.sweeps import run_sweep
from pydem_edu.sweeps.index import SweepIndex

recorded = []
record = SweepIndex.set_done

def set_done_but_killed_at_the_second(self, key, metrics, wall_s):
    if recorded:
        os._exit(9)
    recorded.append(key)
    record(self, key, metrics, wall_s)

SweepIndex.set_done = set_done_but_killed_at_the_second
run_sweep(sys.argv[1], workers=1, progress=False)
"""


def test_a_run_finished_but_not_recorded_is_recorded_from_its_metrics_not_run_again(tmp_path, monkeypatch):
    path = _write_sweep(tmp_path, '[sweep]\nbase = "tiny.toml"\n[grid]\nseed = [0, 1]\n')
    log = tmp_path / "killed.log"  # a file, not a pipe: a surviving pool worker would hold a pipe open
    with open(log, "w") as output:
        process = subprocess.Popen([sys.executable, "-c", _KILLED_BEFORE_RECORDING_THE_SECOND_RUN, str(path)],
                                   cwd=tmp_path, stdout=output, stderr=output, start_new_session=True)
        try:
            process.wait(timeout=120)
        finally:
            try:  # its pool worker too, if it outlived the coordinator
                os.killpg(process.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
    assert process.returncode == 9, log.read_text()
    sweep = tmp_path / "sweep"
    rows = _index(sweep)
    assert [r["status"] for r in rows] == ["done", "running"] and rows[1]["metrics"] is None  # killed in between
    files = [sweep / row["directory"] / "metrics.json" for row in rows]
    finished = [(file.read_text(), file.stat().st_mtime_ns) for file in files]  # both runs wrote theirs

    def must_not_run(*args, **kwargs):
        raise AssertionError("a finished run was run again")

    monkeypatch.setattr(pydem_edu.runs.avalanche, "run_avalanche", must_not_run)  # inherited by the forked worker
    assert run_sweep(path, workers=1, progress=False) == {"pending": 0, "running": 0, "done": 2, "failed": 0}
    assert [(file.read_text(), file.stat().st_mtime_ns) for file in files] == finished  # not rewritten
    rows = _index(sweep)
    assert [(r["status"], r["error"]) for r in rows] == [("done", None), ("done", None)]
    for row, (text, _) in zip(rows, finished, strict=True):  # recorded fresh (seed 0) or taken from the file (1)
        assert json.loads(row["metrics"]) == summarize(json.loads(text))
    assert rows[1]["wall_s"] == pytest.approx(json.loads(finished[1][0])["wall_time_s"]["total"])  # its own run's


# --- (b) a local worker process that dies ----------------------------------------------------


@needs_fork
def test_a_worker_that_dies_once_breaks_the_pool_and_every_run_still_ends_done(tmp_path, monkeypatch):
    path = _write_sweep(tmp_path, THREE_SEEDS)
    log, marker, submitted = tmp_path / "calls.log", tmp_path / "died-once", tmp_path / "submitted"
    _signal_when_submitted(monkeypatch, submitted)
    monkeypatch.setattr(pydem_edu.runs.avalanche, "run_avalanche",
                        _stand_in_run(log, dies=0, marker=marker, submitted=submitted))
    # one worker: seed 0 kills it once the coordinator waits for it; seeds 1 and 2, claimed one at a time, come after
    assert run_sweep(path, workers=1, progress=False) == {"pending": 0, "running": 0, "done": 3, "failed": 0}
    assert marker.exists()  # the worker did die
    assert _calls(log) == {0: 2, 1: 1, 2: 1}  # seed 0 again (alone) after its death, the lost ones once each
    _assert_all_done_with_their_own_metrics(tmp_path / "sweep", [0, 1, 2])


@needs_fork
def test_a_worker_that_dies_while_runs_are_still_being_submitted(tmp_path, monkeypatch):
    """The pool can break before the next run is submitted: ``submit`` itself then raises BrokenProcessPool.

    That run never started: it goes to a new pool as it is, while the run whose worker died runs
    again alone.
    """

    class PoolBrokenDuringSubmission(ProcessPoolExecutor):
        """The first pool submits its second run only once its first has ended (here: killed its worker)."""

        instances = 0

        def __init__(self, *args, **kwargs) -> None:
            super().__init__(*args, **kwargs)
            type(self).instances += 1
            self.first: Future | None = None
            self.holds_back = type(self).instances == 1

        def submit(self, fn, /, *args, **kwargs) -> Future:
            if self.holds_back and self.first is not None:
                wait([self.first], timeout=60)
            future = super().submit(fn, *args, **kwargs)
            self.first = self.first or future
            return future

    path = _write_sweep(tmp_path, THREE_SEEDS)
    log, marker = tmp_path / "calls.log", tmp_path / "died-once"
    monkeypatch.setattr(pydem_edu.runs.avalanche, "run_avalanche", _stand_in_run(log, dies=0, marker=marker))
    monkeypatch.setattr(runner, "ProcessPoolExecutor", PoolBrokenDuringSubmission)
    # two workers: seed 0 is submitted, then seed 1, which waits for seed 0 to kill its worker and finds the pool broken
    assert run_sweep(path, workers=2, progress=False) == {"pending": 0, "running": 0, "done": 3, "failed": 0}
    assert marker.exists() and PoolBrokenDuringSubmission.instances == 3  # the first, seed 0 alone, the rest
    assert _calls(log) == {0: 2, 1: 1, 2: 1}
    _assert_all_done_with_their_own_metrics(tmp_path / "sweep", [0, 1, 2])


@needs_fork
def test_a_run_that_kills_its_worker_every_time_fails_alone(tmp_path, monkeypatch):
    """A run whose worker always dies is recorded as failed; the runs lost with it are run, once each."""
    path = _write_sweep(tmp_path, THREE_SEEDS)
    log, submitted = tmp_path / "calls.log", tmp_path / "submitted"
    _signal_when_submitted(monkeypatch, submitted)
    monkeypatch.setattr(pydem_edu.runs.avalanche, "run_avalanche",
                        _stand_in_run(log, dies=1, marker=None, submitted=submitted))
    assert run_sweep(path, workers=1, progress=False) == {"pending": 0, "running": 0, "done": 2, "failed": 1}
    rows = _index(tmp_path / "sweep")
    assert [r["status"] for r in rows] == ["done", "failed", "done"]
    assert "worker process died" in rows[1]["error"] and "BrokenProcessPool" in rows[1]["error"]
    assert not (tmp_path / "sweep" / rows[1]["directory"] / "metrics.json").exists()
    assert _calls(log) == {0: 1, 1: 2, 2: 1}  # the deadly run twice (the bound), the others once
    for row in (rows[0], rows[2]):
        seed = json.loads(row["params"])["seed"]
        assert json.loads(row["metrics"])["L"] == 100.0 + seed


# --- (c) a Dask worker that dies ----------------------------------------------------------------


def _kills_its_dask_worker_the_first_time(kind: str, scenario_fields: dict, directory: str,
                                          cache_dir: str | None = None, law_files: tuple[str, ...] = ()) -> dict:
    """``execute_run`` on a Dask worker, except that the run of seed 0 first leaves a partial directory
    and kills its worker process (once: the marker file ``worker-killed`` in the sweep directory says so).

    Shipped to the workers by value (cloudpickle), so it imports what it uses itself.
    """
    import os
    from pathlib import Path

    from pydem_edu.sweeps.runner import execute_run  # the worker's own module, not patched

    marker = Path(directory).parents[1] / "worker-killed"
    if scenario_fields["seed"] == 0 and not marker.exists():
        Path(directory).mkdir(parents=True, exist_ok=True)
        (Path(directory) / "partial.txt").write_text("the remains of an attempt killed mid-run")
        marker.write_text(str(os.getpid()))
        os._exit(70)
    return execute_run(kind, scenario_fields, directory, cache_dir, law_files)


def test_a_run_whose_dask_worker_dies_is_retried_and_recorded_done(tmp_path, monkeypatch):
    dask = pytest.importorskip("dask")
    distributed = pytest.importorskip("distributed")
    cloudpickle = pytest.importorskip("cloudpickle")
    path = _write_sweep(tmp_path, '[sweep]\nbase = "tiny.toml"\n[grid]\nseed = [0, 1]\n')
    monkeypatch.setattr(runner, "execute_run", _kills_its_dask_worker_the_first_time)
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        try:  # Dask's default policy, whatever the local configuration: a task outlives 3 worker deaths
            with dask.config.set({"distributed.scheduler.allowed-failures": 3}):
                cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                                   dashboard_address=None, silence_logs=logging.CRITICAL)
        except (OSError, RuntimeError, TimeoutError) as error:
            pytest.skip(f"no Dask LocalCluster here: {error}")
        with cluster:
            counts = run_sweep(path, scheduler=cluster.scheduler_address, progress=False)
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    assert (tmp_path / "sweep" / "worker-killed").exists()  # the worker did die during seed 0
    assert counts == {"pending": 0, "running": 0, "done": 2, "failed": 0}
    rows = _index(tmp_path / "sweep")
    assert [r["status"] for r in rows] == ["done", "done"] and all(r["error"] is None for r in rows)
    for row in rows:
        folder = tmp_path / "sweep" / row["directory"]
        metrics = json.loads((folder / "metrics.json").read_text())
        assert json.loads(row["metrics"]) == summarize(metrics)
        assert metrics["scenario"]["seed"] == json.loads(row["params"])["seed"]
    assert not (tmp_path / "sweep" / rows[0]["directory"] / "partial.txt").exists()  # the retry started afresh
