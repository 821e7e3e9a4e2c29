"""Execute a sweep: the missing runs on a local process pool or an existing Dask cluster.

``run_sweep(path)`` (``pydem-edu sweep FILE.toml``):

* reads and validates the sweep file (:mod:`pydem_edu.sweeps.spec`) before anything runs;
* registers every run in ``DIR/index.sqlite`` (:mod:`pydem_edu.sweeps.index`, written here only)
  and runs the ones that are missing: not done, or done but without their ``metrics.json``;
  failed runs are run again only with ``retry_failed``;
* each run writes its own directory ``DIR/runs/KEY`` as ``pydem-edu run`` does (without VTK and
  animation); a directory that already holds a ``metrics.json`` is never overwritten (its result
  is taken as it is), one without is an interrupted attempt and is cleared first;
* workers: ``workers`` local processes (default: the number of cores), which end with their
  coordinator however it dies (:mod:`pydem_edu.sweeps.processes`), or, with ``scheduler``, the
  workers of the Dask distributed cluster at that address (Dask's own ``Client``; Dask
  reschedules the run of a worker that dies, and reports ``KilledWorker`` after
  ``distributed.scheduler.allowed-failures`` deaths, 3 by default);
* a run that raises is recorded as failed with its error, the others go on; a local worker
  process that dies breaks the pool: the runs it lost that had not started go to a new pool, the
  ones that had started run once more, each alone, and one whose lone worker dies too is recorded
  as failed (``_run_locally``);
* one progress line: done / running / failed of the total, and the ETA.

Killed at any point and started again, a sweep runs only what is missing.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import time as wallclock
import traceback
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures import as_completed as local_as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict
from pathlib import Path

from pydem_edu.errors import InputError
from pydem_edu.io.files import make_directory
from pydem_edu.sweeps.index import SweepIndex
from pydem_edu.sweeps.processes import end_with_coordinator
from pydem_edu.sweeps.spec import SweepSpec, load_sweep
from pydem_edu.validation import require_count


def summarize(metrics: dict) -> dict:
    """The numbers of a run's metrics.json that the index keeps: its measurements and how it ended."""
    summary = {k: v for k, v in (metrics.get("ours") or {}).items() if isinstance(v, int | float | bool) or v is None}
    summary["at_rest"] = bool(metrics.get("at_rest"))
    summary["stop_reason"] = metrics.get("stop_reason", "")
    summary["simulated_s"] = metrics.get("simulated_time_after_release_s")
    return summary


def execute_run(kind: str, scenario_fields: dict, directory: str, cache_dir: str | None = None) -> dict:
    """Run one scenario of ``kind`` (a registered kind's name, :mod:`pydem_edu.scenarios.kinds`) into
    ``directory`` (in a worker process); returns {"metrics", "wall_s", "reused"}."""
    out = Path(directory)
    done = out / "metrics.json"
    if done.exists():  # finished earlier (the coordinator stopped before recording it): never redone
        metrics = json.loads(done.read_text())
        return {"metrics": summarize(metrics), "wall_s": metrics.get("wall_time_s", {}).get("total"), "reused": True}
    if out.exists():  # the remains of an interrupted attempt
        shutil.rmtree(out)
    out.mkdir(parents=True)
    started = wallclock.perf_counter()
    from pydem_edu.scenarios.kinds import scenario_kind

    scenario_type = scenario_kind(kind)
    scenario_type.run_function()(scenario_type.scenario_class(**scenario_fields), out, cache_dir=cache_dir,
                                 progress=False, vtk=False, animation=False)
    wall_s = wallclock.perf_counter() - started
    # summarised from the file, as a reused run is: the index then holds what metrics.json says (null, not NaN)
    return {"metrics": summarize(json.loads(done.read_text())), "wall_s": wall_s, "reused": False}


