"""Two coordinators on one sweep folder, and pool workers whose coordinator dies.

* Coordinators claim runs in the index (a lease naming their process id and host): two started
  together on one folder share the runs and execute each exactly once; a claim whose coordinator
  is gone, or whose lease has lapsed, is taken over; a live one is respected.
* A coordinator killed by SIGKILL takes its local pool workers with it: none is left running.

The coordinators are child processes running a script that replaces ``run_avalanche`` by a
stand-in (inherited by the forked pool workers), so the tests need the ``fork`` start method.
Their ordering is made deterministic with files: each stand-in run waits for a ``release`` file
that the test creates once both coordinators have a run started.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

from pydem_edu.sweeps.index import Coordinator, SweepIndex
from tests.test_sweeps import TINY, _index

pytestmark = pytest.mark.skipif("fork" not in multiprocessing.get_all_start_methods(),
                                reason="the stand-in run is patched in the coordinator and inherited by forked workers")

#: four runs of the tiny avalanche of test_sweeps, told apart by their packing seed
FOUR_SEEDS = '[sweep]\nbase = "tiny.toml"\n[grid]\nseed = [0, 1, 2, 3]\n'

#: a coordinator (argv: sweep file, log, release file, workers, progress, guards) whose runs are
#: stand-ins: each notes "seed coordinator-pid worker-pid" in the log when it starts, waits for the
#: release file, writes a metrics.json.  guards: which of the workers' two ties to their coordinator
#: are on ("both", or "pdeathsig" or "watchdog" alone).
_COORDINATOR = """
import json, multiprocessing, os, sys, time
from pathlib import Path

multiprocessing.set_start_method("fork", force=True)
import pydem_edu.runs.avalanche
import pydem_edu.sweeps.processes as processes
from pydem_edu.sweeps import run_sweep

log, release, guards = Path(sys.argv[2]), Path(sys.argv[3]), sys.argv[6]
if guards == "watchdog":
    processes._kill_me_when_parent_exits = lambda: False
elif guards == "pdeathsig":
    processes._watch = lambda coordinator_pid, parent_pid: None

def run_avalanche(scenario, out, **options):
    with open(log, "a") as file:  # appends are atomic: the workers of both coordinators note their start
        file.write(f"{scenario.seed} {os.getppid()} {os.getpid()}\\n")  # a forked worker's parent: its coordinator
    deadline = time.monotonic() + 120
    while not release.exists():
        if time.monotonic() > deadline:
            raise TimeoutError("never released")
        time.sleep(0.01)
    metrics = {"ours": {"L": 100.0 + scenario.seed}, "at_rest": True, "stop_reason": "at rest",
               "simulated_time_after_release_s": 1.0, "wall_time_s": {"total": 0.01}}
    (Path(out) / "metrics.json").write_text(json.dumps(metrics))
    return metrics

pydem_edu.runs.avalanche.run_avalanche = run_avalanche
print(json.dumps(run_sweep(sys.argv[1], workers=int(sys.argv[4]), progress=sys.argv[5] == "progress")))
"""


def _write_sweep(folder: Path, sweep: str) -> Path:
    (folder / "tiny.toml").write_text(TINY.format(duration=1.0))
    path = folder / "sweep.toml"
    path.write_text(sweep)
    return path


def _start_coordinator(path: Path, log: Path, release: Path, output: Path, workers: int = 1, progress: bool = False,
                       guards: str = "both") -> subprocess.Popen:
    """A coordinator in a session of its own (so that it and its workers can be killed as one group).

    Its stdout (the final counts, as JSON) and stderr (the progress, with ``progress``) go to ``output``.
    """
    arguments = [str(path), str(log), str(release), str(workers), "progress" if progress else "quiet", guards]
    with open(output, "w") as file:
        return subprocess.Popen([sys.executable, "-c", _COORDINATOR, *arguments], cwd=path.parent, stdout=file,
                                stderr=file, start_new_session=True)


def _starts(log: Path) -> list[tuple[int, int, int]]:
    """(seed, coordinator pid, worker pid) of every stand-in run started so far."""
    if not log.exists():
        return []
    return [tuple(int(word) for word in line.split()) for line in log.read_text().splitlines()]


def _wait_until(condition, what: str, processes: list[subprocess.Popen], timeout: float = 60.0) -> None:
    """Wait for ``condition()``, failing when a coordinator exits first or after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while not condition():
        exited = [p for p in processes if p.poll() is not None]
        assert not exited, f"a coordinator exited (status {exited[0].returncode}) before {what}"
        assert time.monotonic() < deadline, f"no {what} after {timeout} s"
        time.sleep(0.02)


def _kill_sessions(processes: list[subprocess.Popen]) -> None:
    for process in processes:
        try:
            os.killpg(process.pid, signal.SIGKILL)  # the coordinator and any worker left in its session
        except ProcessLookupError:
            pass
        process.wait()


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists and is not a zombie (killed, waiting to be reaped)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    stat = Path(f"/proc/{pid}/stat")
    try:
        return stat.read_text().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except FileNotFoundError:
        return not stat.parent.parent.exists()  # gone meanwhile, or a system without /proc


