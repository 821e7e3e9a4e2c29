"""Execute a sweep: the missing runs on a local process pool or an existing Dask cluster.

``run_sweep(path)`` (``pydem-edu sweep FILE.toml``):

* reads and validates the sweep file (:mod:`pydem_edu.sweeps.spec`) before anything runs;
* registers every run in ``DIR/index.sqlite`` (:mod:`pydem_edu.sweeps.index`, written here only)
  and runs the ones that are missing: not done, or done but without their ``metrics.json``;
  failed runs are run again only with ``retry_failed``;
* each run writes its own directory ``DIR/runs/KEY`` as ``pydem-edu run`` does (without VTK and
  animation); a directory that already holds a ``metrics.json`` is never overwritten (its result
  is taken as it is), one without is an interrupted attempt and is cleared first;
* workers: ``workers`` local processes (default: the number of cores), or, with ``scheduler``,
  the workers of the Dask distributed cluster at that address (Dask's own ``Client``; Dask
  reschedules the run of a worker that dies, and reports ``KilledWorker`` after a few deaths);
* a run that raises is recorded as failed with its error, the others go on; a local worker
  process that dies breaks the pool: its runs are submitted once more to a new pool, then
  recorded as failed;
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

from pydem_edu.io.files import make_directory
from pydem_edu.sweeps.index import SweepIndex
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
    """Run one scenario into ``directory`` (in a worker process); returns {"metrics", "wall_s", "reused"}."""
    out = Path(directory)
    done = out / "metrics.json"
    if done.exists():  # finished earlier (the coordinator stopped before recording it): never redone
        metrics = json.loads(done.read_text())
        return {"metrics": summarize(metrics), "wall_s": metrics.get("wall_time_s", {}).get("total"), "reused": True}
    if out.exists():  # the remains of an interrupted attempt
        shutil.rmtree(out)
    out.mkdir(parents=True)
    started = wallclock.perf_counter()
    if kind == "chute":
        from pydem_edu.runs.chute import run_chute
        from pydem_edu.scenarios.chute import ChuteScenario

        metrics = run_chute(ChuteScenario(**scenario_fields), out, cache_dir=cache_dir, progress=False, vtk=False,
                            animation=False)
    else:
        from pydem_edu.runs.avalanche import run_avalanche
        from pydem_edu.scenarios.avalanche import AvalancheScenario

        metrics = run_avalanche(AvalancheScenario(**scenario_fields), out, cache_dir=cache_dir, progress=False,
                                vtk=False, animation=False)
    return {"metrics": summarize(metrics), "wall_s": wallclock.perf_counter() - started, "reused": False}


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
    bar = _Progress(len(spec.runs), workers, progress)
    cache = str(out / "packings")
    attempts: dict[str, int] = {}
    queue = list(todo)
    while queue:
        broken: list[tuple[str, dict]] = []
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {}
            for key, fields in queue:
                index.set_running(key)
                attempts[key] = attempts.get(key, 0) + 1
                futures[pool.submit(execute_run, spec.kind, fields, str(out / "runs" / key), cache)] = (key, fields)
            running = len(futures)
            bar.show(index.counts(), running)
            for future in local_as_completed(futures):
                key, fields = futures[future]
                running -= 1
                try:
                    _record(index, key, future.result(), bar)
                except BrokenProcessPool:
                    if attempts[key] < 2:
                        broken.append((key, fields))
                    else:
                        index.set_failed(key, "a worker process died during the run (twice): BrokenProcessPool")
                except Exception as error:  # the run's own error: recorded, the others go on
                    index.set_failed(key, _error_text(error))
                bar.show(index.counts(), running)
        queue = broken  # the pool broke: the runs it lost go once more to a new pool
    bar.close()


def _run_on_dask(spec: SweepSpec, index: SweepIndex, out: Path, todo: list[tuple[str, dict]], scheduler: str,
                 progress: bool) -> None:
    from distributed import Client, as_completed

    try:
        client = Client(scheduler, timeout="30s")
    except (OSError, ValueError) as error:  # no scheduler there, or not an address
        raise ValueError(f"scheduler = {scheduler!r}: cannot connect to a Dask scheduler there ({error})") from None
    with client:
        workers = max(1, sum(w["nthreads"] for w in client.scheduler_info()["workers"].values()))
        bar = _Progress(len(spec.runs), workers, progress)
        cache = str((out / "packings").resolve())
        futures = {}
        for key, fields in todo:
            index.set_running(key)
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