class _Progress:
    def __init__(self, total: int, concurrency: int, enabled: bool) -> None:
        self.total, self.concurrency, self.enabled = total, max(1, concurrency), enabled
        self.started = wallclock.perf_counter()
        self.finished_walls: list[float] = []

    def show(self, counts: dict[str, int], running: int) -> None:
        if not self.enabled:
            return
        done, failed = counts.get("done", 0), counts.get("failed", 0)
        finished = done + failed
        width = 30
        filled = int(width * finished / max(self.total, 1))
        left = self.total - finished
        eta = ""
        if self.finished_walls and left:
            mean = sum(self.finished_walls) / len(self.finished_walls)
            seconds = mean * left / self.concurrency
            eta = f"  ETA {int(seconds // 60)}m{int(seconds % 60):02d}s"
        sys.stderr.write(f"\r[{'#' * filled}{' ' * (width - filled)}] {done}/{self.total} done, {running} running, "
                         f"{failed} failed{eta}   ")
        sys.stderr.flush()

    def note(self, text: str) -> None:
        """A line of its own, under the progress line (only when progress is shown)."""
        if self.enabled:
            sys.stderr.write(f"\n{text}\n")

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write(f"\n{self.total} runs accounted for in {wallclock.perf_counter() - self.started:.0f} s\n")


def _error_text(error: BaseException) -> str:
    lines = traceback.format_exception_only(type(error), error)
    return "".join(lines).strip()


def run_sweep(path: str | Path, out: str | Path | None = None, workers: int | None = None,
              scheduler: str | None = None, retry_failed: bool = False, progress: bool = True) -> dict[str, int]:
    """Run the missing runs of the sweep file ``path`` into ``out`` (default: the file's name without .toml).

    Returns the index's final counts by status.
    """
    if workers is not None:
        require_count("workers", workers)
    spec = load_sweep(path)
    out = Path(out) if out is not None else Path(path).with_suffix("")
    make_directory(out, "sweep directory")
    (out / "runs").mkdir(exist_ok=True)
    index = SweepIndex(out)
    try:
        index.record_start(spec.source)
        todo = _missing_runs(spec, index, out, retry_failed)
        if scheduler:
            _run_on_dask(spec, index, out, todo, scheduler, progress)
        else:
            _run_locally(spec, index, out, todo, workers or os.cpu_count() or 1, progress)
        return index.counts()
    finally:
        index.close()


def _missing_runs(spec: SweepSpec, index: SweepIndex, out: Path, retry_failed: bool) -> list[tuple[str, dict]]:
    keys = []
    for position, params in enumerate(spec.runs):
        key = spec.key(params)
        index.add(key, position, params, f"runs/{key}")
        keys.append(key)
    rows = {row["key"]: row for row in index.rows()}
    todo = []
    for key in keys:
        row = rows[key]
        finished = (out / row["directory"] / "metrics.json").exists()
        if row["status"] == "done" and finished:
            continue
        if row["status"] == "failed" and not retry_failed:
            continue
        todo.append((key, asdict(spec.scenario(row["params"]))))
    return todo


def _record(index: SweepIndex, key: str, result: dict, bar: _Progress) -> None:
    index.set_done(key, result["metrics"], result["wall_s"] if result["wall_s"] is not None else float("nan"))
    if result["wall_s"] is not None and not result.get("reused"):
        bar.finished_walls.append(result["wall_s"])


def _run_locally(spec: SweepSpec, index: SweepIndex, out: Path, todo: list[tuple[str, dict]], workers: int,
                 progress: bool) -> None:
    """Run ``todo`` on pools of ``workers`` local processes, and go on when a worker process dies.

    A worker that dies (a crash in compiled code, the out-of-memory killer) breaks its whole pool:
    every run not finished there reports BrokenProcessPool, without saying which run killed it.
    The lost runs that had not started (no run directory yet) go to a new pool as they are; the
    ones that had started are suspects, and each runs once more alone, in a pool of one worker.
    A suspect whose lone worker dies too is recorded as failed; the others of the sweep go on.
    """
    bar = _Progress(len(spec.runs), workers, progress)
    cache = str(out / "packings")
    queue = list(todo)
    while queue:
        lost = _run_pool(spec, index, out, queue, workers, cache, bar)
        started = [run for run in lost if (out / "runs" / run[0]).exists()]
        suspects = started or lost  # none had started (a worker died between runs): each is tried alone
        if lost:
            bar.note(f"a worker process died: {len(suspects)} run(s) that had started run again one at a time, "
                     f"{len(lost) - len(suspects)} go to a new pool")
        for key, fields in suspects:
            if _run_pool(spec, index, out, [(key, fields)], 1, cache, bar):
                index.set_failed(key, "its worker process died during the run, also when it ran alone "
                                      "(BrokenProcessPool)")
        queue = [run for run in lost if run not in suspects]
    bar.close()