def test_two_coordinators_started_together_share_the_runs_and_run_each_once(tmp_path):
    """Both coordinators find all four runs missing; the claims in the index give each run to one of them."""
    path = _write_sweep(tmp_path, FOUR_SEEDS)
    log, release = tmp_path / "starts.log", tmp_path / "release"
    first = _start_coordinator(path, log, release, tmp_path / "first.out")
    second = _start_coordinator(path, log, release, tmp_path / "second.out")
    try:
        # one worker each: once two runs have started, each coordinator is running one, blocked until released
        _wait_until(lambda: len(_starts(log)) >= 2, "two runs started", [first, second])
        release.touch()
        for process in (first, second):
            process.wait(timeout=120)
    finally:
        _kill_sessions([first, second])
    outputs = [(tmp_path / name).read_text() for name in ("first.out", "second.out")]
    assert (first.returncode, second.returncode) == (0, 0), outputs
    starts = _starts(log)
    assert Counter(seed for seed, _, _ in starts) == {0: 1, 1: 1, 2: 1, 3: 1}, starts  # each run executed once
    assert {coordinator for _, coordinator, _ in starts} == {first.pid, second.pid}  # and the work was shared
    for output in outputs:  # each coordinator returns the final counts, the other's runs included
        assert json.loads(output.splitlines()[-1]) == {"pending": 0, "running": 0, "done": 4, "failed": 0}
    rows = _index(tmp_path / "sweep")
    assert [(r["status"], r["attempts"]) for r in rows] == [("done", 1)] * 4
    assert all(r["claim_pid"] is None for r in rows)  # every claim released at the end


