"""Pool workers whose coordinator dies.

* A coordinator killed by SIGKILL takes its local pool workers with it: none is left running.

The coordinators are child processes running a script that replaces ``run_avalanche`` by a
stand-in (inherited by the forked pool workers), so the tests need the ``fork`` start method.
Their ordering is made deterministic with files: each stand-in run waits for a ``release`` file.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.test_sweeps import TINY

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