def _run_pool(spec: SweepSpec, index: SweepIndex, out: Path, runs: list[tuple[str, dict]], workers: int,
              cache: str, bar: _Progress) -> list[tuple[str, dict]]:
    """Run ``runs`` on one new pool of ``workers`` processes, recording each in the index.

    Each worker is tied to this coordinator (:func:`end_with_coordinator`): it ends when the coordinator dies.

    Returns the runs lost because the pool broke (a worker process died), in the order of ``runs``.
    """
    for key, _ in runs:  # interrupted attempts, cleared first: then a run directory means "started in this pool"
        directory = out / "runs" / key
        if directory.exists() and not (directory / "metrics.json").exists():
            shutil.rmtree(directory)
    lost: list[tuple[str, dict]] = []
    # the pool is created, used and shut down by this one thread: the parent whose exit the workers watch
    with ProcessPoolExecutor(max_workers=workers, initializer=end_with_coordinator, initargs=(os.getpid(),)) as pool:
        futures = {}
        for number, (key, fields) in enumerate(runs):
            try:
                future = pool.submit(execute_run, spec.kind, fields, str(out / "runs" / key), cache)
            except BrokenProcessPool:  # a worker died before every run was submitted
                lost.extend(runs[number:])
                break
            index.set_running(key)
            futures[future] = (key, fields)
        running = len(futures)
        bar.show(index.counts(), running)
        for future in local_as_completed(futures):
            key, fields = futures[future]
            running -= 1
            try:
                _record(index, key, future.result(), bar)
            except BrokenProcessPool:
                lost.append((key, fields))
            except Exception as error:  # the run's own error: recorded, the others go on
                index.set_failed(key, _error_text(error))
            bar.show(index.counts(), running)
    order = {key: number for number, (key, _) in enumerate(runs)}
    return sorted(lost, key=lambda run: order[run[0]])


def _run_on_dask(spec: SweepSpec, index: SweepIndex, out: Path, todo: list[tuple[str, dict]], scheduler: str,
                 progress: bool) -> None:
    from distributed import Client, as_completed

    try:
        client = Client(scheduler, timeout="30s")
    except (OSError, ValueError) as error:  # no scheduler there, or not an address
        raise InputError(f"scheduler = {scheduler!r}: cannot connect to a Dask scheduler there ({error})") from None
    with client:
        workers = max(1, sum(w["nthreads"] for w in client.scheduler_info()["workers"].values()))
        bar = _Progress(len(spec.runs), workers, progress)
        cache = str((out / "packings").resolve())
        futures = {}
        for key, fields in todo:
            index.set_running(key)
            # no retries=: those rerun a run that raised, and a run's own error comes back the same.  A run
            # whose worker dies is rescheduled by the scheduler itself, up to its allowed-failures (3 by
            # default) deaths, after which the future raises KilledWorker and the run is recorded as failed.
            future = client.submit(execute_run, spec.kind, fields, str((out / "runs" / key).resolve()), cache,
                                   key=f"pydem-run-{key}-{wallclock.time_ns()}", pure=False)
            futures[future] = key
        running = len(futures)
        bar.show(index.counts(), running)
        for future in as_completed(list(futures)):
            key = futures[future]
            running -= 1
            try:
                _record(index, key, future.result(), bar)
            except Exception as error:  # the run's error, or KilledWorker after repeated worker deaths
                index.set_failed(key, _error_text(error))
            bar.show(index.counts(), running)
        bar.close()