@pytest.mark.parametrize("guards", [
    "both",  # as the runner sets them up
    pytest.param("pdeathsig", marks=pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl is Linux's")),
    "watchdog",  # the portable one alone: what a system without prctl has
])
def test_a_coordinator_killed_by_sigkill_leaves_no_worker_running(tmp_path, guards):
    """The worker of a killed coordinator must not go on with its run (or block for ever afterwards); each guard suffices."""
    path = _write_sweep(tmp_path, FOUR_SEEDS)
    log, release = tmp_path / "starts.log", tmp_path / "never-released"
    coordinator = _start_coordinator(path, log, release, tmp_path / "coordinator.out", guards=guards)
    try:
        _wait_until(lambda: len(_starts(log)) >= 1, "a run started", [coordinator])
        [(_, parent, worker)] = _starts(log)
        assert parent == coordinator.pid and _alive(worker)
        os.kill(coordinator.pid, signal.SIGKILL)  # the coordinator alone, not its process group
        coordinator.wait()
        deadline = time.monotonic() + 20.0  # a grace time, far above the worker's reaction
        while _alive(worker) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _alive(worker), "the worker outlived its coordinator"
    finally:
        _kill_sessions([coordinator])



def test_a_coordinator_waits_for_a_run_another_holds_and_takes_it_over_when_that_one_dies(tmp_path):
    """The second coordinator finds the only run claimed by a live first one: it waits, it does not run it.

    Once the first is killed (its worker with it), the claim names a process gone from this host:
    the waiting coordinator takes the run over at once, runs it, and ends with every run done.
    """
    path = _write_sweep(tmp_path, '[sweep]\nbase = "tiny.toml"\n[grid]\nseed = [0]\n')
    log, release, waiting_output = tmp_path / "starts.log", tmp_path / "release", tmp_path / "second.out"
    first = _start_coordinator(path, log, release, tmp_path / "first.out")
    second = None
    try:
        _wait_until(lambda: len(_starts(log)) == 1, "the first coordinator's run started", [first])
        second = _start_coordinator(path, log, release, waiting_output, progress=True)
        _wait_until(lambda: "running in another coordinator" in waiting_output.read_text(), "the second waiting",
                    [first, second])
        assert f"pid {first.pid} on {socket.gethostname()}" in waiting_output.read_text()
        assert len(_starts(log)) == 1  # waiting: the run was not started a second time
        os.kill(first.pid, signal.SIGKILL)
        first.wait()  # reaped: its pid is gone from this host
        release.touch()
        second.wait(timeout=120)
    finally:
        _kill_sessions([first] + ([second] if second else []))
    assert second.returncode == 0, waiting_output.read_text()
    assert [(seed, coordinator) for seed, coordinator, _ in _starts(log)] == [(0, first.pid), (0, second.pid)]
    assert json.loads(waiting_output.read_text().splitlines()[-1])["done"] == 1
    [row] = _index(tmp_path / "sweep")
    assert (row["status"], row["attempts"], row["claim_pid"]) == ("done", 2, None)


# --- the claims in the index, one rule at a time ------------------------------------------------


def _index_of_three_runs(folder: Path) -> SweepIndex:
    index = SweepIndex(folder)
    for position, key in enumerate(("a", "b", "c")):
        index.add(key, position, {"seed": position}, f"runs/{key}")
    return index


def _gone_pid() -> int:
    """The pid of a process that has ended and been reaped."""
    process = subprocess.Popen([sys.executable, "-c", "pass"])
    process.wait()
    return process.pid


def test_claims_go_in_file_order_and_a_live_coordinators_claim_is_respected(tmp_path):
    index = _index_of_three_runs(tmp_path)
    try:
        me, other = Coordinator.this_process(), Coordinator.this_process()  # two coordinators, both alive here
        assert index.claim_next(other, ["a", "b", "c"])["key"] == "a"
        assert index.claim_next(me, ["a", "b", "c"])["key"] == "b"  # not a: the other holds it
        assert index.claim_next(me, ["a", "b", "c"])["key"] == "c"  # not b again: me holds it already
        assert index.claim_next(me, ["a", "b", "c"]) is None
        assert [row["key"] for row in index.held_elsewhere(me, ["a", "b", "c"])] == ["a"]
        index.set_done("a", {"L": 1.0}, 1.0)  # recording a run ends its claim
        assert index.held_elsewhere(me, ["a", "b", "c"]) == []
        index.release(me)  # on the way out: b and c are free again
        assert index.claim_next(other, ["a", "b", "c"])["key"] == "b"
        assert index.claim_next(me, ["a"]) is None  # only the runs asked for: a is done
    finally:
        index.close()


def test_a_claim_whose_coordinator_is_gone_from_this_host_is_taken_over_at_once(tmp_path):
    index = _index_of_three_runs(tmp_path)
    try:
        dead = Coordinator("dead-token", _gone_pid(), socket.gethostname())
        index.claim_next(dead, ["a"])
        index.set_running("a")  # it was running the run when it died
        me = Coordinator.this_process()
        assert index.held_elsewhere(me, ["a"]) == []
        row = index.claim_next(me, ["a"])
        assert (row["key"], row["status"]) == ("a", "running")
        assert index.rows()[0]["claim_token"] == me.token
    finally:
        index.close()


def test_a_claim_from_another_host_holds_until_its_lease_lapses(tmp_path, monkeypatch):
    index = _index_of_three_runs(tmp_path)
    try:
        # its pid means nothing here (this pid is gone here), so only its lease can end the claim
        elsewhere = Coordinator("remote-token", _gone_pid(), socket.gethostname() + "-elsewhere")
        index.claim_next(elsewhere, ["a"])
        me = Coordinator.this_process()
        assert index.claim_next(me, ["a"]) is None and len(index.held_elsewhere(me, ["a"])) == 1
        index.renew(elsewhere)
        claimed_until = index.rows()[0]["claim_until"]
        monkeypatch.setattr(time, "time", lambda: claimed_until + 1.0)  # the lease's end has passed, unrenewed
        assert index.held_elsewhere(me, ["a"]) == []
        assert index.claim_next(me, ["a"])["key"] == "a"
    finally:
        index.close()


def test_a_failed_run_is_retried_once_not_again_after_another_coordinator_retried_it(tmp_path):
    index = _index_of_three_runs(tmp_path)
    try:
        index.set_running("a")
        index.set_failed("a", "RuntimeError: boom")
        retry = index.failed_attempts()
        assert retry == {"a": 1}
        me, other = Coordinator.this_process(), Coordinator.this_process()
        assert index.claim_next(me, ["a"]) is None  # failed runs are not run again unless asked to
        assert index.claim_next(other, ["a"], retry)["key"] == "a"
        index.set_running("a")
        index.set_failed("a", "RuntimeError: boom again")  # the other's retry failed too
        assert index.claim_next(me, ["a"], retry) is None  # me asked for a retry, and it has been made
    finally:
        index.close()


def test_an_index_written_before_the_claims_gets_their_columns(tmp_path):
    with sqlite3.connect(tmp_path / "index.sqlite") as connection:  # the layout without the claim columns
        connection.executescript("""
            CREATE TABLE runs (key TEXT PRIMARY KEY, position INTEGER, params TEXT NOT NULL, status TEXT NOT NULL,
                metrics TEXT, wall_s REAL, error TEXT, attempts INTEGER NOT NULL DEFAULT 0, started REAL,
                finished REAL, directory TEXT NOT NULL);
            CREATE TABLE sweep (started REAL, source TEXT);
            INSERT INTO runs (key, position, params, status, directory) VALUES ('a', 0, '{}', 'running', 'runs/a');
        """)
    connection.close()
    index = SweepIndex(tmp_path)
    try:
        me = Coordinator.this_process()
        row = index.claim_next(me, ["a"])  # a run left running by a coordinator of before: nobody holds it
        assert (row["key"], index.rows()[0]["claim_pid"]) == ("a", me.pid)
    finally:
        index.close()
